"""``kit lab [LESSONS]``: JupyterLab on the lessons folder, and its address.

Without an argument it opens the lessons folder ``kit check`` would find (the
current folder, ``./lessons``, the parent, then the kit's own); with one, that
folder (a copy of the lessons a student keeps); ``--copy DEST`` first copies
the kit's lessons (and the scenario files they load) to ``DEST`` and opens the
copy, so that the kit's own stay untouched.  The server listens on 127.0.0.1
only, on a free port unless ``--port`` says, with a token of its own; the
command prints the address to open.  As root, JupyterLab needs
``--allow-root``: the command adds it.
"""

from __future__ import annotations

import argparse
import os
import secrets
import shutil
import socket
import subprocess
import sys
from pathlib import Path

from kit.errors import KitError


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "lab",
        help="open the lessons in JupyterLab and print the address",
        description=(
            "Start JupyterLab on the lessons folder (the one 'kit check' finds, or "
            "LESSONS), listening on 127.0.0.1, and print the address with its token. "
            "--copy DEST copies the kit's lessons and scenario files to DEST first "
            "and opens the copy. Stop it with Ctrl-C."
        ),
    )
    p.add_argument(
        "lessons", nargs="?", type=Path, default=None, help="the lessons folder"
    )
    p.add_argument(
        "--copy",
        type=Path,
        default=None,
        metavar="DEST",
        help="copy the kit's lessons (and scenarios) to DEST and open the copy",
    )
    p.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    p.add_argument(
        "--no-browser", action="store_true", help="do not open a web browser"
    )
    p.add_argument(
        "--print-command",
        action="store_true",
        help="print the JupyterLab command line and exit without starting it",
    )
    p.set_defaults(func=run)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def copy_lessons(source: Path, dest: Path) -> Path:
    """Copy the lessons folder ``source`` (and ``scenarios/`` beside it) into
    ``dest``; return the copy's lessons folder.  Refuses a ``dest`` that
    already holds a ``lessons/`` folder (a student's work is never
    overwritten)."""
    from kit.grading import scenarios_dir

    target = dest / "lessons"
    if target.exists():
        raise KitError(f"{target} already exists: open it with 'kit lab {target}'")
    ignore = shutil.ignore_patterns("__pycache__", ".ipynb_checkpoints", "*.pyc")
    shutil.copytree(source, target, ignore=ignore)
    scenarios = dest / "scenarios"
    if not scenarios.exists():
        shutil.copytree(scenarios_dir(source / "00"), scenarios)
    return target


def command(lessons: Path, port: int, token: str, browser: bool) -> list[str]:
    """The JupyterLab command line for ``lessons`` on 127.0.0.1:``port``.

    Examples
    --------
    >>> cmd = command(Path("/c/lessons"), 8888, "t", browser=False)
    >>> cmd[1:3], "--ServerApp.root_dir=/c/lessons" in cmd, "--no-browser" in cmd
    (['-m', 'jupyterlab'], True, True)
    """
    cmd = [
        sys.executable,
        "-m",
        "jupyterlab",
        f"--ServerApp.root_dir={lessons}",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}",
    ]
    if not browser:
        cmd.append("--no-browser")
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # JupyterLab refuses root without it
    return cmd


def run(args: argparse.Namespace) -> int:
    from kit.grading import find_lessons_dir

    if args.copy is not None and args.lessons is not None:
        raise KitError("give either LESSONS or --copy DEST, not both")
    if not 0 <= args.port <= 65535:
        raise KitError(f"--port {args.port}: must be between 0 and 65535")
    lessons = find_lessons_dir(args.lessons)
    if args.copy is not None:
        lessons = copy_lessons(lessons, args.copy.resolve())
        print(f"copied the lessons to {lessons}")
    port = args.port or free_port()
    token = secrets.token_hex(16)
    cmd = command(lessons, port, token, browser=not args.no_browser)
    if args.print_command:
        print(" ".join(cmd))
        return 0
    print(f"JupyterLab on {lessons}")
    print(f"open http://127.0.0.1:{port}/lab?token={token}", flush=True)
    print("(Ctrl-C stops it)", flush=True)
    proc = subprocess.Popen(cmd, cwd=lessons)
    try:
        return proc.wait()
    except KeyboardInterrupt:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        raise
