"""Opening a rig's port: exclusively, with a lock file naming the holder.

:func:`open_port` opens any port name or pyserial URL (``/dev/ttyACM0``,
``COM3``, ``socket://host:port``, ``spy://PORT``, ``kitemu://...``) with
:func:`serial.serial_for_url`, after taking a :class:`PortLock`, so a second
program on a busy port is refused with words that name the first one.
"""

from __future__ import annotations

import json
import os
import re
import sys
import tempfile
import time
import weakref
from pathlib import Path
from typing import Protocol

import serial

from kit.errors import KitError

_TermiosError: type[Exception]
try:  # a pulled cable can fail in termios (tcdrain) rather than in pyserial
    from termios import error as _TermiosError
except ImportError:  # not POSIX
    _TermiosError = OSError

#: What a port that vanished raises.
PORT_ERRORS = (serial.SerialException, OSError, _TermiosError)

#: Timeout of one read from the port, s: replies are awaited in slices of it.
READ_TIMEOUT = 0.02


class SerialPort(Protocol):
    """What the kit uses of a pyserial port (:func:`open_port`'s, or any)."""

    timeout: float | None

    @property
    def in_waiting(self) -> int: ...
    def read(self, size: int = 1) -> bytes: ...
    def write(self, data: bytes, /) -> int | None: ...
    def flush(self) -> None: ...
    def reset_input_buffer(self) -> None: ...
    def close(self) -> None: ...


#: The lock of each port :func:`open_port` opened, released by :func:`close_port`.
_LOCKS: weakref.WeakKeyDictionary[object, PortLock] = weakref.WeakKeyDictionary()

# ``kitemu://`` (kit.rig.urlhandler.protocol_kitemu) for serial_for_url.
if "kit.rig.urlhandler" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("kit.rig.urlhandler")


class PortLock:
    """An exclusive claim on a port: a locked file naming the holder's PID.

    The file sits in the temporary folder, named after the port (its real
    path, so two names of one device share a lock); it is locked with
    ``flock`` while held, so a program that died leaves no stale claim.
    """

    def __init__(self, url: str) -> None:
        name = url
        if name.startswith("spy://"):  # pyserial's spy wraps a real port
            name = name[len("spy://") :].split("?", 1)[0]
        name = os.path.realpath(name) if os.path.exists(name) else name
        safe = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_")
        self.path = Path(tempfile.gettempdir()) / f"kit-rig-{safe}.lock"
        self.url = url
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the port, or raise KitError naming the program that holds it."""
        try:
            import fcntl
        except ImportError:  # Windows: COM ports are exclusive already
            return
        for _ in range(5):  # the file may be replaced under us: see below
            try:  # never through a link planted in the shared temporary folder
                fd = os.open(
                    self.path,
                    os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0),
                    0o644,
                )
            except OSError:
                return  # no lock file possible: pyserial's exclusive open remains
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = self._holder(fd)
                os.close(fd)
                raise KitError(
                    f"{self.url}: the port is in use by another program ({holder}; "
                    f"lock {self.path}); wait for it to end or stop it, then try again"
                ) from None
            try:  # the holder before us may have removed the file as we opened it
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except OSError:
                same = False
            if same:
                break
            os.close(fd)
        else:
            return
        note = {
            "pid": os.getpid(),
            "command": " ".join(sys.argv[:4])[:200] or "python",
            "since": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(note).encode())
        self._fd = fd

    @staticmethod
    def _holder(fd: int) -> str:
        """Who holds the lock, as its file says (read with care: anyone can write)."""
        try:
            info = json.loads(os.pread(fd, 4096, 0) or b"{}")
            if not isinstance(info, dict):
                raise ValueError
        except (OSError, ValueError, RecursionError):
            return "pid unknown"
        words = {k: str(info.get(k, "?"))[:200] for k in ("pid", "command", "since")}
        text = f"pid {words['pid']}: {words['command']}, since {words['since']}"
        return "".join(ch if ch.isprintable() else "?" for ch in text)

    def release(self) -> None:
        """Give the port up (and remove the lock file)."""
        fd = self._fd
        if fd is not None:
            self._fd = None
            try:
                os.unlink(self.path)  # no lock files left behind
            except OSError:
                pass
            os.close(fd)  # closing drops the flock


def open_port(
    url: str, baudrate: int = 115200, timeout: float = READ_TIMEOUT
) -> SerialPort:
    """Open ``url`` exclusively with :func:`serial.serial_for_url`.

    The port's :class:`PortLock` is held until :func:`close_port` releases
    it.  KitError if it cannot be opened or is in use.
    """
    lock = PortLock(url)
    lock.acquire()
    try:
        ser = serial.serial_for_url(
            url, baudrate=baudrate, timeout=timeout, exclusive=True
        )
    except (serial.SerialException, ValueError, OSError) as err:
        lock.release()
        if "exclusively lock" in str(err):
            raise KitError(
                f"{url}: the port is in use by another program (it holds an "
                "exclusive lock on it; 'fuser -v PORT' names it)"
            ) from None
        raise KitError(
            f"{url}: cannot open the serial port ({err}); is the rig plugged in? "
            "'kit rig ports' lists the ports"
        ) from None
    _LOCKS[ser] = lock
    return ser


def close_port(ser: SerialPort) -> None:
    """Close a port from :func:`open_port` (or any pyserial port) and its lock."""
    try:
        ser.close()
    except PORT_ERRORS:
        pass
    lock = _LOCKS.pop(ser, None)
    if lock is not None:
        lock.release()
