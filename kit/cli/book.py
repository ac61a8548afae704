"""``kit book --out DIR``: the lessons as a static HTML textbook.

Every lesson's notebook run on the kit's reference (every figure shows), the
paper's figures reproduced, the kit's reading of the paper, a table of
contents and equations typeset offline (:mod:`kit.book`).  Open
``DIR/index.html`` in a browser; nothing is fetched from the network.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "book",
        help="build the lessons as a static HTML book",
        description=(
            "Build a static HTML book of all lessons, each run on the kit's reference "
            "so that every figure shows, with the paper's figures reproduced, the "
            "kit's reading of the paper (docs/PAPER.md), a table of contents and "
            "equations typeset offline; each lesson links to its blank notebook. "
            "Open DIR/index.html."
        ),
    )
    p.add_argument(
        "--out", type=Path, default=Path("book"), help="output folder (default: book)"
    )
    p.add_argument(
        "--lessons", type=Path, default=None, metavar="DIR", help="the lessons folder"
    )
    p.add_argument(
        "--fast",
        action="store_true",
        help="small computations (KIT_FAST=1), as the tests build it",
    )
    p.add_argument(
        "--jobs", type=int, default=2, help="notebooks run at once (default 2)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from kit import book
    from kit.errors import KitError

    if args.jobs < 1:
        raise KitError(f"--jobs {args.jobs}: must be 1 or more")
    start = time.perf_counter()
    index = book.build(args.out, lessons=args.lessons, fast=args.fast, jobs=args.jobs)
    print(f"the book: {index} ({time.perf_counter() - start:.0f} s)")
    return 0
