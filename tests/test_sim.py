"""The SimPy process model, in SimPy's own style: processes append env.now to a log."""

from __future__ import annotations

import math

import numpy as np
import pytest
import simpy

from kit import geometry, sim
from kit.rig import US, Rig, ticks
from kit.scenario import Robot
from kit.sensor import Sensor


class BoxWorld:
    """A stand-in world: an empty rectangular room, one ray along the beam axis."""

    def __init__(self, w=4.0, h=3.0, noise=0.0):
        self.w, self.h, self.noise = w, h, noise

    def echo(self, x, y, bearing, tilt=0.0, rng=None):
        c, s = math.cos(bearing), math.sin(bearing)
        ts = []
        if c > 1e-12:
            ts.append((self.w - x) / c)
        if c < -1e-12:
            ts.append(-x / c)
        if s > 1e-12:
            ts.append((self.h - y) / s)
        if s < -1e-12:
            ts.append(-y / s)
        r = min(ts)
        if self.noise and rng is not None:
            r += rng.normal(0.0, self.noise)
        return r

    def segments(self):
        w, h = self.w, self.h
        return np.array(
            [[[0, 0], [w, 0]], [[w, 0], [w, h]], [[w, h], [0, h]], [[0, h], [0, 0]]],
            dtype=float,
        )


ROBOT = Robot(
    speed=0.2,
    turn_time=1.0,
    pan_step=math.radians(1.8),
    pan_rate=200.0,
    tilt_step=math.radians(1.8),
    tilt_rate=200.0,
)


def make_rig(world=None, pose=(1.0, 1.5, 0.0), **kw):
    env = simpy.Environment()
    rig = sim.SimRig(env, world or BoxWorld(), Sensor(), ROBOT, pose=pose, **kw)
    return env, rig


def ping_once(rig):
    """One ping of a fresh rig: the time its process ends, and the reading."""
    env = rig.env
    log = []

    def proc(env):
        reading = yield from rig.ping()
        log.append((env.now, reading))

    env.process(proc(env))
    env.run(until=ticks(1.0))
    return log[0]


def test_simrig_is_a_rig():
    _, rig = make_rig()
    assert isinstance(rig, Rig)


def test_echo_arrives_at_its_time_of_flight():
    env, rig = make_rig()
    log = []

    def proc(env):
        yield from rig.pan_to(sim.PAN["ahead"])  # heading 0: the wall 3 m away
        reading = yield from rig.ping()
        log.append(("done", env.now, reading))

    env.process(proc(env))
    env.run(until=ticks(1.0))
    (_, t_done, reading) = log[0]
    s = rig.sensor
    r = 3.0
    events = rig.log.arrays()
    t_emit = events["t"][events["kind"] == sim.EMIT][0]
    t_echo = events["t"][events["kind"] == sim.ECHO][0]
    assert t_echo - t_emit == ticks(2 * r / s.c)
    assert t_done == t_echo
    assert reading.t == t_emit
    # The emission waits for the ping clock's tick.
    assert t_emit % ticks(s.period) == 0
    assert reading.counts == s.counts(r)
    assert abs(reading.range - r) < s.resolution
    # The burst ends 1.5 ms after the emission.
    t_burst = events["t"][events["kind"] == sim.BURST][0]
    assert t_burst - t_emit == ticks(1.5e-3)


def test_no_echo_waits_for_range_max():
    class Silent(BoxWorld):
        def echo(self, *a, **k):
            return None

    _, rig = make_rig(Silent())
    t, reading = ping_once(rig)
    assert reading.range is None and reading.counts is None
    assert t - reading.t == ticks(2 * rig.sensor.range_max / rig.sensor.c)
    assert rig.log.count("silence") == 1


def test_pan_of_90_degrees_takes_its_steps_and_time():
    env, rig = make_rig()
    log = []

    def proc(env):
        t0 = env.now
        steps = yield from rig.pan_to(math.pi / 2)
        log.append((steps, env.now - t0, rig.pan.angle))
        steps = yield from rig.pan_to(0.0)
        log.append((steps, env.now - t0, rig.pan.angle))

    env.process(proc(env))
    env.run(until=ticks(2.0))
    assert log[0] == (50, 50 * ticks(1 / 200), pytest.approx(math.pi / 2))
    assert log[1] == (50, 100 * ticks(1 / 200), 0.0)
    steps = rig.log.arrays()
    pan_t = steps["t"][steps["kind"] == sim.PAN_STEP]
    assert len(pan_t) == 100
    assert np.all(np.diff(pan_t) == ticks(1 / 200))


@pytest.mark.parametrize("pan_rate", [5.0, 10.0, 20.0, 200.0, 333.0])
def test_a_pan_then_a_ping_as_with_a_stepper_process_of_its_own(pan_rate):
    # SimRig drives its steppers inside the caller's process; the pings after
    # a pan come at the same ticks, and the log is the same row for row, as
    # when the stepper ran as a process of its own (the old SimRig), also when
    # the last step ends on one of the ping clock's ticks.  The order decides
    # there when the clock timed that tick after the last step's timeout was
    # set (steps as slow as the clock's period or slower: 5 and 10 steps/s).
    robot = Robot(**{**ROBOT.__dict__, "pan_rate": pan_rate})

    def scan(own_process):
        env = simpy.Environment()
        rig = sim.SimRig(env, BoxWorld(), Sensor(), robot, pose=(1.0, 1.5, 0.0))

        def pan(angle):
            if own_process:
                if rig.pan.steps_to(angle):
                    yield env.process(rig.pan.run(angle))
            else:
                yield from rig.pan_to(angle)

        def proc(env):
            # The first pan starts on a tick (t = 0): its last step ends on one.
            for angle in (math.pi / 2, math.pi, math.pi / 2, 0.0, math.pi):
                yield from pan(angle)
                for _ in range(2):
                    yield from rig.ping()
            yield from rig.move(0.2)  # ends on a tick: a pan from there
            yield from pan(0.0)
            yield from rig.ping()

        env.process(proc(env))
        env.run(until=ticks(200.0))
        return rig.log.rows, [r.t for r in rig.readings]

    old, new = scan(True), scan(False)
    assert len(new[1]) == 11
    assert new == old


def test_tilt_stepper_moves_one_step_per_event():
    env, rig = make_rig()
    log = []

    def proc(env):
        yield from rig.tilt_to(math.radians(9.0))
        log.append(env.now)

    env.process(proc(env))
    env.run(until=ticks(1.0))
    assert log == [5 * ticks(1 / 200)]
    assert rig.log.count("tilt") == 5


def test_move_and_turn_take_their_time():
    env, rig = make_rig()
    log = []

    def proc(env):
        yield from rig.move(0.2)
        log.append((env.now, rig.pose()))
        yield from rig.turn(math.pi / 2)
        log.append((env.now, rig.pose()))
        yield from rig.turn(math.pi)
        log.append((env.now, rig.pose()))

    env.process(proc(env))
    env.run(until=ticks(10.0))
    assert log[0][0] == ticks(1.0)
    assert log[0][1] == pytest.approx((1.2, 1.5, 0.0))
    assert log[1][0] == ticks(2.0)
    assert log[1][1][2] == math.pi / 2
    assert log[2][0] == ticks(4.0)
    assert log[2][1][2] == 3 * math.pi / 2


def test_move_into_a_wall_is_refused():
    env, rig = make_rig(pose=(3.75, 1.5, 0.0), clearance=0.1)
    log = []

    def proc(env):
        moved = yield from rig.move(0.2)
        log.append((moved, env.now, rig.pose()))

    env.process(proc(env))
    env.run(until=ticks(5.0))
    assert log == [(False, 0, (3.75, 1.5, 0.0))]
    assert rig.log.count("blocked") == 1


# --- the controller, on stand-ins for the grid and nets -------------------------


class StandInGrid:
    """Records integrations; arc cells are the one cell at the echo."""

    def __init__(self, cols=20, rows=15, cell=0.2):
        self.cell = self.eps = cell  # the band half-width: one cell, as the grid's
        self.omega = math.radians(30)
        self.v = np.zeros((rows, cols))
        self.calls = []

    def integrate(self, x, y, bearing, r):
        self.calls.append((x, y, bearing, r))
        if r is not None:
            c = int((x + r * math.cos(bearing)) / self.cell)
            w = int((y + r * math.sin(bearing)) / self.cell)
            rows, cols = self.v.shape
            self.v[min(max(w, 0), rows - 1), min(max(c, 0), cols - 1)] = 0.8

    def g2w(self, cols, rows):
        return (np.asarray(cols) + 0.5) * self.cell, (
            np.asarray(rows) + 0.5
        ) * self.cell

    def visit(self, x0, y0, x1, y1):
        """The grid's free footprint, off here."""

    def arc_cells(self, x, y, bearing, r, n=4):
        c = int((x + r * math.cos(bearing)) / self.cell)
        w = int((y + r * math.sin(bearing)) / self.cell)
        rows, cols = self.v.shape
        w, c = min(max(w, 0), rows - 1), min(max(c, 0), cols - 1)
        return np.full(n, w), np.full(n, c)


def nn1_standin(x):
    """Obstructed when any of a cone's four inputs is positive."""
    x = np.asarray(x).reshape(3, 4)
    return (x > 0).any(axis=1).astype(float)


def choose(obstructed):
    for name, o in zip(("ahead", "left", "right"), obstructed, strict=True):
        if not o:
            return name
    return "back"


def run_controller(world, plan, pose, **kw):
    env, rig = make_rig(world, pose=pose, **kw)
    grid = StandInGrid()
    proc = env.process(
        sim.controller(rig, grid, nn1_standin, choose, plan, place=rig.place)
    )
    env.run(until=proc)
    return env, rig, grid, proc.value


PLAN = dict(step=0.2, safety=0.6, max_time=3600.0, pings=2, key_cell=0.2)


def test_two_pings_per_cone_averaged():
    plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **{**PLAN, "step": 0})
    env, rig, grid, trace = run_controller(BoxWorld(noise=0.01), plan, plan.scans[0])
    # One position scanned (then the robot is back where it was: a repeat).
    assert len(trace.positions) == 1
    assert len(rig.readings) == 6
    pans = [r.pan for r in rig.readings]
    assert pans == pytest.approx([0, 0, math.pi / 2, math.pi / 2, math.pi, math.pi])
    assert len(grid.calls) == 3
    right = grid.calls[0][3]
    assert right == pytest.approx(
        (rig.readings[0].range + rig.readings[1].range) / 2, abs=1e-12
    )


def test_loop_detection_ends_a_scan():
    plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **PLAN)
    env, rig, grid, trace = run_controller(BoxWorld(), plan, plan.scans[0])
    assert [e for _, e in trace.scan_ends] == ["repeat"]
    traj = trace.trajectory
    last = sim._pose_key(*traj[-1][1:4], plan.key_cell)
    earlier = [sim._pose_key(*p[1:4], plan.key_cell) for p in traj[:-1]]
    assert last in earlier
    # The robot went round: it turned at least four times, and never hit a wall.
    assert rig.log.count("turn") >= 4
    assert rig.log.count("blocked") == 0
    assert env.now < ticks(plan.max_time)


def test_next_scan_starts_at_its_start():
    starts = [(1.1, 1.5, 0.0), (2.0, 1.0, math.pi / 2)]
    plan = sim.ScanPlan(scans=starts, **PLAN)
    env, rig, grid, trace = run_controller(BoxWorld(), plan, starts[0])
    assert [e for _, e in trace.scan_ends] == ["repeat", "repeat"]
    second = [p for p in trace.trajectory if p[4] == 1]
    assert second[0][1:4] == (2.0, 1.0, math.pi / 2)


def test_the_stop_point_ends_the_run():
    """The stop point ends the last scan (it is passed by the earlier ones)."""
    starts = [(1.1, 1.5, 0.0), (1.1, 1.5, 0.0)]
    plan = sim.ScanPlan(scans=starts, stop=(2.1, 1.5), stop_radius=0.1, **PLAN)
    env, rig, grid, trace = run_controller(BoxWorld(), plan, starts[0])
    assert trace.reached_stop
    assert [e for _, e in trace.scan_ends] == ["repeat", "stop"]
    x, y = trace.trajectory[-1][1:3]
    assert math.hypot(x - 2.1, y - 1.5) <= 0.1
    first = [p for p in trace.trajectory if p[4] == 0]
    assert any(math.hypot(p[1] - 2.1, p[2] - 1.5) <= 0.1 for p in first)
    # In the last scan the robot moved straight from the start to the stop.
    names = rig.log.names()
    last_place = len(names) - 1 - names[::-1].index("place")
    assert names[last_place:].count("move") == 5


def test_max_time_guards_a_robot_that_never_repeats():
    plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **{**PLAN, "max_time": 5.0})
    env, rig, grid, trace = run_controller(BoxWorld(), plan, plan.scans[0])
    assert trace.timed_out
    assert [e for _, e in trace.scan_ends] == ["max_time"]
    # It stops at the first position after max_time.
    assert ticks(5.0) <= env.now < ticks(5.0) + ticks(10.0)


def test_safety_rule_overrides_a_wrong_nn1():
    """A net that never sees anything must still not drive into the wall."""
    plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **{**PLAN, "max_time": 120.0})
    env, rig = make_rig(BoxWorld(), pose=plan.scans[0])
    grid = StandInGrid()

    def blind(x):
        return np.zeros(3)

    proc = env.process(sim.controller(rig, grid, blind, choose, plan))
    env.run(until=proc)
    trace = proc.value
    assert trace.overrides > 0
    x, y, _ = rig.pose()
    assert 0.1 <= x <= 3.9 and 0.1 <= y <= 2.9


def test_same_seed_same_readings_bit_for_bit():
    def once(seed):
        plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **PLAN)
        env, rig, grid, trace = run_controller(
            BoxWorld(noise=0.01), plan, plan.scans[0], rng=np.random.default_rng(seed)
        )
        return grid.v.copy(), [r.range for r in rig.readings], rig.log.arrays()

    a, b, c = once(3), once(3), once(4)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert all(np.array_equal(a[2][k], b[2][k], equal_nan=True) for k in a[2])
    assert a[1] != c[1]


def test_realtime_environment_paces_the_run():
    env = sim.make_env(realtime=0.05)  # 20 times faster than the wall clock
    assert isinstance(env, simpy.rt.RealtimeEnvironment)
    rig = sim.SimRig(env, BoxWorld(), Sensor(), ROBOT, pose=(1.0, 1.5, 0.0))

    def proc(env):
        yield from rig.move(0.2)  # 1 s simulated

    import time

    t0 = time.perf_counter()
    env.run(until=env.process(proc(env)))
    wall = time.perf_counter() - t0
    assert env.now == US
    assert wall >= 0.04


def test_event_log_csv():
    env, rig = make_rig()

    def proc(env):
        yield from rig.ping()

    env.process(proc(env))
    env.run(until=ticks(0.5))
    lines = rig.log.csv_lines()
    assert lines[0] == "t_us,t_s,event,a,b"
    assert [ln.split(",")[2] for ln in lines[1:]] == ["emit", "burst", "echo"]


def test_counter_matches_the_sensor_bit_for_bit():
    _, rig = make_rig()
    s = rig.sensor
    for r in np.random.default_rng(0).uniform(s.range_min, s.range_max, 500):
        n, d, tof = rig.counter(float(r))
        assert n == s.counts(float(r))
        assert d == s.range_of(n)
        assert tof == 2 * float(r) / s.c


def test_collision_test_small_and_large_agree():
    """The plain-Python and NumPy collision tests give the same answers."""
    rng = np.random.default_rng(5)
    segs = rng.uniform(0, 4, size=(40, 2, 2))
    big = geometry.Walls(segs)
    assert big.n > geometry._SMALL
    blocked = 0
    for _ in range(300):
        p = rng.uniform(0, 4, 2)
        q = p + rng.normal(0, 0.3, 2)
        # A path is clear of all the surfaces iff it is clear of each one.
        each = all(geometry.Walls(segs[i : i + 1]).clear(p, q, 0.1) for i in range(40))
        assert big.clear(p, q, 0.1) == each
        assert geometry.Walls(segs[:8]).clear(p, q, 0.1) == all(
            geometry.Walls(segs[i : i + 1]).clear(p, q, 0.1) for i in range(8)
        )
        blocked += not each
    assert 0 < blocked < 300


def test_an_echo_during_the_burst_is_logged_before_its_end():
    class Near(BoxWorld):
        def echo(self, *a, **k):
            return 0.1  # 0.58 ms there and back, inside the 1.5 ms burst

    _, rig = make_rig(Near())
    t, reading = ping_once(rig)
    assert rig.log.names() == ["emit", "echo", "burst"]
    ev = rig.log.arrays()
    assert list(ev["t"] - reading.t) == [
        0,
        ticks(2 * 0.1 / rig.sensor.c),
        ticks(1.5e-3),
    ]
    assert t - reading.t == ticks(1.5e-3)
    assert reading.range == pytest.approx(0.1, abs=0.01)


class ProtocolOnly:
    """Exposes exactly the Rig protocol of a rig, nothing else."""

    def __init__(self, rig):
        self.env = rig.env
        for name in ("pose", "pan_to", "tilt_to", "ping", "move", "turn", "close"):
            setattr(self, name, getattr(rig, name))


def test_controller_uses_only_the_rig_protocol():
    plan = sim.ScanPlan(scans=[(1.1, 1.5, 0.0)], **PLAN)
    env, rig = make_rig(BoxWorld(), pose=plan.scans[0])
    only = ProtocolOnly(rig)
    assert isinstance(only, Rig)
    grid = StandInGrid()
    proc = env.process(sim.controller(only, grid, nn1_standin, choose, plan))
    env.run(until=proc)
    assert [e for _, e in proc.value.scan_ends] == ["repeat"]
    assert len(rig.readings) == 6 * len(proc.value.positions)


def test_cone_inputs_see_a_near_echo_on_a_map_that_believes_its_arc_empty():
    """Within the safety distance the four inputs are the cone's P_O, whatever v."""
    from kit import equations as eq
    from kit.grid import OccupancyGrid
    from kit.nets import load_nn1

    g = OccupancyGrid(20, 15, 0.2, omega=math.radians(20), eps=0.3)
    x, y, r = 1.1, 1.5, 0.5
    # Earlier cones that looked past the arc (echoes 3 m away) empty its cells.
    for dy in (-0.1, 0.0, 0.1):
        for _ in range(5):
            g.integrate(x - 0.4, y + dy, 0.0, 3.0)
    g.integrate(x, y, 0.0, r)  # this cone's echo
    rows, cols = g.arc_cells(x, y, 0.0, r)
    assert np.all(g.v[rows, cols] < 0)  # the map calls the arc empty
    before = g.p.copy()
    e = sim.cone_inputs(g, x, y, 0.0, r, 0.6)
    theta = -g.omega / 2 + (np.arange(4) + 0.5) * g.omega / 4
    assert e.tolist() == [7 / 16, 15 / 16, 15 / 16, 7 / 16]
    np.testing.assert_allclose(e, eq.p_occupied(r, theta, r, g.eps, g.omega))
    assert np.array_equal(g.p, before)  # reading the inputs leaves the map
    # NN1 calls that cone obstructed, in each of its three places.
    X = np.zeros((3, 12))
    for k in range(3):
        X[k, 4 * k : 4 * k + 4] = e
    assert load_nn1().predict(X).tolist() == np.eye(3, dtype=bool).tolist()


@pytest.mark.parametrize("r", [None, 0.61, 3.0, math.nan])
def test_cone_inputs_are_zero_without_an_echo_within_the_safety_distance(r):
    from kit.grid import OccupancyGrid

    g = OccupancyGrid(20, 15, 0.2)
    g.integrate(1.0, 1.0, 0.0, 0.61 if r is None or math.isnan(r) else r)
    assert sim.cone_inputs(g, 1.0, 1.0, 0.0, r, 0.6).tolist() == [0.0] * 4
    assert sim.cone_inputs(g, 1.0, 1.0, 0.0, 0.6, 0.6).min() > 0  # at the safety


def test_cone_inputs_spread_across_the_arc_for_any_n():
    from kit.grid import OccupancyGrid

    g = OccupancyGrid(20, 15, 0.2)
    for n in (1, 2, 4, 7):
        e = sim.cone_inputs(g, 1.0, 1.0, 0.3, 0.4, 0.6, n=n)
        u = 2 * (np.arange(n) + 0.5) / n - 1  # sector middles, in units of omega/2
        np.testing.assert_allclose(e, 1 - u**2)
        assert e.shape == (n,) and np.all(e > 0)
    with pytest.raises(ValueError, match="n must be"):
        sim.cone_inputs(g, 1.0, 1.0, 0.3, 0.4, 0.6, n=0)


def test_shipped_nn1_steers_without_the_safety_rule():
    """In the tiny room NN1 calls every cone with an echo within safety obstructed.

    Reading the map's arc cells instead (emptied there by earlier cones), the
    safety rule had to overrule NN1 at 3 of the 63 positions.
    """
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scenarios" / "tiny_room.yaml"
    result = sim.run(path)
    safety = result.scenario.robot.safety
    near = [rd for rd in result.readings if rd.range is not None and rd.range <= safety]
    assert result.metrics["positions"] > 10 and len(near) > 10  # work to do
    assert result.metrics["safety_overrides"] == 0
