"""Running the graders: ``kit check`` (one lesson, a student's own machine)
and ``kit grade`` (every lesson, every student of a class).

The graders run in a pytest process of the grader's (:mod:`kit.grading.plugin`)
for each student; that process starts the student's sandboxed worker.  The
maximum of each lesson is taken from the graders themselves (collected once,
with no student code), never from a student's run; a student's records are
matched against them, and a record that is missing or unreadable costs that
test only.  A student whose run fails in any way gets 0 on what did not run,
with a message; the class goes on.
"""

from __future__ import annotations

import json
import os
import secrets
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path
from typing import TypeGuard

import numpy as np

from kit.errors import KitError
from kit.grading.checks import DEFAULT_TIMEOUT
from kit.grading.exercises import find_lessons, find_lessons_dir, lesson_number
from kit.grading.report import (
    Grades,
    ItemRecord,
    Outcome,
    Record,
    TestRecord,
    WarningRecord,
)
from kit.grading.sandbox import (
    PYTHON_ENV,
    Limits,
    bwrap_problem,
    kill_group,
    sandbox_status,
)

#: Extra seconds past a test's own limit before its process is stopped from outside.
GRACE = 5.0
#: Seconds the graders may take to be collected before the process is stopped.
COLLECT_LIMIT = 120.0
#: How many times a student's run is restarted after a test stopped the process.
RESTARTS = 10
#: Seconds all of one student's tests may take, by default.
STUDENT_TIMEOUT = 600.0
_MESSAGE = 500
DEFAULT_LIMITS = Limits()


def _env(
    submission: Path | None,
    lessons_dir: Path,
    results: Path,
    reference_mode: bool,
    limits: Limits,
    sandbox: bool,
) -> dict[str, str]:
    """The environment of a grader's pytest process (:mod:`kit.grading.plugin`
    reads it)."""
    env = dict(os.environ)
    for key in ("KIT_GRADE", "KIT_SUBMISSION", "KIT_RESULTS", "KIT_SANDBOX"):
        env.pop(key, None)
    if reference_mode:
        env["KIT_GRADE"] = "reference"
    if submission is not None:
        env["KIT_SUBMISSION"] = str(submission)
    if not sandbox:
        env["KIT_SANDBOX"] = "off"
    env.setdefault("KIT_RUN", secrets.token_hex(8))
    env.update(
        KIT_LESSONS=str(lessons_dir),
        KIT_RESULTS=str(results),
        KIT_LIMITS=json.dumps(asdict(limits)),
        **PYTHON_ENV,
    )
    return env


def _pytest_command(
    lessons_dir: Path, targets: list[str], timeout: float, collect: bool = False
) -> list[str]:
    cmd = [sys.executable, "-m", "pytest"]
    ini = lessons_dir / "pytest.ini"
    if ini.is_file():
        cmd += ["-c", str(ini)]
    cmd += ["--rootdir", str(lessons_dir), "-p", "kit.grading.plugin"]
    cmd += [
        "-p",
        "no:cacheprovider",
        "-q",
        "--tb=no",
        "--no-header",
        "-p",
        "no:randomly",
    ]
    if collect:
        cmd += ["--collect-only"]
    cmd += [f"--kit-timeout={timeout:g}", *targets]
    return cmd


def _valid(r: object) -> TypeGuard[Record]:
    if not isinstance(r, dict) or not isinstance(r.get("id"), str):
        return False
    kind = r.get("type")
    if kind == "item":
        return (
            isinstance(r.get("lesson"), str)
            and isinstance(r.get("name"), str)
            and type(r.get("max")) is int
            and 0 <= r["max"] <= 1000
        )
    if kind == "test":
        return isinstance(r.get("passed"), bool) and isinstance(r.get("message"), str)
    if kind == "warning":
        return isinstance(r.get("message"), str)
    return kind == "start"


def read_records(path: Path) -> tuple[list[Record], int]:
    """The valid records of a results file, and how many lines were not."""
    if not path.is_file():
        return [], 0
    out: list[Record] = []
    bad = 0
    with open(path, "rb") as f:
        data = f.read(64 * 2**20)
    for line in data.decode("utf-8", errors="replace").splitlines():
        try:
            r = json.loads(line)
        except (json.JSONDecodeError, RecursionError, ValueError):
            bad += 1
            continue
        if _valid(r):
            out.append(r)
        else:
            bad += 1
    return out, bad


def _watch(
    proc: subprocess.Popen[bytes], results: Path, timeout: float, deadline: float
) -> bool:
    """Wait for ``proc``; stop it if a test runs far past its time limit or
    the student's time is up.  True if it was stopped for the latter."""
    started = time.monotonic()
    current, since, size = None, started, -1
    while proc.poll() is None:
        time.sleep(0.05)
        now = time.monotonic()
        new = results.stat().st_size if results.exists() else 0
        if new != size:
            size = new
            records, _ = read_records(results)
            last = records[-1] if records else None
            current = last["id"] if last and last["type"] == "start" else None
            since = now
        stuck = current is not None and now - since > timeout + GRACE
        never = size <= 0 and now - started > COLLECT_LIMIT
        if stuck or never or now > deadline:
            kill_group(proc)
            return now > deadline
    return False


def _zero(item: ItemRecord, message: str) -> TestRecord:
    """A test that did not run, or did not end: no points."""
    return {**item, "type": "test", "passed": False, "points": 0, "message": message}


def _items(
    records: list[Record], lessons_dir: Path, output: str
) -> dict[str, ItemRecord]:
    """The graders' tests by id, from the records of a run (:class:`KitError`
    with the end of the run's ``output`` if it found none)."""
    items = {r["id"]: r for r in records if r["type"] == "item"}
    if not items:
        tail = output[-2000:]
        raise KitError(f"the graders in {lessons_dir} could not run:\n{tail}")
    return items


def collect(
    lessons_dir: Path, targets: list[Path], timeout: float = DEFAULT_TIMEOUT
) -> dict[str, ItemRecord]:
    """The graders' tests by id, each with its lesson, name and points, from
    the graders alone (no student code runs)."""
    lessons_dir = Path(lessons_dir).resolve()
    with tempfile.TemporaryDirectory(prefix="kit-collect-") as tmp:
        results = Path(tmp) / "items.jsonl"
        env = _env(None, lessons_dir, results, True, Limits(), False)
        proc = subprocess.run(
            _pytest_command(lessons_dir, [str(t) for t in targets], timeout, True),
            cwd=tmp,
            env=env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            timeout=COLLECT_LIMIT,
        )
        records, _ = read_records(results)
    return _items(
        records, lessons_dir, (proc.stdout + proc.stderr).decode(errors="replace")
    )


def run_graders(
    lessons_dir: Path,
    targets: list[Path],
    *,
    submission: Path | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    reference_mode: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
    student_timeout: float = STUDENT_TIMEOUT,
    items: dict[str, ItemRecord] | None = None,
) -> list[TestRecord | WarningRecord]:
    """Run the graders ``targets`` (folders or files) for one student and
    return one record per test: ``lesson, name, points, max, passed, message``.

    The graders run in a pytest process of the grader's; the student's code
    in a sandboxed worker it starts (:mod:`kit.grading.sandbox`) with
    ``limits``.  Each test has ``timeout`` seconds and the student
    ``student_timeout`` in all.  ``items`` are the tests as
    :func:`collect` found them: only those count, with their own points.  If
    not given they are collected first, or, in the sandbox (where the student
    cannot reach the records), taken from the run's own records.
    """
    for what, value in (("per test", timeout), ("per student", student_timeout)):
        if not (np.isfinite(value) and value > 0):
            raise KitError(f"the time limit {what} must be positive, got {value:g} s")
    lessons_dir = Path(lessons_dir).resolve()
    own_items = items is None and sandbox and bwrap_problem() is None
    if items is None and not own_items:
        items = collect(lessons_dir, targets, timeout)
    items = items or {}
    done: dict[str, TestRecord] = {}
    warnings: list[str] = []
    args = [str(t) for t in targets]
    deadline = time.monotonic() + student_timeout
    stopped_for_time = False
    with tempfile.TemporaryDirectory(prefix="kit-grade-") as tmp:
        for attempt in range(RESTARTS + 1):
            results = Path(tmp) / f"results-{attempt}.jsonl"
            log = Path(tmp) / f"pytest-{attempt}.log"
            env = _env(
                submission, lessons_dir, results, reference_mode, limits, sandbox
            )
            with open(log, "w", encoding="utf-8") as log_file:
                proc = subprocess.Popen(
                    _pytest_command(lessons_dir, args, timeout),
                    cwd=tmp,
                    env=env,
                    stdin=subprocess.DEVNULL,
                    stdout=log_file,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
                stopped_for_time = _watch(proc, results, timeout, deadline)
            records, bad = read_records(results)
            if own_items and attempt == 0:
                output = log.read_text(encoding="utf-8", errors="replace")
                items = _items(records, lessons_dir, output)
            for r in records:
                if r["type"] == "test" and r["id"] in items:
                    done[r["id"]] = _accept(items[r["id"]], r)
                elif r["type"] == "warning":
                    warnings.append(r["message"][:_MESSAGE])
            starts = [r["id"] for r in records if r["type"] == "start"]
            if starts and starts[-1] in items and starts[-1] not in done:
                done[starts[-1]] = _zero(
                    items[starts[-1]],
                    f"all your tests together ran past the {student_timeout:g} s limit"
                    if stopped_for_time
                    else "this test stopped the grading process: it ran far past "
                    f"its {timeout:g} s limit, or the grader's process ended",
                )
            args = [i for i in items if i not in done]
            if not args or stopped_for_time:
                break
    out: list[TestRecord | WarningRecord] = []
    for i, item in items.items():
        why = "not run"
        if stopped_for_time:
            why = (
                f"not run: all your tests together took more than {student_timeout:g} s"
            )
        out.append(done.get(i) or _zero(item, why))
    for w in dict.fromkeys(warnings):
        out.append({"type": "warning", "lesson": "", "message": w})
    return out


def _accept(item: ItemRecord, r: Outcome) -> TestRecord:
    """A test's record, with the points the graders give it (never the record's)."""
    passed = r["passed"] is True
    return {
        **item,
        "type": "test",
        "passed": passed,
        "points": item["max"] if passed else 0,
        "message": r["message"][:_MESSAGE],
        "output": str(r.get("output", ""))[:2000],
    }


def _select(lessons: dict[str, Path], only: Iterable[str] | None) -> dict[str, Path]:
    if not only:
        return lessons
    chosen = {}
    for name in only:
        num = lesson_number(name)
        if num not in lessons:
            known = ", ".join(p.name for p in lessons.values())
            raise KitError(f"no lesson {name!r}; the lessons are: {known}")
        chosen[num] = lessons[num]
    return dict(sorted(chosen.items()))


def _sandbox_choice(sandbox: bool, require: bool) -> bool:
    if require and (not sandbox or bwrap_problem() is not None):
        why = "--no-sandbox was given" if not sandbox else bwrap_problem()
        raise KitError(f"--require-sandbox: the sandbox is not available ({why})")
    return sandbox


def check(
    lesson: str,
    lessons_dir: Path | None = None,
    *,
    timeout: float = DEFAULT_TIMEOUT,
    reference_mode: bool = False,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
    require_sandbox: bool = False,
) -> list[TestRecord]:
    """Grade one lesson's ``exercise.py`` (``kit check NN``), the same way
    ``kit grade`` does: in a sandboxed worker, over a copy of the lessons."""
    # check() and grade() repeat run_graders' options one by one on purpose:
    # the command line passes them as keywords, and each default is one of
    # this module's constants, so no default is written twice.
    sandbox = _sandbox_choice(sandbox, require_sandbox)
    lessons_dir = find_lessons_dir(lessons_dir)
    chosen = _select(find_lessons(lessons_dir), [lesson])
    records = run_graders(
        lessons_dir,
        list(chosen.values()),
        submission=None if reference_mode else lessons_dir,
        timeout=timeout,
        reference_mode=reference_mode,
        limits=limits,
        sandbox=sandbox,
    )
    return [r for r in records if r["type"] == "test"]


def _extra_targets(tests: Path | None, chosen: dict[str, Path]) -> list[Path]:
    if tests is None:
        return []
    tests = Path(tests)
    if not tests.is_dir():
        raise KitError(f"{tests}: no such folder of extra tests")
    out = []
    for d in sorted(tests.iterdir()):
        if d.is_dir() and lesson_number(d.name) in chosen and any(d.glob("test_*.py")):
            out.append(d.resolve())
    if not out:
        raise KitError(
            f"{tests}: no lesson folders (NN_topic/ with test_*.py) "
            "for the chosen lessons"
        )
    return out


def students_of(submissions: Path) -> list[Path]:
    """The student folders of a submissions folder (hidden ones, links and
    the report's own folders left out)."""
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise KitError(f"{submissions}: no such submissions folder")
    found = [
        d
        for d in sorted(submissions.iterdir())
        if d.is_dir() and not d.is_symlink() and not d.name.startswith((".", "_"))
    ]
    if not found:
        raise KitError(f"{submissions}: no student folders in it")
    return found


def grade(
    submissions: Path,
    lessons_dir: Path | None = None,
    *,
    tests: Path | None = None,
    jobs: int = 1,
    timeout: float = DEFAULT_TIMEOUT,
    only: Iterable[str] | None = None,
    progress: bool = True,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
    require_sandbox: bool = False,
    student_timeout: float = STUDENT_TIMEOUT,
) -> Grades:
    """Grade every student folder of ``submissions`` on every lesson.

    Each student's code runs in their own sandboxed worker (``jobs`` students
    at a time) with ``timeout`` seconds per test and ``student_timeout`` in
    all; ``tests`` is a folder of instructor-only graders
    (``NN_topic/test_*.py``) run with the lessons' own.
    """
    from tqdm import tqdm

    if jobs < 1:
        raise KitError(f"--jobs must be at least 1, got {jobs}")
    sandbox = _sandbox_choice(sandbox, require_sandbox)
    lessons_dir = find_lessons_dir(lessons_dir)
    chosen = _select(find_lessons(lessons_dir), only)
    targets = list(chosen.values()) + _extra_targets(tests, chosen)
    students = students_of(submissions)
    names = {num: d.name for num, d in chosen.items()}
    items = collect(lessons_dir, targets, timeout)
    for r in items.values():
        num = lesson_number(r["lesson"])
        if num in names:
            r["lesson"] = names[num]

    def one(student: Path) -> list[TestRecord | WarningRecord]:
        try:
            records = run_graders(
                lessons_dir,
                targets,
                submission=student.resolve(),
                timeout=timeout,
                limits=limits,
                sandbox=sandbox,
                student_timeout=student_timeout,
                items=items,
            )
        except Exception as exc:  # noqa: BLE001 - one student never stops the class
            return [
                _zero(i, f"grading failed: {exc}"[:_MESSAGE]) for i in items.values()
            ]
        return records

    results: dict[str, list[TestRecord]] = {}
    warnings: dict[str, list[str]] = {}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(one, s): s.name for s in students}
        bar = tqdm(
            total=len(futures), desc="grading", unit="student", disable=not progress
        )
        for fut in as_completed(futures):
            records = fut.result()
            name = futures[fut]
            results[name] = [r for r in records if r["type"] == "test"]
            warnings[name] = [r["message"] for r in records if r["type"] == "warning"]
            bar.update()
        bar.close()
    results = {s.name: results[s.name] for s in students}
    lessons = [names[n] for n in chosen]
    maxima = {
        n: sum(r["max"] for r in items.values() if r["lesson"] == n) for n in lessons
    }
    return Grades(
        lessons=lessons,
        maxima=maxima,
        results=results,
        warnings={k: v for k, v in warnings.items() if v},
        sandbox=sandbox_status(sandbox),
    )
