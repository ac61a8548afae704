"""``kit check NN`` (a student grades one lesson) and ``kit grade DIR`` (an
instructor grades a class)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from kit import grading
from kit.cli import add_folder_option
from kit.errors import KitError
from kit.options import bounded, seconds


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "check",
        help="grade one lesson's exercise.py and show each test's points and hint",
        description=(
            "Run the grader of lesson NN on your lessons/NN_topic/exercise.py and "
            "print each test, its points, a hint for each failure and the score."
        ),
    )
    p.add_argument(
        "lesson", help="lesson number or folder, e.g. 01 or 01_time_of_flight"
    )
    add_folder_option(p, "--lessons", "the lessons folder (default: found from here)")
    _add_timeout(p)
    p.add_argument(
        "--reference",
        action="store_true",
        help="grade the kit's reference implementation instead",
    )
    _add_sandbox(p)
    p.set_defaults(func=_check)

    g = subparsers.add_parser(
        "grade",
        help="grade a class (one folder per student) into grades.csv and results.json",
        description=(
            "Grade every student folder of SUBMISSIONS_DIR (a copy of lessons/, or "
            "just the exercise.py files in NN_topic/ folders) on every lesson; each "
            "student's code runs in its own sandboxed worker (bubblewrap: "
            "read-only system, no network, private /tmp, nothing of the "
            "instructor's or of other students) with resource limits and a time "
            "limit per test; the scores come from the graders alone."
        ),
        epilog=f"default limits of a student's worker: {grading.Limits().describe()}",
    )
    g.add_argument("submissions", type=Path, metavar="SUBMISSIONS_DIR")
    add_folder_option(
        g, "--tests", "instructor-only extra graders, in NN_topic/test_*.py folders"
    )
    g.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="students graded at once (default %(default)s)",
    )
    add_folder_option(
        g, "--lessons", "the lessons folder with the graders (default: found from here)"
    )
    g.add_argument(
        "--lesson",
        action="append",
        default=None,
        metavar="NN",
        help="grade only this lesson (repeatable)",
    )
    _add_timeout(g)
    add_folder_option(
        g,
        "--out",
        "where to write grades.csv and results.json (default: SUBMISSIONS_DIR)",
    )
    g.add_argument(
        "--student-timeout",
        type=seconds,
        default=grading.runner.STUDENT_TIMEOUT,
        metavar="S",
        help="seconds all of one student's tests may take (default %(default)g)",
    )
    g.add_argument(
        "--format",
        choices=["kit", "gradescope"],
        default="kit",
        help="results.json in the kit's form, or Gradescope's autograder form "
        "(with one student; per student in _gradescope/ always)",
    )
    _add_sandbox(g)
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.set_defaults(func=_grade)


def _add_timeout(p) -> None:
    p.add_argument(
        "--timeout",
        type=seconds,
        default=grading.DEFAULT_TIMEOUT,
        metavar="S",
        help="seconds per test (default %(default)g)",
    )


def _add_sandbox(p) -> None:
    d = grading.Limits()
    p.add_argument(
        "--require-sandbox",
        action="store_true",
        help="refuse to grade unless bubblewrap isolates the student's code",
    )
    p.add_argument(
        "--no-sandbox",
        action="store_true",
        help="no bubblewrap: a separate process with limits only",
    )
    for name, unit, kind in (
        ("memory", "MiB of address space", bounded(1, 1e6)),
        ("cpu", "CPU seconds per lesson", bounded(0.01, 1e6)),
        ("processes", "processes and threads (when run as root)", int),
        ("file-size", "MiB, the largest file written", bounded(0.001, 1e6)),
        ("open-files", "open files", int),
        ("tmp-size", "MiB of the private /tmp and /submission", bounded(1, 1e6)),
    ):
        p.add_argument(
            f"--{name}",
            type=kind,
            default=getattr(d, name.replace("-", "_")),
            metavar="N",
            help=f"student worker's limit: {unit} (default %(default)g)",
        )


def _limits(args: argparse.Namespace) -> grading.Limits:
    values = {}
    for f in ("memory", "cpu", "processes", "file_size", "open_files", "tmp_size"):
        v = getattr(args, f)
        if not (math.isfinite(v) and v > 0):
            raise KitError(f"--{f.replace('_', '-')} must be positive, got {v:g}")
        values[f] = v
    return grading.Limits(**values)


def _sandboxed(args: argparse.Namespace) -> dict[str, Any]:
    """The options ``kit check`` and ``kit grade`` share (timeout, limits,
    sandbox), as keyword arguments; says on stderr how the code is sandboxed."""
    print(grading.sandbox_status(not args.no_sandbox), file=sys.stderr)
    return dict(
        timeout=args.timeout,
        limits=_limits(args),
        sandbox=not args.no_sandbox,
        require_sandbox=args.require_sandbox,
    )


def _check(args: argparse.Namespace) -> int:
    records = grading.check(
        args.lesson,
        args.lessons,
        reference_mode=args.reference,
        **_sandboxed(args),
    )
    for line in grading.score_lines(records, verbose=True):
        print(line)
    return 0 if all(r["passed"] for r in records) else 1


def _grade(args: argparse.Namespace) -> int:
    grades = grading.grade(
        args.submissions,
        args.lessons,
        tests=args.tests,
        jobs=args.jobs,
        only=args.lesson,
        progress=not args.no_progress,
        student_timeout=args.student_timeout,
        **_sandboxed(args),
    )
    written = grades.write(args.out or args.submissions, format=args.format)
    print(grades.table())
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
