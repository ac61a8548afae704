"""The occupancy grid: sonar cones projected on cells (sec. 6 and 7 of the paper).

A grid of ``rows`` x ``cols`` square cells of side ``cell`` metres covers the
floor; its origin is the room's lower-left corner and ``p[row, col]`` holds the
occupancy probability of the cell whose lower-left corner is
``(col * cell, row * cell)`` (row 0 at the bottom).  Each reading projects the
sonar pattern of sec. 4 (eqs. 4-9) on the cells of its cone, turns it into
p(M|o) (:func:`kit.equations.measurement_likelihood`), updates the cells with
the Bayes rule of eq. (13) and passes their certainty values through the
hysteresis comparator of Fig 12.  Every formula comes from
:mod:`kit.equations`; this module applies them to the cells :mod:`kit.cells` finds.

**Which cells are in the cone (the kit's reading).**  A cell is represented
by its centre, at distance delta and angle theta from the sensor
(:mod:`kit.cells` finds the cells a cone reaches and their delta, theta).  A
reading updates exactly the cells whose centre gets some evidence from the
pattern, ``P_E(delta, theta) > 0`` or ``P_O(delta, theta) > 0``:
``|theta| < omega/2`` and ``R_min <= delta < R - eps`` (probably empty) or
``R - eps < delta < R + eps`` (probably occupied).  A centre where both
profiles vanish would get p(M|o) = 1/2, which leaves p unchanged; such a cell
is not touched, so its hysteresis state stays unknown until some evidence
reaches it.

**omega and eps: the kit's one choice.**  These defaults are the kit's and
the scenarios' (both come from the scenario format's table,
``kit.scenario.fields``, and the paper rooms do not override them):
``omega`` = 30 deg, the aperture of the 2-D projection that eqs. (4)-(9)
use ("about 30 deg", sec. 4; sec. 2's 20 deg and sec. 3-3's "20 to 25 deg"
are the sensor's own view, which the simulated sensor's ``fov`` of 25 deg
models); ``eps`` = one cell side (``eps=None``).
The paper gives no value of eps, the "mean sonar deviation error": its
readings differ by less than 5 cm (sec. 3-3), but with ``eps`` below half a
cell the occupied band, 2 eps wide, can fall between cell centres and the
arc would leave no trace, so the kit takes the smallest band that every arc
marks, one cell (0.19812 m on the paper's grid).

**Readings without an echo.**  ``r=None`` (or NaN, or a range above ``rmax``)
is a reading without an echo: the paper rejects it (``no_echo="skip"``, the
default); ``no_echo="clear"`` instead empties the cone up to ``rmax`` with the
probably-empty profile of eq. (5) taken with ``R - eps = rmax`` and no occupied
band.  Ranges up to ``rmin`` are rejected as in sec. 3-2.

**Two update rules.**  ``update="bayes"`` (or "paper"): eq. (13) then Fig 12's
hysteresis on v = 2p - 1.  ``update="logodds"``: the standard log-odds rule with
clamping, as OctoMap does it: ``l += logit(p(M|o))`` clamped to ``[logit(p_min),
logit(p_max)]`` (OctoMap's 0.12 and 0.97 by default), ``p = 1 / (1 + exp(-l))``
and the state is OctoMap's plain threshold: occupied when ``p > 1/2``.

**The hysteresis switched off.**  ``hysteresis=False`` (with the paper's
rule) replaces Fig 12's comparator by plain thresholding of v with its
single rising threshold: after each update a cell is occupied when
``v > t_o`` and empty otherwise, whatever its state before (the comparator
of :func:`kit.equations.hysteresis` applied as if every cell were unknown;
``t_e`` is not used).  With ``t_o=0, t_e=0`` it is the paper's "in theory" reading,
the sign of v (sec. 6).  The log-odds rule has no hysteresis either way.

**State flips.**  :attr:`~OccupancyGrid.flips` counts, per cell, the updates
that changed its state between empty and occupied (a cell's first update,
from unknown, is not a flip): what the comparator is there to hold down
("to discard several state changes due to bad reflections", sec. 6).

**Cost.**  A reading visits only the cells of its cone's bounding box
(:meth:`~OccupancyGrid.integrate`) or, row by row, of the interval where each
row of that box cuts the cone (:meth:`~OccupancyGrid.integrate_many`), so its
cost does not grow with the grid (:mod:`kit.cells`).  ``integrate_many``
computes the cones of many readings at once, then applies the updates in the
readings' order: all the cells' first updates together, then all their second
updates, and so on, which is the same arithmetic, in the same order for every
cell, as one reading at a time (``benchmarks/bench_grid.py`` measures both,
docs/benchmarks.md has figures).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit import equations as eq
from kit import gridfile
from kit.cells import Cells, Floats, Ints
from kit.errors import KitError
from kit.params import count as _count
from kit.params import flag as _flag
from kit.params import number as _number
from kit.scenario.fields import FIELD, si_default

__all__ = ["OccupancyGrid", "UPDATES", "NO_ECHO"]

_PAPER = {p: si_default(p) for p in FIELD}  # the table's defaults, SI units
#: Update rules (the ``update`` model parameter; "paper" is an old name of "bayes").
UPDATES = FIELD["model.update"].choices
#: Policies for readings without an echo (the ``no_echo`` model parameter).
NO_ECHO = FIELD["model.no_echo"].choices

#: Default beam width in the plane, rad (the paper: about 30 deg, sec. 4).
OMEGA = si_default("model.omega")

_CHUNK = 100_000  # bounding-box cells handled at once by integrate_many
#: Clamping bounds of the log-odds rule, as probabilities (OctoMap's defaults).
P_MIN, P_MAX = 0.12, 0.97


def _logit(p: float | Floats) -> Floats:
    return np.log(p) - np.log1p(-p)


class OccupancyGrid(Cells):
    """An occupancy grid updated by sonar readings (Achour et al., sec. 6-7).

    Parameters
    ----------
    cols, rows : int
        Size of the grid in cells (the paper's runs: 75 x 45).
    cell : float, m
        Side of a square cell (the paper: 0.65 ft = 0.19812 m).
    omega : float, rad
        Beam width in the plane, in (0, pi) (the paper: 30 deg).
    eps : float or None, m
        Mean sonar deviation error, the half-width of the occupied band
        (> 0; None: one cell side, see the module's notes).
    rmin, rmax : float, m
        Ranges outside ]rmin, rmax] are rejected (sec. 3-2: 9.45 mm, 8 m).
    k : float
        Confidence in the sensor model, in (0, 1), of
        :func:`kit.equations.measurement_likelihood`.
    update : {"bayes", "logodds"}
        Bayes rule of eq. (13) with Fig 12's hysteresis, or log-odds with
        clamping as OctoMap.
    no_echo : {"skip", "clear"}
        Readings without an echo are rejected, or clear the cone up to rmax.
    t_o, t_e : float
        Hysteresis thresholds on v, -1 <= t_e <= t_o <= 1 (the paper: 0.25,
        0.1).
    hysteresis : bool
        Fig 12's comparator (True), or plain thresholding of v at ``t_o``
        (False; see the module's notes).
    p_min, p_max : float
        Clamping bounds of the log-odds rule, as probabilities,
        0 < p_min < 1/2 < p_max < 1 (OctoMap: 0.12, 0.97).
    k_e : float or None
        Confidence in the probably-empty evidence, in (0, 1); None (the
        default) is ``k``: p(M|o) = 1/2 + (k P_O - k_e P_E) / 2.  A smaller
        k_e trusts an absent echo less than a present one (a specular wall
        at grazing incidence sends none back); not in the paper.
    free_footprint : bool
        :meth:`visit` empties the cells the robot's centre passes through
        (the usual remedy for arcs a far echo laid across a passage; not in
        the paper).  Off by default.

    Attributes
    ----------
    p : ndarray of float, shape (rows, cols)
        Occupancy probability of each cell, 0.5 before any reading (sec. 7).
    state : ndarray of int8, shape (rows, cols)
        Hysteresis state: -1 empty, 0 unknown (never updated), +1 occupied.
    flips : ndarray of int32, shape (rows, cols)
        How many updates changed the cell's state between empty and occupied.

    Examples
    --------
    >>> import numpy as np
    >>> g = OccupancyGrid(20, 10, 0.2)
    >>> g.p.shape, float(g.p[0, 0]), int(g.state[0, 0])
    ((10, 20), 0.5, 0)
    >>> g.integrate(0.1, 1.1, 0.0, 2.0)          # a wall 2 m ahead, along +x
    >>> col, row = g.w2g(2.1, 1.1)               # the cell on the arc
    >>> int(g.state[row, col]), int(g.classes[row, col])
    (1, 3)
    >>> col, row = g.w2g(1.0, 1.1)               # a cell half-way along the axis
    >>> int(g.state[row, col]), bool(g.v[row, col] < 0)
    (-1, True)
    """

    def __init__(
        self,
        cols: int,
        rows: int,
        cell: float,
        *,
        omega: float = OMEGA,
        eps: float | None = None,
        rmin: float = _PAPER["sensor.range_min"],
        rmax: float = _PAPER["sensor.range_max"],
        k: float = _PAPER["model.k"],
        update: str = _PAPER["model.update"],
        no_echo: str = _PAPER["model.no_echo"],
        t_o: float = _PAPER["model.t_o"],
        t_e: float = _PAPER["model.t_e"],
        p_min: float = P_MIN,
        p_max: float = P_MAX,
        hysteresis: bool = _PAPER["model.hysteresis"],
        free_footprint: bool = _PAPER["model.free_footprint"],
        k_e: float | None = _PAPER["model.k_e"],
    ) -> None:
        positive, unit = (lambda v: v > 0), (lambda v: 0 < v < 1)
        self.cols = _count("cols", cols)
        self.rows = _count("rows", rows)
        self.cell = _number("cell", cell, positive, "> 0 m")
        self.omega = _number(
            "omega", omega, lambda v: 0 < v < math.pi, "in (0, pi) rad"
        )
        self.eps = (
            self.cell if eps is None else _number("eps", eps, lambda v: v > 0, "> 0 m")
        )
        self.rmin = _number("rmin", rmin, lambda v: v >= 0, ">= 0 m")
        self.rmax = _number("rmax", rmax)
        if not self.rmax > self.rmin:
            raise ValueError(f"rmax must be > rmin, got rmax={rmax!r}, rmin={rmin!r}")
        self.k = _number("k", k, unit, "in (0, 1)")
        update = dict(FIELD["model.update"].aliases).get(update, update)
        if update not in UPDATES:
            raise ValueError(f"update must be one of {UPDATES}, got {update!r}")
        self.update = str(update)
        if no_echo not in NO_ECHO:
            raise ValueError(f"no_echo must be one of {NO_ECHO}, got {no_echo!r}")
        self.no_echo = str(no_echo)
        self.t_o = _number("t_o", t_o, lambda v: -1 <= v <= 1, "in [-1, 1]")
        self.t_e = _number("t_e", t_e)
        if not -1 <= self.t_e <= self.t_o:
            raise ValueError(f"t_e must be in [-1, t_o], got t_e={t_e!r}, t_o={t_o!r}")
        self.p_min = _number("p_min", p_min, lambda v: 0 < v < 0.5, "in (0, 0.5)")
        self.p_max = _number("p_max", p_max, lambda v: 0.5 < v < 1, "in (0.5, 1)")
        self.hysteresis = _flag("hysteresis", hysteresis)
        self.free_footprint = _flag("free_footprint", free_footprint)
        self.k_e = (
            None
            if k_e is None
            else _number("k_e", k_e, lambda v: 0 < v < 1, "in (0, 1) or None")
        )
        self.l_min = float(_logit(self.p_min))
        self.l_max = float(_logit(self.p_max))

        self.p = np.full((self.rows, self.cols), 0.5)
        self.state = np.zeros((self.rows, self.cols), dtype=np.int8)
        self.flips = np.zeros((self.rows, self.cols), dtype=np.int32)
        # Cells the robot's centre passed through (visit, free_footprint).
        self.visited = np.zeros((self.rows, self.cols), dtype=bool)
        # Log-odds of p, kept exactly for the "logodds" rule.
        self.l = np.zeros((self.rows, self.cols)) if self.update == "logodds" else None
        # The cells' geometry, computed once (kit.cells): centres, cones.
        super().__init__(self.cols, self.rows, self.cell, self.omega)

    # --- views -------------------------------------------------------------------

    @property
    def v(self) -> Floats:
        """Certainty values v = 2p - 1 (:func:`kit.equations.certainty`)."""
        return np.asarray(eq.certainty(self.p))

    @property
    def classes(self) -> NDArray[np.int64]:
        """The six classes of Table 3 and 0 unknown (:func:`kit.equations.classify`)."""
        return np.asarray(eq.classify(self.v))

    @property
    def model(self) -> dict[str, Any]:
        """The model parameters, as a dict ready to pass to the constructor."""
        return {name: getattr(self, name) for name in gridfile.MODEL}

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``, the shape of :attr:`p`."""
        return (self.rows, self.cols)

    def __repr__(self) -> str:
        return (
            f"OccupancyGrid({self.cols}, {self.rows}, {self.cell!r}, "
            + ", ".join(f"{k}={v!r}" for k, v in self.model.items())
            + ")"
        )

    # --- readings ------------------------------------------------------------

    def integrate(self, x: float, y: float, bearing: float, r: float | None) -> None:
        """Integrate one reading: project its cone and update its cells.

        The cells of the cone (see the module's notes) get p(M|o) from eqs.
        (4)-(9) and :func:`kit.equations.measurement_likelihood`, then the
        grid's update rule (eq. (13) and Fig 12, or log-odds).  Only the
        cone's bounding box is visited.

        Parameters
        ----------
        x, y : float, m
            Position of the sensor.
        bearing : float, rad
            World direction of the beam's axis (0 = +x, counter-clockwise).
        r : float or None, m
            Range measured; None (or NaN, or above ``rmax``) when no echo came
            back, handled by the ``no_echo`` policy.  Ranges up to ``rmin`` are
            rejected.

        Examples
        --------
        >>> g = OccupancyGrid(20, 10, 0.2)
        >>> g.integrate(0.1, 1.1, 0.0, None)          # no echo: skipped
        >>> int((g.state != 0).sum())
        0
        """
        x, y, b = _number("x", x), _number("y", y), _number("bearing", bearing)
        try:
            r = math.nan if r is None else float(r)
        except (TypeError, ValueError):
            raise ValueError(f"r must be a range in m or None, got {r!r}") from None
        echo = r <= self.rmax  # False for NaN
        if (echo and not r > self.rmin) or (not echo and self.no_echo == "skip"):
            return  # rejected (sec. 3-2)
        # The probably-empty profile's R (eq. 5) and the cone's outer radius.
        r_pe, r_out = (r, r + self.eps) if echo else (self.rmax + self.eps, self.rmax)
        cells = self._one(x, y, b, r_out)
        if cells is None:
            return
        index, delta, theta = cells
        pmo, informed = self._evidence(delta, theta, r_pe, echo)
        self._update(index[informed], pmo)

    def integrate_many(
        self, xs: ArrayLike, ys: ArrayLike, bearings: ArrayLike, rs: ArrayLike
    ) -> None:
        """Integrate readings in order; the same result as :meth:`integrate` on each.

        The cones' geometry and p(M|o) are computed for many readings at once;
        the updates, which depend on their order (eq. (13) in floating point,
        the hysteresis, the clamping), are then applied in the readings' order
        for every cell, by rounds (see the module's notes): the result is the
        same, bit for bit, as calling :meth:`integrate` on each reading.

        Parameters
        ----------
        xs, ys, bearings : array_like of float, shape (n,)
            Sensor positions (m) and beam bearings (rad).
        rs : array_like, shape (n,)
            Ranges (m); None or NaN for no echo.

        Examples
        --------
        >>> g1, g2 = OccupancyGrid(20, 10, 0.2), OccupancyGrid(20, 10, 0.2)
        >>> xs, ys, bs, rs = [0.1, 3.9], [1.1, 1.0], [0.0, np.pi], [2.0, 1.5]
        >>> g1.integrate_many(xs, ys, bs, rs)
        >>> for reading in zip(xs, ys, bs, rs):
        ...     g2.integrate(*reading)
        >>> bool((g1.p == g2.p).all() and (g1.state == g2.state).all())
        True
        """
        xs, ys, bs, r_pe, r_out, echo = self._readings(xs, ys, bearings, rs)
        if xs.size == 0:
            return
        c0, c1, r0, r1 = self._box(xs, ys, bs, r_out)
        n = np.maximum(c1 - c0, 0) * np.maximum(r1 - r0, 0)
        # Chunks of consecutive readings of about _CHUNK bounding-box cells each.
        cum = np.cumsum(n)
        cuts = np.searchsorted(cum, np.arange(_CHUNK, cum[-1], _CHUNK), side="right")
        edges = np.unique(np.r_[0, cuts, xs.size])
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            part = slice(a, b)
            flat, which, delta, theta = self._many(
                xs[part], ys[part], bs[part], r_out[part], r0[part], r1[part]
            )
            pmo, informed = self._evidence(
                delta, theta, r_pe[part][which], echo[part][which]
            )
            self._update_many(flat[informed], pmo)

    def arc_cells(
        self, x: float, y: float, bearing: float, r: float, n: int = 4
    ) -> tuple[Ints, Ints]:
        """The ``n`` cells spread across the cone's arc at range ``r``.

        The arc is cut in ``n`` equal sectors across ``[-omega/2, omega/2]``;
        the cells holding their middle points are returned in order of
        increasing theta (from the beam's right to its left).  Points outside
        the grid are moved to its nearest border cell.  These are Fig 8's
        grey cells, where the paper's NN1 looks (Achour et al., sec. 5-1);
        what NN1 reads there is the ``robot.nn1_inputs`` option
        (:func:`kit.controller.nn1_inputs`): the cells' certainty values with
        ``map``, or, with the default ``cone``, the cone's own profile at the
        sectors' middles, which does not read the map at all.

        Parameters
        ----------
        x, y : float, m
        bearing : float, rad
        r : float, m
            Range of the arc (> 0).
        n : int
            Number of cells (>= 1).

        Returns
        -------
        rows, cols : ndarray of int, shape (n,)
            Ready to index :attr:`p`, :attr:`v` or :attr:`state`.

        Examples
        --------
        >>> g = OccupancyGrid(20, 10, 0.2)
        >>> rows, cols = g.arc_cells(0.1, 1.1, 0.0, 2.0)
        >>> rows.tolist(), cols.tolist()
        ([3, 4, 6, 7], [10, 10, 10, 10])
        >>> g.integrate(0.1, 1.1, 0.0, 2.0)
        >>> (g.v[rows, cols] > 0).tolist()          # the echo filled the arc
        [True, True, True, True]
        """
        n = _count("n", n)
        r = _number("r", r)
        if not r > 0:
            raise ValueError(f"r must be > 0 m, got {r!r}")
        return self._arc(
            _number("x", x), _number("y", y), _number("bearing", bearing), r, n
        )

    def visit(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """The robot's centre went from ``(x0, y0)`` to ``(x1, y1)`` (m).

        With ``free_footprint`` the cells of that straight path
        (:func:`kit.metrics.path_cells`' rule) are known free: the robot's
        body was there.  They join :attr:`visited`, and every visited cell
        (these and those of earlier calls, which later readings may have
        marked again) takes the value one reading at full strength gives an
        empty cell from the prior, ``p = (1 - k) / 2``
        (:func:`kit.equations.measurement_likelihood` with P_E = 1), if it
        held more, and the empty state; under the log-odds rule ``l`` is set
        to match (clamped).  Without ``free_footprint`` nothing changes.

        Examples
        --------
        >>> g = OccupancyGrid(20, 10, 0.2, free_footprint=True)
        >>> g.integrate(0.1, 1.1, 0.0, 2.0)          # an arc across x = 2.1 m
        >>> col, row = g.w2g(2.1, 1.1)
        >>> int(g.state[row, col])
        1
        >>> g.visit(1.5, 1.1, 2.5, 1.1)              # the robot drove through it
        >>> int(g.state[row, col]), round(float(g.p[row, col]), 3)
        (-1, 0.05)
        """
        if not self.free_footprint:
            return
        from kit.metrics import path_cells

        traj = [[0, _number("x0", x0), _number("y0", y0), 0, 0]]
        traj.append([0, _number("x1", x1), _number("y1", y1), 0, 0])
        self.visited |= path_cells(traj, self.cols, self.rows, self.cell)
        cells = self.visited
        p_free = (1.0 - self.k) / 2.0
        self.p[cells] = np.minimum(self.p[cells], p_free)
        self.state[cells] = eq.EMPTY
        if self.l is not None:
            self.l[cells] = np.clip(_logit(self.p[cells]), self.l_min, self.l_max)
            self.p[cells] = 1.0 / (1.0 + np.exp(-self.l[cells]))

    # --- saving --------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the grid and its model parameters to ``path`` (:mod:`kit.gridfile`).

        Examples
        --------
        >>> import os, tempfile
        >>> g = OccupancyGrid(20, 10, 0.2, update="logodds")
        >>> g.integrate(0.1, 1.1, 0.3, 1.5)
        >>> path = os.path.join(tempfile.mkdtemp(), "map.npz")
        >>> g.save(path)
        >>> h = OccupancyGrid.load(path)
        >>> bool((h.p == g.p).all()), h.update, h.model == g.model
        (True, 'logodds', True)
        """
        layers = {"p": self.p, "state": self.state, "flips": self.flips}
        if self.l is not None:
            layers["l"] = self.l
        gridfile.write(path, (self.cols, self.rows, self.cell), self.model, layers)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> OccupancyGrid:
        """Read a grid written by :meth:`save`.

        Raises
        ------
        kit.errors.KitError
            If the file cannot be read or is not a grid; the message names it.
        """
        name = os.fspath(path)
        size, model, layers = gridfile.read(path)
        try:
            grid = cls(*size, **model)
        except ValueError as err:
            raise KitError(f"{name}: {err}") from err
        for key in gridfile.LAYERS:
            if (key == "l" and grid.l is None) or (
                key == "flips" and key not in layers
            ):
                continue
            if key not in layers or layers[key].shape != grid.shape:
                raise KitError(f"{name}: field '{key}' missing or not {grid.shape}")
            setattr(grid, key, layers[key])
        return grid

    # --- the work ------------------------------------------------------------

    def _readings(
        self, xs: ArrayLike, ys: ArrayLike, bearings: ArrayLike, rs: ArrayLike
    ) -> tuple[Floats, Floats, Floats, Floats, Floats, NDArray[np.bool_]]:
        """Validate readings; keep those to integrate with their cones' ranges."""
        xs = np.asarray(xs, dtype=float).ravel()
        ys = np.asarray(ys, dtype=float).ravel()
        bs = np.asarray(bearings, dtype=float).ravel()
        rs = np.asarray(rs)
        if rs.dtype == object:
            rs = np.array([np.nan if r is None else r for r in rs.ravel()])
        rs = rs.astype(float).ravel()
        if not xs.size == ys.size == bs.size == rs.size:
            raise ValueError(
                "xs, ys, bearings and rs must have the same length, got "
                f"{xs.size}, {ys.size}, {bs.size}, {rs.size}"
            )
        for name, a in (("x", xs), ("y", ys), ("bearing", bs)):
            if not np.isfinite(a).all():
                raise ValueError(f"{name} must be finite")
        echo = rs <= self.rmax  # False for NaN
        keep = echo & (rs > self.rmin)
        if self.no_echo == "clear":
            keep |= ~echo
        r_pe = np.where(echo, rs, self.rmax + self.eps)
        r_out = np.where(echo, rs + self.eps, self.rmax)
        return xs[keep], ys[keep], bs[keep], r_pe[keep], r_out[keep], echo[keep]

    def _evidence(
        self,
        delta: Floats,
        theta: Floats,
        r_pe: float | Floats,
        echo: bool | NDArray[np.bool_],
    ) -> tuple[Floats, NDArray[np.bool_]]:
        """p(M|o) of the cells with some evidence, and which cells those are.

        Eqs. (4) and (7) are the products of eqs. (5), (6) and (8), (9); the
        angular profiles (6) and (9) are the same function, computed once.
        """
        # The equations' arithmetic without their checks: __init__ checked
        # omega, eps, rmin and k, and the readings' r_pe > rmin.
        p_theta = eq._pe_theta(theta, self.omega)  # eqs. (6) and (9)
        pe = eq._pe_delta(delta, r_pe, self.eps, self.rmin)  # (fresh arrays:
        pe *= p_theta  # the products in place)
        if isinstance(echo, np.ndarray) or echo:
            po = eq._po_delta(delta, r_pe, self.eps)
            po *= p_theta  # eq. (7)
            if isinstance(echo, np.ndarray):
                po = np.where(echo, po, 0.0)
        else:  # no echo: nothing is probably occupied
            po = np.zeros_like(pe)
        informed = (pe + po) > 0  # both are >= 0
        pe = pe[informed] if self.k_e is None else pe[informed] * (self.k_e / self.k)
        return eq._likelihood(pe, po[informed], self.k), informed

    def _update(self, idx: Ints, pmo: Floats) -> None:
        """Update the distinct cells ``idx`` (flat indices) by one measurement each."""
        p = self.p.reshape(-1)
        state = self.state.reshape(-1)
        before = state[idx]
        if self.update == "bayes":
            p_new = eq._bayes(p[idx], pmo)  # eq. (13)
            p[idx] = p_new
            # Without the hysteresis, every cell is compared as if unknown.
            held = before if self.hysteresis else eq.UNKNOWN
            v_new = eq._certainty(p_new)  # __init__ checked t_e <= t_o:
            after = eq._hysteresis(held, v_new, self.t_o, self.t_e)
        else:
            assert self.l is not None  # made by __init__ for the log-odds rule
            lo = self.l.reshape(-1)
            l_new = np.clip(lo[idx] + _logit(pmo), self.l_min, self.l_max)
            lo[idx] = l_new
            p[idx] = 1.0 / (1.0 + np.exp(-l_new))
            after = np.where(l_new > 0, eq.OCCUPIED, eq.EMPTY)
        state[idx] = after
        self.flips.reshape(-1)[idx] += (before != eq.UNKNOWN) & (after != before)

    def _update_many(self, flat: Ints, pmo: Floats) -> None:
        """Apply measurements given cone after cone, in the order they come.

        A cell's k-th measurement only depends on its (k-1)-th, so all the
        cells' k-th measurements are applied at once, k = 0, 1, ...: the
        same operations, in the same order for each cell, as one cone at a time.
        """
        n = flat.size
        if n == 0:
            return
        order = np.argsort(flat, kind="stable")
        f = flat[order]
        first = np.r_[True, f[1:] != f[:-1]]
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n) - np.maximum.accumulate(
            np.where(first, np.arange(n), 0)
        )
        by_rank = np.argsort(rank, kind="stable")
        bounds = np.r_[0, np.cumsum(np.bincount(rank))]
        for k in range(bounds.size - 1):
            sel = by_rank[bounds[k] : bounds[k + 1]]
            self._update(flat[sel], pmo[sel])
