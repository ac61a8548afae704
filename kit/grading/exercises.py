"""Finding lessons and exercises, and taking a trusted copy of a submission.

A lesson is a folder ``lessons/NN_topic/`` with a notebook, the ``exercise.py``
a student edits and a grader ``test_NN_topic.py``.  A student's folder holds
their exercises as ``NN_topic/exercise.py`` (or ``lessons/NN_topic/...``, or a
flat ``exercise_NN.py``).  The grader never reads a student's folder in place:
:func:`copy_submission` copies its regular files (no links, no special files,
bounded in size) into a folder of the grader's, and the student's worker gets
only that copy.
"""

from __future__ import annotations

import ast
import inspect
import os
import re
import shutil
import stat
import sys
import textwrap
from pathlib import Path

from kit.errors import KitError

_LESSON = re.compile(r"^(\d\d)(?:_\w+)?$")
_ROOT = Path(__file__).resolve().parents[2]


def _kit_root() -> Path:
    """The folder that holds the ``kit`` package (the repository, or a copy)."""
    here = Path(getattr(sys.modules.get("kit.grading"), "__file__", __file__)).resolve()
    for parent in here.parents:
        if parent.name == "kit":
            return parent.parent
    return _ROOT


#: Bounds of the copy of a student's folder: total bytes, files, one file's bytes.
COPY_BYTES, COPY_FILES, COPY_FILE_BYTES = 50 * 2**20, 2000, 5 * 2**20


def lesson_number(name: str) -> str | None:
    """The two-digit number of a lesson folder or id (``"01_tof"`` -> ``"01"``).

    Examples
    --------
    >>> lesson_number("01_time_of_flight"), lesson_number("7"), lesson_number("x")
    ('01', '07', None)
    """
    name = str(name).strip()
    if name.isdigit() and len(name) <= 2:
        return f"{int(name):02d}"
    m = _LESSON.match(name)
    return m.group(1) if m else None


def find_lessons(lessons_dir: Path) -> dict[str, Path]:
    """The lesson folders of ``lessons_dir`` that have a grader, by number."""
    found = {}
    for d in sorted(Path(lessons_dir).iterdir()):
        num = lesson_number(d.name)
        if d.is_dir() and num and "_" in d.name and any(d.glob("test_*.py")):
            found[num] = d
    return found


def find_lessons_dir(hint: str | Path | None = None) -> Path:
    """The lessons folder: ``hint`` if given, else the first of the current
    folder, ``./lessons``, the parent (inside a lesson) and the kit's own."""
    if hint is not None:
        d = Path(hint)
        if not d.is_dir():
            raise KitError(f"{d}: no such lessons folder")
        if not find_lessons(d):
            raise KitError(f"{d}: no lesson folders (NN_topic/ with a grader) in it")
        return d.resolve()
    cwd = Path.cwd()
    for d in (cwd, cwd / "lessons", cwd.parent, _kit_root() / "lessons"):
        if d.is_dir() and find_lessons(d):
            return d.resolve()
    raise KitError("no lessons folder found here; pass --lessons DIR")


def scenarios_dir(lesson_dir: str | Path = ".") -> Path:
    """The folder of the kit's scenario files, for a lesson's notebook.

    A notebook runs in its lesson's folder (``lesson_dir``, default the
    current one): the first of ``scenarios/`` beside the lessons folder (the
    repository's layout, or a copy of it) and ``scenarios/`` in the kit's
    source tree, that holds ``*.yaml`` files.  Raises :class:`KitError` naming
    both places if neither does.

    Examples
    --------
    >>> (scenarios_dir() / "tiny_room.yaml").is_file()
    True
    """
    here = Path(lesson_dir).resolve()
    candidates = [here.parent.parent / "scenarios", _kit_root() / "scenarios"]
    for d in candidates:
        if d.is_dir() and any(d.glob("*.yaml")):
            return d
    places = " nor ".join(str(d) for d in dict.fromkeys(candidates))
    raise KitError(
        f"no scenario files (scenarios/*.yaml) in {places}: copy the kit's "
        "scenarios/ folder beside your lessons/ folder"
    )


def exercise_candidates(root: Path, lesson: str) -> list[Path]:
    """Where a student's folder ``root`` may hold the exercise of ``lesson``."""
    num = lesson_number(lesson)
    out = []
    for base in (root, root / "lessons"):
        if not base.is_dir() or base.is_symlink():
            continue
        for d in sorted(base.iterdir()):
            if d.is_dir() and not d.is_symlink() and lesson_number(d.name) == num:
                out.append(d / "exercise.py")
        for name in (f"{lesson}.py", f"exercise_{num}.py", f"{num}_exercise.py"):
            out.append(base / name)
    return out


def find_exercise(root: Path, lesson: str) -> Path | None:
    """The exercise file of ``lesson`` in the folder ``root``, or None."""
    for p in exercise_candidates(Path(root), lesson):
        if p.is_file() and not p.is_symlink():
            return p
    return None


def lesson_stub(lesson_dir: Path, lessons: Path | None = None) -> Path | None:
    """The lesson's own ``exercise.py`` (the stub), beside its grader or in
    the lessons folder ``lessons`` (for instructor-only graders kept apart)."""
    own = Path(lesson_dir) / "exercise.py"
    if own.is_file():
        return own
    if lessons is not None:
        return find_exercise(Path(lessons), Path(lesson_dir).name)
    return None


def stub_targets(path: Path | None) -> dict[str, str]:
    """The ``@reference("module:name")`` targets of an exercise file's
    functions, by function name, read without importing it.

    Examples
    --------
    >>> stub_targets(_ROOT / "lessons/00_kit_and_paper/exercise.py")
    {'certainty': 'kit.equations:certainty'}
    """
    if path is None:
        return {}
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return {}
    out = {}
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        for deco in node.decorator_list:
            if (
                isinstance(deco, ast.Call)
                and getattr(deco.func, "id", getattr(deco.func, "attr", None))
                == "reference"
                and deco.args
                and isinstance(deco.args[0], ast.Constant)
                and isinstance(deco.args[0].value, str)
            ):
                out[node.name] = deco.args[0].value
    return out


def _squeeze(text: str) -> str:
    return " ".join(text.split())


def copied_source(path: Path, targets: dict[str, str]) -> list[str]:
    """Warnings for the functions of ``targets`` whose kit source appears
    verbatim in the exercise file ``path`` (as its code, or in a string).

    The kit's functions are only inspected here, on the grader's side.
    """
    from kit.grading.checks import resolve

    try:
        text = _squeeze(Path(path).read_text(encoding="utf-8", errors="replace"))
    except OSError:
        return []
    out = []
    for name, target in targets.items():
        try:
            src = textwrap.dedent(inspect.getsource(resolve(target)))
            node = ast.parse(src).body[0]
        except (ImportError, AttributeError, OSError, TypeError, SyntaxError):
            continue
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            continue
        body = node.body
        if body and isinstance(body[0], ast.Expr):  # leave out the docstring
            body = body[1:]
        code = _squeeze("\n".join(ast.unparse(n) for n in body))
        lines = src.splitlines()
        start = body[0].lineno - 1 if body else len(lines)
        raw = _squeeze("\n".join(lines[start:]))
        if len(code) > 20 and (raw in text or code in text):
            out.append(
                f"{name} looks like a copy of the kit's source of "
                f"{target.replace(':', '.')}: the instructor will see this"
            )
    return out


def copy_submission(src: Path, dest: Path) -> Path:
    """Copy the student's folder ``src`` into ``dest`` (a new folder of the
    grader's) and return ``dest``.

    Only folders and regular files are copied, never followed links, devices
    or pipes; files over :data:`COPY_FILE_BYTES`, and anything past
    :data:`COPY_FILES` files or :data:`COPY_BYTES` in all, are left out; so is
    ``__pycache__`` (nothing compiled by anyone else is reused).
    """
    src, dest = Path(src), Path(dest)
    dest.mkdir(parents=True, exist_ok=False)
    budget = {"bytes": COPY_BYTES, "files": COPY_FILES}

    def walk(s: Path, d: Path, depth: int) -> None:
        if depth > 12:
            return
        try:
            entries = sorted(os.scandir(s), key=lambda e: e.name)
        except OSError:
            return
        for e in entries:
            if e.name == "__pycache__" or budget["files"] <= 0:
                continue
            try:
                st = e.stat(follow_symlinks=False)
            except OSError:
                continue
            if stat.S_ISDIR(st.st_mode):
                (d / e.name).mkdir()
                walk(Path(e.path), d / e.name, depth + 1)
            elif stat.S_ISREG(st.st_mode) and st.st_size <= min(
                COPY_FILE_BYTES, budget["bytes"]
            ):
                _copy_file(Path(e.path), d / e.name, st.st_size)
                budget["files"] -= 1
                budget["bytes"] -= st.st_size

    walk(src, dest, 0)
    return dest


def _copy_file(src: Path, dest: Path, size: int) -> None:
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(src, flags)
    except OSError:
        return
    with os.fdopen(fd, "rb") as f, open(dest, "xb") as out:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            return
        shutil.copyfileobj(f, out, length=min(size, 2**20) or 1)
        out.truncate(min(out.tell(), COPY_FILE_BYTES))
