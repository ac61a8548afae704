"""The simulated rig: :class:`kit.rig.Rig` on SimPy and a world (sec. 2-3, 5).

The paper's rig is a small robot carrying one ultrasonic range finder on two
stepper motors: M2 pans the sensor (0, pi/2, pi = right, ahead, left), M1 tilts
it.  The PC fires the transmitter on a 100 ms emission-reception period, the
burst lasts 1.5 ms, and a counter clocked at T = 2x/c (eq. 1) counts from the
emission to the first echo, so that the range is d = c T N / 2 (eqs. 2-3).

This module models that rig as SimPy processes, each a plain generator on a
:class:`simpy.Environment` whose time ``env.now`` counts integer microseconds
(:data:`kit.rig.US` per second; integer ticks never drift by float rounding):

- the *ping clock* (:meth:`SimRig._clock`), one tick per ``sensor.period``;
- the *emission* (:meth:`SimRig.ping`, in the pinging process): the
  transmitter's burst (``sensor.burst``) and the echo, which arrives one time
  of flight after the emission; the counter's N is computed (eqs. 1-3), not
  counted one event per pulse;
- the *pan stepper* M2 and the *tilt stepper* M1 (:class:`Stepper`), steps of
  ``robot.pan_step`` rad at ``robot.pan_rate`` steps/s, each logged at its
  time (two events per turn: the steps are computed, not one event each);
- the *robot base* (:meth:`SimRig.move`, :meth:`SimRig.turn`): one move of
  ``robot.step`` at ``robot.speed``, 90 deg turns in ``robot.turn_time``.

The controller that drives it (or a serial rig) is :mod:`kit.controller`;
:func:`kit.sim.run` puts a whole run together.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

import numpy as np
import simpy

from kit.geometry import Walls
from kit.rig import US, Reading, RobotParams, robot_of, ticks
from kit.rig import events as ev
from kit.rig.events import HALF_PI, EventLog, snap_heading
from kit.scenario.objects import Robot
from kit.sensor import Sensor

if TYPE_CHECKING:
    from kit.world import World

__all__ = ["Stepper", "SimRig", "US"]


class Stepper:
    """A stepper motor (M1 or M2): steps of ``step`` rad at ``rate`` steps/s.

    Its position is kept as an integer number of steps from angle 0, so a long
    run never drifts.  :meth:`run` is the motor's process: a plain generator
    that waits ``1 / rate`` s per step and logs each step at its time.

    Parameters
    ----------
    env : simpy.Environment
    step : float, rad
        Step angle (1.8 deg for a 200-step motor).
    rate : float, steps/s
    log : EventLog
    kind : int
        :data:`~kit.rig.events.PAN_STEP` or :data:`~kit.rig.events.TILT_STEP`,
        for the log.
    """

    def __init__(
        self, env: simpy.Environment, step: float, rate: float, log: EventLog, kind: int
    ) -> None:
        if not step > 0 or not rate > 0:
            raise ValueError("a stepper needs step > 0 rad and rate > 0 steps/s")
        self.env = env
        self.step = float(step)
        self.dt = ticks(1.0 / rate)
        self.log = log
        self.kind = kind
        self.index = 0
        # The angles after each step of a run from index i0 by n steps, by
        # (i0, n): a scan repeats the same few runs (right, ahead, left).
        self._runs: dict[tuple[int, int], list[float]] = {}

    @property
    def angle(self) -> float:
        """Current angle, rad."""
        return self.index * self.step

    def steps_to(self, angle: float) -> int:
        """Signed number of steps from here to the step nearest ``angle``."""
        return int(round(angle / self.step)) - self.index

    def run(self, angle: float) -> Generator[simpy.Event, object, int]:
        """Process: step to the step nearest ``angle``; returns the steps made.

        The steps follow one another every ``dt`` ticks and nothing else can
        act on the motor meanwhile, so the process waits once for all but the
        last step and once for the last: the last step ends at the same tick,
        scheduled at the same tick, as with one timeout per step, so SimPy
        orders it against the ping clock in the same way (whenever ``dt``
        differs from the clock's period; the log is then the same row for
        row).  Each step is logged at its own time.
        """
        n = self.steps_to(angle)
        if n == 0:
            return 0
        d = 1 if n > 0 else -1
        dt = self.dt
        t0 = self.env.now
        if abs(n) > 1:
            yield self.env.timeout(dt * (abs(n) - 1))
        yield self.env.timeout(dt)
        i0 = self.index
        angles = self._runs.get((i0, n))
        if angles is None:
            angles = [(i0 + k * d) * self.step for k in range(1, abs(n) + 1)]
            if len(self._runs) < 64:
                self._runs[(i0, n)] = angles
        # Step k (1, 2, ...) at t0 + k dt, at its angle.
        times = itertools.count(t0 + dt, dt)
        kinds, nans = itertools.repeat(self.kind), itertools.repeat(math.nan)
        self.log.rows.extend(zip(times, kinds, angles, nans, strict=False))
        self.index = i0 + n
        return abs(n)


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
    robot : kit.scenario.Robot, optional
        ``speed`` m/s, ``turn_time`` s per 90 deg, ``pan_step``/``tilt_step``
        rad, ``pan_rate``/``tilt_rate`` steps/s (a scenario's ``robot``;
        default ``Robot()``, the table's defaults).  Anything else, a dict
        included, is a TypeError: a misspelt key would silently be a default.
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
        world: World,
        sensor: Sensor | None = None,
        robot: RobotParams | None = None,
        *,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        rng: np.random.Generator | None = None,
        clearance: float = 0.1,
        log: EventLog | None = None,
    ) -> None:
        self.env = env
        self.world = world
        self.sensor = sensor if sensor is not None else Sensor()
        robot = Robot() if robot is None else robot_of(robot, "SimRig")
        self.speed = float(robot.speed)
        self.turn_time = float(robot.turn_time)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.clearance = float(clearance)
        self.log = log if log is not None else EventLog()
        self.readings: list[Reading] = []
        self.pan = Stepper(env, robot.pan_step, robot.pan_rate, self.log, ev.PAN_STEP)
        self.tilt = Stepper(
            env, robot.tilt_step, robot.tilt_rate, self.log, ev.TILT_STEP
        )
        self._x, self._y = float(pose[0]), float(pose[1])
        self._h = snap_heading(float(pose[2]))
        s = self.sensor
        self._period = ticks(s.period)
        self._burst_t = ticks(s.burst)
        self._listen = ticks(2.0 * s.range_max / s.c)
        # The counter (eqs. 1-3) is the sensor's; c is kept for the TOF.
        self._c = float(s.c)
        self._quantise = s.quantise
        self._n_max = int(s.counts(s.range_max))
        self._walls: Walls | None = None
        try:
            self._walls = Walls(world.segments())
        except (AttributeError, NotImplementedError):  # a world with no walls
            pass
        self._tick: simpy.Event = env.event()
        # Until when the process driving the rig moves or turns (ticks),
        # and when the clock wakes next: see _clock.
        self._busy_until = self._wake = int(env.now)
        self._skipping = False
        self._clock_proc = env.process(self._clock())

    # --- processes -----------------------------------------------------------

    def _clock(self) -> Generator[simpy.Event, object, None]:
        """Process: the ping clock, one tick per emission-reception period.

        A tick nobody waits for (the robot is moving, turning or panning) is
        not triggered: the same untriggered event stands for the next tick,
        and the order of every other event is the same.  While the process
        driving the rig moves or turns until ``_busy_until``, it cannot
        ping: the clock sleeps from one tick to the last tick before then in
        one timeout, and from there it times the next tick as it always does
        (scheduled one period ahead, at that tick), so SimPy orders that tick
        against the end of the move as before (a turn of a stepper inside
        that process likewise, :meth:`_drive`).  A ping from another process
        meanwhile wakes the clock (:meth:`ping`), which then ticks on the
        same period.
        """
        env = self.env
        period = self._period
        origin = int(env.now)
        wait = period
        while True:
            self._wake, self._skipping = int(env.now) + wait, wait > period
            try:
                yield env.timeout(wait)
            except simpy.Interrupt:  # a ping while the clock skipped ticks
                wait = period - (int(env.now) - origin) % period
                continue
            if self._tick.callbacks:
                tick, self._tick = self._tick, env.event()
                tick.succeed(env.now)
            # The ticks before the last one ahead of _busy_until wait for nobody.
            wait = period * max((self._busy_until - int(env.now) - 1) // period, 1)

    def counter(self, r: float) -> tuple[int, float, float]:
        """The counter for a true range ``r`` m: ``(N, d, TOF)``.

        TOF = 2r/c; N = floor(TOF / T) with T = 2x/c the counter's period
        (eq. 1); d = c T N / 2 (eqs. 2-3): N and d are
        :meth:`kit.sensor.Sensor.quantise`'s.  Achour et al., eqs. (1)-(3).

        Examples
        --------
        >>> import simpy
        >>> rig = SimRig(simpy.Environment(), world=None)
        >>> n, d, tof = rig.counter(2.5)
        >>> n, round(d, 4), round(tof * 1e3, 3)
        (250, 2.5, 14.568)
        """
        n, d = self._quantise(r)
        return n, d, 2.0 * r / self._c

    # --- the Rig protocol ------------------------------------------------------

    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._h)

    def pan_to(self, angle: float) -> Generator[simpy.Event, Any, int]:
        """Turn M2 to ``angle`` rad (:meth:`Stepper.run`); returns the steps made."""
        return (yield from self._drive(self.pan, angle))

    def tilt_to(self, angle: float) -> Generator[simpy.Event, Any, int]:
        """Turn M1 to ``angle`` rad (:meth:`Stepper.run`); returns the steps made."""
        return (yield from self._drive(self.tilt, angle))

    def _drive(self, motor: Stepper, angle: float) -> Generator[simpy.Event, Any, int]:
        """Run ``motor`` to ``angle`` inside the caller's process.

        The caller resumes when a process of the motor's own would have
        ended: that process's end is one more event at the motor's last
        tick, after the events already due then (the ping clock's among
        them), as the timeout of 0 is.
        """
        n = abs(motor.steps_to(angle))
        if n == 0:
            return 0
        # The caller cannot ping before the last step: the clock may sleep
        # through the turn as through a move (_clock).
        self._busy_until = int(self.env.now) + motor.dt * n
        steps = yield from motor.run(angle)
        yield self.env.timeout(0)
        return steps

    def ping(self) -> Generator[simpy.Event, object, Reading]:
        """Wait for the ping clock's next tick, emit, wait for the echo.

        Returns the :class:`kit.rig.Reading`.  The emission, with the
        counter's N (eqs. 1-3): the transmitter fires at ``t0`` (the tick)
        and its burst lasts ``sensor.burst`` (sec. 3-2: 1.5 ms; logged
        ``burst`` when it ends).  The echo arrives one time of flight
        ``2 r / c`` after ``t0``; the counter has then counted ``N = floor(TOF
        / T)`` pulses and the reading is ``d = c T N / 2``.  With no echo (or
        a range outside ``[range_min, range_max]``) the receiver gives up
        after the time of flight of ``range_max`` (logged ``silence``).
        Returns when both the burst and the echo (or silence) are over.
        """
        env = self.env
        if self._skipping and self._wake - self._period >= env.now:
            # Another process pings during a move: the clock ticks again.
            self._busy_until = int(env.now)
            self._clock_proc.interrupt()
        yield self._tick
        s = self.sensor
        rows = self.log.rows  # (EventLog.append's rows, appended to directly)
        t0 = env.now
        x, y, h = self._x, self._y, self._h
        pan, tilt = self.pan.angle, self.tilt.angle
        rows.append((t0, ev.EMIT, pan, tilt))
        r = self.world.echo(x, y, h + pan - HALF_PI, tilt, rng=self.rng)
        n = d = None
        if r is not None and s.range_min <= r <= s.range_max:
            n, d, tof = self.counter(r)
            if s.range_min <= d <= s.range_max:
                end, arrival = ticks(tof), (ev.ECHO, n, d)
            else:
                n = d = None
        if d is None:
            end, arrival = self._listen, (ev.SILENCE, self._n_max, math.nan)
        burst = self._burst_t
        # Nothing acts on the transducer until both are over: one wait, and
        # the burst's end and the arrival logged each at its own time.
        yield env.timeout(max(end, burst))
        if end > burst:
            rows.append((t0 + burst, ev.BURST, s.burst, math.nan))
            rows.append((t0 + end, *arrival))
        else:  # an echo from nearer than c * burst / 2 comes back during the burst
            rows.append((t0 + end, *arrival))
            rows.append((t0 + burst, ev.BURST, s.burst, math.nan))
        reading = Reading(int(t0), x, y, h, pan, tilt, n, d)  # t0: integer ticks
        self.readings.append(reading)
        return reading

    def move(self, distance: float) -> Generator[simpy.Event, object, bool]:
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
            self.log.append(self.env.now, ev.BLOCKED, distance, h)
            return False
        dt = ticks(abs(distance) / self.speed)
        self._busy_until = int(self.env.now) + dt  # no ping before (_clock)
        yield self.env.timeout(dt)
        self._x, self._y = nx, ny
        self.log.append(self.env.now, ev.MOVE, distance, h)
        return True

    def turn(self, angle: float) -> Generator[simpy.Event, object, bool]:
        """Turn the base in place by ``angle`` rad (90 deg in ``turn_time``)."""
        dt = ticks(self.turn_time * abs(angle) / HALF_PI)
        self._busy_until = int(self.env.now) + dt  # no ping before (_clock)
        yield self.env.timeout(dt)
        self._h = snap_heading(self._h + angle)
        self.log.append(self.env.now, ev.TURN, angle, self._h)
        return True

    def place(
        self, x: float, y: float, heading: float
    ) -> Generator[simpy.Event, object, None]:
        """The operator sets the robot down at ``(x, y, heading)`` (no time)."""
        self._x, self._y, self._h = float(x), float(y), snap_heading(heading)
        self.log.append(self.env.now, ev.PLACE, self._x, self._y)
        return
        yield  # a generator, like the other actions

    def close(self) -> None:
        """Nothing to release in a simulation."""
