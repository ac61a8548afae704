"""The serial rig: :class:`kit.rig.Rig` over a serial line (``hardware/PROTOCOL.md``).

:class:`SerialRig` talks protocol v1 to the rig's firmware (or to its emulator,
``kit rig emulate``) through pyserial's :func:`serial.serial_for_url`, so a
port name (``/dev/ttyACM0``, ``COM3``), ``loop://`` or ``socket://host:port``
all work.  Each action does its blocking I/O and then yields the wall time it
took as a SimPy timeout, so the controller of ``kit.sim`` drives it unchanged.

What it guards against (the line itself, the handshake, damaged and lost
lines and a device that stops answering, is :class:`kit.rig.link.Link`'s):

- a second program on the same port: the port is opened exclusively (a lock
  file naming the holder's PID, and pyserial's ``exclusive=True``);
- a rig whose state is not what the host believes: after the handshake (a
  session nonce, ``N``, so no reply from before the port opened is taken) and
  before every scan the host reads the rig's state (``Q?``: nonce, homing,
  pan/tilt steps, pose) and its ``V``/``C`` answers again, and stops when they
  differ (a board that reset, a rig moved by hand, another device);
- a pose outside the scenario's room: refused, and a move the scenario's walls
  would stop counts as blocked, as in the simulation.

Every reading that arrives intact goes to the session log (if any) before the
controller sees it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator
from typing import TYPE_CHECKING

import simpy

from kit.errors import KitError
from kit.rig import Reading, RobotParams, robot_of, ticks
from kit.rig import protocol as pr
from kit.rig.events import EVENT_KINDS, TWO_PI, EventLog, snap_heading
from kit.rig.link import Link
from kit.rig.operator import Room, prompt_operator, trust_operator
from kit.rig.port import READ_TIMEOUT as _READ_TIMEOUT
from kit.rig.port import SerialPort, close_port, open_port
from kit.rig.protocol import DeviceInfo
from kit.scenario.fields import si_default
from kit.sensor import Sensor

if TYPE_CHECKING:
    from kit.rig.session import SessionLog

#: ``operator(action, pose, detail) -> bool``: see :func:`prompt_operator`.
Operator = Callable[[str, tuple[float, float, float], str], bool]

__all__ = [
    "SerialRig",
    "DeviceInfo",
    "Room",
    "open_port",
    "prompt_operator",
    "trust_operator",
]


class SerialRig:
    """The rig over a serial line, speaking protocol v1.

    Parameters
    ----------
    env : simpy.Environment
        Time in integer microseconds; each action yields its wall time.
    port : str
        Port name or pyserial URL (``/dev/ttyACM0``, ``socket://host:port``,
        ``spy://PORT``, ``kitemu://SCENARIO``).
    sensor : kit.sensor.Sensor, optional
        Converts counts to ranges (:meth:`~kit.sensor.Sensor.range_of`) and
        rejects ranges outside ``[range_min, range_max]``.
    robot : kit.scenario.Robot, optional
        A scenario's ``robot`` (anything else is a TypeError): its ``speed``
        and ``turn_time`` bound how long a drive or turn may take; its
        ``pan_step``/``tilt_step`` are used for the angles when they agree
        with the device's steps per revolution (so an emulated run repeats a
        simulated one exactly).
    start : (x, y, heading), optional
        Where the robot stands now, m and rad (``kit run --start``).  Without
        it the first :meth:`place` asks the operator to put the robot there.
    room : Room, optional
        Where the robot may be: a pose outside it is refused, a move its walls
        would stop counts as blocked.
    session : kit.rig.session.SessionLog, optional
        Every intact reading is appended (and flushed) before it is used.
    timeout : float, s
        How long to wait for a reply beyond the time the action should take.
    retries : int
        How many times a command is sent again when its reply is lost.
    handshake : float, s
        How long to wait for the firmware after opening the port (an Arduino
        resets when its port opens and needs about 2 s).
    operator : callable, optional
        ``operator(action, pose, detail) -> bool`` does what the rig cannot:
        drive and turn a rig with no base, and place it at a scan's start
        (default: :func:`prompt_operator`).
    serial_port : optional
        An already open pyserial port (then ``port`` only names it).
    """

    def __init__(
        self,
        env: simpy.Environment,
        port: str,
        *,
        sensor: Sensor | None = None,
        robot: RobotParams | None = None,
        start: tuple[float, float, float] | None = None,
        room: Room | None = None,
        session: SessionLog | None = None,
        timeout: float = 0.5,
        retries: int = 8,
        handshake: float = 5.0,
        baudrate: int = 115200,
        operator: Operator | None = None,
        serial_port: SerialPort | None = None,
        log: EventLog | None = None,
    ) -> None:
        self.env = env
        self.port = port
        self.sensor = sensor if sensor is not None else Sensor()
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.session = session
        self.operator = operator if operator is not None else prompt_operator
        self.room = room
        self.log = log
        self.readings: list[Reading] = []
        if robot is not None:
            robot = robot_of(robot, "SerialRig")
        speed, turn_time = si_default("robot.speed"), si_default("robot.turn_time")
        self._speed = float(speed if robot is None else robot.speed)
        self._turn_time = float(turn_time if robot is None else robot.turn_time)
        # The scenario's step angles, when there is a scenario (see _angle).
        self._hints: tuple[float | None, float | None] = (
            (None, None) if robot is None else (robot.pan_step, robot.tilt_step)
        )
        self._known = start is not None  # is the pose known?
        x, y, h = start if start is not None else (0.0, 0.0, 0.0)
        self._x, self._y, self._h = float(x), float(y), snap_heading(float(h))
        if self._known:
            self._check_inside((self._x, self._y), "the start (--start)")
        self._closed = False
        self._can_place = True
        self._pan = self._tilt = 0
        self.ser = serial_port if serial_port is not None else open_port(port, baudrate)
        self.link = Link(self.ser, port, timeout=self.timeout, retries=self.retries)
        #: The link's counts (:attr:`kit.rig.link.Link.stats`).
        self.stats = self.link.stats
        try:
            if self.ser.timeout != _READ_TIMEOUT:
                self.ser.timeout = _READ_TIMEOUT
            self.device = self.link.handshake(float(handshake))
            self.nonce = self.link.nonce
            cfg = self.device.config
            self._pan_step = self._step_angle(cfg["pan_steps_per_rev"])
            self._tilt_step = self._step_angle(cfg["tilt_steps_per_rev"])
            self.has_base = bool(cfg["base"])
            # With switches each axis may turn up to a full revolution.
            spr = (cfg["pan_steps_per_rev"], cfg["tilt_steps_per_rev"])
            self.link.command("H", duration=self._steps_time(*spr))
            if self._known:
                self._tell_place()
            self.homed = self.check_state("after homing")["homed"]
        except BaseException:
            close_port(self.ser)
            raise

    # --- wire ----------------------------------------------------------------

    def _step_angle(self, steps_per_rev: int) -> float:
        if steps_per_rev <= 0:
            raise KitError(
                f"{self.port}: the device reports {steps_per_rev} steps per revolution"
            )
        return TWO_PI / steps_per_rev

    def _angle(self, steps: int, axis: int) -> float:
        """The angle of ``steps``, rad, written as the scenario's motor writes it.

        When the angle is within 1e-9 rad of a whole number of the scenario's
        steps (``robot.pan_step``), it is that multiple, so a rig whose motor
        differs from the scenario's (the Uno's 4076 half steps against a
        1.8 degree motor) gives the simulated rig's angles bit for bit, as
        :func:`~kit.rig.events.snap_heading` does for headings.
        """
        a = steps * (self._pan_step, self._tilt_step)[axis]
        hint = self._hints[axis]
        if hint:
            k = round(a / hint)
            if abs(k * hint - a) < 1e-9:
                return k * hint
        return a

    def _steps_time(self, *steps: int) -> float:
        cfg = self.device.config
        rates = (cfg["pan_rate"], cfg["tilt_rate"])
        return max(abs(n) / max(r, 1) for n, r in zip(steps, rates, strict=False))

    # --- the rig's state ---------------------------------------------------

    def check_state(self, when: str) -> dict[str, int]:
        """Read the rig's state (``Q?``, ``V?``, ``C?``); KitError when it is not
        what the host believes (a reset, a rig moved by hand, another device)."""
        state = self.link.query("Q?").args
        q = dict(zip(pr.STATE_FIELDS, state, strict=True))
        v = self.link.query("V?")
        c = self.link.query("C?")
        d = self.device
        wrong = []
        if q["nonce"] != self.nonce:
            wrong.append(
                f"its session is {q['nonce']}, not {self.nonce}: the board reset "
                "(a power dip, the reset button) or another program opened it"
            )
        if v.args != (d.model, d.major, d.firmware) or c.args != tuple(
            d.config.values()
        ):
            wrong.append("its version or configuration changed: another device?")
        if q["homed"] == pr.NOT_HOMED:
            wrong.append("it is not homed")
        elif (q["pan"], q["tilt"]) != (self._pan, self._tilt):
            wrong.append(
                f"its pan/tilt are at steps {q['pan']}, {q['tilt']}, the kit "
                f"believes {self._pan}, {self._tilt}"
            )
        if self._known and self._can_place:
            x, y = q["x_um"] / 1e6, q["y_um"] / 1e6
            dh = (q["heading_mdeg"] - math.degrees(self._h) * 1000) % 360_000
            far = math.hypot(x - self._x, y - self._y) > 1e-3
            if far or min(dh, 360_000 - dh) > 100:
                wrong.append(
                    f"it stands at x={x:.3f} m, y={y:.3f} m, heading "
                    f"{q['heading_mdeg'] / 1000:.1f} deg; the kit believes "
                    f"x={self._x:.3f}, y={self._y:.3f}, {math.degrees(self._h):.1f} deg"
                )
        if wrong:
            raise KitError(
                f"{self.port}: the rig's state {when} is not what the kit "
                f"believes: {'; '.join(wrong)}"
            )
        return q

    def _check_inside(self, xy: tuple[float, float], what: str) -> None:
        if self.room is not None and not self.room.inside(*xy):
            x0, y0, x1, y1 = self.room.bounds
            raise KitError(
                f"{what} x={xy[0]:.3f} m, y={xy[1]:.3f} m is outside the "
                f"scenario's room ({x0:g}..{x1:g} m by {y0:g}..{y1:g} m)"
            )

    # --- the Rig protocol ----------------------------------------------------

    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._h)

    def _move_axes(self, pan: int, tilt: int) -> Generator[simpy.Event, object, float]:
        t0 = time.monotonic()
        cfg = self.device.config
        if not (cfg["pan_min"] <= pan <= cfg["pan_max"]):
            raise KitError(
                f"{self.port}: pan step {pan} is outside the rig's travel "
                f"[{cfg['pan_min']}, {cfg['pan_max']}]"
            )
        if not (cfg["tilt_min"] <= tilt <= cfg["tilt_max"]):
            raise KitError(
                f"{self.port}: tilt step {tilt} is outside the rig's travel "
                f"[{cfg['tilt_min']}, {cfg['tilt_max']}]"
            )
        duration = self._steps_time(pan - self._pan, tilt - self._tilt)
        msg = self.link.command("M", pan, tilt, duration=duration)
        self._pan, self._tilt = msg.args[0], msg.args[1]
        self._event("pan", self._angle(self._pan, 0))
        yield self.env.timeout(ticks(time.monotonic() - t0))
        return abs(duration)

    def pan_to(self, angle: float) -> Generator[simpy.Event, object, float]:
        """Turn M2 to the step nearest ``angle`` rad."""
        target = int(round(angle / self._pan_step))
        if target == self._pan:
            return 0
        return (yield from self._move_axes(target, self._tilt))

    def tilt_to(self, angle: float) -> Generator[simpy.Event, object, float]:
        """Turn M1 to the step nearest ``angle`` rad."""
        target = int(round(angle / self._tilt_step))
        if target == self._tilt:
            return 0
        return (yield from self._move_axes(self._pan, target))

    def ping(self) -> Generator[simpy.Event, object, Reading]:
        """One emission; returns the :class:`~kit.rig.Reading` (logged first)."""
        t0 = time.monotonic()
        t = int(self.env.now)  # integer ticks
        period = self.device.config["period_ms"] / 1000.0
        msg = self.link.command("S", duration=period)
        counts, pan, tilt = msg.args
        s = self.sensor
        n = counts
        d = None
        if n is not None:
            d = float(s.range_of(n))
            if not s.range_min <= d <= s.range_max:
                n = d = None
        reading = Reading(
            t,
            self._x,
            self._y,
            self._h,
            self._angle(pan, 0),
            self._angle(tilt, 1),
            n,
            d,
        )
        if self.session is not None:
            self.session.reading(
                reading, seq=msg.seq, counts=counts, pan=pan, tilt=tilt
            )
        self.readings.append(reading)
        self._event("emit", reading.pan, reading.tilt, t=t)
        if d is None:
            self._event("silence", math.nan)
        else:
            self._event("echo", n, d)
        yield self.env.timeout(ticks(time.monotonic() - t0))
        return reading

    def move(self, distance: float) -> Generator[simpy.Event, object, bool]:
        """Drive ahead ``distance`` m; ``False`` when the base could not go.

        Without a base the operator carries the rig, unless the scenario's
        room says the robot could not go there (then the move is blocked, as
        in the simulation, and nobody is asked).
        """
        t0 = time.monotonic()
        x, y, h = self._x, self._y, self._h
        nx = round(x + distance * math.cos(h), 9)
        ny = round(y + distance * math.sin(h), 9)
        um = int(round(distance * 1e6))
        if self.has_base:
            speed = self.device.config["base_speed"] or self._speed * 1e6
            msg = self.link.command("F", um, duration=abs(um) / speed)
            moved = msg.args[0]
            ok = moved == um
            if not ok and moved:
                d = moved / 1e6
                nx = round(x + d * math.cos(h), 9)
                ny = round(y + d * math.sin(h), 9)
            if moved:
                self._x, self._y = nx, ny
                self._check_inside((nx, ny), f"{self.port}: the base drove to")
        else:
            ok = (self.room is None or self.room.can_go((x, y), (nx, ny))) and bool(
                self.operator("move", (nx, ny, h), f"move {distance:.3f} m ahead")
            )
            if ok:
                self._x, self._y = nx, ny
                self._tell_place()
        self._event("move" if ok else "blocked", distance, h)
        yield self.env.timeout(ticks(time.monotonic() - t0))
        return ok

    def turn(self, angle: float) -> Generator[simpy.Event, object, bool]:
        """Turn the base in place by ``angle`` rad (counter-clockwise > 0)."""
        t0 = time.monotonic()
        mdeg = int(round(math.degrees(angle) * 1000))
        h = snap_heading(self._h + angle)
        if self.has_base:
            rate = self.device.config["turn_rate"] or 90000 / self._turn_time
            duration = abs(mdeg) / rate
            msg = self.link.command("T", mdeg, duration=duration)
            if msg.args[0] != mdeg:
                h = snap_heading(self._h + math.radians(msg.args[0] / 1000))
            self._h = h
        else:
            self.operator(
                "turn", (self._x, self._y, h), f"turn {math.degrees(angle):.0f} deg"
            )
            self._h = h
            self._tell_place()
        self._event("turn", angle, self._h)
        yield self.env.timeout(ticks(time.monotonic() - t0))
        return True

    def place(
        self, x: float, y: float, heading: float
    ) -> Generator[simpy.Event, object, None]:
        """Set the robot down at a scan's start, then check the rig's state.

        The operator puts the robot there (unless it stands there already, by
        ``start`` or the last scan) and the rig is told (``P``); then the
        state is read back before the scan begins.
        """
        t0 = time.monotonic()
        pose = (float(x), float(y), snap_heading(float(heading)))
        self._check_inside(pose[:2], "the scan's start")
        if not self._known or (self._x, self._y, self._h) != pose:
            if not self.operator("place", pose, "start of a scan"):
                raise KitError(
                    f"the operator could not put the rig at the scan's start "
                    f"x={pose[0]:.3f} m, y={pose[1]:.3f} m"
                )
            self._x, self._y, self._h = pose
            self._known = True
            self._tell_place()
        self.check_state("before the scan")
        self._event("place", pose[0], pose[1])
        yield self.env.timeout(ticks(time.monotonic() - t0))

    def _tell_place(self) -> bool:
        """Tell the rig where the operator put it (``P``); False if it cannot."""
        if not self._can_place:
            return False
        x, y, h = self.pose()
        mdeg = round(math.degrees(h) * 1000)
        msg = self.link.command("P", round(x * 1e6), round(y * 1e6), mdeg)
        if msg.kind == "E":
            self._can_place = False
            return False
        return True

    def _event(
        self, kind: str, a: float = math.nan, b: float = math.nan, t: int | None = None
    ) -> None:
        if self.log is not None:
            self.log.append(
                self.env.now if t is None else t, EVENT_KINDS.index(kind), a, b
            )

    def close(self) -> None:
        """Close the port (and its lock) and the session log."""
        if self._closed:
            return
        self._closed = True
        close_port(self.ser)
        if self.session is not None:
            self.session.close()

    def __enter__(self) -> SerialRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
