"""The rig's emulator: the firmware's protocol, backed by a world, on a port.

:class:`RigModel` is the firmware's behaviour (``rig_core.cpp``) on an emulated
rig: the same replies, the same "a repeated sequence number gets the last reply
again" rule, the same errors, and the Uno build's configuration (``C?``: 4076
half steps per turn at 400 steps/s, the same travel, base speeds and emission
period), with every duration scaled by ``time_scale``.  Echoes come from the
scenario's world at the emulated rig's pose, drawn with the same generator, in
the same order, as the simulated rig's, so a run on the emulator repeats the
simulation.

:class:`Board` is a board that resets when its port opens, as an Arduino Uno
does: each connection gets a fresh :class:`RigModel` (pose, homing, random
draws) and the ``V`` line first; it also puts the faults on the line.  Two
transports carry it: :class:`Emulator`, a pseudo-terminal served by a thread
(``kit rig emulate SCENARIO`` prints ``port: /dev/pts/N``), and the in-process
pyserial URL ``kitemu://`` (:mod:`kit.rig.urlhandler.protocol_kitemu`), which
needs no pseudo-terminal.

Faults, for teaching and tests (all drawn from one seeded generator per
connection): ``garble`` (probability that a line, in either direction, has one
byte changed), ``drop`` (probability that a line is lost), ``delay_ms`` (extra
latency of every reply) and ``disconnect_after`` (close the port, as a pulled
cable, after that many replies).
"""

from __future__ import annotations

import math
import os
import select
import threading
import time
import tty
from collections.abc import Callable
from typing import TYPE_CHECKING, TypedDict

import numpy as np

from kit.rig import protocol as pr
from kit.rig.events import HALF_PI, snap_heading
from kit.sensor import Sensor

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from kit.scenario import Scenario
    from kit.world import World

__all__ = ["RigModel", "Board", "Emulator", "from_scenario", "UNO"]

MODEL = "sonar_rig_emulator"
FIRMWARE = "1.0.0"


class Faults(TypedDict, total=False):
    """:class:`Board`'s fault options, as :func:`board_of` passes them on."""

    garble: float
    drop: float
    delay_ms: float
    disconnect_after: int | None
    fault_seed: int


class BoardOptions(Faults, total=False):
    """:func:`board_of`'s options, as :func:`from_scenario` passes them on."""

    seed: int | None
    time_scale: float
    base: bool
    switches: bool


class UnoSettings(TypedDict):
    """The firmware build's settings the emulator keeps (see :data:`UNO`)."""

    steps_per_rev: int
    rate: int
    pan: tuple[int, int]
    tilt: tuple[int, int]
    base_speed: int
    turn_rate: int


#: The Uno build's settings (``firmware/sonar_rig/config.h``), which the emulator
#: reports and keeps: half steps per turn, rates (steps/s), travel, base speed
#: (micrometres/s) and turn rate (millidegrees/s) with a base.
UNO: UnoSettings = {
    "steps_per_rev": 4076,
    "rate": 400,
    "pan": (0, 2038),
    "tilt": (-510, 510),
    "base_speed": 200_000,
    "turn_rate": 90_000,
}


class RigModel:
    """The firmware's behaviour (``rig_core.cpp``) on an emulated rig.

    :meth:`handle` takes one framed body (or a :class:`~kit.rig.protocol.BadLine`)
    and the current time (s) and returns the replies as ``(due, line)`` pairs:
    the time each is to be sent and its bytes.

    Parameters
    ----------
    world, sensor
        The scenario's world and :class:`~kit.sensor.Sensor` (its counter
        period T is the emulated firmware's).
    pose : (x, y, heading)
        Where the robot stands at power-up, m and rad.
    rng : numpy.random.Generator
        Given to ``world.echo``, one draw sequence per ping as the simulated
        rig's.
    time_scale : float
        Multiplies every duration (0: reply at once).
    base : bool
        Whether the rig has drive motors.
    switches : bool
        Whether the rig has home switches (``Q``'s ``homed`` is then 1, else 2).
    clearance : float, m
        A drive that would come closer than this to a surface does not move.
    """

    def __init__(
        self,
        world: World,
        sensor: Sensor,
        pose: tuple[float, float, float],
        rng: np.random.Generator,
        *,
        time_scale: float = 1.0,
        base: bool = True,
        switches: bool = True,
        clearance: float = 0.1,
    ) -> None:
        self.world = world
        self.sensor = sensor
        self.rng = rng
        self.scale = float(time_scale)
        self.base = bool(base)
        self.switches = bool(switches)
        self.clearance = float(clearance)
        spr = UNO["steps_per_rev"]
        self.pan_step = self.tilt_step = 2 * math.pi / spr
        self.rate = float(UNO["rate"])
        # The timings the host is told are the emulated ones (scaled), so its
        # timeouts fit; a scale of 0 answers at once.
        fast = 10_000_000  # "at once"; the C line keeps within 80 characters

        def rate(r: float) -> int:
            return fast if self.scale == 0 else min(fast, int(round(r / self.scale)))

        self.config = (
            spr,
            spr,
            rate(self.rate),
            rate(self.rate),
            *UNO["pan"],
            *UNO["tilt"],
            int(self.base),
            int(round(sensor.counter_period * 1e9)),
            int(round(sensor.period * 1000 * self.scale)),
            rate(UNO["base_speed"]) if self.base else 0,
            rate(UNO["turn_rate"]) if self.base else 0,
        )
        self.segments: np.ndarray | None = None
        try:
            self.segments = np.asarray(world.segments(), dtype=float).reshape(-1, 2, 2)
        except (AttributeError, NotImplementedError):  # a world with no walls
            pass
        self.x, self.y = float(pose[0]), float(pose[1])
        self.h = snap_heading(float(pose[2]))
        self.pan = self.tilt = 0
        self.homed = pr.NOT_HOMED
        self.nonce = 0
        self.seq = 0
        self.accepted: pr.Message | None = None  # the last accepted command
        self.last: list[bytes] = []  # latest reply to it
        self.busy_until = 0.0
        self.pending_done: tuple[float, bytes] | None = None
        self.pings = 0

    def hello(self) -> bytes:
        """The ``V`` line the board sends first."""
        return pr.reply_version(MODEL, pr.PROTOCOL_MAJOR, FIRMWARE)

    def state(self) -> tuple[int, ...]:
        """The ``Q`` reply's fields (:data:`kit.rig.protocol.STATE_FIELDS`)."""
        mdeg = round(math.degrees(self.h) * 1000) % 360_000
        x, y = round(self.x * 1e6), round(self.y * 1e6)
        return (self.nonce, self.homed, self.pan, self.tilt, x, y, mdeg)

    def _error(self, now: float, seq: int, code: pr.Err) -> list[tuple[float, bytes]]:
        return [(now, pr.reply_error(seq, code))]

    def _finish(self, now: float) -> None:
        """Make a finished job's final reply the one repeats get."""
        if self.pending_done is not None and now >= self.pending_done[0]:
            self.last = [self.pending_done[1]]
            self.pending_done = None

    def handle(self, item: str | pr.BadLine, now: float) -> list[tuple[float, bytes]]:
        """The replies to one line from the host, as ``(due, line)`` pairs."""
        self._finish(now)
        if isinstance(item, pr.BadLine):
            return self._error(now, 0, item.code)
        try:
            cmd = pr.parse_command(item)
        except pr.ProtocolError as err:
            return self._error(now, err.seq, err.code)
        kind, args = cmd.kind, cmd.args
        seq = 0 if cmd.seq is None else cmd.seq  # None: a query, answered here
        if kind == "V?":
            return [(now, self.hello())]
        if kind == "C?":
            return [(now, pr.reply_config(self.config))]
        if kind == "Q?":
            return [(now, pr.reply_state(self.state()))]
        busy = now < self.busy_until
        if kind == "N":  # a new session: never a repeat, always acted on
            if busy:
                return self._error(now, seq, pr.Err.BUSY)
            if not 1 <= args[0] <= pr.SEQ_MAX:
                return self._error(now, seq, pr.Err.BAD_ARGUMENT)
            self._accept(seq, cmd)
            self.nonce = args[0]
            self.last = [pr.reply_done(seq, self.nonce)]
            return [(now, self.last[0])]
        if seq == self.seq:  # a repeat: the host lost our reply
            if cmd != self.accepted:
                return self._error(now, seq, pr.Err.BAD_ARGUMENT)
            return [(now, line) for line in self.last]
        if busy:
            return self._error(now, seq, pr.Err.BUSY)
        if kind in ("M", "S") and not self.homed:
            return self._error(now, seq, pr.Err.NOT_HOMED)
        if kind in ("F", "T") and not self.base:
            return self._error(now, seq, pr.Err.NO_BASE)
        cfg = self.config
        if kind == "M" and not (
            cfg[4] <= args[0] <= cfg[5] and cfg[6] <= args[1] <= cfg[7]
        ):
            return self._error(now, seq, pr.Err.BAD_ARGUMENT)
        self._accept(seq, cmd)
        ack = pr.reply_ack(seq)
        if kind == "H":  # steps back to the switches at step 0
            duration = max(abs(self.pan), abs(self.tilt)) / self.rate
            self.homed = pr.HOMED_SWITCHES if self.switches else pr.HOMED_IN_PLACE
            self.pan = self.tilt = 0
            return self._job(now, duration, ack, pr.reply_done(seq, 0, 0))
        if kind == "M":
            duration = max(abs(args[0] - self.pan), abs(args[1] - self.tilt))
            self.pan, self.tilt = args
            return self._job(now, duration / self.rate, ack, pr.reply_done(seq, *args))
        if kind == "S":
            self.pings += 1
            counts = self._echo()
            done = now + self.sensor.period * self.scale
            line = pr.reply_reading(seq, counts, self.pan, self.tilt)
            self.last = []
            self.busy_until = done
            self.pending_done = (done, line)
            return [(done, line)]
        if kind == "F":
            moved = self._drive(args[0])
            duration = abs(moved) / UNO["base_speed"]
            return self._job(now, duration, ack, pr.reply_done(seq, moved))
        if kind == "T":
            self.h = snap_heading(self.h + math.radians(args[0] / 1000.0))
            duration = abs(args[0]) / UNO["turn_rate"]
            return self._job(now, duration, ack, pr.reply_done(seq, args[0]))
        # P: the operator put the robot somewhere.
        self.x, self.y = args[0] / 1e6, args[1] / 1e6
        self.h = snap_heading(math.radians((args[2] % 360_000) / 1000.0))
        return self._job(now, 0.0, ack, pr.reply_done(seq, 1))

    def _accept(self, seq: int, cmd: pr.Message) -> None:
        self.seq = seq
        self.accepted = cmd

    def _job(
        self, now: float, duration: float, ack: bytes, done_line: bytes
    ) -> list[tuple[float, bytes]]:
        done = now + duration * self.scale
        self.last = [ack]
        self.busy_until = done
        self.pending_done = (done, done_line)
        return [(now, ack), (done, done_line)]

    def _echo(self) -> int | None:
        """The counter's N for one ping at the rig's pose (eqs. 1-3), or None."""
        s = self.sensor
        pan = self.pan * self.pan_step
        tilt = self.tilt * self.tilt_step
        r = self.world.echo(self.x, self.y, self.h + pan - HALF_PI, tilt, rng=self.rng)
        if r is None or not s.range_min <= r <= s.range_max:
            return None
        return int(s.counts(r))

    def _drive(self, um: int) -> int:
        """Drive ``um`` micrometres ahead unless a surface is in the way."""
        from kit.geometry import path_clear

        d = um / 1e6
        nx = round(self.x + d * math.cos(self.h), 9)
        ny = round(self.y + d * math.sin(self.h), 9)
        if not path_clear(self.segments, (self.x, self.y), (nx, ny), self.clearance):
            return 0
        self.x, self.y = nx, ny
        return um


class Board:
    """A board that resets when its port opens, with faults on its line.

    :meth:`connect` is the reset: a fresh :class:`RigModel` from
    ``make_model()``, a fresh fault generator from ``fault_seed``, and the
    ``V`` line queued first.  :meth:`receive` takes the host's bytes,
    :meth:`take` gives the reply bytes that are due.  Times are seconds on any
    clock that only goes forward.

    Parameters
    ----------
    make_model : callable
        ``make_model() -> RigModel``, called at each connection.
    garble, drop : float
        Probability that a line (either direction) is damaged / lost.
    delay_ms : float
        Extra latency of every reply, ms.
    disconnect_after : int, optional
        Close the port after this many replies of a connection.
    fault_seed : int
        Seed of the faults' draws, the same at every connection.
    """

    def __init__(
        self,
        make_model: Callable[[], RigModel],
        *,
        garble: float = 0.0,
        drop: float = 0.0,
        delay_ms: float = 0.0,
        disconnect_after: int | None = None,
        fault_seed: int = 0,
    ) -> None:
        for name, p in (("garble", garble), ("drop", drop)):
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"--{name} must be a probability in [0, 1], got {p}")
        if not delay_ms >= 0:
            raise ValueError(f"--delay-ms must be >= 0, got {delay_ms}")
        self.make_model = make_model
        self.garble = float(garble)
        self.drop = float(drop)
        self.delay = float(delay_ms) / 1000.0
        self.disconnect_after = disconnect_after
        self.fault_seed = int(fault_seed)
        self.model: RigModel = make_model()
        self.connections = 0
        self.sent = 0  # replies sent, all connections
        self.faults = {"garbled": 0, "dropped": 0}
        self._reader = pr.LineReader()
        self._queue: list[tuple[float, int, bytes]] = []
        self._order = 0
        self._t0 = 0.0
        self._sent_here = 0
        self.rng = np.random.default_rng(self.fault_seed)

    def connect(self, now: float) -> None:
        """The port opened: reset, and queue the ``V`` line."""
        if self.connections:
            self.model = self.make_model()
        self.connections += 1
        self.rng = np.random.default_rng(self.fault_seed)
        self._reader.reset()
        self._queue = []
        self._t0 = now
        self._sent_here = 0
        self._push(now, self.model.hello())

    def _push(self, at: float, line: bytes) -> None:
        self._queue.append((at, self._order, line))
        self._order += 1

    def _damage(self, line: bytes) -> bytes | None:
        """The line as the fault model lets it through (None: lost)."""
        if self.drop and self.rng.random() < self.drop:
            self.faults["dropped"] += 1
            return None
        if self.garble and self.rng.random() < self.garble:
            self.faults["garbled"] += 1
            b = bytearray(line)
            i = int(self.rng.integers(1, max(2, len(b) - 2)))  # keep '$' and '\n'
            old = b[i]
            while b[i] == old:
                b[i] = int(self.rng.integers(33, 127))
            return bytes(b)
        return line

    def receive(self, data: bytes, now: float) -> None:
        """Bytes from the host; the replies are queued."""
        for item in self._reader.feed(data):
            if isinstance(item, str) and (self.drop or self.garble):
                # The line as it came (the empty body too: it is a line).
                line = pr.reframe(item)
                damaged = self._damage(line)
                if damaged is None:
                    continue
                if damaged != line:
                    item = pr.BadLine(damaged, "garbled by the emulator")
            for at, line in self.model.handle(item, now - self._t0):
                self._push(self._t0 + at + self.delay, line)

    def next_due(self) -> float | None:
        """When the next queued reply is due (None: nothing queued)."""
        return min((q[0] for q in self._queue), default=None)

    def take(self, now: float) -> tuple[bytes, bool]:
        """The reply bytes due by ``now``, and whether the cable is now pulled."""
        self._queue.sort()
        out = bytearray()
        while self._queue and self._queue[0][0] <= now:
            _, _, line = self._queue.pop(0)
            damaged = self._damage(line)
            self.sent += 1
            self._sent_here += 1
            if damaged is not None:
                out += damaged
            if (
                self.disconnect_after is not None
                and self._sent_here >= self.disconnect_after
            ):
                return bytes(out), True
        return bytes(out), False


class Emulator:
    """A :class:`Board` on a pseudo-terminal, served by :meth:`serve`.

    The board resets each time the port is opened: the emulator holds only
    the master side, so it sees when the last user of the port closes it
    (the master reads a hang-up) and when someone opens it again.

    Parameters
    ----------
    board : Board
    """

    def __init__(self, board: Board) -> None:
        self.board = board
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)  # only users of the port hold the slave side
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.disconnected = False

    @property
    def model(self) -> RigModel:
        """The rig model of the current (or last) connection."""
        return self.board.model

    @property
    def faults(self) -> dict[str, int]:
        """The board's counts of garbled and dropped lines."""
        return self.board.faults

    @property
    def sent(self) -> int:
        """Replies the board sent, all connections."""
        return self.board.sent

    @property
    def disconnect_after(self) -> int | None:
        """The board's pulled-cable fault (replies per connection), if any."""
        return self.board.disconnect_after

    def serve(self) -> None:
        """Answer on the pseudo-terminal until :meth:`stop` or the disconnect."""
        poll = select.poll()
        poll.register(self.master, select.POLLIN | select.POLLHUP)
        connected = False
        board = self.board
        while not self._stop.is_set():
            now = time.monotonic()
            due = board.next_due() if connected else None
            wait = 0.05 if due is None else max(0.0, min(due - now, 0.05))
            try:
                events = poll.poll(wait * 1000)
            except (OSError, ValueError):  # the port was closed under us
                return
            hup = any(ev & select.POLLHUP for _, ev in events)
            if hup:
                connected = False  # nobody holds the port: wait for an open
                time.sleep(0.002)
                continue
            if not connected:
                connected = True
                board.connect(time.monotonic())
            if any(ev & select.POLLIN for _, ev in events):
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    data = b""
                board.receive(data, time.monotonic())
            out, pulled = board.take(time.monotonic())
            if out:
                try:
                    os.write(self.master, out)
                except OSError:
                    return
            if pulled:
                self.disconnect()
                return

    def disconnect(self) -> None:
        """Close the port as a pulled cable would."""
        if not self.disconnected:
            self.disconnected = True
            try:
                os.close(self.master)
            except OSError:
                pass

    def start(self) -> Emulator:
        """Serve in a background thread (for tests and notebooks).

        Starting twice (``with emulator.start():``) keeps the one thread: two
        would read the same pseudo-terminal, and the one left running after
        :meth:`stop` would read from whatever file next gets its descriptor.
        """
        if self._thread is None:
            self._thread = threading.Thread(target=self._run_safely, daemon=True)
            self._thread.start()
        return self

    def _run_safely(self) -> None:
        try:
            self.serve()
        finally:
            self.disconnect()

    def stop(self) -> None:
        """Stop serving (waits for the thread) and close the port."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
        self.disconnect()

    def __enter__(self) -> Emulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def board_of(
    scenario: Scenario,
    *,
    seed: int | None = None,
    time_scale: float = 1.0,
    base: bool = True,
    switches: bool = True,
    **faults: Unpack[Faults],
) -> Board:
    """A :class:`Board` of ``scenario``'s rig (echo seed: the scenario's).

    At power-up the robot stands at the first scan's start.  ``faults`` go to
    :class:`Board` (``garble``, ``drop``, ``delay_ms``, ``disconnect_after``,
    ``fault_seed``).
    """
    start = scenario.robot.scans[0]
    pose = (float(start.start[0]), float(start.start[1]), float(start.heading))
    echo_seed = int(scenario.seed if seed is None else seed)

    def make_model() -> RigModel:
        return RigModel(
            scenario.world,
            scenario.sensor,
            pose,
            np.random.default_rng(echo_seed),
            time_scale=time_scale,
            base=base,
            switches=switches,
            clearance=0.5 * float(scenario.grid.cell),
        )

    return Board(make_model, **faults)


def from_scenario(scenario: Scenario, **kw: Unpack[BoardOptions]) -> Emulator:
    """An :class:`Emulator` (a pseudo-terminal) of ``scenario``'s rig.

    The options are :func:`board_of`'s.
    """
    return Emulator(board_of(scenario, **kw))
