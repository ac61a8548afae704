"""The student's side of grading: a worker process that imports a student's
exercises and runs their functions for the grader, inside the sandbox.

Run as ``python -m kit.grading.worker CMD_FD REPLY_FD`` by
:mod:`kit.grading.sandbox`: the grader's commands come on the first file
descriptor and the replies go to the second (:mod:`kit.grading.wire`
frames).  The first command sets the worker up: it copies the submission
into the sandbox's writable folder, drops to an unprivileged user where it
can, sets the resource limits and imports NumPy and the kit.  Then, for
each lesson, it forks a child that

- makes the kit functions the lesson's stub names (``@reference``)
  uncallable: their code is replaced by one that raises, so no route to them
  (an import under another name, a thread, a profiler switched off, a kit
  function that calls them) reaches the kit's code; and an audit hook refuses
  to read their source again (``inspect.getsource``, ``importlib.reload``,
  ``open``), to start programs and to use ``ctypes`` or ``gc``'s object lists;
- imports the student's exercise file and answers calls of its functions
  until the grader ends the lesson (or the child dies: then the worker says
  so, and the grader's proxy fails that call).

Nothing here is trusted: whatever a student does to this process changes at
most what their own functions seem to return.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
import resource
import shutil
import sys
import traceback
import types
from collections.abc import Callable
from typing import Any, cast

import numpy as np

from kit.grading import wire

CMD, REPLY = 3, 4  # the pipes' descriptors, set from the command line by main()
_DENIED_EVENTS = {
    "subprocess.Popen",
    "os.system",
    "os.exec",
    "os.posix_spawn",
    "os.spawn",
    "os.startfile",
    "ctypes.dlopen",
    "ctypes.dlsym",
    "ctypes.dlsym/handle",
    "ctypes.addressof",
    "ctypes.cdata",
    "ctypes.cdata/buffer",
    "ctypes.string_at",
    "ctypes.wstring_at",
    "ctypes.PyObj_FromPtr",
    "ctypes.call_function",
    "gc.get_referrers",
    "gc.get_referents",
    "gc.get_objects",
}
_LIMITS = {
    "memory": (resource.RLIMIT_AS, 2**20),
    "processes": (getattr(resource, "RLIMIT_NPROC", None), 1),
    "file_size": (resource.RLIMIT_FSIZE, 2**20),
    "open_files": (resource.RLIMIT_NOFILE, 1),
}


class CalledReference(BaseException):
    """A student's function called the kit function it re-implements."""


def _setup(cfg: wire.Config) -> None:
    root, src = cfg["root"], cfg.get("src")
    if src:  # the sandbox: copy the read-only submission into the tmpfs
        shutil.copytree(src, root, symlinks=True, dirs_exist_ok=True)
    uid = cfg.get("uid")
    if uid is not None and os.getuid() == 0:
        for dirpath, dirs, files in os.walk(root):
            for name in [dirpath, *(os.path.join(dirpath, f) for f in dirs + files)]:
                os.lchown(name, uid, uid)
        os.setgroups([])
        os.setgid(uid)
        os.setuid(uid)
    for key, (which, unit) in _LIMITS.items():
        value = cfg["limits"].get(key)
        if key == "processes" and uid is None:
            # Counted over all the processes of the user: only for a user of
            # the worker's own (the grader runs as root), else it would count
            # the instructor's processes too.
            continue
        if which is not None and value:
            n = int(value * unit)
            resource.setrlimit(which, (n, n))
    os.chdir(root)
    sys.dont_write_bytecode = True
    if cfg.get("reference"):
        os.environ["KIT_GRADE"] = "reference"
    import kit.grading.checks  # noqa: F401  (the exercises' `reference`)

    for name in cfg.get("preload", []):
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 - the student's call will say so
            pass


def _command() -> object | None:
    """The grader's next message, or None once the grader is gone (or sent a
    frame that is not a message: it is not the grader then)."""
    try:
        return wire.recv(CMD)
    except (EOFError, OSError, wire.WireError):
        return None


def main() -> None:
    """The worker: set up from the first message, then one child per lesson."""
    global CMD, REPLY
    CMD, REPLY = int(sys.argv[1]), int(sys.argv[2])
    try:
        received = wire.recv(CMD)
        if not isinstance(received, dict):
            raise TypeError(f"the set-up is {type(received).__name__}, not a dict")
        # The grader's own message (Worker.start), checked as it is used.
        cfg = cast(wire.Config, received)
        _setup(cfg)
    except Exception as exc:  # noqa: BLE001
        wire.send(REPLY, {"error": f"the worker could not start: {exc!r}"})
        return
    wire.send(REPLY, {"ready": True})
    while True:
        msg = _command()
        if msg is None:
            os._exit(0)
        if not isinstance(msg, dict) or msg.get("op") != "load":
            continue
        pid = os.fork()
        if pid == 0:
            code = 0
            try:
                _lesson(cfg, msg)
            except BaseException:  # noqa: BLE001
                code = 70
            os._exit(code)
        status = os.waitpid(pid, 0)[1]
        wire.send(REPLY, {"exited": _status(status)})


def _status(status: int) -> str:
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        what = {
            9: "was killed (SIGKILL: a memory or CPU limit?)",
            24: "ran out of CPU time",
        }
        return what.get(sig, f"was stopped by signal {sig}")
    return f"ended with exit status {os.WEXITSTATUS(status)}"


# --- One lesson, in a child ---------------------------------------------------------


def _lesson(cfg: wire.Config, msg: dict[str, Any]) -> None:
    cpu = cfg["limits"].get("cpu")
    if cpu:
        resource.setrlimit(resource.RLIMIT_CPU, (int(cpu), int(cpu) + 1))
    called: list[str] = []
    if not cfg.get("reference"):
        denied = _block(msg.get("targets", {}), called)
        sys.addaudithook(_audit(denied))
    reply, module = _import(cfg, msg)
    _send(reply)
    if module is None:
        return
    while True:
        cmd = _command()
        if not isinstance(cmd, dict) or cmd.get("op") != "call":
            return
        called.clear()
        _send(_call(cfg, module, cmd, called))


def _send(reply: dict[str, object]) -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001
            pass
    try:
        body = wire.encode(reply)
    except wire.WireError as exc:
        body = wire.encode(
            {"raised": {"type": "WireError", "mro": [], "message": str(exc)}}
        )
    wire.write_frame(REPLY, body)


def _block(targets: dict[str, str], called: list[str]) -> set[str]:
    """Make each target uncallable; the paths (and the names, but for a
    package's ``__init__``) of their modules' source and compiled files."""
    from kit.grading.checks import resolve

    names: set[str] = set()
    for target in set(targets.values()):
        try:
            obj = resolve(target)
        except Exception:  # noqa: BLE001
            continue
        fn = getattr(obj, "__func__", obj)
        if not isinstance(fn, types.FunctionType):
            continue
        module = sys.modules.get(fn.__module__)
        for attr in ("__file__", "__cached__"):
            path = getattr(module, attr, None)
            if path:
                names.add(os.path.realpath(path))
                if not os.path.basename(path).startswith("__init__."):
                    names.add(os.path.basename(path))
        shown = target.replace(":", ".")

        def blocked(_shown: str = shown) -> None:
            called.append(_shown)
            raise CalledReference(_shown)

        hook = f"__kit_blocked_{fn.__name__}__"
        fn.__globals__[hook] = blocked
        src = f"def {fn.__name__}(*args, **kwargs):\n    raise {hook}()\n"
        code = next(
            c
            for c in compile(src, f"<{shown}, not callable here>", "exec").co_consts
            if isinstance(c, types.CodeType)
        )
        if not fn.__code__.co_freevars:
            fn.__code__ = code
            continue
        stand_in = types.FunctionType(code, fn.__globals__, fn.__name__)
        for mod in list(sys.modules.values()):
            if getattr(mod, "__name__", "").startswith("kit"):
                for k, v in list(vars(mod).items()):
                    if v is fn:
                        setattr(mod, k, stand_in)
    return names


def _audit(denied: set[str]) -> Callable[[str, tuple[Any, ...]], None]:
    def hook(event: str, args: tuple[Any, ...]) -> None:
        if event == "open" and args and isinstance(args[0], (str, bytes)):
            path = os.fsdecode(args[0])
            if os.path.basename(path) in denied or os.path.realpath(path) in denied:
                raise PermissionError(
                    "the kit's source of the functions you are asked to write "
                    "cannot be read while grading"
                )
        elif event in _DENIED_EVENTS:
            raise PermissionError(f"{event} is not allowed while grading")

    return hook


def _import(
    cfg: wire.Config, msg: dict[str, Any]
) -> tuple[dict[str, object], types.ModuleType | None]:
    """The reply to a ``load`` command, and the student's module if it loaded."""
    if not msg.get("path"):
        return {"error": msg.get("missing", "no exercise file")}, None
    path = os.path.join(cfg["root"], str(msg["path"]))
    name = f"exercise_{msg.get('lesson', 'x')}"
    base = os.path.basename(path)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # not a Python source file
        return {"error": f"{base} is not a Python file (a name ending .py)"}, None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    sys.path.insert(0, os.path.dirname(path))
    try:
        spec.loader.exec_module(module)
    except SystemExit:
        return {
            "error": f"{base} calls sys.exit() (or exit()) when imported: "
            "remove that call"
        }, None
    except SyntaxError as exc:
        return {
            "error": f"{base} has a syntax error (line {exc.lineno}): {exc.msg}; "
            "run the notebook's first cells to see where"
        }, None
    except BaseException as exc:  # noqa: BLE001
        line = _where(exc, cfg["root"])
        at = f" (line {line[1].rsplit(' ', 1)[-1]})" if line else ""
        return {
            "error": f"importing {base} raised {type(exc).__name__}: {_text(exc)}{at}"
        }, None
    functions: dict[str, object] = {}
    for k, v in vars(module).items():
        if k.startswith("__") or isinstance(v, type) or not callable(v):
            continue
        functions[k] = _signature(v)
    return {"loaded": functions}, module


def _signature(fn: Callable[..., object]) -> list[list[object]] | None:
    """``[name, kind, has no default, {"value": v} or {"repr": text}]`` for
    each parameter (:func:`kit.grading.remote._signature` rebuilds it)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None
    out: list[list[object]] = []
    for p in sig.parameters.values():
        default = None if p.default is p.empty else p.default
        shown: dict[str, object]
        try:
            wire.encode(default)
            shown = {"value": default}
        except wire.WireError:
            shown = {"repr": repr(default)[:60]}
        out.append([p.name, int(p.kind), p.default is p.empty, shown])
    return out


def _text(exc: BaseException) -> str:
    try:
        return str(exc)[:500]
    except Exception:  # noqa: BLE001
        return ""


def _where(exc: BaseException, root: str) -> list[str] | None:
    """(function, 'file line N') of the innermost frame in the submission."""
    try:
        frames = traceback.StackSummary.extract(
            traceback.walk_tb(exc.__traceback__), lookup_lines=False
        )
    except Exception:  # noqa: BLE001
        return None
    for frame in reversed(frames):
        if str(frame.filename).startswith(root):
            return [
                frame.name,
                f"{os.path.basename(frame.filename)} line {frame.lineno}",
            ]
    return None


def _snapshot(x: object) -> object:
    """What to compare to see whether a call changed an argument in place."""
    if isinstance(x, np.ndarray):
        return x.tobytes(), x.shape, x.dtype.str
    try:
        return wire.encode(x)
    except wire.WireError:
        return None


def _raised(exc: BaseException, root: str) -> dict[str, object]:
    """The reply for an exception of the student's (:func:`kit.grading.remote._rebuild`
    makes it an exception again)."""
    return {
        "raised": {
            "type": type(exc).__name__,
            "mro": [c.__name__ for c in type(exc).__mro__],
            "message": _text(exc),
            "where": _where(exc, root),
        }
    }


def _call(
    cfg: wire.Config, module: types.ModuleType, cmd: dict[str, Any], called: list[str]
) -> dict[str, object]:
    """The reply to a ``call`` command: its result, or what it raised."""
    name = str(cmd.get("name"))
    fn = getattr(module, name, None)
    if not callable(fn):  # the student's code deleted or replaced it meanwhile
        gone = AttributeError(f"the exercise has no function {name} any more")
        return _raised(gone, cfg["root"])
    args, kwargs = list(cmd.get("args", [])), dict(cmd.get("kwargs", {}))
    mutable = [
        (k, v, _snapshot(v))
        for k, v in [*enumerate(args), *kwargs.items()]
        if not isinstance(v, (int, float, complex, str, bytes, type(None)))
    ]
    try:
        result = fn(*args, **kwargs)
    except BaseException as exc:  # noqa: BLE001
        if called:
            return {"called": called[0]}
        return _raised(exc, cfg["root"])
    if called:
        return {"called": called[0]}
    changed = [[k, v] for k, v, before in mutable if _snapshot(v) != before]
    return {"ok": result, "changed": changed}


if __name__ == "__main__":
    main()
