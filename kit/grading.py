"""Autograding of the lessons: the graders' helpers, their pytest plugin, and
the ``kit check`` and ``kit grade`` commands.

A lesson is a folder ``lessons/NN_topic/`` with a notebook, the ``exercise.py``
a student edits and a grader ``test_NN_topic.py``.  Its pieces fit like this:

- ``exercise.py`` holds stubs decorated with :func:`reference`, naming the
  kit's own function.  With ``KIT_GRADE=reference`` the decorator hands back the
  kit's function, so the notebook and the grader run on the reference.
- The grader's tests take the fixture ``ex`` (the student's exercise module,
  loaded by :func:`load_exercise`), carry ``@pytest.mark.points(N)`` and compare
  the student's functions with the kit's with :func:`agree` and :func:`expect`,
  whose failures are hints a student can act on.
- This module is also the pytest plugin (``lessons/conftest.py`` loads it): it
  turns every failure into one hint, stops a test after a time limit, writes
  the results to ``$KIT_RESULTS`` (JSON lines) and ends the run with the score
  ``score: X/Y`` of each lesson and in total.
- :func:`check` runs one lesson's grader for a student; :func:`grade` runs every
  lesson for every student of a class, each student in its own process.

Environment variables: ``KIT_GRADE=reference`` (grade the kit itself),
``KIT_SUBMISSION`` (a student's folder to take the exercises from),
``KIT_LESSONS`` (the lessons folder, for instructor-only tests kept elsewhere),
``KIT_TIMEOUT`` (seconds per test, default 10), ``KIT_RESULTS`` (where the
plugin writes its records).
"""

from __future__ import annotations

import csv
import functools
import importlib
import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from types import CodeType, ModuleType

import numpy as np
import pytest

from kit.errors import KitError

__all__ = [
    "reference",
    "GradeFailure",
    "ExerciseError",
    "GradeTimeout",
    "agree",
    "same_signature",
    "expect",
    "guard",
    "load_exercise",
    "find_lessons",
    "find_lessons_dir",
    "scenarios_dir",
    "check",
    "grade",
]

#: Seconds a single test may take before it is stopped (``KIT_TIMEOUT``).
DEFAULT_TIMEOUT = 10.0
_LESSON = re.compile(r"^(\d\d)(?:_\w+)?$")


# --- The exercises ----------------------------------------------------------------


def _reference_mode() -> bool:
    """Whether ``KIT_GRADE=reference`` asks for the kit's own functions."""
    return os.environ.get("KIT_GRADE", "").strip().lower() == "reference"


def _resolve(target: str):
    module, _, name = target.partition(":")
    obj = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def reference(target: str) -> Callable:
    """Mark an exercise stub with the kit function it re-implements.

    ``target`` is ``"package.module:name"``.  Normally the decorator returns
    the student's function untouched (with ``__kit_reference__`` set); with
    the environment variable ``KIT_GRADE=reference`` it returns the kit's
    function instead, so a notebook or a grader runs on the reference.

    Examples
    --------
    >>> @reference("kit.equations:certainty")
    ... def certainty(p):
    ...     raise NotImplementedError
    >>> certainty.__kit_reference__
    'kit.equations:certainty'
    """

    def wrap(fn):
        if _reference_mode():
            return _resolve(target)
        fn.__kit_reference__ = target
        return fn

    return wrap


class GradeFailure(AssertionError):
    """A test failed; the message is the hint shown to the student."""


class ExerciseError(Exception):
    """The student's exercise file is missing or cannot be imported."""


class GradeTimeout(BaseException):
    """A test ran past its time limit (a ``BaseException`` so that a student's
    ``except Exception`` does not swallow it)."""


def _short(x) -> str:
    """A short description of a value for a hint (never a whole array)."""
    if isinstance(x, np.ndarray) and x.ndim > 0:
        if x.size <= 4 and x.dtype.kind in "biuf":
            return np.array2string(x, precision=4, separator=", ")
        return f"an array of shape {x.shape}"
    if isinstance(x, (list, tuple)) and len(x) > 4:
        return f"a {type(x).__name__} of {len(x)} items"
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.6g}"
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _arg_repr(args, kwargs) -> str:
    parts = [_short(a) for a in args] + [f"{k}={_short(v)}" for k, v in kwargs.items()]
    return ", ".join(parts)


def _copy(x):
    return x.copy() if isinstance(x, np.ndarray) else x


def _mismatch(got, want, rtol, atol) -> str | None:
    """Why ``got`` does not match ``want``, or None when it does."""
    if want is None or isinstance(want, (str, bytes, bool)):
        return None if got == want else f"you returned {_short(got)}, not {want!r}"
    if isinstance(want, (list, tuple)) and any(
        isinstance(w, (str, slice)) for w in want
    ):
        if not isinstance(got, (list, tuple)) or len(got) != len(want):
            return f"you returned {_short(got)}; a list of {len(want)} is expected"
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            if g != w:
                return f"item {i} is {g!r}, not {w!r}"
        return None
    try:
        g = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return f"you returned {_short(got)}, which is not a number or an array"
    w = np.asarray(want, dtype=float)
    if g.shape != w.shape:
        if w.ndim == 0:
            return f"you returned {_short(got)}; a single number is expected"
        return f"you returned shape {g.shape}, the kit returns shape {w.shape}"
    ok = np.isclose(g, w, rtol=rtol, atol=atol, equal_nan=True)
    if ok.all():
        return None
    if w.ndim == 0:
        return f"you returned {float(g):.6g}, the kit returns {float(w):.6g}"
    idx = tuple(int(i) for i in np.argwhere(~ok)[0])
    return (
        f"{int((~ok).sum())} of {w.size} values differ; at index {idx} you have "
        f"{g[idx]:.6g} instead of {w[idx]:.6g}"
    )


def agree(student, ref, *args, hint: str, rtol=1e-7, atol=1e-9, **kwargs):
    """Call the student's function and the kit's with the same arguments and
    fail with ``hint`` if the results differ.

    The arguments are copied for each call, so a function that changes its
    inputs in place cannot spoil the comparison.  The failure names the call
    and the first value that differs, never the whole array.

    Returns the student's result.

    Examples
    --------
    >>> agree(lambda p: 2 * p - 1, lambda p: 2 * p - 1, 0.25, hint="v = 2p - 1")
    -0.5

    Outside ``KIT_GRADE=reference`` the student's call is watched by
    :func:`guard`: calling ``ref`` itself fails with a hint.
    """
    if not _reference_mode() and not _guarded(student):
        student = guard(student, ref)
    got = student(*(_copy(a) for a in args), **{k: _copy(v) for k, v in kwargs.items()})
    want = ref(*(_copy(a) for a in args), **{k: _copy(v) for k, v in kwargs.items()})
    why = _mismatch(got, want, rtol, atol)
    if why:
        name = getattr(student, "__name__", "your function")
        raise GradeFailure(f"{hint} [{name}({_arg_repr(args, kwargs)}): {why}]")
    return got


def same_signature(student, ref) -> None:
    """Fail unless ``student`` takes the same arguments (names and defaults)
    as the kit's ``ref``.

    Examples
    --------
    >>> same_signature(lambda p, k=0.9: p, lambda p, k=0.9: p)
    """
    import inspect

    def args(fn):
        return [
            (p.name, p.default)
            for p in inspect.signature(fn).parameters.values()
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        ]

    want = args(ref)
    if args(student) != want:
        shown = ", ".join(
            n if d is inspect.Parameter.empty else f"{n}={d!r}" for n, d in want
        )
        name = getattr(ref, "__name__", "this function")
        raise GradeFailure(
            f"{name} must take the arguments ({shown}), as in the stub: keep "
            "the first line of the stub as it was"
        )


def expect(condition, hint: str) -> None:
    """Fail with ``hint`` unless ``condition`` holds.

    Examples
    --------
    >>> expect(1 + 1 == 2, "arithmetic")
    """
    if not bool(np.all(condition)):
        raise GradeFailure(hint)


# --- Calls to the kit's own function ---------------------------------------------
#
# A student's function must not just call the kit function it re-implements
# (``return kit.equations.pe_delta(...)``, or ``from kit.equations import
# pe_delta as ref``).  While a guarded function runs, a profile function
# (``sys.setprofile``, so only during the student's call) watches for a call
# whose code object is the reference's: that catches every route to it, an
# import under another name, ``np.vectorize``, ``functools.partial``, a kit
# class that calls it.  Other kit functions stay allowed: a later lesson may use
# an earlier lesson's kit function.


@dataclass
class _Watch:
    name: str
    target: str
    hit: bool = False

    @property
    def message(self) -> str:
        return (
            f"{self.name} calls {self.target}, the function you are asked to "
            "write: implement the formula yourself"
        )


class _CalledReference(BaseException):
    """Raised into a student's call at the call of the kit's own function (a
    ``BaseException`` so that the student's ``except Exception`` lets it by)."""

    def __init__(self, watch: _Watch):
        super().__init__(watch.message)
        self.watch = watch


#: The reference code objects being watched now, and who watches each.
_WATCHED: dict[CodeType, _Watch] = {}


def _profile(frame, event, arg, _watched=_WATCHED):
    if event == "call":
        watch = _watched.get(frame.f_code)
        if watch is not None:
            watch.hit = True
            raise _CalledReference(watch)


def _code_of(fn) -> CodeType | None:
    import inspect

    try:
        fn = inspect.unwrap(fn)
    except ValueError:  # a cycle of __wrapped__
        return None
    fn = getattr(fn, "__func__", fn)
    code = getattr(fn, "__code__", None)
    return code if isinstance(code, CodeType) else None


def _guarded(fn) -> bool:
    return getattr(fn, "__kit_guard__", None) is not None


def guard(student: Callable, ref: Callable, *, name=None, target=None) -> Callable:
    """``student`` wrapped so that a call to the kit's ``ref`` from inside it
    fails with a hint (:class:`GradeFailure`).

    ``name`` (the student's function) and ``target`` (``ref``'s dotted name)
    are for the hint.  The watch costs a profile call per function call while
    the student's function runs, and nothing after it.  A ``ref`` without a
    code object (a NumPy ufunc, a builtin) is not watched.

    Examples
    --------
    >>> import kit.equations as eq
    >>> def certainty(p):
    ...     return eq.certainty(p)
    >>> guard(certainty, eq.certainty)(0.75)
    Traceback (most recent call last):
    ...
    kit.grading.GradeFailure: certainty calls kit.equations.certainty, the \
function you are asked to write: implement the formula yourself
    >>> guard(lambda p: 2 * p - 1, eq.certainty)(0.75)
    0.5
    """
    code = _code_of(ref)
    if code is None:
        return student
    name = name or getattr(student, "__name__", "your function")
    if target is None:
        target = (
            f"{getattr(ref, '__module__', '?')}.{getattr(ref, '__qualname__', '?')}"
        )

    @functools.wraps(student)
    def guarded(*args, **kwargs):
        if code in _WATCHED:  # already watched further out (recursion)
            return student(*args, **kwargs)
        watch = _WATCHED[code] = _Watch(name, target)
        previous = sys.getprofile()
        sys.setprofile(_profile)
        try:
            result = student(*args, **kwargs)
        except BaseException:
            if watch.hit:  # whatever the student's code made of it
                raise GradeFailure(watch.message) from None
            raise
        finally:
            sys.setprofile(previous)
            del _WATCHED[code]
        if watch.hit:  # caught and swallowed by a bare except
            raise GradeFailure(watch.message)
        return result

    guarded.__kit_guard__ = code
    return guarded


# --- Finding lessons and exercises ----------------------------------------------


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
    candidates = [
        cwd,
        cwd / "lessons",
        cwd.parent,
        Path(__file__).parents[1] / "lessons",
    ]
    for d in candidates:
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
    candidates = [
        here.parent.parent / "scenarios",
        Path(__file__).resolve().parents[1] / "scenarios",
    ]
    for d in candidates:
        if d.is_dir() and any(d.glob("*.yaml")):
            return d
    places = " nor ".join(str(d) for d in dict.fromkeys(candidates))
    raise KitError(
        f"no scenario files (scenarios/*.yaml) in {places}: copy the kit's "
        "scenarios/ folder beside your lessons/ folder"
    )


def _exercise_candidates(root: Path, lesson: str) -> list[Path]:
    """Where a student's folder may hold the exercise of ``lesson``."""
    num = lesson_number(lesson)
    out = []
    for base in (root, root / "lessons"):
        if not base.is_dir():
            continue
        for d in sorted(base.iterdir()):
            if d.is_dir() and lesson_number(d.name) == num:
                out.append(d / "exercise.py")
        for name in (f"{lesson}.py", f"exercise_{num}.py", f"{num}_exercise.py"):
            out.append(base / name)
    return out


def exercise_path(lesson_dir: Path) -> Path | None:
    """The exercise file that the grader in ``lesson_dir`` grades.

    ``$KIT_SUBMISSION`` (a student's folder) if set, else the lesson's own
    ``exercise.py``; ``None`` if the submission has none for this lesson.
    """
    lesson_dir = Path(lesson_dir)
    submission = os.environ.get("KIT_SUBMISSION")
    if submission and not _reference_mode():
        for p in _exercise_candidates(Path(submission), lesson_dir.name):
            if p.is_file():
                return p
        return None
    return _lesson_exercise(lesson_dir)


def _lesson_exercise(lesson_dir: Path) -> Path | None:
    """The lesson's own ``exercise.py`` (the stubs, when grading a class)."""
    own = lesson_dir / "exercise.py"
    if own.is_file():
        return own
    lessons = os.environ.get("KIT_LESSONS")
    if lessons:
        for p in _exercise_candidates(Path(lessons), lesson_dir.name):
            if p.is_file():
                return p
    return None


_LOADED: dict[Path, ModuleType | ExerciseError] = {}


def stub_targets(path: Path | None) -> dict[str, str]:
    """The ``@reference("module:name")`` targets of an exercise file's
    functions, by function name, read without importing it.

    Examples
    --------
    >>> from pathlib import Path
    >>> stub_targets(Path(__file__).parents[1] / "lessons/00_kit_and_paper/exercise.py")
    {'certainty': 'kit.equations:certainty'}
    """
    import ast

    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError, TypeError):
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


def _guard_module(module: ModuleType, lesson_dir: Path) -> None:
    """Guard each function of a student's module that re-implements a kit
    function: the one its lesson's stub names (kept even if the student took
    the ``@reference`` line out or changed it), else its own ``@reference``."""
    targets = stub_targets(_lesson_exercise(lesson_dir))
    for name, obj in list(vars(module).items()):
        if name.startswith("__") or isinstance(obj, type) or not callable(obj):
            continue
        target = targets.get(name) or getattr(obj, "__kit_reference__", None)
        if not isinstance(target, str) or _guarded(obj):
            continue
        try:
            ref = _resolve(target)
        except (ImportError, AttributeError, ValueError):
            continue
        setattr(
            module, name, guard(obj, ref, name=name, target=target.replace(":", "."))
        )


def _line_of(exc: BaseException, path: Path) -> str:
    if isinstance(exc, SyntaxError) and exc.lineno:
        return f" (line {exc.lineno})"
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        if Path(frame.filename) == path:
            return f" (line {frame.lineno})"
    return ""


def load_exercise(lesson_dir: Path) -> ModuleType:
    """Import the exercise module that the grader of ``lesson_dir`` grades.

    Raises :class:`ExerciseError` with a message for the student if the file
    is missing, has a syntax error, raises or exits when imported, or takes
    too long to import.  Results are cached, failures included.
    """
    lesson_dir = Path(lesson_dir).resolve()
    path = exercise_path(lesson_dir)
    if path is None:
        raise ExerciseError(
            f"no exercise file for lesson {lesson_dir.name} in your submission "
            f"(expected {lesson_dir.name}/exercise.py)"
        )
    path = path.resolve()
    cached = _LOADED.get(path)
    if isinstance(cached, ExerciseError):
        raise cached
    if cached is not None:
        return cached
    name = f"exercise_{lesson_dir.name}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    sys.path.insert(0, str(path.parent))
    try:
        spec.loader.exec_module(module)
    except GradeTimeout:
        err = ExerciseError(
            f"importing {path.name} takes too long: is there a loop that never "
            "ends at the top level of the file?"
        )
    except SystemExit:
        err = ExerciseError(
            f"{path.name} calls sys.exit() (or exit()) when imported: remove that call"
        )
    except SyntaxError as exc:
        err = ExerciseError(
            f"{path.name} has a syntax error{_line_of(exc, path)}: {exc.msg}; "
            "run the notebook's first cells to see where"
        )
    except Exception as exc:
        err = ExerciseError(
            f"importing {path.name} raised {type(exc).__name__}: {exc}"
            f"{_line_of(exc, path)}"
        )
    else:
        if not _reference_mode():
            _guard_module(module, lesson_dir)
        _LOADED[path] = module
        return module
    finally:
        if sys.path and sys.path[0] == str(path.parent):
            sys.path.pop(0)
    sys.modules.pop(name, None)
    _LOADED[path] = err
    raise err


# --- The pytest plugin ------------------------------------------------------------


def pytest_addoption(parser):
    group = parser.getgroup("kit", "kit lessons grading")
    group.addoption(
        "--kit-timeout",
        type=float,
        default=None,
        help=f"seconds per test (default $KIT_TIMEOUT or {DEFAULT_TIMEOUT:g})",
    )


def pytest_configure(config):
    config.addinivalue_line("markers", "points(n): points a lesson test is worth")
    try:
        from hypothesis import HealthCheck, Phase, settings
    except ImportError:  # pragma: no cover - hypothesis is a dependency
        pass
    else:
        settings.register_profile(
            "kit-grading",
            derandomize=True,
            database=None,
            deadline=None,
            max_examples=40,
            report_multiple_bugs=False,  # one failure, so one hint
            suppress_health_check=[HealthCheck.too_slow],
            phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink],
        )
        settings.load_profile("kit-grading")
    config.stash[_STATE] = _State(timeout=_timeout(config))


def _grading_profile() -> None:
    try:
        from hypothesis import settings
    except ImportError:  # pragma: no cover - hypothesis is a dependency
        return
    settings.load_profile("kit-grading")


@dataclass
class _State:
    timeout: float
    records: list[dict] = field(default_factory=list)
    out: object = None


_STATE = pytest.StashKey[_State]()
_RECORD = pytest.StashKey[dict]()


def _timeout(config) -> float:
    value = config.getoption("--kit-timeout")
    if value is None:
        value = float(os.environ.get("KIT_TIMEOUT", DEFAULT_TIMEOUT))
    return value


def _id(item) -> str:
    """The test's path and name (with its class, if any): an argument for pytest."""
    return "::".join([str(item.path), *item.nodeid.split("::")[1:]])


def _lesson_of(item) -> str:
    return Path(item.path).parent.name


def _points_of(item) -> int:
    mark = item.get_closest_marker("points")
    return int(mark.args[0]) if mark and mark.args else 1


def _write(config, record: dict) -> None:
    state = config.stash[_STATE]
    path = os.environ.get("KIT_RESULTS")
    if not path:
        return
    if state.out is None:
        state.out = open(path, "a", encoding="utf-8")  # noqa: SIM115
    state.out.write(json.dumps(record) + "\n")
    state.out.flush()


def pytest_collection_finish(session):
    # Again after collection: a conftest met on the way may have loaded its own.
    _grading_profile()
    for item in session.items:
        _write(
            session.config,
            {
                "type": "item",
                "id": _id(item),
                "lesson": _lesson_of(item),
                "name": item.name,
                "max": _points_of(item),
            },
        )


@pytest.fixture(scope="module")
def ex(request):
    """The student's exercise module of this test's lesson (the kit's
    reference with ``KIT_GRADE=reference``)."""
    return load_exercise(Path(request.path).parent)


@functools.cache
def _can_alarm() -> bool:
    return (
        hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )


def _alarm(seconds: float):
    def on_alarm(signum, frame):
        raise GradeTimeout(seconds)

    if not (_can_alarm() and seconds > 0):
        return None
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    return previous


def _disarm(previous) -> None:
    if previous is not None:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _write(item.config, {"type": "start", "id": _id(item)})
    item.stash[_RECORD] = {
        "type": "test",
        "id": _id(item),
        "lesson": _lesson_of(item),
        "name": item.name,
        "max": _points_of(item),
        "passed": True,
        "message": "",
    }
    try:
        return (yield)
    finally:
        _finish(item)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    previous = _alarm(item.config.stash[_STATE].timeout)
    try:
        return (yield)
    finally:
        _disarm(previous)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    previous = _alarm(item.config.stash[_STATE].timeout)
    try:
        return (yield)
    finally:
        _disarm(previous)


def _student_frame(exc: BaseException) -> tuple[str, str] | None:
    """(function, 'file line N') of the innermost frame in an exercise file."""
    tb = traceback.extract_tb(exc.__traceback__)
    for frame in reversed(tb):
        p = Path(frame.filename)
        if p.name == "exercise.py" or p in _LOADED:
            return frame.name, f"{p.name} line {frame.lineno}"
    return None


def hint_for(exc: BaseException, timeout: float = DEFAULT_TIMEOUT) -> str:
    """The one-line hint a student sees for the exception ``exc`` of a test.

    Examples
    --------
    >>> hint_for(GradeFailure("PE must be 1 at Rmin"))
    'PE must be 1 at Rmin'
    """
    while isinstance(exc, BaseExceptionGroup) and exc.exceptions:
        exc = exc.exceptions[0]
    where = _student_frame(exc)
    fn = f"{where[0]}()" if where else "your code"
    if isinstance(exc, (GradeFailure, ExerciseError)):
        return str(exc)
    if isinstance(exc, GradeTimeout):
        return (
            f"{fn} took longer than {timeout:g} s: look for a loop that never ends"
            " (or a very slow one; use NumPy on whole arrays)"
        )
    if isinstance(exc, SystemExit):
        return f"{fn} called sys.exit() (or exit()): return a value instead"
    if isinstance(exc, NotImplementedError) and where:
        return (
            f"{fn} is still a stub: replace `raise NotImplementedError` with your code"
        )
    if where:
        msg = str(exc).splitlines()[0] if str(exc) else ""
        return f"{fn} raised {type(exc).__name__}: {msg} ({where[1]})"
    if isinstance(exc, AssertionError):
        first = str(exc).split("\nassert ")[0].strip()
        return first or "a check of the grader failed"
    return f"the grader failed with {type(exc).__name__}: {exc}"


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    record = item.stash.get(_RECORD, None)
    if record is not None and report.failed and record["passed"]:
        record["passed"] = False
        exc = call.excinfo.value if call.excinfo else None
        record["message"] = (
            hint_for(exc, item.config.stash[_STATE].timeout)
            if exc is not None
            else f"failed in {report.when}"
        )
    if record is not None and report.skipped and call.when != "teardown":
        record["passed"] = False
        record["message"] = "skipped"
    return report


def _finish(item) -> None:
    record = item.stash.get(_RECORD, None)
    if record is None:
        return
    record["points"] = record["max"] if record["passed"] else 0
    item.config.stash[_STATE].records.append(record)
    _write(item.config, record)


def scores(records: Iterable[dict]) -> dict[str, tuple[int, int]]:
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


def score_lines(records: list[dict], verbose: bool = True) -> list[str]:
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


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    records = config.stash[_STATE].records
    if not records:
        return
    terminalreporter.section("kit: points and hints")
    for line in score_lines(records, verbose=True):
        terminalreporter.write_line(line)


def pytest_unconfigure(config):
    state = config.stash.get(_STATE, None)
    if state is not None and state.out is not None:
        state.out.close()


# --- Running graders in subprocesses: kit check and kit grade ------------------------

#: Extra seconds past a test's own limit before its process is stopped from outside.
GRACE = 5.0
#: Seconds the graders may take to be collected before the process is stopped.
COLLECT_LIMIT = 120.0
#: How many times a student's run is restarted after a test stopped the process.
RESTARTS = 10


def _env(submission: Path | None, lessons_dir: Path, results: Path, reference_mode):
    env = dict(os.environ)
    for key in ("KIT_GRADE", "KIT_SUBMISSION", "KIT_RESULTS"):
        env.pop(key, None)
    if reference_mode:
        env["KIT_GRADE"] = "reference"
    if submission is not None:
        env["KIT_SUBMISSION"] = str(submission)
    env.update(
        KIT_LESSONS=str(lessons_dir),
        KIT_RESULTS=str(results),
        PYTHONDONTWRITEBYTECODE="1",
        MPLBACKEND="Agg",
        PYTHONHASHSEED="0",
    )
    return env


def _pytest_command(lessons_dir: Path, targets: list[str], timeout: float) -> list[str]:
    cmd = [sys.executable, "-m", "pytest"]
    ini = lessons_dir / "pytest.ini"
    if ini.is_file():
        cmd += ["-c", str(ini)]
    cmd += [
        "--rootdir",
        str(lessons_dir),
        "-p",
        "kit.grading",
        "-p",
        "no:cacheprovider",
    ]
    cmd += ["-q", "--tb=no", "--no-header", "-p", "no:randomly"]
    cmd += [f"--kit-timeout={timeout:g}", *targets]
    return cmd


def _read_records(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut by a kill
            pass
    return out


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError, AttributeError):
        proc.kill()


def _watch(proc: subprocess.Popen, results: Path, timeout: float) -> None:
    """Wait for ``proc``; stop it if one test runs far past its time limit."""
    started = time.monotonic()
    current, since, seen = None, started, 0
    while proc.poll() is None:
        time.sleep(0.05)
        records = _read_records(results)
        if len(records) != seen:
            seen = len(records)
            last = records[-1]
            current = last["id"] if last["type"] == "start" else None
            since = time.monotonic()
        now = time.monotonic()
        stuck = current is not None and now - since > timeout + GRACE
        never = seen == 0 and now - started > COLLECT_LIMIT
        if stuck or never:
            _kill(proc)
            proc.wait()
            return


def run_graders(
    lessons_dir: Path,
    targets: list[Path],
    *,
    submission: Path | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    reference_mode: bool = False,
) -> list[dict]:
    """Run the graders ``targets`` (folders or files) in a subprocess and
    return one record per test: ``lesson, name, points, max, passed, message``.

    The student's code runs in that subprocess; each test has ``timeout``
    seconds (an alarm inside the process, and a watchdog outside it for code
    that ignores the alarm).  A test that ends the process (``os._exit``, a
    crash) or runs past the watchdog gets 0 points and the run goes on with the
    tests after it, in a new process.
    """
    if not (np.isfinite(timeout) and timeout > 0):
        raise KitError(f"the time limit per test must be positive, got {timeout:g} s")
    lessons_dir = Path(lessons_dir).resolve()
    items: dict[str, dict] = {}
    done: dict[str, dict] = {}
    args = [str(t) for t in targets]
    with tempfile.TemporaryDirectory(prefix="kit-grade-") as tmp:
        for attempt in range(RESTARTS + 1):
            results = Path(tmp) / f"results-{attempt}.jsonl"
            log = Path(tmp) / f"pytest-{attempt}.log"
            env = _env(submission, lessons_dir, results, reference_mode)
            with open(log, "w", encoding="utf-8") as out:
                proc = subprocess.Popen(
                    _pytest_command(lessons_dir, args, timeout),
                    cwd=tmp,
                    env=env,
                    stdin=subprocess.DEVNULL,
                    stdout=out,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
                _watch(proc, results, timeout)
            records = _read_records(results)
            for r in records:
                if r["type"] == "item":
                    items.setdefault(r["id"], r)
                elif r["type"] == "test":
                    done[r["id"]] = r
            if not items:
                tail = log.read_text(encoding="utf-8", errors="replace")[-2000:]
                raise KitError(f"the graders in {lessons_dir} could not run:\n{tail}")
            starts = [r["id"] for r in records if r["type"] == "start"]
            if starts and starts[-1] not in done:
                stopped = items[starts[-1]]
                done[stopped["id"]] = dict(
                    stopped,
                    type="test",
                    passed=False,
                    points=0,
                    message=(
                        "this test stopped the grading process: it ran far past "
                        f"its {timeout:g} s limit, or the code ended the process "
                        "(os._exit, a crash)"
                    ),
                )
            args = [i for i in items if i not in done]
            if not args:
                break
    out = []
    for i, item in items.items():
        r = done.get(i) or dict(
            item, type="test", passed=False, points=0, message="not run"
        )
        out.append(r)
    return out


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


def check(
    lesson: str,
    lessons_dir: Path | None = None,
    *,
    timeout: float = DEFAULT_TIMEOUT,
    reference_mode: bool = False,
) -> list[dict]:
    """Grade one lesson's ``exercise.py`` in place (``kit check NN``)."""
    lessons_dir = find_lessons_dir(lessons_dir)
    chosen = _select(find_lessons(lessons_dir), [lesson])
    return run_graders(
        lessons_dir,
        list(chosen.values()),
        timeout=timeout,
        reference_mode=reference_mode,
    )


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
    """The student folders of a submissions folder (hidden ones left out)."""
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise KitError(f"{submissions}: no such submissions folder")
    found = [
        d
        for d in sorted(submissions.iterdir())
        if d.is_dir() and not d.name.startswith((".", "_"))
    ]
    if not found:
        raise KitError(f"{submissions}: no student folders in it")
    return found


@dataclass
class Grades:
    """The outcome of :func:`grade`: per student, per lesson, per test."""

    lessons: list[str]
    maxima: dict[str, int]
    results: dict[str, list[dict]]

    def points(self, student: str, lesson: str) -> int:
        return sum(r["points"] for r in self.results[student] if r["lesson"] == lesson)

    def total(self, student: str) -> int:
        return sum(r["points"] for r in self.results[student])

    def table(self) -> str:
        """The summary table: one row per student, one column per lesson."""
        heads = [lesson_number(n) or n for n in self.lessons]
        width = max([len("student")] + [len(s) for s in self.results])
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
            rows.append(
                "  ".join(
                    [f"{s:<{width}}"]
                    + cells
                    + [f"{f'{self.total(s)}/{total_max}':>{tw}}"]
                )
            )
        return "\n".join(rows)

    def write(self, out: Path) -> tuple[Path, Path]:
        """Write ``grades.csv`` and ``results.json`` into ``out``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        csv_path, json_path = out / "grades.csv", out / "results.json"
        with open(csv_path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["student", "lesson", "points", "max"])
            for s in self.results:
                for n in self.lessons:
                    w.writerow([s, n, self.points(s, n), self.maxima[n]])
        doc = {
            "lessons": {n: self.maxima[n] for n in self.lessons},
            "students": {
                s: {
                    "total": self.total(s),
                    "max": sum(self.maxima.values()),
                    "lessons": {
                        n: {
                            "points": self.points(s, n),
                            "max": self.maxima[n],
                            "tests": [
                                {
                                    k: r[k]
                                    for k in (
                                        "name",
                                        "points",
                                        "max",
                                        "passed",
                                        "message",
                                    )
                                }
                                for r in recs
                                if r["lesson"] == n
                            ],
                        }
                        for n in self.lessons
                    },
                }
                for s, recs in self.results.items()
            },
        }
        json_path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        return csv_path, json_path


def grade(
    submissions: Path,
    lessons_dir: Path | None = None,
    *,
    tests: Path | None = None,
    jobs: int = 1,
    timeout: float = DEFAULT_TIMEOUT,
    only: Iterable[str] | None = None,
    progress: bool = True,
) -> Grades:
    """Grade every student folder of ``submissions`` on every lesson.

    Each student's code runs in its own subprocess (``jobs`` at a time) with
    ``timeout`` seconds per test; ``tests`` is a folder of instructor-only
    graders (``NN_topic/test_*.py``) run with the lessons' own.
    """
    from tqdm import tqdm

    if jobs < 1:
        raise KitError(f"--jobs must be at least 1, got {jobs}")
    lessons_dir = find_lessons_dir(lessons_dir)
    chosen = _select(find_lessons(lessons_dir), only)
    targets = list(chosen.values()) + _extra_targets(tests, chosen)
    students = students_of(submissions)
    names = {num: d.name for num, d in chosen.items()}

    def one(student: Path) -> list[dict]:
        records = run_graders(
            lessons_dir, targets, submission=student.resolve(), timeout=timeout
        )
        for r in records:
            r["lesson"] = names.get(lesson_number(r["lesson"]), r["lesson"])
        return records

    results: dict[str, list[dict]] = {}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(one, s): s.name for s in students}
        bar = tqdm(
            total=len(futures), desc="grading", unit="student", disable=not progress
        )
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            bar.update()
        bar.close()
    results = {s.name: results[s.name] for s in students}
    first = next(iter(results.values()))
    lessons = [names[n] for n in chosen]
    maxima = {n: sum(r["max"] for r in first if r["lesson"] == n) for n in lessons}
    return Grades(lessons=lessons, maxima=maxima, results=results)
