"""The graders' checks: :func:`agree`, :func:`expect`, :func:`same_signature`,
the :func:`reference` decorator of the exercise stubs, and the one-line hint a
student sees for a failure (:func:`hint_for`).

These run on the trusted side (the grader's process); the student's functions
they are given are proxies (:mod:`kit.grading.remote`) whose calls run in the
student's sandboxed worker, so nothing here can be reached by student code.
"""

from __future__ import annotations

import importlib
import os
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

#: Seconds a single test may take before it is stopped (``KIT_TIMEOUT``).
DEFAULT_TIMEOUT = 10.0


def reference_mode() -> bool:
    """Whether ``KIT_GRADE=reference`` asks for the kit's own functions."""
    return os.environ.get("KIT_GRADE", "").strip().lower() == "reference"


def resolve(target: str) -> Any:
    """The object a ``"package.module:name"`` target names (anything a module
    holds: the caller knows what it asked for)."""
    module, _, name = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


_F = TypeVar("_F", bound=Callable[..., Any])
_E = TypeVar("_E", bound=BaseException)
_T = TypeVar("_T")


def reference(target: str) -> Callable[[_F], _F]:
    """Mark an exercise stub with the kit function it re-implements.

    ``target`` is ``"package.module:name"``.  Normally the decorator returns
    the student's function untouched (with ``__kit_reference__`` set); with
    the environment variable ``KIT_GRADE=reference`` it returns the kit's
    function instead, so a notebook or a grader runs on the reference.  In a
    student's grading worker the function ``target`` names is made uncallable
    (:mod:`kit.grading.worker`), so a student's function cannot just call it.

    Examples
    --------
    >>> @reference("kit.equations:certainty")
    ... def certainty(p):
    ...     raise NotImplementedError
    >>> certainty.__kit_reference__
    'kit.equations:certainty'
    """

    def wrap(fn: _F) -> _F:
        if reference_mode():
            kits: _F = resolve(target)  # the function the stub stands for
            return kits
        setattr(fn, "__kit_reference__", target)  # noqa: B010 - any function takes it
        return fn

    return wrap


class GradeFailure(AssertionError):
    """A test failed; the message is the hint shown to the student."""


class ExerciseError(Exception):
    """The student's exercise file is missing or cannot be imported."""


class GradeTimeout(BaseException):
    """A test ran past its time limit (a ``BaseException`` so that an
    ``except Exception`` does not swallow it)."""


class WorkerDied(Exception):
    """The student's worker process ended during a call (``os._exit``, a
    crash, a resource limit); the message says which."""


class StudentExit(Exception):
    """A student's function called ``sys.exit()`` (seen from the grader)."""


_ORIGIN = "__kit_origin__"


@dataclass(frozen=True)
class Origin:
    """Where an exception of a student's function came from, as the worker
    said: the proxy (:mod:`kit.grading.remote`) marks the exception it raises
    with it, and :func:`hint_for` reads it.

    Examples
    --------
    >>> exc = Origin(where=("rho", "exercise.py line 3")).mark(ValueError("x"))
    >>> hint_for(exc)
    'rho() raised ValueError: x (exercise.py line 3)'
    """

    #: The student's function the grader called.
    function: str | None = None
    #: ``(function, "file line N")`` of the student's code that raised.
    where: tuple[str, str] | None = None
    #: The student's exception class, when it was rebuilt as another one.
    kind: str | None = None

    def mark(self, exc: _E) -> _E:
        """``exc``, marked with this origin."""
        setattr(exc, _ORIGIN, self)  # noqa: B010 - any exception takes attributes
        return exc

    @staticmethod
    def of(exc: BaseException) -> Origin:
        """The origin ``exc`` was marked with (an empty one if none)."""
        found = getattr(exc, _ORIGIN, None)
        return found if isinstance(found, Origin) else Origin()


def _short(x: object) -> str:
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


def _arg_repr(args: Sequence[object], kwargs: dict[str, object]) -> str:
    parts = [_short(a) for a in args] + [f"{k}={_short(v)}" for k, v in kwargs.items()]
    return ", ".join(parts)


def _copy(x: _T) -> _T:
    return x.copy() if isinstance(x, np.ndarray) else x


def _mismatch(got: object, want: object, rtol: float, atol: float) -> str | None:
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


def agree(
    student: Callable[..., object],
    ref: Callable[..., object],
    *args: object,
    hint: str,
    rtol: float = 1e-7,
    atol: float = 1e-9,
    **kwargs: object,
) -> object:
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
    """
    got = student(*(_copy(a) for a in args), **{k: _copy(v) for k, v in kwargs.items()})
    want = ref(*(_copy(a) for a in args), **{k: _copy(v) for k, v in kwargs.items()})
    why = _mismatch(got, want, rtol, atol)
    if why:
        name = getattr(student, "__name__", "your function")
        raise GradeFailure(f"{hint} [{name}({_arg_repr(args, kwargs)}): {why}]")
    return got


def same_signature(student: Callable[..., object], ref: Callable[..., object]) -> None:
    """Fail unless ``student`` takes the same arguments (names and defaults)
    as the kit's ``ref``.

    Examples
    --------
    >>> same_signature(lambda p, k=0.9: p, lambda p, k=0.9: p)
    """
    import inspect

    def args(fn: Callable[..., object]) -> list[tuple[str, object]]:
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


def expect(condition: npt.ArrayLike, hint: str) -> None:
    """Fail with ``hint`` unless ``condition`` holds.

    Examples
    --------
    >>> expect(1 + 1 == 2, "arithmetic")
    """
    if not bool(np.all(condition)):
        raise GradeFailure(hint)


def _student_frame(exc: BaseException) -> tuple[str, str] | None:
    """(function, 'file line N') of the student's code that raised ``exc``:
    what the worker reported for it, else the innermost frame of a file
    named ``exercise.py`` (an exception raised in this process, as in the
    kit's own tests; :func:`kit.grading.worker._where` finds the frame in the
    worker, where a traceback never reaches the grader)."""
    where = Origin.of(exc).where
    if where is not None:
        return where
    tb = traceback.extract_tb(exc.__traceback__)
    for frame in reversed(tb):
        p = Path(frame.filename)
        if p.name == "exercise.py":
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
    name = Origin.of(exc).function or (where[0] if where else None)
    fn = f"{name}()" if name else "your code"
    if isinstance(exc, (GradeFailure, ExerciseError, WorkerDied)):
        return str(exc)
    if isinstance(exc, GradeTimeout):
        return (
            f"{fn} took longer than {timeout:g} s: look for a loop that never ends"
            " (or a very slow one; use NumPy on whole arrays)"
        )
    if isinstance(exc, (SystemExit, StudentExit)):
        return f"{fn} called sys.exit() (or exit()): return a value instead"
    if isinstance(exc, NotImplementedError) and where:
        return (
            f"{fn} is still a stub: replace `raise NotImplementedError` with your code"
        )
    if where:
        msg = str(exc).splitlines()[0] if str(exc) else ""
        at = f" ({where[1]})" if where[1] else ""
        kind = Origin.of(exc).kind or type(exc).__name__
        return f"{fn} raised {kind}: {msg}{at}"
    if isinstance(exc, AssertionError):
        first = str(exc).split("\nassert ")[0].strip()
        return first or "a check of the grader failed"
    return f"the grader failed with {type(exc).__name__}: {exc}"
