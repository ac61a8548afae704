"""The class report: scores, the summary table, and the files an instructor
takes away (``grades.csv``, ``gradebook.csv``, ``results.json``, one feedback
file per student, Gradescope's ``results.json``).

Every file is written by the grader alone, after all students, atomically
(a temporary file in the same folder, then a rename that replaces a link
rather than following it).
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, NotRequired, TypedDict

from kit.errors import KitError
from kit.files import spreadsheet_text
from kit.grading.exercises import lesson_number
from kit.scenario.values import text as escaped

#: The output folders of the feedback files (left out as students on a regrade).
FEEDBACK_DIR, GRADESCOPE_DIR = "_feedback", "_gradescope"


# --- The records (JSON lines) the plugin writes and the runner reads -------------


class ItemRecord(TypedDict):
    """A grader's test, as collected: its points come from here only."""

    type: Literal["item"]
    id: str  # the test's path and name, an argument for pytest
    lesson: str
    name: str
    max: int


class StartRecord(TypedDict):
    """A test has started (the runner's watch sees which one is running)."""

    type: Literal["start"]
    id: str


class Outcome(TypedDict):
    """A test's outcome as a results file holds it: all the runner trusts of
    it (:func:`kit.grading.runner.read_records` checks these fields)."""

    type: Literal["test"]
    id: str
    passed: bool
    message: str
    output: NotRequired[object]


class TestRecord(TypedDict):
    """A test's result with the points the graders give it: what the plugin
    writes, :func:`kit.grading.run_graders` returns and :class:`Grades` holds."""

    type: Literal["test"]
    id: str
    lesson: str
    name: str
    max: int
    passed: bool
    message: str
    points: NotRequired[int]  # set when the test has ended
    output: NotRequired[str]


class WarningRecord(TypedDict):
    """Something the instructor should see (a copy of the kit's source)."""

    type: Literal["warning"]
    lesson: NotRequired[str]
    message: str


#: A line of a results file, once checked.
Record = ItemRecord | StartRecord | Outcome | WarningRecord


def scores(records: Iterable[TestRecord]) -> dict[str, tuple[int, int]]:
    """Points and maximum of each lesson, from test records.

    Examples
    --------
    >>> scores([{"lesson": "01_a", "points": 2, "max": 2},
    ...         {"lesson": "01_a", "points": 0, "max": 3}])
    {'01_a': (2, 5)}
    """
    out: dict[str, list[int]] = {}
    for r in records:
        s = out.setdefault(r["lesson"], [0, 0])
        s[0] += r["points"]
        s[1] += r["max"]
    return {k: (v[0], v[1]) for k, v in sorted(out.items())}


def score_lines(records: list[TestRecord], verbose: bool = True) -> list[str]:
    """The lines that end a graded run: each test, then the scores."""
    lines = []
    by_lesson = scores(records)
    width = max((len(k) for k in by_lesson), default=5)
    for lesson, (pts, mx) in by_lesson.items():
        if verbose:
            lines.append(f"{lesson}")
            for r in records:
                if r["lesson"] != lesson:
                    continue
                mark = "PASS" if r["passed"] else "FAIL"
                lines.append(f"  {mark} {r['points']:>2}/{r['max']:<2} {r['name']}")
                if r["message"]:
                    lines.append(f"             hint: {r['message']}")
        lines.append(f"{lesson:<{width}}  score: {pts}/{mx}")
    total = (
        sum(p for p, _ in by_lesson.values()),
        sum(m for _, m in by_lesson.values()),
    )
    lines.append(f"{'total':<{width}}  score: {total[0]}/{total[1]}")
    return lines


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        raise KitError(f"{path} is a folder: cannot write the grades there")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _folder(path: Path) -> Path:
    """``path`` as a real folder of the grader's (never a link)."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise KitError(f"{path} is a link or a file, not a folder: remove it first")
    path.mkdir(parents=True, exist_ok=True)
    return path


@dataclass
class Grades:
    """The outcome of :func:`kit.grading.grade`: per student, per lesson, per test."""

    lessons: list[str]
    maxima: dict[str, int]
    results: dict[str, list[TestRecord]]
    warnings: dict[str, list[str]] = field(default_factory=dict)
    sandbox: str = ""

    def points(self, student: str, lesson: str) -> int:
        return sum(r["points"] for r in self.results[student] if r["lesson"] == lesson)

    def total(self, student: str) -> int:
        return sum(r["points"] for r in self.results[student])

    def table(self) -> str:
        """The summary table: one row per student, one column per lesson."""
        heads = [lesson_number(n) or n for n in self.lessons]
        # (a folder's name may hold control characters: shown escaped)
        shown = {s: escaped(s) for s in self.results}
        width = max([len("student")] + [len(v) for v in shown.values()])
        cols = [
            max(len(h), len(f"{self.maxima[n]}/{self.maxima[n]}"))
            for h, n in zip(heads, self.lessons, strict=True)
        ]
        total_max = sum(self.maxima.values())
        tw = max(len("total"), len(f"{total_max}/{total_max}"))
        rows = [
            "  ".join(
                [f"{'student':<{width}}"]
                + [f"{h:>{c}}" for h, c in zip(heads, cols, strict=True)]
                + [f"{'total':>{tw}}"]
            )
        ]
        for s in self.results:
            cells = [
                f"{f'{self.points(s, n)}/{self.maxima[n]}':>{c}}"
                for n, c in zip(self.lessons, cols, strict=True)
            ]
            flag = "  (warnings)" if self.warnings.get(s) else ""
            rows.append(
                "  ".join(
                    [f"{shown[s]:<{width}}"]
                    + cells
                    + [f"{f'{self.total(s)}/{total_max}':>{tw}}"]
                )
                + flag
            )
        return "\n".join(rows)

    def _tests(self, student: str, lesson: str) -> list[dict]:
        keys = ("name", "points", "max", "passed", "message", "output")
        return [
            {k: r.get(k, "") for k in keys}
            for r in self.results[student]
            if r["lesson"] == lesson
        ]

    def to_json(self) -> dict:
        return {
            "sandbox": self.sandbox,
            "lessons": {n: self.maxima[n] for n in self.lessons},
            "students": {
                s: {
                    "total": self.total(s),
                    "max": sum(self.maxima.values()),
                    "warnings": self.warnings.get(s, []),
                    "lessons": {
                        n: {
                            "points": self.points(s, n),
                            "max": self.maxima[n],
                            "tests": self._tests(s, n),
                        }
                        for n in self.lessons
                    },
                }
                for s in self.results
            },
        }

    def grades_csv(self) -> str:
        """One row per student and lesson: ``student, lesson, points, max``."""
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["student", "lesson", "points", "max"])
        for s in self.results:
            for n in self.lessons:
                w.writerow([spreadsheet_text(s), n, self.points(s, n), self.maxima[n]])
        return buf.getvalue()

    def gradebook_csv(self) -> str:
        """One row per student, one column per lesson and the total: the
        shape a gradebook (Moodle, Canvas, a spreadsheet) imports."""
        buf = io.StringIO()
        w = csv.writer(buf)
        total_max = sum(self.maxima.values())
        w.writerow(
            ["student", *(f"{n} [{self.maxima[n]}]" for n in self.lessons)]
            + [f"total [{total_max}]"]
        )
        for s in self.results:
            points = (self.points(s, n) for n in self.lessons)
            w.writerow([spreadsheet_text(s), *points, self.total(s)])
        return buf.getvalue()

    def feedback(self, student: str) -> str:
        """A student's feedback: each test, its points, its hint, its output."""
        total_max = sum(self.maxima.values())
        lines = [f"# {student}: {self.total(student)}/{total_max}", ""]
        for w in self.warnings.get(student, []):
            lines.append(f"warning: {w}")
        for n in self.lessons:
            lines += ["", f"## {n}: {self.points(student, n)}/{self.maxima[n]}", ""]
            for t in self._tests(student, n):
                mark = "PASS" if t["passed"] else "FAIL"
                lines.append(f"- {mark} {t['points']}/{t['max']} {t['name']}")
                if t["message"]:
                    lines.append(f"  hint: {t['message']}")
                if t["output"]:
                    out = t["output"].rstrip()[:800]
                    lines += ["  output:", *("    " + x for x in out.splitlines())]
        return "\n".join(lines) + "\n"

    def gradescope(self, student: str) -> dict:
        """Gradescope's autograder ``results.json`` for one student."""
        tests = [
            {
                "name": f"{n} {t['name']}",
                "score": t["points"],
                "max_score": t["max"],
                "output": "\n".join(x for x in (t["message"], t["output"][:800]) if x),
            }
            for n in self.lessons
            for t in self._tests(student, n)
        ]
        doc = {
            "score": self.total(student),
            "output": "\n".join(self.warnings.get(student, [])),
            "tests": tests,
        }
        return doc

    def write(self, out: Path, format: str = "kit") -> list[Path]:
        """Write the report into ``out``: ``grades.csv``, ``gradebook.csv``,
        ``results.json`` (the kit's, or with ``format="gradescope"`` and one
        student, Gradescope's) and ``_feedback/<student>.md``; with
        ``format="gradescope"`` also ``_gradescope/<student>.json``."""
        out = _folder(Path(out))
        written = []
        for name, text in (
            ("grades.csv", self.grades_csv()),
            ("gradebook.csv", self.gradebook_csv()),
        ):
            write_atomic(out / name, text)
            written.append(out / name)
        doc = self.to_json()
        if format == "gradescope":
            scope = _folder(out / GRADESCOPE_DIR)
            for s in self.results:
                write_atomic(
                    scope / f"{s}.json", json.dumps(self.gradescope(s), indent=1)
                )
            if len(self.results) == 1:
                doc = self.gradescope(next(iter(self.results)))
        write_atomic(out / "results.json", json.dumps(doc, indent=1) + "\n")
        written.append(out / "results.json")
        fb = _folder(out / FEEDBACK_DIR)
        for s in self.results:
            write_atomic(fb / f"{s}.md", self.feedback(s))
        written.append(fb)
        return written
