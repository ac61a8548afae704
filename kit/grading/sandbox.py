"""The sandbox a student's worker runs in, and the grader's handle on it.

On Linux with bubblewrap (``bwrap``) the worker sees a read-only system, the
Python installation and the kit, a private ``/tmp`` and a private copy of the
student's folder (``/submission``), both small tmpfs; no network, a new PID
namespace (everything the student starts dies with the worker), a fixed
minimal environment, and, when the grader runs as root, an unprivileged user.
Everywhere, the worker has resource limits (:class:`Limits`) and runs in its
own process; without bubblewrap the file system is not isolated, and
:func:`sandbox_status` says so.

:class:`Worker` is the grader's side: it starts the sandbox, sends commands,
reads replies, keeps a bounded excerpt of the student's output, and stops
the whole sandbox on a time limit or a broken reply.
"""

from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from kit.grading import wire

#: Bytes of a student's output kept for the feedback.
OUTPUT_CAP = 64 * 1024
#: Where the unprivileged users a worker runs as (when the grader is root)
#: start: one user per worker (``UID_BASE`` + the grader process's id), so
#: that the process limit of one student's worker is not shared with another's.
UID_BASE = 1_000_000
#: Seconds the worker may take to start (import NumPy and the kit).
START_LIMIT = 60.0
#: What every Python process of grading runs with (the graders' and the
#: worker): no bytecode written, the same hashes, plots without a display.
PYTHON_ENV = {
    "PYTHONDONTWRITEBYTECODE": "1",
    "PYTHONHASHSEED": "0",
    "MPLBACKEND": "Agg",
}


@dataclass(frozen=True)
class Limits:
    """Resource limits of a student's worker (``kit grade --help`` lists them)."""

    memory: float = 1024  # MiB of address space
    cpu: float = 120  # CPU seconds per lesson
    processes: int = 64  # processes and threads of the worker's user
    file_size: float = 16  # MiB, the largest file it may write
    open_files: int = 64
    tmp_size: float = 64  # MiB of /tmp and of /submission, each (sandbox only)

    def describe(self) -> str:
        """One line for ``--help``."""
        return (
            f"memory {self.memory:g} MiB, CPU {self.cpu:g} s per lesson, "
            f"{self.processes} processes, files up to {self.file_size:g} MiB, "
            f"{self.open_files} open files, /tmp {self.tmp_size:g} MiB"
        )


@functools.cache
def _bwrap() -> str | None:
    """The ``bwrap`` program, found once: the one :func:`bwrap_problem` tried
    is the one every worker runs."""
    return shutil.which("bwrap")


@functools.cache
def bwrap_problem() -> str | None:
    """Why bubblewrap cannot sandbox here, or None when it can."""
    if not sys.platform.startswith("linux"):
        return f"bubblewrap is Linux only (this is {sys.platform})"
    exe = _bwrap()
    if exe is None:
        return "bwrap is not installed (Debian/Ubuntu: apt-get install bubblewrap)"
    try:
        probe = subprocess.run(
            [exe, *_bwrap_args(None), "true"],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"bwrap cannot run: {exc}"
    if probe.returncode != 0:
        err = probe.stderr.decode(errors="replace").strip().splitlines()
        return f"bwrap cannot run here: {err[-1] if err else probe.returncode}"
    return None


def sandbox_status(sandbox: bool = True) -> str:
    """A line that says whether a student's files and system are isolated."""
    if not sandbox:
        return (
            "sandbox off: student code runs with limits only, file-system "
            "isolation is off"
        )
    problem = bwrap_problem()
    if problem is None:
        return "sandbox: bubblewrap (read-only system, no network, private /tmp)"
    return (
        f"sandbox unavailable ({problem}): student code runs in a separate "
        "process with resource limits, but file-system isolation is OFF"
    )


def _ro_paths() -> list[str]:
    """What the worker reads: the system, Python and the kit."""
    import kit

    paths = ["/usr", "/etc/ld.so.cache", "/etc/alternatives", "/etc/fonts"]
    paths += [sys.base_prefix, sys.prefix, str(Path(kit.__file__).resolve().parent)]
    for p in sys.path:  # an editable install, a PYTHONPATH
        if p and Path(p).is_dir() and not p.startswith(("/usr", sys.prefix)):
            if (Path(p) / "kit").is_dir() or p.endswith("site-packages"):
                paths.append(p)
    return [p for p in dict.fromkeys(str(Path(p)) for p in paths) if Path(p).exists()]


def _bwrap_args(limits: Limits | None, src: Path | None = None) -> list[str]:
    size = int((limits or Limits()).tmp_size * 2**20)
    args = ["--unshare-net", "--unshare-pid", "--unshare-ipc", "--unshare-uts"]
    args += ["--unshare-cgroup-try", "--die-with-parent", "--new-session"]
    if os.geteuid() != 0:
        args += ["--unshare-user"]
    for link in ("bin", "lib", "lib64", "sbin"):
        target = Path("/", link)
        if target.is_symlink():
            args += ["--symlink", os.readlink(target), f"/{link}"]
        elif target.is_dir() and f"/{link}" != "/usr":
            args += ["--ro-bind", f"/{link}", f"/{link}"]
    # The private /tmp first: a kit or Python installed below /tmp (a clone
    # there, a virtual environment) is then bound on top of it, not hidden.
    args += ["--proc", "/proc", "--dev", "/dev"]
    args += ["--size", str(size), "--perms", "1777", "--tmpfs", "/tmp"]
    args += ["--size", str(size), "--perms", "0777", "--tmpfs", "/submission"]
    made = {"/tmp", "/submission"}
    for p in _ro_paths():
        for parent in reversed(Path(p).parents):
            if str(parent) != "/" and str(parent) not in made:
                made.add(str(parent))
                args += ["--perms", "0755", "--dir", str(parent)]
        args += ["--ro-bind", p, p]
    if src is not None:
        args += ["--ro-bind", str(src), "/.src"]
    args += ["--clearenv", "--chdir", "/"]
    return args


def _env(sandboxed: bool, root: str) -> dict[str, str]:
    env = {
        "PATH": "/usr/bin:/bin",
        "HOME": "/tmp" if sandboxed else root,
        "TMPDIR": "/tmp" if sandboxed else root,
        "LANG": "C.UTF-8",
        **PYTHON_ENV,
        "PYTHONNOUSERSITE": "1",
        "MPLCONFIGDIR": "/tmp" if sandboxed else root,
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    if os.environ.get("KIT_RUN"):  # which grading run a worker belongs to
        env["KIT_RUN"] = os.environ["KIT_RUN"][:64]
    return env


def kill_group(proc: subprocess.Popen[bytes]) -> None:
    """Kill ``proc`` and its process group (everything it started in its own
    session), and wait for it."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError, AttributeError):  # no killpg
        pass
    try:
        proc.kill()
    except ProcessLookupError:
        pass
    proc.wait()


class Worker:
    """A student's sandboxed worker, seen from the grader.

    ``submission`` is the grader's copy of the student's folder (never the
    folder itself).  The worker starts on first use and again after it died
    or was stopped; every start imports the student's files afresh.
    """

    def __init__(
        self,
        submission: Path,
        *,
        limits: Limits | None = None,
        sandbox: bool = True,
        reference: bool = False,
        preload: Sequence[str] = (),
    ):
        self.submission = Path(submission)
        self.limits = limits or Limits()
        self.sandboxed = sandbox and bwrap_problem() is None
        self.reference = reference
        self.preload = list(preload)
        self.proc: subprocess.Popen[bytes] | None = None
        self.lesson: str | None = None
        self.output = bytearray()
        self.output_lost = 0
        self._reader: threading.Thread | None = None
        self.cmd = self.rep = -1  # the pipes' descriptors, while it runs

    @property
    def root(self) -> str:
        """The student's folder as the worker sees it."""
        return "/submission" if self.sandboxed else str(self.submission)

    # --- the process ------------------------------------------------------------

    def start(self) -> None:
        """Start the worker and wait until it is ready (``RuntimeError`` if not)."""
        exe = _bwrap() if self.sandboxed else None
        if self.sandboxed and exe is None:
            raise RuntimeError("bwrap is gone: the grading worker cannot start")
        cmd_r, cmd_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out_r, out_w = os.pipe()
        python = [sys.executable, "-I", "-m", "kit.grading.worker", str(cmd_r)]
        python.append(str(rep_w))
        if exe is not None:
            # bwrap passes the pipes' file descriptors on (their numbers in argv).
            argv = [exe, *_bwrap_args(self.limits, self.submission)]
            env = _env(True, self.root)
            for k, v in env.items():
                argv += ["--setenv", k, v]
            argv += python
            env_outer = {"PATH": "/usr/bin:/bin"}
        else:
            argv = python
            env_outer = _env(False, self.root)
        self.proc = subprocess.Popen(
            argv,
            stdin=subprocess.DEVNULL,
            stdout=out_w,
            stderr=out_w,
            env=env_outer,
            cwd=self.root if not self.sandboxed else "/",
            pass_fds=(cmd_r, rep_w),
            start_new_session=True,
        )
        for fd in (cmd_r, rep_w, out_w):
            os.close(fd)
        self.cmd, self.rep = cmd_w, rep_r
        self.lesson = None
        self._reader = threading.Thread(target=self._drain, args=(out_r,), daemon=True)
        self._reader.start()
        config: wire.Config = {
            "root": self.root,
            "src": "/.src" if self.sandboxed else None,
            "uid": UID_BASE + os.getpid()
            if self.sandboxed and os.geteuid() == 0
            else None,
            "limits": asdict(self.limits),
            "preload": self.preload,
            "reference": self.reference,
        }
        wire.send(self.cmd, config)
        reply = self._recv(time.monotonic() + START_LIMIT)
        if not isinstance(reply, dict) or not reply.get("ready"):
            self.stop()
            why = reply.get("error") if isinstance(reply, dict) else None
            raise RuntimeError(why or "the grading worker did not start")

    def start_paused(self) -> None:
        """:meth:`start`, with a test's alarm (``SIGALRM`` timer) paused
        meanwhile: the sandbox's start is not the student's time."""
        main = threading.current_thread() is threading.main_thread()
        left = signal.setitimer(signal.ITIMER_REAL, 0)[0] if main else 0.0
        try:
            self.start()
        finally:
            if left > 0:
                signal.setitimer(signal.ITIMER_REAL, left)

    def _drain(self, fd: int) -> None:
        while True:
            try:
                chunk = os.read(fd, 65536)
            except OSError:
                break
            if not chunk:
                break
            room = OUTPUT_CAP - len(self.output)
            self.output += chunk[: max(room, 0)]
            self.output_lost += max(len(chunk) - max(room, 0), 0)
        os.close(fd)

    def alive(self) -> bool:
        """Whether the worker process is running."""
        return self.proc is not None and self.proc.poll() is None

    def stop(self) -> None:
        """Stop the worker and everything it started (its whole sandbox)."""
        proc, self.proc = self.proc, None
        self.lesson = None
        if proc is None:
            return
        for fd in (self.cmd, self.rep):
            try:
                os.close(fd)
            except OSError:
                pass
        kill_group(proc)
        if self._reader is not None:
            self._reader.join(timeout=1.0)

    # --- messages ---------------------------------------------------------------

    def _recv(self, deadline: float | None = None) -> object:
        return wire.recv(self.rep, deadline)

    def request(self, msg: dict[str, object], timeout: float | None = None) -> object:
        """Send ``msg`` and return the reply within ``timeout`` seconds (of
        the worker's time: starting it does not count); on any failure (a
        time limit, the worker gone, a broken reply) stop it and raise."""
        if not self.alive():
            self.start_paused()
        deadline = None if timeout is None else time.monotonic() + timeout
        try:
            wire.send(self.cmd, msg)
            return self._recv(deadline)
        except BaseException:
            self.stop()
            raise

    def end_lesson(self) -> None:
        """End the current lesson's child (its state goes with it)."""
        if self.lesson is None or not self.alive():
            self.lesson = None
            return
        self.lesson = None
        try:
            wire.send(self.cmd, {"op": "end"})
            reply = self._recv(time.monotonic() + 10)
        except BaseException:
            self.stop()
            raise
        if not (isinstance(reply, dict) and "exited" in reply):
            self.stop()
