"""The controller: the paper's navigation and scanning loop on any rig (sec. 5).

At each position the controller reads three cones (right, ahead, left), fuses
them into the grid, asks NN1 which ways are obstructed (its inputs:
:func:`nn1_inputs`) and moves the way :func:`kit.nets.choose_direction`
favours.  It uses only the :class:`kit.rig.Rig` protocol, so the simulated rig
(:class:`kit.rig.simulated.SimRig`) and a serial one plug in unchanged.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import simpy
from numpy.typing import ArrayLike, NDArray

from kit import equations as eq
from kit.cells import sector_middles
from kit.nets import DIRECTIONS
from kit.rig import Rig, Step, ticks
from kit.rig.events import HALF_PI, PAN
from kit.scenario.fields import si_default

if TYPE_CHECKING:
    from kit.grid import OccupancyGrid

__all__ = [
    "ScanPlan",
    "Trace",
    "Decision",
    "controller",
    "cone_inputs",
    "nn1_inputs",
    "NN1_INPUTS",
    "NAVIGATORS",
    "threshold_rule",
    "NN1_ORDER",
    "TURN_OF",
]

#: NN1's readings of a cone (the ``robot.nn1_inputs`` option, :func:`nn1_inputs`).
NN1_INPUTS = ("map", "cone", "pings", "constant")
#: Who decides which ways are obstructed (the ``robot.navigator`` option).
NAVIGATORS = ("nn1", "threshold")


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
    nn1_inputs : {"map", "cone", "pings", "constant"}
        What NN1 reads on each cone's arc (:func:`nn1_inputs`).
    navigator : {"nn1", "threshold"}
        NN1 decides, or the rule "any input > 0" per direction (an ablation).
    """

    scans: Sequence[tuple[float, float, float]]
    step: float
    safety: float
    stop: tuple[float, float] | None = None
    stop_radius: float = 0.1
    max_time: float = float(si_default("robot.max_time"))
    pings: int = int(si_default("sensor.pings"))
    key_cell: float = 0.2
    nn1_inputs: str = str(si_default("robot.nn1_inputs"))
    navigator: str = str(si_default("robot.navigator"))


#: One boolean per direction of :data:`NN1_ORDER` (ahead, left, right).
Three = tuple[bool, bool, bool]


@runtime_checkable
class Navigator(Protocol):
    """NN1 as the controller uses it: ``predict`` (n, 12) inputs -> (n, 3)."""

    def predict(self, X: NDArray[np.float64]) -> ArrayLike:
        """Obstructed (ahead, left, right) for each row of 12 arc inputs."""
        ...


@dataclass
class Decision:
    """One of NN1's decisions: where, on what, and what NN1 and the rule said.

    Attributes
    ----------
    x, y : float, m
        Position of the sensor.
    bearings : tuple of 3 float, rad
        World bearings of the ahead, left and right cones' axes.
    inputs : ndarray, shape (12,)
        NN1's inputs (ahead, left, right arcs).
    nn1 : tuple of 3 bool
        NN1's answer (obstructed ahead, left, right).
    threshold : tuple of 3 bool
        The rule "any input > 0" on the same inputs.
    """

    x: float
    y: float
    bearings: tuple[float, float, float]
    inputs: NDArray[np.float64]
    nn1: Three
    threshold: Three


@dataclass
class Trace:
    """What the controller records while it runs (filled in place).

    ``collisions`` counts the moves the rig refused (the base would have run
    into a surface: a bumper the paper's robot does not have); ``blocked`` is
    its old name, kept as an alias.
    """

    trajectory: list[tuple[int, float, float, float, int]] = field(default_factory=list)
    scan_ends: list[tuple[int, str]] = field(default_factory=list)
    positions: list[tuple[int, int]] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    overrides: int = 0
    collisions: int = 0
    reached_stop: bool = False
    timed_out: bool = False
    on_scan_end: Callable[[int], None] | None = None
    on_position: Callable[[int], None] | None = None

    @property
    def blocked(self) -> int:
        """The old name of :attr:`collisions`."""
        return self.collisions


#: NN1's cone order (Table 1: vector 1 ahead, vector 2 left, vector 3 right).
#: NN1's three outputs, in order (Table 1): the nets define them.
NN1_ORDER = DIRECTIONS
#: Turn angle before the step for each direction, rad (ccw > 0).
TURN_OF = {"ahead": 0.0, "left": HALF_PI, "right": -HALF_PI, "back": math.pi}


def _pose_key(x: float, y: float, h: float, cell: float) -> tuple[int, int, int]:
    return (round(2.0 * x / cell), round(2.0 * y / cell), round(h / HALF_PI) % 4)


def cone_inputs(
    grid: OccupancyGrid,
    x: float,
    y: float,
    bearing: float,
    r: float | None,
    safety: float,
    n: int = 4,
) -> NDArray[np.float64]:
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
        The map; only its aperture ``omega`` (rad) is read.  The map is not
        changed.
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
    return _arc_profile(grid.omega, n).copy()


def nn1_inputs(
    grid: OccupancyGrid,
    x: float,
    y: float,
    bearing: float,
    r: float | None,
    safety: float,
    reading: str = "map",
    n: int = 4,
    pings: Sequence[float | None] | None = None,
) -> NDArray[np.float64]:
    """NN1's inputs for one cone, as the ``robot.nn1_inputs`` option reads them.

    Zero when the (averaged) echo is absent or beyond ``safety``, as the
    paper has it ("all the inputs are set to zero if there is no reflected
    echo"); otherwise, on the ``n`` cells of the cone's arc
    (:meth:`kit.grid.OccupancyGrid.arc_cells`, Fig 8's grey cells):

    - ``"map"`` (the paper's reading, sec. 5-1: "the cells contents"): the
      cells' fused occupancy certainty after this position's readings, read
      from the map, its occupied part only,

      .. math:: e_i = \\max(v_i, 0), \\qquad v_i = 2 p_i - 1;

    - ``"cone"``: the cone's own P_O on its arc (eq. 9 at the middle of
      sector i, as :func:`cone_inputs`) scaled by how well the cone's pings
      agree with their average R: eq. (8) at each ping's range r_j, zero for
      a ping without an echo, averaged over the m pings,

      .. math:: e_i = P_O(\\theta_i) \\, \\frac{1}{m} \\sum_j P_O(\\delta = r_j);

    - ``"pings"`` (the default): each ping read as its own probability
      profile (sec. 1: "the reading is a probability that the area is empty
      or occupied"; sec. 3-3: the readings of a position are averaged "to
      enhance the occupancy and emptiness certainties"), eq. (7) on the
      cells of that ping's arc, with P_O(delta) of eq. (8) at each cell's
      centre (sec. 8: a cell's content "depends on its own position within
      the sensor cone") and P_O(theta) of eq. (9) at its sector's middle;
      a ping without an echo, or with its echo beyond ``safety``, counts 0;
      averaged over the m pings,

      .. math:: e_i = \\frac{1}{m} \\sum_{j: r_j \\le s} P_O(\\theta_i) \\,
                P_O(\\delta = d_{ij}; R = r_j),

      d_ij the distance from the sensor to the centre of cell i of ping j's
      arc.  The gate is per ping, so a wall at the safety distance that one
      ping of two reads within it is seen (docs/PAPER.md, 4.4);
    - ``"constant"``: eq. (7) on the arc itself, :func:`cone_inputs` (7/16,
      15/16, 15/16, 7/16 for n = 4, whatever the echo: NN1 then sees three
      booleans).

    Parameters
    ----------
    grid : kit.grid.OccupancyGrid
        The map, already updated with this position's readings (not changed).
    x, y : float, m
        Position of the sensor.
    bearing : float, rad
        World direction of the cone's axis.
    r : float or None, m
        The cone's averaged range; None when no echo came back.
    safety : float, m
    reading : {"map", "cone", "pings", "constant"}
    n : int
    pings : sequence of (float or None), optional
        The cone's pings' ranges, m (``"cone"``, ``"pings"``; default: one
        ping at ``r``).

    Returns
    -------
    e : ndarray, shape (n,), in [0, 1]

    Examples
    --------
    >>> from kit.grid import OccupancyGrid
    >>> g = OccupancyGrid(20, 10, 0.2)
    >>> g.integrate(0.3, 1.0, 0.0, 1.0)                  # a wall 1 m ahead
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 1.0, 1.2, "map").round(3).tolist()
    [0.769, 0.769, 0.769, 0.769]
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 1.0, 1.2, "cone", pings=[1.0, None]).tolist()
    [0.21875, 0.46875, 0.46875, 0.21875]
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 0.97, 1.2, "pings", pings=[0.97, None]).round(3)
    array([0.212, 0.454, 0.454, 0.212])
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 1.0, 0.9, "map").tolist()  # beyond the safety
    [0.0, 0.0, 0.0, 0.0]
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 0.95, 0.9, "cone", pings=[0.9, 1.0]).tolist()
    [0.0, 0.0, 0.0, 0.0]
    >>> nn1_inputs(g, 0.3, 1.0, 0.0, 0.95, 0.9, "pings", pings=[0.9, 1.0]).round(3)
    array([0.171, 0.366, 0.366, 0.171])
    """
    if reading == "constant":
        return cone_inputs(grid, x, y, bearing, r, safety, n)
    if reading not in NN1_INPUTS:
        raise ValueError(f"reading must be one of {NN1_INPUTS}, got {reading!r}")
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be an int >= 1, got {n!r}")
    if reading == "pings":
        return _ping_inputs(grid, x, y, bearing, r, safety, n, pings)
    if r is None or not r <= safety:
        return np.zeros(n)
    rows, cols = grid.arc_cells(x, y, bearing, r, n)
    if reading == "map":
        return np.maximum(np.asarray(grid.v)[rows, cols], 0.0)
    rs = [r] if pings is None else list(pings)
    if not rs:
        raise ValueError("pings must hold at least one range (or None)")
    eps = grid.eps  # one cell side unless the model sets it
    echoed = np.array([q for q in rs if q is not None], dtype=float)
    agree = float(np.sum(eq.po_delta(echoed, r, eps))) / len(rs)  # eq. (8)
    return cone_inputs(grid, x, y, bearing, r, safety, n) * agree


def _ping_inputs(
    grid: OccupancyGrid,
    x: float,
    y: float,
    bearing: float,
    r: float | None,
    safety: float,
    n: int,
    pings: Sequence[float | None] | None,
) -> NDArray[np.float64]:
    """The ``"pings"`` reading of :func:`nn1_inputs`: each ping's eq. (7) on
    its arc's cells, gated by the safety distance ping by ping, averaged."""
    rs = [r] if pings is None else list(pings)
    if not rs:
        raise ValueError("pings must hold at least one range (or None)")
    near = [q for q in rs if q is not None and q <= safety]
    out = np.zeros(n)
    if not near:  # (most cones: nothing within the safety distance)
        return out
    eps = grid.eps
    po_theta = _arc_profile(grid.omega, n)  # eq. (9)
    for q in near:
        rows, cols = grid.arc_cells(x, y, bearing, q, n)
        cx, cy = grid.g2w(cols, rows)
        d = np.hypot(np.asarray(cx) - x, np.asarray(cy) - y)
        # Eq. (8) without its checks: arc_cells took q > 0, the grid eps > 0.
        out += po_theta * eq._po_delta(d, q, eps)
    return out / len(rs)


@functools.lru_cache(maxsize=64)
def _arc_profile(omega: float, n: int) -> NDArray[np.float64]:
    """Eq. (9) at the middles of the ``n`` sectors of an arc, as
    :meth:`kit.grid.OccupancyGrid.arc_cells` cuts it (read-only: the same for
    every reading of a grid, so computed once)."""
    profile = np.asarray(eq.po_theta(sector_middles(omega, n), omega), dtype=float)
    profile.flags.writeable = False
    return profile


def controller(
    rig: Rig,
    grid: OccupancyGrid,
    nn1: Navigator | Callable[[NDArray[np.float64]], ArrayLike],
    choose_direction: Callable[[Three], str],
    plan: ScanPlan,
    *,
    place: Callable[[float, float, float], Step] | None = None,
    trace: Trace | None = None,
) -> Generator[simpy.Event, object, Trace]:
    """Process: the paper's navigation and scanning loop on any :class:`Rig`.

    At each position: pan M2 to right, ahead and left (0, pi/2, pi; the sweep
    goes back and forth, right-to-left then left-to-right, as the paper's rod
    does), ``plan.pings`` pings per cone averaged (no-echo pings are left out of
    the average; no echo if none came back); integrate the three cones into
    ``grid``; NN1 on the 12 cone-arc inputs (:func:`nn1_inputs`, as
    ``plan.nn1_inputs`` reads them: 4 per cone, zero when the echo is absent
    or beyond ``plan.safety``) -> ``choose_direction`` -> move: ahead is one step,
    left/right a 90 deg turn then one step, back a 180 deg turn.

    The safety rule, a guard behind NN1: a cone whose averaged echo is within
    the safety distance is obstructed whatever NN1 says, and a move the rig
    refuses (``move`` returns ``False``: the base would run into a surface, a
    collision) makes that direction obstructed; both are counted in
    ``trace.overrides`` / ``trace.collisions``.  Every decision is kept in
    ``trace.decisions`` (:class:`Decision`: NN1's inputs, its answer and the
    rule "any input > 0" on them), for :func:`kit.metrics.nn1_scores`;
    ``plan.navigator`` says which of the two steers.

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
    nn_seen: dict[bytes, Three] = {}
    for k, start in enumerate(plan.scans):
        if place is not None:
            yield from place(*start)
        seen: set[tuple[int, int, int]] = set()
        end = "max_time"
        while True:
            x, y, h = rig.pose()
            now = int(env.now)  # integer ticks (kit.rig.US per second)
            trace.trajectory.append((now, x, y, h, k))
            # The way from the last position of this scan (model.free_footprint).
            last = trace.trajectory[-2] if len(trace.trajectory) > 1 else None
            grid.visit(*(last[1:3] if last and last[4] == k else (x, y)), x, y)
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
            if now >= max_t:
                trace.timed_out = True
                break
            seen.add(key)
            cones: dict[str, tuple[float, float | None]] = {}
            pinged: dict[str, list[float | None]] = {}
            for name in sweep:
                yield from rig.pan_to(PAN[name])
                rs: list[float] = []
                bearing = h + PAN[name] - HALF_PI
                for _ in range(plan.pings):
                    reading = yield from rig.ping()
                    if reading.range is not None:
                        rs.append(reading.range)
                        bearing = reading.bearing
                cones[name] = (bearing, (sum(rs) / len(rs)) if rs else None)
                pinged[name] = [*rs, *[None] * (plan.pings - len(rs))]
            sweep = sweep[::-1]
            for name in ("right", "ahead", "left"):
                bearing, r = cones[name]
                grid.integrate(x, y, bearing, r)
            inputs = np.concatenate(
                [
                    nn1_inputs(
                        grid,
                        x,
                        y,
                        *cones[name],
                        plan.safety,
                        plan.nn1_inputs,
                        pings=pinged[name],
                    )
                    for name in NN1_ORDER
                ]
            )
            inputs_key = inputs.tobytes()
            nn_answer = nn_seen.get(inputs_key)
            if nn_answer is None:  # NN1 is deterministic: ask once per input
                nn_answer = _obstructed(nn1, inputs)
                if len(nn_seen) < 4096:
                    nn_seen[inputs_key] = nn_answer
            rule = threshold_rule(inputs)
            ahead, left, right = (cones[name] for name in NN1_ORDER)
            trace.decisions.append(
                Decision(x, y, (ahead[0], left[0], right[0]), inputs, nn_answer, rule)
            )
            nn_obstructed = nn_answer if plan.navigator == "nn1" else rule
            near = [r is not None and r <= plan.safety for _, r in (ahead, left, right)]
            obstructed = [a or b for a, b in zip(nn_obstructed, near, strict=True)]
            if obstructed != list(nn_obstructed):
                trace.overrides += 1
            trace.positions.append((now, len(trace.trajectory) - 1))
            if trace.on_position is not None:
                trace.on_position(k)
            while True:
                a, b, c = (bool(o) for o in obstructed)
                direction = choose_direction((a, b, c))
                turn = TURN_OF[direction]
                if turn:
                    yield from rig.turn(turn)
                if direction == "back":
                    break
                moved = yield from rig.move(plan.step)
                if moved is not False:
                    break
                trace.collisions += 1
                # Face the way the robot was facing and mark that way obstructed.
                if turn:
                    yield from rig.turn(-turn)
                obstructed[NN1_ORDER.index(direction)] = True
        trace.scan_ends.append((int(env.now), end))
        if trace.on_scan_end is not None:
            trace.on_scan_end(k)
        if end in ("stop", "max_time"):
            break
    return trace


def threshold_rule(inputs: ArrayLike) -> Three:
    """The rule "any input > 0" per direction: NN1's baseline and ablation.

    Examples
    --------
    >>> threshold_rule([0, 0, 0, 0.01] + [0] * 4 + [0.5] * 4)
    (True, False, True)
    """
    e = np.asarray(inputs, dtype=float).reshape(3, -1)
    a, b, c = np.any(e > 0, axis=1).tolist()  # Python bools
    return (a, b, c)


def _obstructed(
    nn1: Navigator | Callable[[NDArray[np.float64]], ArrayLike],
    inputs: NDArray[np.float64],
) -> Three:
    """NN1's answer (ahead, left, right obstructed) for 12 inputs."""
    x = np.asarray(inputs, dtype=float)[None, :]
    if isinstance(nn1, Navigator):
        y = np.asarray(nn1.predict(x)).reshape(-1)
    else:
        y = np.asarray(nn1(x)).reshape(-1)
    if y.dtype.kind == "f" and not np.all((y == 0) | (y == 1)):
        y = y > 0.5
    a, b, c = (bool(v) for v in y[:3])
    return (a, b, c)
