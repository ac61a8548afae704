"""The student's exercise as the graders see it: a proxy whose functions run
in the student's worker (:class:`kit.grading.sandbox.Worker`).

A call sends its arguments (plain data, :mod:`kit.grading.wire`) and gets the
result back, or the student's exception rebuilt as a plain exception of the
same built-in class (``ValueError`` stays a ``ValueError``, so a grader's
``except ValueError`` works) carrying where it was raised.  Arrays, random
generators and kit objects a student's function changed in place are changed
in the caller too, so a grader can test that a function leaves its inputs
alone.  A call that runs past the test's time limit, or that ends the worker,
fails that test only: the worker is started again for the next.
"""

from __future__ import annotations

import builtins
import inspect
import time
from typing import TypedDict

import numpy as np

from kit.grading import wire
from kit.grading.checks import (
    ExerciseError,
    GradeFailure,
    GradeTimeout,
    Origin,
    StudentExit,
    WorkerDied,
)
from kit.grading.sandbox import Worker


class LessonSpec(TypedDict):
    """What the worker needs to load a lesson's exercise (a ``load`` command)."""

    path: str  # the exercise file, relative to the student's folder
    targets: dict[str, str]  # the kit functions it may not call, by function
    missing: str  # the message for a file that is not there


class Session:
    """A pytest run's handle on one student's worker, lesson by lesson."""

    def __init__(self, worker: Worker, timeout: float):
        self.worker = worker
        self.timeout = timeout
        self.test: str | None = None
        #: What a call that ended the worker raised, by (test, lesson, function).
        self.failed: dict[tuple[str | None, str, str], BaseException] = {}
        self.lessons: dict[str, LessonSpec] = {}

    def close(self) -> None:
        """Stop the student's worker."""
        self.worker.stop()

    def _limit(self) -> float:
        """Seconds a reply may take: the test's limit and a little more."""
        return self.timeout + 2.0

    def exercise(
        self, lesson: str, path: str | None, targets: dict[str, str], missing: str
    ) -> RemoteExercise:
        """The proxy of ``lesson``'s exercise (:class:`ExerciseError` if the
        file is missing or cannot be imported)."""
        if path is None:
            self.lessons.pop(lesson, None)
            raise ExerciseError(missing)
        self.lessons[lesson] = {"path": path, "targets": targets, "missing": missing}
        functions = self._load(lesson)
        return RemoteExercise(self, lesson, functions, targets)

    def _load(self, lesson: str) -> dict[str, object]:
        spec = self.lessons[lesson]
        w = self.worker
        if w.lesson is not None and w.alive():
            w.end_lesson()
        name = spec["path"].rsplit("/", 1)[-1]
        msg = {"op": "load", "lesson": lesson, **spec}
        try:
            reply = w.request(msg, self._limit())
        except (GradeTimeout, TimeoutError):
            raise ExerciseError(
                f"importing {name} takes too long: is there a loop that never "
                "ends at the top level of the file?"
            ) from None
        except (EOFError, OSError, wire.WireError, RuntimeError) as exc:
            raise ExerciseError(f"importing {name} ended the worker ({exc})") from None
        if isinstance(reply, dict) and isinstance(reply.get("loaded"), dict):
            w.lesson = lesson
            return reply["loaded"]
        if isinstance(reply, dict) and "error" in reply:
            try:  # the child ends after an import error
                w._recv(time.monotonic() + self._limit())
            except BaseException:  # noqa: BLE001
                w.stop()
            raise ExerciseError(str(reply["error"])[:500])
        w.stop()
        what = reply.get("exited") if isinstance(reply, dict) else "a broken reply"
        raise ExerciseError(f"importing {name} ended the worker: it {what}")

    def call(
        self,
        lesson: str,
        name: str,
        args: tuple[object, ...],
        kwargs: dict[str, object],
    ) -> object:
        """Run the student's function ``name`` of ``lesson`` in the worker."""
        key = (self.test, lesson, name)
        if key in self.failed:  # it ended the worker in this test already
            raise self.failed[key]
        w = self.worker
        if w.lesson != lesson or not w.alive():
            self._load(lesson)
        try:
            reply = w.request(
                {"op": "call", "name": name, "args": list(args), "kwargs": kwargs},
                self._limit(),
            )
        except (GradeTimeout, TimeoutError):
            late = Origin(function=name).mark(GradeTimeout(self.timeout))
            self.failed[key] = late
            raise late from None
        except (EOFError, OSError, wire.WireError) as err:
            died = WorkerDied(
                f"{name}() ended the grading worker ({type(err).__name__}): it must "
                "return a value, not end the process (os._exit, a signal, a crash)"
            )
            self.failed[key] = died
            raise died from None
        if not isinstance(reply, dict):
            w.stop()
            raise WorkerDied(f"{name}() sent the grader a broken reply")
        if "ok" in reply:
            _copy_back(args, kwargs, reply.get("changed"))
            return reply["ok"]
        if "called" in reply:
            raise GradeFailure(
                f"{name} calls {reply['called']}, the function you are asked to "
                "write: implement the formula yourself"
            )
        if "raised" in reply and isinstance(reply["raised"], dict):
            raise _rebuild(reply["raised"], name)
        w.lesson = None
        what = reply.get("exited", "ended")
        exc = WorkerDied(
            f"{name}() ended the grading worker: it {what}; it must return a value, "
            "within the limits (os._exit, a crash, too much memory or CPU time)"
        )
        self.failed[key] = exc
        raise exc


class MissingFunction(ExerciseError, AttributeError):
    """The student's exercise has no function of that name."""


class RemoteExercise:
    """A student's exercise module: its functions, as :class:`RemoteFunction`."""

    def __init__(
        self,
        session: Session,
        lesson: str,
        functions: dict[str, object],
        targets: dict[str, str],
    ):
        self._session = session
        self._lesson = lesson
        self._functions = functions
        self._targets = targets

    def __getattr__(self, name: str) -> RemoteFunction:
        if name.startswith("__") or name not in self._functions:
            if name.startswith("__"):
                raise AttributeError(name)
            raise MissingFunction(
                f"your exercise has no function {name}: keep the stub's name"
            )
        return RemoteFunction(
            self._session,
            self._lesson,
            name,
            self._functions[name],
            self._targets.get(name),
        )

    def __dir__(self) -> list[str]:
        return sorted(self._functions)


class _Shown:
    """A default value that could not cross: equal to nothing."""

    def __init__(self, text: object):
        self.text = str(text)[:60]

    def __repr__(self) -> str:
        return self.text


class RemoteFunction:
    """One of the student's functions; calling it runs it in the worker."""

    def __init__(
        self,
        session: Session,
        lesson: str,
        name: str,
        params: object,
        target: str | None,
    ):
        self._session, self._lesson = session, lesson
        self.__name__ = self.__qualname__ = name
        self.__kit_reference__ = target
        self.__signature__ = _signature(params)

    def __call__(self, *args: object, **kwargs: object) -> object:
        return self._session.call(self._lesson, self.__name__, args, kwargs)

    def __repr__(self) -> str:
        return f"<the student's {self.__name__}>"


def _signature(params: object) -> inspect.Signature | None:
    """The signature :func:`kit.grading.worker._signature` sent, or None."""
    if not isinstance(params, list):
        return None
    try:
        out = []
        for name, kind, empty, shown in params:
            default: object = inspect.Parameter.empty
            if not empty:
                default = shown["value"] if "value" in shown else _Shown(shown["repr"])
            out.append(
                inspect.Parameter(
                    str(name), inspect._ParameterKind(kind), default=default
                )
            )
        return inspect.Signature(out)
    except (TypeError, ValueError, KeyError):
        return None


def _builtin_class(names: object) -> type[Exception]:
    for n in names if isinstance(names, list) else []:
        cls = getattr(builtins, str(n), None)
        if (
            isinstance(cls, type)
            and issubclass(cls, Exception)
            and cls.__module__ == "builtins"
        ):
            return cls
    return Exception


def _rebuild(info: dict[str, object], name: str) -> BaseException:
    message = str(info.get("message", ""))[:500]
    kind = str(info.get("type", "Exception"))
    if kind == "WireError":
        return GradeFailure(
            f"{name}() returned a value the grader cannot take: {message}"
        )
    exc: Exception
    if kind == "SystemExit":
        exc = StudentExit(message)
    else:
        cls = _builtin_class(info.get("mro"))
        try:
            exc = cls(message)
        except Exception:  # noqa: BLE001 - a class that takes other arguments
            exc = Exception(message)
    sent = info.get("where")
    where = (name, "")
    if isinstance(sent, list) and len(sent) == 2:
        function, line = sent
        if isinstance(function, str) and isinstance(line, str):
            where = (function[:80], line[:120])
    shown = kind if kind not in (exc.__class__.__name__, "SystemExit") else None
    return Origin(where=where, kind=shown).mark(exc)


def _copy_back(
    args: tuple[object, ...], kwargs: dict[str, object], changed: object
) -> None:
    """Changes the student's function made to its arguments, made here too."""
    if not isinstance(changed, list):
        return
    for item in changed:
        if not (isinstance(item, list) and len(item) == 2):
            continue
        key, new = item
        if isinstance(key, int) and not isinstance(key, bool) and 0 <= key < len(args):
            old = args[key]
        elif isinstance(key, str) and key in kwargs:
            old = kwargs[key]
        else:
            continue
        if isinstance(old, np.ndarray) and isinstance(new, np.ndarray):
            if old.shape == new.shape and old.flags.writeable:
                try:
                    old[...] = new
                except (TypeError, ValueError):
                    pass
        elif isinstance(old, np.random.Generator) and isinstance(
            new, np.random.Generator
        ):
            if type(old.bit_generator) is type(new.bit_generator):
                old.bit_generator.state = new.bit_generator.state
        elif type(old) is type(new) and hasattr(old, "__dict__"):
            for k, v in vars(new).items():
                if k in vars(old) and type(vars(old)[k]) is type(v):
                    setattr(old, k, v)
