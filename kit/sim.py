"""The rig in SimPy: timed emissions, echoes, stepper steps, robot moves (sec. 2-3, 5).

The paper's rig is a small robot carrying one ultrasonic range finder on two
stepper motors: M2 pans the sensor (0, pi/2, pi = right, ahead, left), M1 tilts
it.  The PC fires the transmitter on a 100 ms emission-reception period, the
burst lasts 1.5 ms, and a counter clocked at T = 2x/c (eq. 1) counts from the
emission to the first echo, so that the range is d = c T N / 2 (eqs. 2-3).

This module models that rig as SimPy processes, each a plain generator on a
:class:`simpy.Environment` whose time ``env.now`` counts integer microseconds
(:data:`kit.rig.US` per second; integer ticks never drift by float rounding):

- the *ping clock* (:meth:`SimRig._clock`), one tick per ``sensor.period``;
- the *emission* (:meth:`SimRig._emission`): the transmitter's burst
  (``sensor.burst``) and the echo, which arrives one time of flight after the
  emission; the counter's N is computed (eqs. 1-3 through
  :meth:`kit.sensor.Sensor.counts`), not counted one event per pulse;
- the *pan stepper* M2 and the *tilt stepper* M1 (:class:`Stepper`), one event
  per step of ``robot.pan_step`` rad at ``robot.pan_rate`` steps/s;
- the *robot base* (:meth:`SimRig.move`, :meth:`SimRig.turn`): one move of
  ``robot.step`` at ``robot.speed``, 90 deg turns in ``robot.turn_time``;
- the *controller* (:func:`controller`), which drives any :class:`kit.rig.Rig`
  (this simulated one or a serial one) as the paper does: at each position it
  reads three cones, fuses them into the grid, asks NN1 which way is
  obstructed and moves.

:func:`run` puts it all together for a scenario and returns a :class:`RunResult`
(grid, trajectory, event log, readings, metrics); ``kit run`` writes it to disk.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import simpy
import simpy.rt

from kit import equations as eq
from kit.rig import US, Reading, Rig, ticks
from kit.rig.serial import snap_heading  # the serial rig keeps the same poses
from kit.sensor import Sensor

__all__ = [
    "EVENT_KINDS",
    "EventLog",
    "Stepper",
    "SimRig",
    "controller",
    "ScanPlan",
    "RunResult",
    "run",
    "HALF_PI",
    "PAN",
    "scores",
    "plan_of",
    "make_env",
]

HALF_PI = 0.5 * math.pi

#: Pan angles (motor M2) of the three cones the paper keeps, rad (sec. 3-3).
PAN = {"right": 0.0, "ahead": HALF_PI, "left": math.pi}

#: Names of the event kinds in the log, by code.
EVENT_KINDS = (
    "emit",  # transmitter fired; a = pan rad, b = tilt rad
    "burst",  # end of the 1.5 ms emission burst; a = burst s
    "echo",  # first echo received; a = counter N, b = range m
    "silence",  # no echo before the counter's range_max; a = counts at range_max
    "pan",  # one step of M2; a = pan angle after the step, rad
    "tilt",  # one step of M1; a = tilt angle after the step, rad
    "move",  # base moved straight ahead; a = distance m, b = heading rad
    "turn",  # base turned in place; a = angle rad (ccw > 0), b = heading after
    "blocked",  # a move refused: the world would be entered; a = distance m
    "place",  # the operator placed the robot at a scan's start; a = x m, b = y m
)
(
    EMIT,
    BURST,
    ECHO,
    SILENCE,
    PAN_STEP,
    TILT_STEP,
    MOVE,
    TURN,
    BLOCKED,
    PLACE,
) = range(len(EVENT_KINDS))


class EventLog:
    """Every emission, echo, stepper step, move and turn, with its time.

    A compact list of tuples ``(t, kind, a, b)``: ``t`` in integer
    microseconds, ``kind`` a code of :data:`EVENT_KINDS`, and two values ``a``,
    ``b`` whose meaning depends on the kind (listed in :data:`EVENT_KINDS`;
    NaN where unused).  :meth:`arrays` gives it as a structure of arrays.

    Examples
    --------
    >>> log = EventLog()
    >>> log.append(0, ECHO, 343.0, 3.43)
    >>> len(log), log.names()[0]
    (1, 'echo')
    """

    __slots__ = ("rows",)

    def __init__(self) -> None:
        self.rows: list[tuple[int, int, float, float]] = []

    def append(self, t: int, kind: int, a: float = math.nan, b: float = math.nan):
        self.rows.append((t, kind, a, b))

    def __len__(self) -> int:
        return len(self.rows)

    def names(self) -> list[str]:
        """The kind of each event, by name."""
        return [EVENT_KINDS[r[1]] for r in self.rows]

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as NumPy arrays ``t`` (int64 us), ``kind`` (int8), ``a``, ``b``."""
        if not self.rows:
            t, k, a, b = (), (), (), ()
        else:
            t, k, a, b = zip(*self.rows, strict=True)
        return {
            "t": np.asarray(t, dtype=np.int64),
            "kind": np.asarray(k, dtype=np.int8),
            "a": np.asarray(a, dtype=float),
            "b": np.asarray(b, dtype=float),
        }

    def count(self, kind: int | str) -> int:
        """How many events of one kind (code or name)."""
        if isinstance(kind, str):
            kind = EVENT_KINDS.index(kind)
        return sum(1 for r in self.rows if r[1] == kind)

    def csv_lines(self) -> list[str]:
        """The log as CSV lines: ``t_us,t_s,event,a,b`` (header first)."""
        lines = ["t_us,t_s,event,a,b"]
        names = EVENT_KINDS
        for t, k, a, b in self.rows:
            sa = "" if a != a else f"{a:.9g}"
            sb = "" if b != b else f"{b:.9g}"
            lines.append(f"{t},{t / US:.6f},{names[k]},{sa},{sb}")
        return lines


class Stepper:
    """A stepper motor (M1 or M2): one step of ``step`` rad per event at ``rate``.

    Its position is kept as an integer number of steps from angle 0, so a long
    run never drifts.  :meth:`run` is the motor's process: a plain generator
    that yields one timeout of ``1 / rate`` s per step and logs each step.

    Parameters
    ----------
    env : simpy.Environment
    step : float, rad
        Step angle (1.8 deg for a 200-step motor).
    rate : float, steps/s
    log : EventLog
    kind : int
        :data:`PAN_STEP` or :data:`TILT_STEP`, for the log.
    """

    def __init__(self, env, step: float, rate: float, log: EventLog, kind: int):
        if not step > 0 or not rate > 0:
            raise ValueError("a stepper needs step > 0 rad and rate > 0 steps/s")
        self.env = env
        self.step = float(step)
        self.dt = ticks(1.0 / rate)
        self.log = log
        self.kind = kind
        self.index = 0

    @property
    def angle(self) -> float:
        """Current angle, rad."""
        return self.index * self.step

    def steps_to(self, angle: float) -> int:
        """Signed number of steps from here to the step nearest ``angle``."""
        return int(round(angle / self.step)) - self.index

    def run(self, angle: float) -> Generator[simpy.Event, object, int]:
        """Process: step to the step nearest ``angle``; returns the steps made."""
        n = self.steps_to(angle)
        d = 1 if n > 0 else -1
        timeout = self.env.timeout
        dt = self.dt
        rows = self.log.rows
        kind = self.kind
        step = self.step
        nan = math.nan
        t = self.env.now
        i = self.index
        for _ in range(abs(n)):
            yield timeout(dt)
            t += dt  # == env.now: integer ticks, one timeout of dt per step
            i += d
            self.index = i
            rows.append((t, kind, i * step, nan))
        return abs(n)


def _param(obj, name, default=None):
    """``obj.name`` or ``obj[name]`` (scenario sections may be either)."""
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


class _Walls:
    """The world's surfaces, ready for the base's collision test."""

    def __init__(self, segments):
        segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        self.n = len(segs)
        self.a = segs[:, 0, :]
        self.ab = segs[:, 1, :] - self.a
        self.ll = np.einsum("ij,ij->i", self.ab, self.ab)
        self.ends = np.concatenate([segs[:, 0, :], segs[:, 1, :]])

    def clear(self, p0, p1, clearance: float) -> bool:
        """True when the path p0 -> p1 stays ``clearance`` m from every surface."""
        if self.n == 0:
            return True
        if self.n <= _SMALL:
            return self._clear_small(p0, p1, clearance)
        p = np.asarray(p0, dtype=float)
        q = np.asarray(p1, dtype=float)
        a, ab, ll = self.a, self.ab, self.ll
        r = q - p
        # Crossing: p + t r = a + u ab with t, u in [0, 1].
        denom = r[0] * ab[:, 1] - r[1] * ab[:, 0]
        ap = a - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ap[:, 0] * ab[:, 1] - ap[:, 1] * ab[:, 0]) / denom
            u = (ap[:, 0] * r[1] - ap[:, 1] * r[0]) / denom
        if np.any((denom != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)):
            return False
        # The end point's distance to every surface.
        qa = q - a
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.clip(np.where(ll > 0, (qa * ab).sum(axis=1) / ll, 0.0), 0.0, 1.0)
        dq = qa - w[:, None] * ab
        if np.min((dq * dq).sum(axis=1)) < clearance * clearance:
            return False
        # The surfaces' ends' distance to the path.
        rr = float(r @ r)
        if rr > 0:
            e = self.ends - p
            w = np.clip((e @ r) / rr, 0.0, 1.0)
            de = e - w[:, None] * r
            if np.min((de * de).sum(axis=1)) < clearance * clearance:
                return False
        return True

    def _clear_small(self, p0, p1, clearance: float) -> bool:
        """:meth:`clear` in plain Python: faster than NumPy for a few surfaces."""
        px, py = float(p0[0]), float(p0[1])
        qx, qy = float(p1[0]), float(p1[1])
        rx, ry = qx - px, qy - py
        rr = rx * rx + ry * ry
        c2 = clearance * clearance
        for (ax, ay), (bx, by), ll in zip(
            self.a.tolist(), self.ab.tolist(), self.ll.tolist(), strict=True
        ):
            denom = rx * by - ry * bx
            apx, apy = ax - px, ay - py
            if denom != 0:
                t = (apx * by - apy * bx) / denom
                u = (apx * ry - apy * rx) / denom
                if 0 <= t <= 1 and 0 <= u <= 1:
                    return False
            qax, qay = qx - ax, qy - ay
            w = min(max((qax * bx + qay * by) / ll, 0.0), 1.0) if ll > 0 else 0.0
            dx, dy = qax - w * bx, qay - w * by
            if dx * dx + dy * dy < c2:
                return False
            if rr > 0:
                for ex, ey in ((ax - px, ay - py), (ax + bx - px, ay + by - py)):
                    w = min(max((ex * rx + ey * ry) / rr, 0.0), 1.0)
                    dx, dy = ex - w * rx, ey - w * ry
                    if dx * dx + dy * dy < c2:
                        return False
        return True


#: Up to this many surfaces the collision test runs in plain Python.
_SMALL = 24


def _path_clear(segments, p0, p1, clearance: float) -> bool:
    """True when the path p0 -> p1 stays ``clearance`` m away from every segment.

    Examples
    --------
    >>> wall = np.array([[[1.0, -1.0], [1.0, 1.0]]])
    >>> _path_clear(wall, (0, 0), (0.5, 0), 0.1), _path_clear(wall, (0, 0), (2, 0), 0.1)
    (True, False)
    >>> _path_clear(wall, (0, 0), (0.95, 0), 0.1)
    False
    """
    if segments is None or len(segments) == 0:
        return True
    return _Walls(segments).clear(p0, p1, clearance)


class SimRig:
    """The simulated rig: :class:`kit.rig.Rig` on a SimPy environment and a world.

    Parameters
    ----------
    env : simpy.Environment
        Time in integer microseconds.
    world : kit.world.World
        Anything with ``echo(x, y, bearing, tilt=0.0, rng=None)`` (m, rad ->
        range m or None) and ``segments()``.
    sensor : kit.sensor.Sensor
        Timings (``period``, ``burst``), counter (``counts``, ``range_of``) and
        the accepted range ``[range_min, range_max]``.
    robot : object or dict
        ``speed`` m/s, ``turn_time`` s per 90 deg, ``pan_step``/``tilt_step``
        rad, ``pan_rate``/``tilt_rate`` steps/s (a scenario's ``robot``).
    pose : (x, y, heading)
        Start pose, m and rad.
    rng : numpy.random.Generator, optional
        Passed to ``world.echo`` for noise and misreadings.
    clearance : float, m
        How close the base's centre may come to a surface; a move that would
        come closer (the world would be entered) is refused and logged as
        ``blocked``.
    log : EventLog, optional
    """

    def __init__(
        self,
        env: simpy.Environment,
        world,
        sensor: Sensor | None = None,
        robot=None,
        *,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        rng: np.random.Generator | None = None,
        clearance: float = 0.1,
        log: EventLog | None = None,
    ):
        self.env = env
        self.world = world
        self.sensor = sensor if sensor is not None else Sensor()
        robot = {} if robot is None else robot
        self.speed = float(_param(robot, "speed", 0.2))
        self.turn_time = float(_param(robot, "turn_time", 1.0))
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.clearance = float(clearance)
        self.log = log if log is not None else EventLog()
        self.readings: list[Reading] = []
        self.pan = Stepper(
            env,
            _param(robot, "pan_step", math.radians(1.8)),
            _param(robot, "pan_rate", 200.0),
            self.log,
            PAN_STEP,
        )
        self.tilt = Stepper(
            env,
            _param(robot, "tilt_step", math.radians(1.8)),
            _param(robot, "tilt_rate", 200.0),
            self.log,
            TILT_STEP,
        )
        self._x, self._y = float(pose[0]), float(pose[1])
        self._h = snap_heading(float(pose[2]))
        s = self.sensor
        self._period = ticks(s.period)
        self._burst_t = ticks(s.burst)
        self._listen = ticks(2.0 * s.range_max / s.c)
        # The counter's constants (eqs. 1-3), computed once per rig.
        self._c = float(s.c)
        self._T = float(s.counter_period)
        self._n_max = int(s.counts(s.range_max))
        try:
            self._walls = _Walls(world.segments())
        except (AttributeError, NotImplementedError):
            self._walls = None
        self._tick: simpy.Event = env.event()
        self._clock_proc = env.process(self._clock())

    # --- processes -----------------------------------------------------------

    def _clock(self) -> Generator[simpy.Event, object, None]:
        """Process: the ping clock, one tick per emission-reception period."""
        env = self.env
        period = self._period
        while True:
            yield env.timeout(period)
            tick, self._tick = self._tick, env.event()
            tick.succeed(env.now)

    def counter(self, r: float) -> tuple[int, float, float]:
        """The counter for a true range ``r`` m: ``(N, d, TOF)``.

        TOF = 2r/c; N = floor(TOF / T) with T = 2x/c the counter's period
        (eq. 1); d = c T N / 2 (eqs. 2-3).  The same numbers as
        :meth:`kit.sensor.Sensor.counts` and :meth:`~kit.sensor.Sensor.range_of`,
        with the constants computed once.  Achour et al., eqs. (1)-(3).

        Examples
        --------
        >>> import simpy
        >>> rig = SimRig(simpy.Environment(), world=None)
        >>> n, d, tof = rig.counter(2.5)
        >>> n, round(d, 4), round(tof * 1e3, 3)
        (250, 2.5, 14.568)
        """
        tof = 2.0 * r / self._c
        n = int(math.floor(tof / self._T * (1 + 1e-12)))
        return n, self._c * (n * self._T) / 2.0, tof

    def _emission(self) -> Generator[simpy.Event, object, Reading]:
        """One emission: the burst, then the echo, with the counter's N (eqs. 1-3).

        A plain generator run inside the caller's process by :meth:`ping`.
        The transmitter fires at ``t0`` and its burst lasts ``sensor.burst``
        (sec. 3-2: 1.5 ms; logged ``burst`` when it ends).  The echo arrives
        one time of flight ``2 r / c`` after ``t0``; the counter has then
        counted ``N = floor(TOF / T)`` pulses and the reading is
        ``d = c T N / 2``.  With no echo (or a range outside ``[range_min,
        range_max]``) the receiver gives up after the time of flight of
        ``range_max`` (logged ``silence``).  Returns when both the burst and
        the echo (or silence) are over.
        """
        env = self.env
        s = self.sensor
        log = self.log
        t0 = env.now
        x, y, h = self._x, self._y, self._h
        pan, tilt = self.pan.angle, self.tilt.angle
        log.append(t0, EMIT, pan, tilt)
        r = self.world.echo(x, y, h + pan - HALF_PI, tilt, rng=self.rng)
        n = d = None
        if r is not None and s.range_min <= r <= s.range_max:
            n, d, tof = self.counter(r)
            if s.range_min <= d <= s.range_max:
                end, arrival = ticks(tof), (ECHO, n, d)
            else:
                n = d = None
        if d is None:
            end, arrival = self._listen, (SILENCE, self._n_max, math.nan)
        burst = self._burst_t
        if end > burst:
            yield env.timeout(burst)
            log.append(env.now, BURST, s.burst)
            yield env.timeout(end - burst)
            log.append(env.now, *arrival)
        else:  # an echo from nearer than c * burst / 2 comes back during the burst
            yield env.timeout(end)
            log.append(env.now, *arrival)
            if burst > end:
                yield env.timeout(burst - end)
            log.append(env.now, BURST, s.burst)
        reading = Reading(t0, x, y, h, pan, tilt, n, d)
        self.readings.append(reading)
        return reading

    # --- the Rig protocol ------------------------------------------------------

    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._h)

    def pan_to(self, angle: float):
        """Turn M2 to ``angle`` rad, one step per event; returns the steps made."""
        if self.pan.steps_to(angle) == 0:
            return 0
        return (yield self.env.process(self.pan.run(angle)))

    def tilt_to(self, angle: float):
        """Turn M1 to ``angle`` rad, one step per event; returns the steps made."""
        if self.tilt.steps_to(angle) == 0:
            return 0
        return (yield self.env.process(self.tilt.run(angle)))

    def ping(self):
        """Wait for the ping clock's next tick, emit, wait for the echo.

        Returns the :class:`kit.rig.Reading`.
        """
        yield self._tick
        return (yield from self._emission())

    def move(self, distance: float):
        """Drive straight ahead ``distance`` m at ``speed`` (one event).

        Returns ``True`` when the base moved, ``False`` when the move was
        refused because the path would come within ``clearance`` of a surface
        (logged as ``blocked``; the base does not move, no time passes).
        """
        x, y, h = self._x, self._y, self._h
        nx = round(x + distance * math.cos(h), 9)
        ny = round(y + distance * math.sin(h), 9)
        if self._walls is not None and not self._walls.clear(
            (x, y), (nx, ny), self.clearance
        ):
            self.log.append(self.env.now, BLOCKED, distance, h)
            return False
        yield self.env.timeout(ticks(abs(distance) / self.speed))
        self._x, self._y = nx, ny
        self.log.append(self.env.now, MOVE, distance, h)
        return True

    def turn(self, angle: float):
        """Turn the base in place by ``angle`` rad (90 deg in ``turn_time``)."""
        yield self.env.timeout(ticks(self.turn_time * abs(angle) / HALF_PI))
        self._h = snap_heading(self._h + angle)
        self.log.append(self.env.now, TURN, angle, self._h)
        return True

    def place(self, x: float, y: float, heading: float):
        """The operator sets the robot down at ``(x, y, heading)`` (no time)."""
        self._x, self._y, self._h = float(x), float(y), snap_heading(heading)
        self.log.append(self.env.now, PLACE, self._x, self._y)
        return
        yield  # a generator, like the other actions

    def close(self) -> None:
        """Nothing to release in a simulation."""


# --- the controller ------------------------------------------------------------


@dataclass
class ScanPlan:
    """What the controller is asked to do (a scenario's ``robot`` section, SI).

    Attributes
    ----------
    scans : sequence of (x, y, heading)
        Start pose of each scan, m and rad.
    step : float, m
        One move of the base.
    safety : float, m
        Echoes nearer than this make a cone obstructed (NN1's inputs).
    stop : (x, y) or None
        The last scan (and the run) ends when the base comes within
        ``stop_radius`` of it.
    stop_radius : float, m
    max_time : float, s
        Simulated time after which the run ends anyway.
    pings : int
        Pings per cone, averaged.
    key_cell : float, m
        Positions are compared on a lattice of half this size (loop detection).
    """

    scans: Sequence[tuple[float, float, float]]
    step: float
    safety: float
    stop: tuple[float, float] | None = None
    stop_radius: float = 0.1
    max_time: float = 3600.0
    pings: int = 2
    key_cell: float = 0.2


@dataclass
class Trace:
    """What the controller records while it runs (filled in place)."""

    trajectory: list[tuple[int, float, float, float, int]] = field(default_factory=list)
    scan_ends: list[tuple[int, str]] = field(default_factory=list)
    positions: list[tuple[int, int]] = field(default_factory=list)
    overrides: int = 0
    blocked: int = 0
    reached_stop: bool = False
    timed_out: bool = False
    on_scan_end: Callable[[int], None] | None = None
    on_position: Callable[[int], None] | None = None


#: NN1's cone order (Table 1: vector 1 ahead, vector 2 left, vector 3 right).
NN1_ORDER = ("ahead", "left", "right")
#: Turn angle before the step for each direction, rad (ccw > 0).
TURN_OF = {"ahead": 0.0, "left": HALF_PI, "right": -HALF_PI, "back": math.pi}


def _pose_key(x, y, h, cell):
    return (round(2.0 * x / cell), round(2.0 * y / cell), round(h / HALF_PI) % 4)


def cone_inputs(grid, x, y, bearing, r, safety, n=4) -> np.ndarray:
    """NN1's inputs for one cone: the cone's occupancy probability on its arc.

    .. math:: e_i = P_O(\\delta = R, \\theta_i) = P_O(\\theta_i)
              = 1 - \\left(\\frac{2 \\theta_i}{\\omega}\\right)^2, \\qquad
              \\theta_i = -\\frac{\\omega}{2} + \\left(i + \\frac12\\right)
              \\frac{\\omega}{n}

    for an echo at R within the safety distance, and e_i = 0 when the
    (averaged) echo is absent or beyond it.  The arc is cut in ``n`` equal
    sectors, as :meth:`kit.grid.OccupancyGrid.arc_cells` cuts it (the same
    order, from the beam's right to its left); e_i is eq. (7) at the middle of
    sector i, where P_O(delta) of eq. (8) is 1.  Achour et al., eqs. (7)-(9)
    and sec. 5-1 ("the twelve probability values emanating from the ahead,
    right and left sensor cones"; "null inputs if there is no obstacle,
    positive inputs if there is probably an obstacle"; "all the inputs are set
    to zero if there is no reflected echo").

    The paper does not say whether NN1 reads this cone's values or the map's
    accumulated ones on the arc; the kit reads the cone's.  The map's arc
    cells are no good for it: a wall beside the robot's path lies in the
    probably-empty region of many earlier cones (the ahead cones that looked
    past it, see the README's map-quality notes), so its cells can hold
    v < 0 (as low as -0.99) while the side cone's echo comes from them at
    0.5 m, and NN1 would be told "free" by a wall within the safety distance.
    The cone's own values make the same spatial situation give the same
    vector (sec. 5-1), whatever the map believes.  They depend on ``n`` only
    (omega cancels): for n = 4, 7/16, 15/16, 15/16, 7/16.

    Parameters
    ----------
    grid : kit.grid.OccupancyGrid
        The map; only its aperture ``omega`` (rad) is read (the paper's
        30 deg for a grid without one).  The map is not changed.
    x, y : float, m
        Position of the sensor.
    bearing : float, rad
        World direction of the cone's axis.
    r : float or None, m
        The cone's (averaged) range; None when no echo came back.
    safety : float, m
        Echoes beyond this leave the way free (all zeros).
    n : int
        Number of arc inputs (NN1: 4).

    Returns
    -------
    e : ndarray, shape (n,), in [0, 1]
        All positive (each >= 7/16 for n = 4) or all zero.

    Examples
    --------
    >>> from kit.grid import OccupancyGrid
    >>> g = OccupancyGrid(20, 10, 0.2)
    >>> cone_inputs(g, 1.0, 1.0, 0.0, 0.5, 0.6).tolist()   # a wall 0.5 m ahead
    [0.4375, 0.9375, 0.9375, 0.4375]
    >>> cone_inputs(g, 1.0, 1.0, 0.0, 0.7, 0.6).tolist()   # beyond the safety
    [0.0, 0.0, 0.0, 0.0]
    >>> cone_inputs(g, 1.0, 1.0, 0.0, None, 0.6).tolist()  # no echo
    [0.0, 0.0, 0.0, 0.0]
    """
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be an int >= 1, got {n!r}")
    if r is None or not r <= safety:
        return np.zeros(n)
    omega = float(getattr(grid, "omega", _OMEGA))
    theta = -omega / 2 + (np.arange(n) + 0.5) * omega / n
    return np.asarray(eq.po_theta(theta, omega), dtype=float).reshape(n)


#: Aperture of a grid that does not give one (the paper's 30 deg), rad.
_OMEGA = math.radians(30.0)


def controller(
    rig: Rig,
    grid,
    nn1,
    choose_direction: Callable,
    plan: ScanPlan,
    *,
    place: Callable | None = None,
    trace: Trace | None = None,
) -> Generator[simpy.Event, object, Trace]:
    """Process: the paper's navigation and scanning loop on any :class:`Rig`.

    At each position: pan M2 to right, ahead and left (0, pi/2, pi; the sweep
    goes back and forth, right-to-left then left-to-right, as the paper's rod
    does), ``plan.pings`` pings per cone averaged (no-echo pings are left out of
    the average; no echo if none came back); integrate the three cones into
    ``grid``; NN1 on the 12 cone-arc inputs (:func:`cone_inputs`: 4 per cone,
    the cone's P_O on its arc, zero when the echo is absent or beyond
    ``plan.safety``) -> ``choose_direction`` -> move: ahead is one step,
    left/right a 90 deg turn then one step, back a 180 deg turn.

    The safety rule, a guard behind NN1: a cone whose averaged echo is within
    the safety distance is obstructed whatever NN1 says (the shipped NN1 never
    needs it: it calls every such cone obstructed), and a move the rig
    refuses (``move`` returns ``False``: the world would be entered) makes that
    direction obstructed; both are counted in ``trace.overrides`` /
    ``trace.blocked``.

    A scan is full when the robot comes back to a position and heading it had
    in this scan; then the next start of ``plan.scans`` begins, on the same
    map (``place`` sets the robot down there: the operator's job on a real
    rig).  The run ends after the last scan, when the base reaches
    ``plan.stop`` during the last scan (the paper stops its fourth scan of
    the cluttered room at (71, 16)), or after ``plan.max_time`` simulated
    seconds.

    Only the :class:`kit.rig.Rig` protocol is used, so a serial rig plugs in
    unchanged.
    """
    trace = trace if trace is not None else Trace()
    env = rig.env
    max_t = ticks(plan.max_time)
    yield from rig.tilt_to(0.0)
    sweep = ("right", "ahead", "left")
    nn_seen: dict[bytes, tuple[bool, bool, bool]] = {}
    for k, start in enumerate(plan.scans):
        if place is not None:
            yield from place(*start)
        seen: set = set()
        end = "max_time"
        while True:
            x, y, h = rig.pose()
            trace.trajectory.append((env.now, x, y, h, k))
            if (
                plan.stop is not None
                and k == len(plan.scans) - 1
                and math.hypot(x - plan.stop[0], y - plan.stop[1]) <= plan.stop_radius
            ):
                trace.reached_stop = True
                end = "stop"
                break
            key = _pose_key(x, y, h, plan.key_cell)
            if key in seen:
                end = "repeat"
                break
            if env.now >= max_t:
                trace.timed_out = True
                break
            seen.add(key)
            cones = {}
            for name in sweep:
                yield from rig.pan_to(PAN[name])
                rs = []
                bearing = h + PAN[name] - HALF_PI
                for _ in range(plan.pings):
                    reading = yield from rig.ping()
                    if reading.range is not None:
                        rs.append(reading.range)
                        bearing = reading.bearing
                cones[name] = (bearing, (sum(rs) / len(rs)) if rs else None)
            sweep = sweep[::-1]
            for name in ("right", "ahead", "left"):
                bearing, r = cones[name]
                grid.integrate(x, y, bearing, r)
            inputs = np.concatenate(
                [
                    cone_inputs(grid, x, y, *cones[name], plan.safety)
                    for name in NN1_ORDER
                ]
            )
            key = inputs.tobytes()
            nn_obstructed = nn_seen.get(key)
            if nn_obstructed is None:  # NN1 is deterministic: ask once per input
                nn_obstructed = _obstructed(nn1, inputs)
                if len(nn_seen) < 4096:
                    nn_seen[key] = nn_obstructed
            near = tuple(
                cones[name][1] is not None and cones[name][1] <= plan.safety
                for name in NN1_ORDER
            )
            obstructed = [a or b for a, b in zip(nn_obstructed, near, strict=True)]
            if obstructed != list(nn_obstructed):
                trace.overrides += 1
            trace.positions.append((env.now, len(trace.trajectory) - 1))
            if trace.on_position is not None:
                trace.on_position(k)
            while True:
                direction = choose_direction(tuple(bool(o) for o in obstructed))
                turn = TURN_OF[direction]
                if turn:
                    yield from rig.turn(turn)
                if direction == "back":
                    break
                moved = yield from rig.move(plan.step)
                if moved is not False:
                    break
                trace.blocked += 1
                # Face the way the robot was facing and mark that way obstructed.
                if turn:
                    yield from rig.turn(-turn)
                obstructed[NN1_ORDER.index(direction)] = True
        trace.scan_ends.append((env.now, end))
        if trace.on_scan_end is not None:
            trace.on_scan_end(k)
        if end in ("stop", "max_time"):
            break
    return trace


def _obstructed(nn1, inputs: np.ndarray) -> tuple[bool, bool, bool]:
    """NN1's answer (ahead, left, right obstructed) for 12 inputs."""
    x = np.asarray(inputs, dtype=float)[None, :]
    if hasattr(nn1, "predict"):
        y = np.asarray(nn1.predict(x)).reshape(-1)
    else:
        y = np.asarray(nn1(x)).reshape(-1)
    if y.dtype.kind == "f" and not np.all((y == 0) | (y == 1)):
        y = y > 0.5
    return tuple(bool(v) for v in y[:3])


# --- a whole run ------------------------------------------------------------------


@dataclass
class RunResult:
    """What :func:`run` returns.

    Attributes
    ----------
    scenario : kit.scenario.Scenario
    grid : kit.grid.OccupancyGrid
        The final map.
    classes : numpy.ndarray of int
        NN2's class of each cell (-3 .. 3, 0 unknown), shape of ``grid.p``.
    truth : numpy.ndarray
        The rasterised ground truth (``kit.metrics.rasterize``).
    trajectory : numpy.ndarray, shape (n, 5)
        ``t_us, x, y, heading, scan`` at each position (m, rad).
    events : EventLog
    readings : list of kit.rig.Reading
    metrics : dict
        The keys of ``metrics.json``.
    scan_metrics : list of dict
        ``evaluate`` after each scan.
    trace : Trace
    """

    scenario: object
    grid: object
    classes: np.ndarray
    truth: np.ndarray
    trajectory: np.ndarray
    events: EventLog
    readings: list
    metrics: dict
    scan_metrics: list
    trace: Trace


def make_env(realtime: float | None = None) -> simpy.Environment:
    """A SimPy environment in integer microseconds.

    ``realtime`` is SimPy's real-time factor, wall seconds per simulated
    second (1 is real time, 0.1 ten times faster); ``None`` runs as fast as
    possible.
    """
    if realtime is None:
        return simpy.Environment(initial_time=0)
    if not realtime > 0:
        raise ValueError("realtime must be > 0 (wall seconds per simulated second)")
    return simpy.rt.RealtimeEnvironment(
        initial_time=0, factor=float(realtime) / US, strict=False
    )


def sim_events(env: simpy.Environment) -> int:
    """Events SimPy has scheduled so far (its event-id counter)."""
    eid = getattr(env, "_eid", None)
    if eid is None:
        return -1
    # itertools.count's repr is "count(N)": read it without consuming an id.
    return int(repr(eid)[6:-1])


def plan_of(scenario) -> ScanPlan:
    """The :class:`ScanPlan` of a scenario's ``robot`` and ``sensor`` sections."""
    robot = scenario.robot
    scans = []
    for s in _param(robot, "scans"):
        start = _param(s, "start")
        scans.append((float(start[0]), float(start[1]), float(_param(s, "heading"))))
    stop = _param(robot, "stop")
    cell = float(_param(scenario.grid, "cell"))
    return ScanPlan(
        scans=scans,
        step=float(_param(robot, "step")),
        safety=float(_param(robot, "safety")),
        stop=None if stop is None else (float(stop[0]), float(stop[1])),
        stop_radius=0.5 * cell,
        max_time=float(_param(robot, "max_time")),
        pings=int(scenario.sensor.pings),
        key_cell=cell,
    )


def run(
    scenario,
    *,
    seed: int | None = None,
    realtime: float | None = None,
    progress: Callable[[dict], None] | None = None,
    rig: Callable[[simpy.Environment, ScanPlan], object] | None = None,
) -> RunResult:
    """Simulate a scenario: the rig, NN1's navigation, the map, NN2's classes.

    Parameters
    ----------
    scenario : kit.scenario.Scenario or str or Path
        A loaded scenario, or the path of a scenario file.
    seed : int, optional
        Seed of the run's random draws (default: the scenario's ``seed``).
        The same scenario and seed give identical maps, bit for bit.
    realtime : float, optional
        Pace the run with the wall clock: wall seconds per simulated second
        (SimPy's ``RealtimeEnvironment`` factor, ``strict=False``).
    progress : callable, optional
        Called with a dict (``scan`` 1-based, ``scans``, ``scan_done``,
        ``sim_time_s``, ``readings``) after each position and at the end of
        each scan (``scan_done`` True).
    rig : callable, optional
        ``rig(env, plan)`` makes the rig to drive instead of the simulated
        one (a :class:`kit.rig.Rig` with ``log``, ``readings`` and ``place``,
        such as :class:`kit.rig.serial.SerialRig`).  The caller closes a rig it
        made; ``run`` closes only the :class:`SimRig` it makes itself.

    Returns
    -------
    RunResult
    """
    from kit import __version__, nets
    from kit import metrics as km
    from kit.grid import OccupancyGrid

    if isinstance(scenario, str | Path):
        from kit import scenario as ks

        scenario = ks.load(scenario)
    wall0 = time.perf_counter()
    seed = int(scenario.seed if seed is None else seed)
    rng = np.random.default_rng(seed)
    plan = plan_of(scenario)
    g = scenario.grid
    cols, rows, cell = int(_param(g, "cols")), int(_param(g, "rows")), _param(g, "cell")
    grid = OccupancyGrid(cols, rows, float(cell), **dict(scenario.model))
    truth = km.rasterize(scenario.world, cols, rows, float(cell))
    env = make_env(realtime)
    own_rig = rig is None
    if own_rig:
        rig = SimRig(
            env,
            scenario.world,
            scenario.sensor,
            scenario.robot,
            pose=plan.scans[0],
            rng=rng,
            clearance=0.5 * float(cell),
        )
    else:
        rig = rig(env, plan)
    nn1 = nets.load_nn1()
    scan_metrics: list[dict] = []
    trace = Trace()

    def report(k, done=False):
        if progress is not None:
            progress(
                {
                    "scan": k + 1,
                    "scans": len(plan.scans),
                    "scan_done": done,
                    "sim_time_s": env.now / US,
                    "readings": len(rig.readings),
                }
            )

    def scan_end(k):
        scan_metrics.append(scores(km.evaluate(grid, truth)))
        report(k, done=True)

    trace.on_scan_end = scan_end
    trace.on_position = report
    proc = env.process(
        controller(
            rig,
            grid,
            nn1,
            nets.choose_direction,
            plan,
            place=rig.place,
            trace=trace,
        )
    )
    try:
        env.run(until=proc)
    finally:
        if own_rig:
            rig.close()
    n_sim_events = sim_events(env)
    sim_s = env.now / US
    nn2 = nets.load_nn2()
    classes = _nn2_classes(nn2, grid)
    wall_s = time.perf_counter() - wall0
    metrics = scores(km.evaluate(grid, truth))
    metrics.update(
        readings=len(rig.readings),
        events=len(rig.log),
        simpy_events=n_sim_events,
        scans=len(trace.scan_ends),
        scan_ends=[e for _, e in trace.scan_ends],
        positions=len(trace.positions),
        safety_overrides=trace.overrides,
        blocked_moves=trace.blocked,
        reached_stop=trace.reached_stop,
        timed_out=trace.timed_out,
        scan_coverage=[s["coverage"] for s in scan_metrics],
        scan_occupied_f1=[s["occupied_f1"] for s in scan_metrics],
        sim_time_s=sim_s,
        wall_time_s=wall_s,
        realtime_factor=(sim_s / wall_s) if wall_s > 0 else math.inf,
        seed=seed,
        kit_version=__version__,
    )
    traj = np.array(trace.trajectory, dtype=float).reshape(-1, 5)
    return RunResult(
        scenario=scenario,
        grid=grid,
        classes=classes,
        truth=truth,
        trajectory=traj,
        events=rig.log,
        readings=rig.readings,
        metrics=metrics,
        scan_metrics=scan_metrics,
        trace=trace,
    )


def _nn2_classes(nn2, grid) -> np.ndarray:
    """NN2's class of every cell; unknown (never updated) cells stay 0."""
    v = np.asarray(grid.v, dtype=float)
    if hasattr(nn2, "classify"):
        c = np.asarray(nn2.classify(v.ravel()))
    else:
        c = np.asarray(nn2.predict(v.reshape(-1, 1)))
    c = c.reshape(v.shape).astype(np.int8)
    state = np.asarray(getattr(grid, "state", v))
    known = (v != 0) if state is v else (v != 0) | (state != 0)
    return np.where(known, c, 0).astype(np.int8)


#: ``kit.metrics.evaluate``'s keys -> ``metrics.json``'s.
SCORE_KEYS = {
    "coverage": "coverage",
    "precision": "occupied_precision",
    "recall": "occupied_recall",
    "f1": "occupied_f1",
    "free_accuracy": "free_accuracy",
    "murphy": "murphy_score",
    "cross_entropy": "cross_entropy",
}


def scores(m: dict) -> dict:
    """``kit.metrics.evaluate``'s scores under ``metrics.json``'s names.

    ``precision``, ``recall``, ``f1`` become ``occupied_precision``,
    ``occupied_recall``, ``occupied_f1``; ``murphy`` becomes ``murphy_score``;
    the counts get a ``truth_`` prefix; values are plain Python numbers.

    Examples
    --------
    >>> scores({"coverage": 1.0, "f1": 0.5, "murphy": 2.0, "cells": 3.0})
    {'coverage': 1.0, 'occupied_f1': 0.5, 'murphy_score': 2.0, 'truth_cells': 3.0}
    """
    out = {SCORE_KEYS[k]: _plain(m[k]) for k in SCORE_KEYS if k in m}
    for k, v in m.items():
        if k not in SCORE_KEYS:
            out[f"truth_{k}"] = _plain(v)
    return out


def _plain(v):
    """NumPy scalars to plain Python for JSON."""
    if isinstance(v, np.generic):
        return v.item()
    return v
