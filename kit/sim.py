"""A whole run: a scenario's world, rig, controller, map and nets (sec. 2-8).

:func:`run` puts the pieces together for a scenario and returns a
:class:`RunResult` (grid, NN2's classes, trajectory, event log, readings,
metrics); ``kit run`` writes it to disk.  The pieces live in their own modules:

- :mod:`kit.rig.simulated`: the simulated rig on SimPy (ping clock, emission
  and echo, pan and tilt steppers, base);
- :mod:`kit.controller`: the paper's navigation and scanning loop on any rig;
- :mod:`kit.rig.events`: the event log and the rig's vocabulary.

Their main names are re-exported here (``kit.sim.SimRig``, ``kit.sim.controller``,
...), as the lessons and older scripts use them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import simpy
import simpy.rt
from numpy.typing import ArrayLike, NDArray

from kit.controller import (
    NN1_ORDER,
    TURN_OF,
    Decision,
    ScanPlan,
    Trace,
    _pose_key,
    cone_inputs,
    controller,
)
from kit.geometry import path_clear
from kit.rig import US, Reading, Rig, Step, robot_of
from kit.rig.events import (
    BLOCKED,
    BURST,
    ECHO,
    EMIT,
    EVENT_KINDS,
    HALF_PI,
    MOVE,
    PAN,
    PAN_STEP,
    PLACE,
    SILENCE,
    TILT_STEP,
    TURN,
    EventLog,
)
from kit.rig.simulated import SimRig, Stepper

if TYPE_CHECKING:
    from kit.grid import OccupancyGrid
    from kit.scenario import Scenario

__all__ = [
    "EVENT_KINDS",
    "EventLog",
    "Stepper",
    "SimRig",
    "controller",
    "cone_inputs",
    "ScanPlan",
    "RunResult",
    "run",
    "HALF_PI",
    "PAN",
    "scores",
    "result_of",
    "nn1_metrics",
    "plan_of",
    "make_env",
    "RunRig",
    "RigFactory",
    # event codes and names used by the report and tests
    "BLOCKED",
    "BURST",
    "ECHO",
    "EMIT",
    "MOVE",
    "NN1_ORDER",
    "PAN_STEP",
    "PLACE",
    "SILENCE",
    "TILT_STEP",
    "TURN",
    "TURN_OF",
    "Trace",
    "_pose_key",
    "path_clear",
]


# --- a whole run ------------------------------------------------------------------


class RunRig(Rig, Protocol):
    """The rig :func:`run` drives: a :class:`kit.rig.Rig` that keeps its event
    log and its readings and that the operator can set down (``place``), as
    :class:`SimRig` and :class:`kit.rig.serial.SerialRig` do."""

    log: EventLog
    readings: list[Reading]

    def place(self, x: float, y: float, heading: float) -> Step:
        """Set the robot down at ``(x, y, heading)``, m and rad."""
        ...


#: ``factory(env, plan)``: makes the rig :func:`run` drives instead of a
#: :class:`SimRig` (``kit.cli.rig.run_rig``'s serial rig).
RigFactory = Callable[[simpy.Environment, ScanPlan], RunRig]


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
    scan_maps : list of dict
        The map after each scan: ``p``, ``state`` and NN2's ``classes``
        (copies taken when the scan ends), for the figures of each scan.
    """

    scenario: Scenario
    grid: OccupancyGrid
    classes: np.ndarray
    truth: np.ndarray
    trajectory: np.ndarray
    events: EventLog
    readings: list[Reading]
    metrics: dict[str, Any]
    scan_metrics: list[dict[str, Any]]
    trace: Trace
    scan_maps: list[dict[str, np.ndarray]] = field(default_factory=list)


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


def plan_of(scenario: Scenario) -> ScanPlan:
    """The :class:`ScanPlan` of a scenario's ``robot`` and ``sensor`` sections."""
    robot = scenario.robot
    robot_of(robot, "plan_of")  # a kit.scenario.Robot, never a mapping
    scans = [
        (float(s.start[0]), float(s.start[1]), float(s.heading)) for s in robot.scans
    ]
    stop = robot.stop
    cell = float(scenario.grid.cell)
    return ScanPlan(
        scans=scans,
        step=float(robot.step),
        safety=float(robot.safety),
        stop=None if stop is None else (float(stop[0]), float(stop[1])),
        stop_radius=0.5 * cell,
        max_time=float(robot.max_time),
        pings=int(scenario.sensor.pings),
        key_cell=cell,
        nn1_inputs=str(robot.nn1_inputs),
        navigator=str(robot.navigator),
    )


def run(
    scenario: Scenario | str | Path,
    *,
    seed: int | None = None,
    realtime: float | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    rig: RigFactory | None = None,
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
    rig : RigFactory, optional
        ``rig(env, plan)`` makes the rig to drive instead of the simulated
        one (a :class:`RunRig`: a :class:`kit.rig.Rig` with ``log``,
        ``readings`` and ``place``, such as :class:`kit.rig.serial.SerialRig`).
        The caller closes a rig it made; ``run`` closes only the
        :class:`SimRig` it makes itself.

    Returns
    -------
    RunResult
    """
    from kit import metrics as km
    from kit import nets
    from kit.grid import OccupancyGrid

    if isinstance(scenario, str | Path):
        from kit import scenario as ks

        scenario = ks.load(scenario)
    wall0 = time.perf_counter()
    seed = int(scenario.seed if seed is None else seed)
    rng = np.random.default_rng(seed)
    plan = plan_of(scenario)
    g = scenario.grid
    cols, rows, cell = int(g.cols), int(g.rows), g.cell
    grid = OccupancyGrid(cols, rows, float(cell), **dict(scenario.model))
    truth = km.rasterize(scenario.world, cols, rows, float(cell))
    env = make_env(realtime)
    own_rig = rig is None
    driven: RunRig
    if rig is None:
        driven = SimRig(
            env,
            scenario.world,
            scenario.sensor,
            scenario.robot,
            pose=plan.scans[0],
            rng=rng,
            clearance=0.5 * float(cell),
        )
    else:
        driven = rig(env, plan)
    nn1 = nets.load_nn1()
    nn2 = nets.load_nn2()
    scan_metrics: list[dict] = []
    scan_maps: list[dict] = []
    trace = Trace()

    def report(k: int, done: bool = False) -> None:
        if progress is not None:
            progress(
                {
                    "scan": k + 1,
                    "scans": len(plan.scans),
                    "scan_done": done,
                    "sim_time_s": env.now / US,
                    "readings": len(driven.readings),
                }
            )

    def scan_end(k: int) -> None:
        scan_metrics.append(scores(km.evaluate(grid, truth)))
        scan_maps.append(
            dict(
                p=grid.p.copy(),
                state=grid.state.copy(),
                classes=_nn2_classes(nn2, grid),
            )
        )
        report(k, done=True)

    trace.on_scan_end = scan_end
    trace.on_position = report
    proc = env.process(
        controller(
            driven,
            grid,
            nn1,
            nets.choose_direction,
            plan,
            place=driven.place,
            trace=trace,
        )
    )
    try:
        env.run(until=proc)
    finally:
        if own_rig:
            driven.close()
    n_sim_events = sim_events(env)
    sim_s = env.now / US
    traj = np.array(trace.trajectory, dtype=float).reshape(-1, 5)
    result = result_of(
        scenario,
        grid,
        trajectory=traj,
        events=driven.log,
        readings=driven.readings,
        trace=trace,
        scan_metrics=scan_metrics,
        truth=truth,
        scan_maps=scan_maps,
    )
    wall_s = time.perf_counter() - wall0
    result.metrics.update(
        events=len(driven.log),
        simpy_events=n_sim_events,
        sim_time_s=sim_s,
        wall_time_s=wall_s,
        realtime_factor=(sim_s / wall_s) if wall_s > 0 else math.inf,
        seed=seed,
    )
    return result


def result_of(
    scenario: Scenario,
    grid: OccupancyGrid,
    *,
    trajectory: ArrayLike,
    events: EventLog,
    readings: list[Reading],
    trace: Trace | None = None,
    scan_metrics: Iterable[dict[str, Any]] = (),
    truth: np.ndarray | None = None,
    positions: int | None = None,
    scan_maps: Iterable[dict[str, np.ndarray]] = (),
) -> RunResult:
    """The :class:`RunResult` of a map and its run: the one path of ``kit run``
    and ``kit replay``.

    NN2 classifies the map's cells, :func:`kit.metrics.evaluate` scores it
    against the rasterised truth (:func:`scores` names the keys), and the
    trace's counts are added: ``scans``, ``scan_ends``, ``positions``,
    ``safety_overrides``, ``collisions`` (moves refused because the base
    would have run into a surface; ``blocked_moves`` is its old name, kept
    for one release), ``reached_stop``, ``timed_out``, ``scan_coverage`` and
    ``scan_occupied_f1``, ``path_occupied`` (cells the robot's centre passed
    through that the map ends calling occupied), and ``nn1``
    (:func:`kit.metrics.nn1_scores` of the trace's decisions against the
    world's truth, :func:`kit.metrics.obstructed`).  The caller adds what
    only it knows (times, seed, event counts).

    Parameters
    ----------
    scenario : kit.scenario.Scenario
    grid : kit.grid.OccupancyGrid
    trajectory : ndarray, shape (n, 5)
        ``t_us, x, y, heading, scan`` at each position.
    events : EventLog
    readings : list of kit.rig.Reading
    trace : Trace, optional
        What the controller recorded (a replay has none: empty counts).
    scan_metrics : list of dict
        ``scores`` after each scan.
    truth : ndarray, optional
        The rasterised truth, if already made.
    positions : int, optional
        Number of positions, when there is no trace.
    scan_maps : list of dict, optional
        The map after each scan (:attr:`RunResult.scan_maps`).

    Returns
    -------
    RunResult
    """
    from kit import __version__, nets
    from kit import metrics as km

    trace = trace if trace is not None else Trace()
    g = scenario.grid
    cols, rows = int(g.cols), int(g.rows)
    cell = float(g.cell)
    if truth is None:
        truth = km.rasterize(scenario.world, cols, rows, cell)
    classes = _nn2_classes(nets.load_nn2(), grid)
    traj = np.asarray(trajectory, dtype=float).reshape(-1, 5)
    metrics_of_scans = list(scan_metrics)
    on_path = km.path_cells(traj, cols, rows, cell)
    metrics = scores(km.evaluate(grid, truth))
    n_scans = len(trace.scan_ends) if trace.scan_ends else 1
    metrics.update(
        readings=len(readings),
        events=len(events),
        scans=n_scans,
        scan_ends=[e for _, e in trace.scan_ends],
        positions=len(trace.positions) if positions is None else int(positions),
        safety_overrides=trace.overrides,
        collisions=trace.collisions,
        blocked_moves=trace.collisions,
        state_flips=int(grid.flips.sum()),
        cells_flipped=int(np.count_nonzero(grid.flips)),
        reached_stop=trace.reached_stop,
        timed_out=trace.timed_out,
        scan_coverage=[s["coverage"] for s in metrics_of_scans],
        scan_occupied_f1=[s["occupied_f1"] for s in metrics_of_scans],
        path_cells=int(on_path.sum()),
        path_occupied=int((on_path & (np.asarray(grid.state) == 1)).sum()),
        nn1=nn1_metrics(scenario, trace.decisions),
        kit_version=__version__,
    )
    return RunResult(
        scenario=scenario,
        grid=grid,
        classes=classes,
        truth=truth,
        trajectory=traj,
        events=events,
        readings=readings,
        metrics=metrics,
        scan_metrics=metrics_of_scans,
        trace=trace,
        scan_maps=list(scan_maps),
    )


#: Positions whose nearby surfaces :func:`nn1_metrics` finds in one NumPy pass.
_NEAR_BLOCK = 256


def nn1_metrics(scenario: Scenario, decisions: Sequence[Decision]) -> dict[str, Any]:
    """:func:`kit.metrics.nn1_scores` of NN1's decisions against the world.

    The truth at each decision is :func:`kit.metrics.obstructed` across the
    sensor's fan (``sensor.fov``, ``sensor.rays``) within ``robot.safety``.
    """
    from kit import metrics as km

    sensor, robot = scenario.sensor, scenario.robot
    safety, fov, rays = float(robot.safety), float(sensor.fov), int(sensor.rays)
    seg: NDArray[np.float64] = (
        np.asarray(scenario.world.segments(), dtype=float)
        if decisions
        else np.empty((0, 2, 2))
    )
    # The surfaces within the safety distance of every position at once; a
    # run decides again at the poses of its earlier scans: the truth of a
    # pose is the world's, computed once.
    points = [(d.x, d.y) for d in decisions]
    near = [
        row
        for i in range(0, len(points), _NEAR_BLOCK)
        for row in km.surfaces_near(seg, points[i : i + _NEAR_BLOCK], safety)
    ]
    truth_of: dict[tuple[float, float, tuple[float, ...]], NDArray[np.bool_]] = {}
    truth = []
    for d, near_d in zip(decisions, near, strict=True):
        key = (d.x, d.y, tuple(d.bearings))
        if key not in truth_of:
            truth_of[key] = km.obstructed(
                scenario.world, d.x, d.y, d.bearings, safety, fov, rays, seg, near_d
            )
        truth.append(truth_of[key])
    out = km.nn1_scores(
        [d.inputs for d in decisions],
        [d.nn1 for d in decisions],
        [d.threshold for d in decisions],
        truth,
    )
    return {k: _plain(v) for k, v in out.items()}


def _nn2_classes(nn2: Any, grid: OccupancyGrid) -> np.ndarray:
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
    "strict_precision": "strict_occupied_precision",
    "strict_recall": "strict_occupied_recall",
    "strict_f1": "strict_occupied_f1",
    "free_accuracy": "free_accuracy",
    "murphy": "murphy_score",
    "cross_entropy": "cross_entropy",
}


def scores(m: Mapping[str, Any]) -> dict[str, Any]:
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


def _plain(v: Any) -> Any:
    """NumPy scalars to plain Python for JSON."""
    if isinstance(v, np.generic):
        return v.item()
    return v
