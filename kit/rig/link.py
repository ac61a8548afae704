"""The host's end of the serial line: protocol v1's exchanges.

``hardware/PROTOCOL.md`` is the protocol.

:class:`Link` sends the commands and reads the replies of one device on an
open pyserial port; :class:`kit.rig.serial.SerialRig` drives the rig through
it.  Every line is built by :mod:`kit.rig.protocol` (``cmd_*``) and every reply
read by :func:`~kit.rig.protocol.parse_message`.  What the link takes care of:

- the handshake: ``$V?`` again and again until the firmware answers (an
  Arduino resets when its port opens), the protocol major version, then a
  session nonce (``N``) so no reply from before the port opened is taken;
- damaged and lost lines: every reply has a timeout, checksums are checked,
  the reader resynchronises on ``$``, and a command whose reply is lost is
  sent again with the same sequence number (the firmware answers a repeat
  with its last reply and never acts twice), at most ``retries`` times;
- a device that stops answering or vanishes: a :class:`kit.errors.KitError`
  naming the port, the command and what happened, and telling a silent device
  from one whose lines arrive garbled.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable

from kit.errors import KitError
from kit.rig import protocol as pr
from kit.rig.port import PORT_ERRORS, SerialPort
from kit.rig.protocol import DeviceInfo

__all__ = ["COMMANDS", "Link"]

#: Each command's line builder (:mod:`kit.rig.protocol`) and its name in messages.
COMMANDS: dict[str, tuple[Callable[..., bytes], str]] = {
    "H": (pr.cmd_home, "home"),
    "M": (pr.cmd_move, "move pan/tilt"),
    "S": (pr.cmd_ping, "ping"),
    "F": (pr.cmd_drive, "drive"),
    "T": (pr.cmd_turn, "turn"),
    "P": (pr.cmd_place, "place"),
    "N": (pr.cmd_session, "session start"),
    "V?": (pr.cmd_version, "version query"),
    "C?": (pr.cmd_config, "configuration query"),
    "Q?": (pr.cmd_state, "state query"),
}


class Link:
    """Protocol v1 on an open port: queries, sequenced commands, resends.

    Parameters
    ----------
    ser : pyserial port
        Open, with a short read timeout (:data:`kit.rig.port.READ_TIMEOUT`).
    port : str
        The port's name, for messages.
    timeout : float, s
        How long to wait for a reply beyond the time the action should take.
    retries : int
        How many times a command is sent again when its reply is lost.
    """

    def __init__(
        self, ser: SerialPort, port: str, *, timeout: float, retries: int
    ) -> None:
        self.ser = ser
        self.port = port
        self.timeout = float(timeout)
        self.retries = int(retries)
        #: sent/resent commands; lines that arrived damaged (``garbled``),
        #: replies never seen (``lost``), late replies to older commands.
        self.stats = {"sent": 0, "resent": 0, "garbled": 0, "lost": 0, "stale": 0}
        #: The session's nonce, once :meth:`handshake` has opened it.
        self.nonce = 0
        self._reader = pr.LineReader()
        self._pending: list[pr.Message] = []
        self._seq = 0

    def _write(self, line: bytes, what: str) -> None:
        try:
            self.ser.write(line)
            self.ser.flush()
        except PORT_ERRORS as err:
            raise KitError(
                f"{self.port}: the device vanished while sending {what} ({err}); "
                "check the cable"
            ) from None

    def _read_message(self, deadline: float, what: str) -> pr.Message | None:
        """The next intact device message before ``deadline``; None on timeout."""
        while True:
            if self._pending:
                return self._pending.pop(0)
            now = time.monotonic()
            if now >= deadline:
                return None
            try:  # the port's own timeout (20 ms) bounds each read
                data = self.ser.read(max(1, self.ser.in_waiting))
            except (*PORT_ERRORS, TypeError) as err:
                raise KitError(
                    f"{self.port}: the device vanished while waiting for the reply "
                    f"to {what} ({err}); check the cable and the power"
                ) from None
            for item in self._reader.feed(data):
                if isinstance(item, pr.BadLine):
                    self.stats["garbled"] += 1
                    continue
                try:
                    self._pending.append(pr.parse_message(item))
                except pr.ProtocolError:  # intact, but no reply (an echo of ours?)
                    self.stats["stale"] += 1

    def handshake(self, seconds: float) -> DeviceInfo:
        """``V?`` until the firmware answers, then ``N`` (the session), ``C?``."""
        try:
            self.ser.reset_input_buffer()
        except (*PORT_ERRORS, AttributeError):
            pass
        deadline = time.monotonic() + seconds
        version = None
        while version is None:
            if time.monotonic() >= deadline and self.stats["garbled"]:
                raise KitError(
                    f"{self.port}: no intact answer to the version query ($V?) "
                    f"within {seconds:g} s: the device answers but its lines are "
                    f"garbled ({self.stats['garbled']} damaged lines): check the "
                    "baud rate (115200), the cable, and the motors' noise"
                )
            if time.monotonic() >= deadline:
                raise KitError(
                    f"{self.port}: no answer to the version query ($V?) within "
                    f"{seconds:g} s: is this the sonar rig, flashed with "
                    "hardware/firmware/sonar_rig, at 115200 baud?"
                )
            self._write(pr.cmd_version(), "the version query")
            wait = min(deadline, time.monotonic() + 0.25)
            while (msg := self._read_message(wait, "the version query")) is not None:
                if msg.kind == "V":
                    version = msg
                    break
        if version.args[1] != pr.PROTOCOL_MAJOR:
            raise KitError(
                f"{self.port}: the device speaks protocol {version.args[1]} "
                f"(firmware {version.args[2]}), the kit speaks "
                f"{pr.PROTOCOL_MAJOR}: flash hardware/firmware/sonar_rig or update "
                "the kit"
            )
        # The session's nonce: everything the rig sent before it echoes the
        # nonce (replies from before the port opened) is left behind.  A
        # session identifier, not a draw of the run: it never reaches a result.
        self.nonce = 1 + secrets.randbelow(pr.SEQ_MAX)
        self._seq = self.nonce  # the session's numbers start at its nonce
        msg = self.command("N", self.nonce, expect=(self.nonce,))
        if msg.kind == "E":
            raise KitError(
                f"{self.port}: the firmware ({version.args[0]} {version.args[2]}) "
                "does not know the session command N: flash "
                "hardware/firmware/sonar_rig"
            )
        self._pending.clear()
        return DeviceInfo(self.query("V?"), self.query("C?"))

    def query(self, name: str) -> pr.Message:
        """Ask ``name`` (``"V?"``, ``"C?"``, ``"Q?"``); its ``V``/``C``/``Q`` reply."""
        build, what = COMMANDS[name]
        line = build()
        kind = name[0]
        garbled = self.stats["garbled"]
        for attempt in range(self.retries + 1):
            if attempt:
                self.stats["resent"] += 1
                self.stats["lost"] += 1
            self._write(line, what)
            deadline = time.monotonic() + self.timeout
            while (msg := self._read_message(deadline, what)) is not None:
                if msg.kind == kind:
                    return msg
                unknown = msg.kind == "E" and msg.args[0] == pr.Err.UNKNOWN_COMMAND
                if unknown and msg.seq == 0:
                    raise KitError(
                        f"{self.port}: the firmware does not know {what} "
                        f"({line.decode().strip()}): flash hardware/firmware/sonar_rig"
                    )
        raise self._silent(what, line, self.stats["garbled"] - garbled)

    def _silent(self, what: str, line: bytes, garbled: int) -> KitError:
        tries = (
            f"after {self.retries + 1} tries ({self.timeout:g} s each beyond its "
            "duration)"
        )
        if garbled:
            return KitError(
                f"{self.port}: no intact reply to {what} "
                f"({line.decode().strip()}) {tries}: the device answers but its "
                f"lines are garbled ({garbled} damaged lines): check the baud rate "
                "(115200), the cable, and the motors' noise on the supply"
            )
        return KitError(
            f"{self.port}: no reply to {what} ({line.decode().strip()}) "
            f"{tries}: the device stopped answering (nothing came back): check "
            "the power, the reset, the cable"
        )

    def _next_seq(self) -> int:
        self._seq = self._seq % pr.SEQ_MAX + 1
        return self._seq

    def command(
        self,
        name: str,
        *args: int,
        duration: float = 0.0,
        expect: tuple[int, ...] | None = None,
    ) -> pr.Message:
        """Send one sequenced command; return its final reply (D or R).

        ``name`` is the command (``"M"``, ``"S"``, ...; :data:`COMMANDS`),
        ``args`` its integer fields after the sequence number; ``duration`` is
        how long the action should take (s); ``expect``, the final reply's
        values (others are stale).  A lost reply makes the command go again
        with the same sequence number.  ``P`` and ``N`` return an ``E`` reply
        of a firmware that does not know them; any other refusal is a
        :class:`~kit.errors.KitError`.
        """
        seq = self._next_seq()
        build, what = COMMANDS[name]
        line = build(seq, *args)
        final = "R" if name == "S" else "D"
        acked = name in ("S", "N")
        garbled = self.stats["garbled"]
        for attempt in range(self.retries + 1):
            if attempt:
                self.stats["resent"] += 1
            self.stats["sent"] += 1
            self._write(line, what)
            wait = self.timeout + (duration if acked else 0.0)
            deadline = time.monotonic() + wait
            answered = False
            while (msg := self._read_message(deadline, what)) is not None:
                if msg.kind == "E" and msg.seq in (seq, 0):
                    answered = True
                    code = msg.args[0]
                    if code in (pr.Err.BAD_CHECKSUM, pr.Err.TOO_LONG):
                        break  # our line arrived damaged: send it again
                    if code == pr.Err.BUSY:
                        time.sleep(min(self.timeout, 0.05))
                        break
                    if code == pr.Err.UNKNOWN_COMMAND and name in ("P", "N"):
                        return msg
                    text = pr.ERROR_TEXT.get(code, f"error {code}")
                    raise KitError(
                        f"{self.port}: the device refused {what} "
                        f"({line.decode().strip()}): {text}"
                    )
                if msg.seq != seq or msg.kind not in ("A", final):
                    self.stats["stale"] += 1
                    continue
                if msg.kind == "A":
                    if not acked:
                        acked = True
                        deadline = time.monotonic() + duration + self.timeout
                    continue
                if expect is not None and msg.args != tuple(expect):
                    self.stats["stale"] += 1
                    continue
                return msg
            if not answered:
                self.stats["lost"] += 1
        raise self._silent(what, line, self.stats["garbled"] - garbled)
