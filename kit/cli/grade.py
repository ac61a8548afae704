"""``kit check NN`` (a student grades one lesson) and ``kit grade DIR`` (an
instructor grades a class)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from kit import grading
from kit.cli import add_folder_option


def register(subparsers) -> None:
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
    p.set_defaults(func=_check)

    g = subparsers.add_parser(
        "grade",
        help="grade a class (one folder per student) into grades.csv and results.json",
        description=(
            "Grade every student folder of SUBMISSIONS_DIR (a copy of lessons/, or "
            "just the exercise.py files in NN_topic/ folders) on every lesson; each "
            "student's code runs in its own process with a time limit per test."
        ),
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
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.set_defaults(func=_grade)


def seconds(text: str) -> float:
    """A time limit from the command line: a positive, finite number of seconds.

    Examples
    --------
    >>> seconds("2.5")
    2.5
    >>> seconds("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a positive number of seconds, got '0'
    """
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"must be a positive number of seconds, got {text!r}"
        )
    return value


def _add_timeout(p) -> None:
    p.add_argument(
        "--timeout",
        type=seconds,
        default=grading.DEFAULT_TIMEOUT,
        metavar="S",
        help="seconds per test (default %(default)g)",
    )


def _check(args: argparse.Namespace) -> int:
    records = grading.check(
        args.lesson, args.lessons, timeout=args.timeout, reference_mode=args.reference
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
        timeout=args.timeout,
        only=args.lesson,
        progress=not args.no_progress,
    )
    csv_path, json_path = grades.write(args.out or args.submissions)
    print(grades.table())
    print(f"wrote {csv_path} and {json_path}")
    return 0
