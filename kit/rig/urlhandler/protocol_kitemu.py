"""``kitemu://``: the rig's emulator in-process, as a pyserial port.

Like pyserial's own ``loop://`` (``serial.urlhandler.protocol_loop``), but a
:class:`kit.rig.emulator.Board` answers, with no pseudo-terminal and no
thread: the board's clock is the wall clock, and its replies are produced
while the host reads.  Each open of the port is a reset of the board (a fresh
rig model, the ``V`` line first), as an Arduino Uno does.

Two forms:

- ``kitemu://SCENARIO.yaml?time_scale=0&base=0&garble=0.01&...``: a board of
  that scenario (a relative path is relative to the working directory; an
  absolute one takes three slashes, ``kitemu:///home/me/room.yaml``).  Options
  are :func:`kit.rig.emulator.board_of`'s: ``seed``, ``time_scale``, ``base``,
  ``switches``, ``garble``, ``drop``, ``delay_ms``, ``disconnect_after``,
  ``fault_seed``.
- ``kitemu://@NAME``: a board put there with :func:`register` (tests,
  notebooks), so its rig model can be looked at after the run.
"""

from __future__ import annotations

import time
import urllib.parse
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

if TYPE_CHECKING:
    from typing_extensions import Buffer

    from kit.rig.emulator import Board

_BOARDS: dict[str, Board] = {}
_OPEN: set[str] = set()

_OPTIONS: dict[str, Callable[[str], object]] = {
    "seed": int,
    "time_scale": float,
    "base": lambda v: v not in ("0", "no", "false"),
    "switches": lambda v: v not in ("0", "no", "false"),
    "garble": float,
    "drop": float,
    "delay_ms": float,
    "disconnect_after": int,
    "fault_seed": int,
}


def register(board: Board, name: str | None = None) -> str:
    """Make ``board`` reachable as ``kitemu://@NAME``; returns the URL."""
    name = name or f"board{id(board):x}"
    _BOARDS[name] = board
    return f"kitemu://@{name}"


def unregister(url: str) -> None:
    """Forget the board of a ``kitemu://@NAME`` URL."""
    _BOARDS.pop(url.split("@", 1)[-1], None)


def _board_of_url(url: str) -> tuple[str, Board]:
    parts = urllib.parse.urlsplit(url)
    if parts.scheme != "kitemu":
        raise SerialException(f"{url}: not a kitemu:// URL")
    where = parts.netloc + parts.path
    if where.startswith("@"):
        try:
            return where, _BOARDS[where[1:]]
        except KeyError:
            raise SerialException(f"{url}: no such emulated board") from None
    from kit import scenario as ks
    from kit.errors import KitError
    from kit.rig.emulator import board_of

    kw: dict[str, Any] = {}  # each option's value, converted by _OPTIONS
    try:
        for key, values in urllib.parse.parse_qs(parts.query, True).items():
            if key not in _OPTIONS:
                raise ValueError(
                    f"unknown option {key!r} (known: {', '.join(_OPTIONS)})"
                )
            kw[key] = _OPTIONS[key](values[-1])
        return where, board_of(ks.load(where), **kw)
    except (KitError, ValueError) as err:
        raise SerialException(f"{url}: {err}") from None


class Serial(SerialBase):
    """A pyserial port whose other end is an emulated board."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._key = ""
        self._board: Board | None = None
        self._buf = bytearray()
        self._pulled = False
        super().__init__(*args, **kwargs)  # opens the port when it is given

    def open(self) -> None:
        """Connect to the board (a reset of it, as an Uno's port opening)."""
        if self.is_open:
            raise SerialException("Port is already open.")
        if self.port is None:
            raise SerialException("Port must be configured before it can be used.")
        self._key, self._board = _board_of_url(self.port)
        if self._key in _OPEN:
            raise SerialException(f"{self.port}: the board is open already")
        _OPEN.add(self._key)
        self._buf = bytearray()
        self._pulled = False
        self._board.connect(time.monotonic())
        self.is_open = True

    def close(self) -> None:
        """Disconnect from the board."""
        if self.is_open:
            self.is_open = False
            _OPEN.discard(self._key)
        super().close()

    def _reconfigure_port(self) -> None:
        pass

    def _alive(self) -> Board:
        if not self.is_open or self._board is None:
            raise PortNotOpenError()
        if self._pulled:
            raise SerialException(f"{self.port}: the device disconnected")
        return self._board

    def _collect(self) -> None:
        out, pulled = self._alive().take(time.monotonic())
        self._buf += out
        if pulled:
            self._pulled = True

    @property
    def in_waiting(self) -> int:
        """Reply bytes waiting to be read."""
        self._collect()
        return len(self._buf)

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes, waiting at most the port's timeout."""
        board = self._alive()
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        while True:
            out, pulled = board.take(time.monotonic())
            self._buf += out
            self._pulled = self._pulled or pulled
            if len(self._buf) >= size or self._pulled:
                break
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                break
            due = board.next_due()
            until = deadline if due is None else min(due, deadline or due)
            time.sleep(max(0.0, min(until - now, 0.01)) if until else 0.01)
        data = bytes(self._buf[:size])
        del self._buf[:size]
        if not data and self._pulled:
            raise SerialException(f"{self.port}: the device disconnected")
        return data

    def write(self, data: Buffer, /) -> int:
        """Give the host's bytes to the board."""
        raw = bytes(data)
        self._alive().receive(raw, time.monotonic())
        return len(raw)

    def flush(self) -> None:
        """Nothing is buffered on the way out."""
        self._alive()

    def reset_input_buffer(self) -> None:
        """Drop the reply bytes received and not read."""
        self._collect()
        self._buf.clear()

    def reset_output_buffer(self) -> None:
        """Nothing is buffered on the way out."""
        self._alive()

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        """Clear to send: always."""
        return True

    @property
    def dsr(self) -> bool:
        """Data set ready: always."""
        return True

    @property
    def ri(self) -> bool:
        """Ring indicator: never."""
        return False

    @property
    def cd(self) -> bool:
        """Carrier detect: always."""
        return True
