"""The sonar rig's serial line protocol, version 1 (``hardware/PROTOCOL.md``).

Every message is one ASCII line ``$BODY*HH`` ended by ``\\n`` (``\\r\\n``
accepted), at most :data:`MAX_LINE` characters from ``$`` to the last checksum
digit.  ``HH`` is the NMEA-style checksum: the XOR of the bytes of ``BODY``, in
two hex digits.  ``BODY`` is comma-separated fields, the first naming the
message.  Anything before a ``$`` is noise and is skipped; a ``$`` always starts
a new line, so a reader resynchronises on the next one after any garbage.

This module is the host's half (the firmware's half is
``hardware/firmware/sonar_rig/protocol.cpp``, which follows the same rules byte
for byte): :class:`LineReader` frames incoming bytes, :func:`parse_message`
reads a device reply, :func:`parse_command` reads a host command (the
emulator's side), and the ``cmd_*`` / ``reply_*`` functions format lines.

Ranges cross the wire as the raw counter value N of eqs. (1)-(3), never in
metres; the host converts them with :meth:`kit.sensor.Sensor.range_of`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntEnum

#: Protocol major version; a device reporting another major is refused.
PROTOCOL_MAJOR = 1
#: Longest line, ``$`` to the last checksum digit, terminator excluded.
MAX_LINE = 80
#: Sequence numbers run 1..SEQ_MAX and wrap; 0 means "unknown" in errors.
SEQ_MAX = 65535
#: Bound of every integer argument (the firmware stores them in int32).
INT_MAX = 2_147_483_647


class Err(IntEnum):
    """Error codes of ``E,seq,code`` replies."""

    BAD_CHECKSUM = 1
    UNKNOWN_COMMAND = 2
    BAD_ARGUMENT = 3
    BUSY = 4
    NOT_HOMED = 5
    NO_BASE = 6
    TOO_LONG = 7


#: Words for each error code, as ``kit rig doctor`` and error messages say them.
ERROR_TEXT = {
    Err.BAD_CHECKSUM: "bad checksum or malformed line",
    Err.UNKNOWN_COMMAND: "unknown command",
    Err.BAD_ARGUMENT: "bad argument",
    Err.BUSY: "busy (a move is still running)",
    Err.NOT_HOMED: "not homed (send H first)",
    Err.NO_BASE: "this rig has no base (drive/turn refused)",
    Err.TOO_LONG: "line too long",
}

#: Host commands: name -> number of integer fields after the name (seq included).
#: ``N,seq,nonce`` opens a session, ``P,seq,x_um,y_um,heading_mdeg`` says where
#: the operator put the robot, ``Q?`` asks for the rig's state.
COMMAND_ARITY = {
    "V?": 0,
    "C?": 0,
    "Q?": 0,
    "N": 2,
    "H": 1,
    "M": 3,
    "S": 1,
    "F": 2,
    "T": 2,
    "P": 4,
}
#: Names of the fields of a ``Q`` (state) reply, in order.
STATE_FIELDS = ("nonce", "homed", "pan", "tilt", "x_um", "y_um", "heading_mdeg")
#: ``homed`` in a ``Q`` reply: not homed, homed on its switches, or zeroed where
#: it stood (no switches: step 0 is wherever the sensor pointed).
NOT_HOMED, HOMED_SWITCHES, HOMED_IN_PLACE = 0, 1, 2

_INT = re.compile(r"-?[0-9]{1,10}\Z")
_HEX = b"0123456789ABCDEFabcdef"


class ProtocolError(ValueError):
    """A line or message that breaks the protocol.

    ``code`` is the :class:`Err` the firmware would answer with, ``seq`` the
    sequence number when it could be read (0 otherwise).
    """

    def __init__(self, message: str, code: Err = Err.BAD_CHECKSUM, seq: int = 0):
        super().__init__(message)
        self.code = Err(code)
        self.seq = seq


def checksum(body: str | bytes) -> int:
    """NMEA-style checksum: XOR of the bytes of ``body``.

    >>> checksum("V?")
    105
    >>> f"{checksum('A,1'):02X}"
    '5C'
    """
    data = body.encode("ascii") if isinstance(body, str) else bytes(body)
    value = 0
    for byte in data:
        value ^= byte
    return value


def frame(body: str, eol: str = "\n") -> bytes:
    """One protocol line for ``body``: ``$BODY*HH`` plus ``eol``.

    >>> frame("V?")
    b'$V?*69\\n'
    """
    if not body or any(ch in "$*" or not " " <= ch <= "~" for ch in body):
        raise ValueError(f"body must be printable ASCII without '$' or '*': {body!r}")
    if len(body) + 4 > MAX_LINE:
        raise ValueError(f"line longer than {MAX_LINE} characters: {body!r}")
    return reframe(body, eol)


def reframe(body: str, eol: str = "\n") -> bytes:
    """``$BODY*HH`` plus ``eol`` for any ASCII ``body``, unchecked.

    :func:`frame` for a body as a reader gave it, the empty one too (the
    emulator re-frames what it read to put its faults on it).

    >>> reframe("")
    b'$*00\\n'
    """
    return f"${body}*{checksum(body):02X}{eol}".encode("ascii")


def unframe(line: bytes) -> str:
    """The body of one complete line (``$`` to checksum, terminator stripped).

    Raises :class:`ProtocolError` when the line is malformed, too long or its
    checksum is wrong.

    >>> unframe(b"$A,1*5C")
    'A,1'
    """
    if line.endswith(b"\r"):
        line = line[:-1]
    if len(line) > MAX_LINE:
        raise ProtocolError("line too long", Err.TOO_LONG)
    if len(line) < 4 or line[:1] != b"$" or line[-3:-2] != b"*":
        raise ProtocolError("malformed line (want $BODY*HH)")
    body, digits = line[1:-3], line[-2:]
    if any(b < 0x20 or b > 0x7E or b in b"$*" for b in body):
        raise ProtocolError("malformed line (non-printable or reserved character)")
    if any(d not in _HEX for d in digits):
        raise ProtocolError("malformed checksum digits")
    if int(digits, 16) != checksum(body):
        raise ProtocolError(
            f"bad checksum: line says {digits.decode()}, body gives "
            f"{checksum(body):02X}"
        )
    return body.decode("ascii")


@dataclass(frozen=True)
class BadLine:
    """A line that arrived damaged: its raw bytes and what is wrong."""

    raw: bytes
    reason: str
    code: Err = Err.BAD_CHECKSUM


class LineReader:
    """Incremental framer: bytes in, bodies (``str``) and :class:`BadLine` out.

    Bytes outside a line are skipped; ``$`` starts a line (dropping any
    partial one: that is the resynchronisation); ``\\n`` ends it.  A line
    longer than :data:`MAX_LINE` is reported once, as too long, when its
    terminator arrives.

    >>> r = LineReader()
    >>> r.feed(b"noise$A,1*5C\\r\\n$A,1*00\\n")
    ['A,1', BadLine(raw=b'$A,1*00', reason='bad checksum: line says 00, body gives 5C', code=<Err.BAD_CHECKSUM: 1>)]
    """  # noqa: E501

    def __init__(self) -> None:
        self._buf = bytearray()
        self._inside = False
        self._overflow = False

    def reset(self) -> None:
        """Forget any partial line."""
        self._buf.clear()
        self._inside = False
        self._overflow = False

    def feed(self, data: bytes) -> list[str | BadLine]:
        out: list[str | BadLine] = []
        for byte in data:
            if byte == 0x24:  # '$'
                self._buf[:] = b"$"
                self._inside = True
                self._overflow = False
            elif not self._inside:
                continue
            elif byte == 0x0A:  # '\n'
                raw = bytes(self._buf)
                overflow = self._overflow
                self.reset()
                if overflow:
                    out.append(BadLine(raw, "line too long", Err.TOO_LONG))
                    continue
                try:
                    out.append(unframe(raw))
                except ProtocolError as err:
                    out.append(BadLine(raw, str(err), err.code))
            elif len(self._buf) >= MAX_LINE + 1:  # room for one trailing '\r'
                self._overflow = True
            else:
                self._buf.append(byte)
        return out


# --- Messages -------------------------------------------------------------------


@dataclass(frozen=True)
class Message:
    """One parsed message.

    ``kind`` is the name field (``"V"``, ``"C"``, ``"A"``, ``"D"``, ``"R"``,
    ``"E"`` from the device; ``"V?"``, ``"C?"``, ``"H"``, ``"M"``, ``"S"``,
    ``"F"``, ``"T"`` from the host), ``seq`` its sequence number (``None`` for
    ``V``/``C`` and queries), ``args`` the remaining fields, typed: integers,
    ``None`` for a no-echo ``X``, strings for the version's model and firmware.
    """

    kind: str
    seq: int | None
    args: tuple


def _int(text: str, what: str, lo: int = -INT_MAX, hi: int = INT_MAX) -> int:
    if not _INT.match(text):
        raise ValueError(f"{what} is not an integer: {text!r}")
    value = int(text)
    if not lo <= value <= hi:
        raise ValueError(f"{what} out of range [{lo}, {hi}]: {value}")
    return value


def _seq(text: str) -> int:
    return _int(text, "sequence number", 1, SEQ_MAX)


_REPLY_ARITY = {"A": 1, "R": 4, "E": 2}


def parse_message(body: str) -> Message:
    """Read a device reply body (already unframed).

    Raises :class:`ProtocolError` for a body that is not a valid reply.

    >>> parse_message("R,7,152,100,0")
    Message(kind='R', seq=7, args=(152, 100, 0))
    >>> parse_message("R,8,X,100,0").args[0] is None
    True
    >>> parse_message("V,sonar_rig,1,1.0.0")
    Message(kind='V', seq=None, args=('sonar_rig', 1, '1.0.0'))
    """
    fields = body.split(",")
    kind = fields[0]
    try:
        if kind == "V":
            if len(fields) != 4 or not fields[1] or not fields[3]:
                raise ValueError("want V,model,major,firmware")
            return Message("V", None, (fields[1], _int(fields[2], "major"), fields[3]))
        if kind == "Q":
            if len(fields) != len(STATE_FIELDS) + 1:
                raise ValueError(f"want {len(STATE_FIELDS)} state fields")
            return Message("Q", None, tuple(_int(f, "state") for f in fields[1:]))
        if kind == "C":
            if len(fields) != len(CONFIG_FIELDS) + 1:
                raise ValueError(f"want {len(CONFIG_FIELDS)} configuration fields")
            return Message(
                "C", None, tuple(_int(f, "configuration") for f in fields[1:])
            )
        if kind == "D":
            if len(fields) not in (3, 4):
                raise ValueError("want D,seq,value[,value]")
            return Message(
                "D", _seq(fields[1]), tuple(_int(f, kind) for f in fields[2:])
            )
        if kind in _REPLY_ARITY:
            if len(fields) != _REPLY_ARITY[kind] + 1:
                raise ValueError(f"want {_REPLY_ARITY[kind]} fields after {kind}")
            if kind == "E":
                seq = _int(fields[1], "sequence number", 0, SEQ_MAX)
                return Message("E", seq, (_int(fields[2], "error code", 0, 255),))
            seq = _seq(fields[1])
            if kind == "R":
                counts = None if fields[2] == "X" else _int(fields[2], "counts", 0)
                return Message(
                    "R", seq, (counts, _int(fields[3], "pan"), _int(fields[4], "tilt"))
                )
            return Message(kind, seq, ())
    except ValueError as err:
        raise ProtocolError(
            f"bad {kind} reply {body!r}: {err}", Err.BAD_ARGUMENT
        ) from None
    raise ProtocolError(f"unknown reply {body!r}", Err.UNKNOWN_COMMAND)


def parse_command(body: str) -> Message:
    """Read a host command body (the device's side; used by the emulator).

    Raises :class:`ProtocolError` with the code and sequence number the
    firmware answers with: an unknown name (names are case-sensitive, the
    empty body has the empty name) is ``UNKNOWN_COMMAND``, a wrong field count
    or a field that is not a decimal integer in range is ``BAD_ARGUMENT``.
    The sequence number of an error is the second field when it is an integer
    1..65535, whatever the command, 0 otherwise.

    >>> parse_command("M,3,100,-20")
    Message(kind='M', seq=3, args=(100, -20))
    >>> parse_command("H,0007")  # leading zeros: still 7
    Message(kind='H', seq=7, args=())
    >>> parse_command("Q,4")
    Traceback (most recent call last):
    ...
    kit.rig.protocol.ProtocolError: unknown command 'Q'
    """
    fields = body.split(",")
    kind = fields[0]
    seq = 0
    if len(fields) > 1 and _INT.match(fields[1]):
        seq = int(fields[1]) if 0 < int(fields[1]) <= SEQ_MAX else 0
    arity = COMMAND_ARITY.get(kind)
    if arity is None:
        raise ProtocolError(f"unknown command {kind!r}", Err.UNKNOWN_COMMAND, seq)
    if len(fields) != arity + 1:
        raise ProtocolError(
            f"wrong number of fields in {body!r}", Err.BAD_ARGUMENT, seq
        )
    if arity == 0:
        return Message(kind, None, ())
    try:
        seq_value = _seq(fields[1])
        args = tuple(_int(f, "argument") for f in fields[2:])
    except ValueError as err:
        raise ProtocolError(str(err), Err.BAD_ARGUMENT, seq) from None
    return Message(kind, seq_value, args)


# --- Formatting -----------------------------------------------------------------


def cmd_version() -> bytes:
    return frame("V?")


def cmd_config() -> bytes:
    return frame("C?")


def cmd_state() -> bytes:
    return frame("Q?")


def cmd_session(seq: int, nonce: int) -> bytes:
    return frame(f"N,{seq},{nonce}")


def cmd_place(seq: int, x_um: int, y_um: int, heading_mdeg: int) -> bytes:
    return frame(f"P,{seq},{x_um},{y_um},{heading_mdeg}")


def cmd_home(seq: int) -> bytes:
    return frame(f"H,{seq}")


def cmd_move(seq: int, pan: int, tilt: int) -> bytes:
    return frame(f"M,{seq},{pan},{tilt}")


def cmd_ping(seq: int) -> bytes:
    return frame(f"S,{seq}")


def cmd_drive(seq: int, micrometres: int) -> bytes:
    return frame(f"F,{seq},{micrometres}")


def cmd_turn(seq: int, millidegrees: int) -> bytes:
    return frame(f"T,{seq},{millidegrees}")


def reply_version(model: str, major: int, firmware: str) -> bytes:
    return frame(f"V,{model},{major},{firmware}", "\r\n")


def reply_config(values: Iterable[int]) -> bytes:
    return frame("C," + ",".join(str(int(v)) for v in values), "\r\n")


def reply_state(values: Iterable[int]) -> bytes:
    return frame("Q," + ",".join(str(int(v)) for v in values), "\r\n")


def reply_ack(seq: int) -> bytes:
    return frame(f"A,{seq}", "\r\n")


def reply_done(seq: int, *values: int) -> bytes:
    return frame(",".join(["D", str(seq), *(str(int(v)) for v in values)]), "\r\n")


def reply_reading(seq: int, counts: int | None, pan: int, tilt: int) -> bytes:
    n = "X" if counts is None else str(int(counts))
    return frame(f"R,{seq},{n},{pan},{tilt}", "\r\n")


def reply_error(seq: int, code: Err) -> bytes:
    return frame(f"E,{seq},{int(code)}", "\r\n")


#: Names of the configuration fields of a ``C`` reply, in order: steps per
#: revolution, rates (steps/s), travel (steps) of pan and tilt, base fitted
#: (0/1), the counter period T of eq. (1) (ns), the emission-reception period
#: (ms), the base's speed (micrometres/s) and turn rate (millidegrees/s).
CONFIG_FIELDS = (
    "pan_steps_per_rev",
    "tilt_steps_per_rev",
    "pan_rate",
    "tilt_rate",
    "pan_min",
    "pan_max",
    "tilt_min",
    "tilt_max",
    "base",
    "counter_period_ns",
    "period_ms",
    "base_speed",
    "turn_rate",
)


class DeviceInfo:
    """What the handshake learnt: ``V`` and ``C`` replies, by name."""

    def __init__(self, version: Message, config: Message) -> None:
        self.model, self.major, self.firmware = version.args
        self.config = dict(zip(CONFIG_FIELDS, config.args, strict=True))

    def __getattr__(self, name: str) -> int:
        try:
            return self.__dict__["config"][name]
        except KeyError:
            raise AttributeError(name) from None

    def to_dict(self) -> dict[str, str | int]:
        return {
            "model": self.model,
            "major": self.major,
            "firmware": self.firmware,
            **self.config,
        }
