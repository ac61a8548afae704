"""The occupancy grid (kit.grid): sonar cones projected on cells, sec. 6-7."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as eq
from kit import grid as kit_grid
from kit.errors import KitError
from kit.grid import OccupancyGrid

CELL = 0.2  # m
BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_grid.py"
finite = {"allow_nan": False, "allow_infinity": False}


def _bench():
    spec = importlib.util.spec_from_file_location("bench_grid", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


loop_integrate = _bench().loop_integrate  # the straightforward per-cell loop


def centres(grid):
    """Cell centres, arrays of shape (rows, cols)."""
    return np.meshgrid(grid.xc, grid.yc)


def polar(grid, x, y, bearing):
    """(delta, theta) of every cell centre seen from a sensor at (x, y)."""
    xc, yc = centres(grid)
    delta = np.hypot(xc - x, yc - y)
    theta = (np.arctan2(yc - y, xc - x) - bearing + np.pi) % (2 * np.pi) - np.pi
    return delta, theta


def random_readings(rng, n, width, height, r_low=0.0, r_high=6.0):
    xs = rng.uniform(0.0, width, n)
    ys = rng.uniform(0.0, height, n)
    bs = rng.uniform(-np.pi, np.pi, n)
    rs = rng.uniform(r_low, r_high, n).astype(object)
    rs[rng.random(n) < 0.15] = None  # no echo
    return xs, ys, bs, rs


# --- the grid -----------------------------------------------------------------


def test_a_new_grid_is_all_unknown_at_0_5():
    # Sec. 7: "Before any measurements are made, the grid is initialised to 0.5."
    g = OccupancyGrid(75, 45, 0.19812)
    assert g.p.shape == g.state.shape == g.shape == (45, 75)
    assert (g.p == 0.5).all()
    assert (g.v == 0.0).all()
    assert (g.state == eq.UNKNOWN).all()
    assert (g.classes == 0).all()


def test_defaults_are_the_papers_and_eps_is_one_cell():
    g = OccupancyGrid(75, 45, 0.19812)
    assert g.omega == pytest.approx(math.radians(30))
    assert g.eps == 0.19812
    assert (g.rmin, g.rmax, g.k, g.t_o, g.t_e) == (0.00945, 8.0, 0.9, 0.25, 0.1)
    assert (g.update, g.no_echo) == ("bayes", "skip")
    assert OccupancyGrid(10, 10, 0.5, eps=0.2).eps == 0.2
    assert OccupancyGrid(10, 10, 0.5, **g.model).model == g.model


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"cols": 0}, "cols"),
        ({"rows": 2.5}, "rows"),
        ({"cols": "many"}, "cols"),
        ({"cell": 0.0}, "cell"),
        ({"cell": float("nan")}, "cell"),
        ({"omega": 0.0}, "omega"),
        ({"omega": math.pi}, "omega"),
        ({"eps": 0.0}, "eps"),
        ({"eps": -0.2}, "eps"),
        ({"eps": 10**400}, "eps"),  # beyond float range: not finite
        ({"cell": 10**400}, "cell"),
        ({"rmin": -0.01}, "rmin"),
        ({"rmax": 0.005}, "rmax"),
        ({"k": 1.0}, "k"),
        ({"k": 0.0}, "k"),
        ({"update": "octomap"}, "update"),
        ({"no_echo": "ignore"}, "no_echo"),
        ({"t_o": 1.5}, "t_o"),
        ({"t_e": 0.3}, "t_e"),
        ({"p_min": 0.5}, "p_min"),
        ({"p_max": 1.0}, "p_max"),
    ],
)
def test_invalid_parameters_raise_naming_them(kwargs, name):
    args = {"cols": 10, "rows": 10, "cell": CELL} | kwargs
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        OccupancyGrid(**args)


# --- coordinates --------------------------------------------------------------


def test_origin_is_the_lower_left_corner_and_p_is_indexed_row_col():
    g = OccupancyGrid(20, 10, CELL)
    assert g.w2g(0.01, 0.01) == (0, 0)
    assert g.w2g(3.99, 0.01) == (19, 0)  # right along x: columns
    assert g.w2g(0.01, 1.99) == (0, 9)  # up along y: rows
    assert g.g2w(0, 0) == pytest.approx((0.1, 0.1))
    assert g.g2w(19, 9) == pytest.approx((3.9, 1.9))
    assert g.contains(19, 9) and not g.contains(20, 0) and not g.contains(0, -1)


@given(st.integers(0, 74), st.integers(0, 44))
def test_g2w_then_w2g_gives_the_cell_back(col, row):
    g = OccupancyGrid(75, 45, 0.19812)
    assert g.w2g(*g.g2w(col, row)) == (col, row)


@given(st.floats(0.0, 14.85, **finite), st.floats(0.0, 8.9, **finite))
def test_w2g_then_g2w_is_the_centre_of_the_cell_holding_the_point(x, y):
    g = OccupancyGrid(75, 45, 0.19812)
    col, row = g.w2g(x, y)
    assert g.contains(col, row)
    xc, yc = g.g2w(col, row)
    assert abs(xc - x) <= g.cell / 2 * (1 + 1e-12)
    assert abs(yc - y) <= g.cell / 2 * (1 + 1e-12)


def test_w2g_and_g2w_take_arrays():
    g = OccupancyGrid(20, 10, CELL)
    cols, rows = g.w2g(np.array([0.05, 1.05]), np.array([0.15, 0.45]))
    assert cols.tolist() == [0, 5] and rows.tolist() == [0, 2]
    xs, ys = g.g2w(cols, rows)
    np.testing.assert_allclose(xs, [0.1, 1.1])
    np.testing.assert_allclose(ys, [0.1, 0.5])


# --- one reading --------------------------------------------------------------


def test_one_reading_empties_the_axis_and_fills_the_arc():
    # A sensor at the middle of the left wall looks along +x at a wall 4 m away.
    g = OccupancyGrid(40, 30, CELL)
    x, y, r = 0.1, 3.1, 4.0  # row 15's centre line is y = 3.1
    g.integrate(x, y, 0.0, r)
    row = 15
    axis = [c for c in range(40) if g.rmin < g.g2w(c, row)[0] - x < r - g.eps]
    assert axis == list(range(1, 19))  # col 0 holds the sensor, col 19 is R - eps
    assert (g.state[row, axis] == eq.EMPTY).all()
    assert (g.v[row, axis] < 0).all()
    assert (np.diff(g.p[row, axis]) >= 0).all()  # surest near the sensor
    arc = g.arc_cells(x, y, 0.0, r)
    assert (g.state[arc] == eq.OCCUPIED).all()
    assert (g.v[arc] > 0).all()
    assert g.classes[row, 20] == 3  # on the axis, on the arc: highly occupied
    # Nothing behind the wall, nothing outside the beam.
    assert (g.state[:, 22:] == eq.UNKNOWN).all() and (g.p[:, 22:] == 0.5).all()
    assert (g.state[:10] == eq.UNKNOWN).all() and (g.state[21:] == eq.UNKNOWN).all()


@given(
    st.floats(-np.pi, np.pi, **finite),
    st.floats(3.0, 5.0, **finite),
    st.floats(-0.1, 0.1, **finite),
    st.floats(-0.1, 0.1, **finite),
)
def test_any_reading_fills_its_four_arc_cells_and_empties_its_axis(b, r, ox, oy):
    g = OccupancyGrid(60, 60, CELL)
    x, y = 6.0 + ox, 6.0 + oy
    g.integrate(x, y, b, r)
    rows, cols = g.arc_cells(x, y, b, r)
    # All four arc cells hold evidence of occupancy; the two nearest the axis
    # pass T_O at once, the outer two may need a second reading (Fig 12).
    assert (g.v[rows, cols] > 0).all()
    assert (g.state[rows[1:3], cols[1:3]] == eq.OCCUPIED).all()
    # Points of the axis from 0.8 m (where a cell's centre is surely inside the
    # beam) to R - eps less a cell's diagonal are in empty cells.
    for d in np.arange(0.8, r - g.eps - g.cell * math.sqrt(2), 0.1):
        col, row = g.w2g(x + d * math.cos(b), y + d * math.sin(b))
        assert g.state[row, col] == eq.EMPTY


def test_a_cell_follows_fig_12_as_readings_come():
    # A wall at 4 m makes the cell on the arc occupied; walls at 4.5 m then lower
    # its v step by step: it stays occupied inside the band [T_E, T_O] and turns
    # empty only below T_E (Fig 12).
    g = OccupancyGrid(40, 30, CELL)
    cell = (15, 20)  # on the axis, 4 m from the sensor
    g.integrate(0.1, 3.1, 0.0, 4.0)
    states, vs = [int(g.state[cell])], [float(g.v[cell])]
    while g.v[cell] >= g.t_e:
        g.integrate(0.1, 3.1, 0.0, 4.5)
        states.append(int(g.state[cell]))
        vs.append(float(g.v[cell]))
    in_band = [g.t_e <= v <= g.t_o for v in vs]
    assert any(in_band)
    assert all(
        s == eq.OCCUPIED for s, band in zip(states, in_band, strict=True) if band
    )
    assert states[0] == eq.OCCUPIED and states[-1] == eq.EMPTY
    # The outer arc cells get v > 0 but below T_O from one reading: empty.
    h = OccupancyGrid(60, 60, CELL)
    h.integrate(6.0, 6.0, 0.0, 3.25)
    rows, cols = h.arc_cells(6.0, 6.0, 0.0, 3.25)
    outer = (rows[[0, 3]], cols[[0, 3]])
    assert (0 < h.v[outer]).all() and (h.v[outer] <= h.t_o).all()
    assert (h.state[outer] == eq.EMPTY).all()


def test_cells_outside_the_cone_are_untouched():
    rng = np.random.default_rng(7)
    g = OccupancyGrid(50, 40, CELL)
    g.p[:] = rng.uniform(0.05, 0.95, g.shape)
    g.state[:] = rng.choice([eq.EMPTY, eq.UNKNOWN, eq.OCCUPIED], g.shape)
    touched = 0
    for _ in range(30):
        p0, s0 = g.p.copy(), g.state.copy()
        x, y = rng.uniform(0, 10), rng.uniform(0, 8)
        b, r = rng.uniform(-np.pi, np.pi), rng.uniform(0.5, 6.0)
        g.integrate(x, y, b, r)
        delta, theta = polar(g, x, y, b)
        cone = (delta <= r + g.eps) & (np.abs(theta) <= g.omega / 2)
        changed = (g.p != p0) | (g.state != s0)
        assert not (changed & ~cone).any()
        touched += changed.sum()
    assert touched > 1000


def test_a_cone_only_visits_its_bounding_box_whatever_the_grid():
    # The cells visited for a reading do not depend on the grid's size.
    small = OccupancyGrid(75, 45, 0.19812)
    big = OccupancyGrid(750, 450, 0.19812)
    rng = np.random.default_rng(3)
    for _ in range(50):
        x, y = rng.uniform(4.0, 10.0), rng.uniform(4.0, 5.0)
        b = rng.uniform(-np.pi, np.pi)
        box = small._box(x, y, b, 3.0 + small.eps)
        assert box == big._box(x, y, b, 3.0 + big.eps)
        c0, c1, r0, r1 = box
        assert (c1 - c0) * (r1 - r0) <= (2 * 3.2 / 0.19812 + 2) ** 2 / 2
        small.integrate(x, y, b, 3.0)
        big.integrate(x, y, b, 3.0)
    np.testing.assert_array_equal(big.p[:45, :75], small.p)
    assert (big.p[45:] == 0.5).all() and (big.p[:, 75:] == 0.5).all()


def test_one_box_computation_for_one_reading_and_for_many():
    # Cones.box takes floats (integrate) or arrays (integrate_many): the same
    # boxes, and each holds every cell of its cone that gets some evidence.
    grid = OccupancyGrid(75, 45, 0.19812)
    rng = np.random.default_rng(17)
    xs, ys = rng.uniform(-1.0, 16.0, 300), rng.uniform(-1.0, 10.0, 300)
    bs, rs = rng.uniform(-4.0, 4.0, 300), rng.uniform(0.05, 9.0, 300)
    boxes = np.array(grid._box(xs, ys, bs, rs + grid.eps)).T
    for (x, y, b, r), box in zip(zip(xs, ys, bs, rs, strict=True), boxes, strict=True):
        one = grid._box(float(x), float(y), float(b), float(r) + grid.eps)
        assert all(type(i) is int for i in one)
        assert one == tuple(box.tolist())
        g = OccupancyGrid(75, 45, 0.19812)
        g.integrate(x, y, b, r)
        rows, cols = np.nonzero(g.state != eq.UNKNOWN)
        c0, c1, r0, r1 = one
        assert ((cols >= c0) & (cols < c1) & (rows >= r0) & (rows < r1)).all()


def test_integrate_equals_the_per_cell_loop_over_the_same_equations():
    # The vectorised cone against a plain loop over every cell (the one the
    # benchmark times): the same equations give the same grid, up to the last
    # bits of arctan2 (NumPy's vectorised one and math.atan2 differ by 1 ulp).
    rng = np.random.default_rng(11)
    for update in ("paper", "logodds"):
        for no_echo in ("skip", "clear"):
            model = {"update": update, "no_echo": no_echo, "rmax": 5.0}
            fast, slow = (
                OccupancyGrid(24, 18, CELL, **model),
                OccupancyGrid(24, 18, CELL, **model),
            )
            for reading in zip(*random_readings(rng, 12, 4.8, 3.6), strict=True):
                fast.integrate(*reading)
                loop_integrate(slow, *reading)
            np.testing.assert_allclose(fast.p, slow.p, rtol=1e-12, atol=0)
            np.testing.assert_array_equal(fast.state, slow.state)
            assert (fast.state != eq.UNKNOWN).sum() > 100


# --- many readings ------------------------------------------------------------


@pytest.mark.parametrize("update", ["paper", "logodds"])
@pytest.mark.parametrize("no_echo", ["skip", "clear"])
def test_integrate_many_equals_integrating_in_order(update, no_echo, monkeypatch):
    rng = np.random.default_rng(5)
    readings = random_readings(rng, 400, 15.0, 9.0, r_low=-0.5, r_high=9.0)
    model = {"update": update, "no_echo": no_echo}
    one = OccupancyGrid(75, 45, 0.19812, **model)
    for reading in zip(*readings, strict=True):
        one.integrate(*reading)
    for chunk in (kit_grid._CHUNK, 3000):  # one chunk, then many
        monkeypatch.setattr(kit_grid, "_CHUNK", chunk)
        many = OccupancyGrid(75, 45, 0.19812, **model)
        many.integrate_many(*readings)
        np.testing.assert_array_equal(many.p, one.p)
        np.testing.assert_array_equal(many.state, one.state)
        if update == "logodds":
            np.testing.assert_array_equal(many.l, one.l)


def test_integrate_many_accepts_nan_for_no_echo_and_checks_its_input():
    a, b = (
        OccupancyGrid(20, 10, CELL, no_echo="clear"),
        OccupancyGrid(20, 10, CELL, no_echo="clear"),
    )
    a.integrate_many([0.1, 3.9], [1.1, 1.0], [0.0, np.pi], [np.nan, 1.5])
    b.integrate_many([0.1, 3.9], [1.1, 1.0], [0.0, np.pi], [None, 1.5])
    np.testing.assert_array_equal(a.p, b.p)
    with pytest.raises(ValueError, match="same length"):
        a.integrate_many([0.1], [1.1, 1.0], [0.0], [1.0])
    with pytest.raises(ValueError, match=r"^x\b"):
        a.integrate_many([np.nan], [1.1], [0.0], [1.0])
    with pytest.raises(ValueError, match=r"^bearing\b"):
        a.integrate(0.1, 1.1, np.inf, 1.0)


# --- readings without an echo, and rejected ones ------------------------------


def test_no_echo_skip_leaves_the_grid_alone():
    # The paper rejects readings above R_max; "skip" does not integrate them.
    g = OccupancyGrid(40, 30, CELL, rmax=3.0)
    for r in (None, float("nan"), 3.5, 0.005, 0.0):
        g.integrate(0.1, 3.1, 0.0, r)
    assert (g.p == 0.5).all() and (g.state == eq.UNKNOWN).all()


def test_no_echo_clear_empties_the_cone_up_to_rmax():
    g = OccupancyGrid(40, 30, CELL, rmax=3.0, no_echo="clear")
    g.integrate(0.1, 3.1, 0.0, None)
    delta, theta = polar(g, 0.1, 3.1, 0.0)
    cleared = g.state != eq.UNKNOWN
    assert (g.state[cleared] == eq.EMPTY).all() and (g.v[cleared] < 0).all()
    assert not (g.state == eq.OCCUPIED).any()
    assert not (cleared & (delta > 3.0)).any()  # nothing beyond R_max
    inner = (delta > g.rmin) & (delta < 2.5) & (np.abs(theta) < g.omega / 4)
    assert (cleared[inner]).all()
    # A reading beyond R_max is a reading without an echo.
    h = OccupancyGrid(40, 30, CELL, rmax=3.0, no_echo="clear")
    h.integrate(0.1, 3.1, 0.0, 7.0)
    np.testing.assert_array_equal(h.p, g.p)


def test_readings_up_to_rmin_are_rejected_even_when_clearing():
    g = OccupancyGrid(40, 30, CELL, no_echo="clear")
    g.integrate(0.1, 3.1, 0.0, g.rmin)
    assert (g.p == 0.5).all()


# --- the log-odds rule --------------------------------------------------------


def test_logodds_clamps_at_octomaps_bounds():
    g = OccupancyGrid(40, 30, CELL, update="logodds")
    for _ in range(40):
        g.integrate(0.1, 3.1, 0.0, 4.0)
    arc, axis = (15, 20), (15, 5)
    assert g.l[arc] == g.l_max and g.p[arc] == pytest.approx(0.97, rel=1e-12)
    assert g.l[axis] == g.l_min and g.p[axis] == pytest.approx(0.12, rel=1e-12)
    assert g.l.max() == g.l_max and g.l.min() == g.l_min
    assert g.state[arc] == eq.OCCUPIED and g.state[axis] == eq.EMPTY
    # Clamped at l_max, the arc cell turns empty again as soon as contrary
    # readings (a wall at 5 m: the cell is 4 m down the axis) bring l below 0.
    pe = eq.p_empty(4.0, 0.0, 5.0, g.eps, g.rmin, g.omega)
    dl = math.log(
        eq.measurement_likelihood(pe, 0.0) / (1 - eq.measurement_likelihood(pe, 0.0))
    )
    contrary = 0
    while g.state[arc] == eq.OCCUPIED and contrary < 40:
        g.integrate(0.1, 3.1, 0.0, 5.0)
        contrary += 1
    assert contrary == math.floor(g.l_max / -dl) + 1


def test_paper_rule_has_no_clamp_so_old_evidence_outweighs_new():
    # The same 40 readings of a wall at 4 m, then 40 of a wall at 5 m: the
    # paper's rule has piled up odds of 19^40 and the cell stays occupied; the
    # clamped log-odds rule lets it go (previous test).
    g = OccupancyGrid(40, 30, CELL)
    for _ in range(40):
        g.integrate(0.1, 3.1, 0.0, 4.0)
    assert g.p[15, 20] > 1 - 1e-12 and g.state[15, 20] == eq.OCCUPIED
    for _ in range(40):
        g.integrate(0.1, 3.1, 0.0, 5.0)
    assert g.state[15, 20] == eq.OCCUPIED and g.v[15, 20] > g.t_e


# --- the arc cells ------------------------------------------------------------


def test_arc_cells_spread_across_the_arc_from_right_to_left():
    g = OccupancyGrid(60, 60, CELL)
    x, y, b, r = 6.05, 6.05, 0.7, 4.0
    rows, cols = g.arc_cells(x, y, b, r)
    assert rows.shape == cols.shape == (4,)
    xc, yc = g.g2w(cols, rows)
    theta = np.arctan2(yc - y, xc - x) - b
    assert (np.diff(theta) > 0).all()  # increasing theta: right to left
    assert (np.abs(theta) < g.omega / 2).all()
    np.testing.assert_allclose(np.hypot(xc - x, yc - y), r, atol=g.cell)
    assert len(set(zip(rows.tolist(), cols.tolist(), strict=True))) == 4
    assert g.arc_cells(x, y, b, r, n=7)[0].shape == (7,)


def test_arc_cells_stay_on_the_grid_and_check_their_arguments():
    g = OccupancyGrid(20, 10, CELL)
    rows, cols = g.arc_cells(3.9, 1.0, 0.0, 5.0)  # the arc is beyond the wall
    assert (cols == 19).all() and ((rows >= 0) & (rows < 10)).all()
    with pytest.raises(ValueError, match=r"^r\b"):
        g.arc_cells(1.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"^n\b"):
        g.arc_cells(1.0, 1.0, 0.0, 1.0, n=0)


# --- save and load ------------------------------------------------------------


@pytest.mark.parametrize("update", ["paper", "logodds"])
def test_save_load_round_trip(tmp_path, update):
    rng = np.random.default_rng(9)
    g = OccupancyGrid(30, 20, CELL, update=update, no_echo="clear", k=0.8, eps=0.25)
    g.integrate_many(*random_readings(rng, 50, 6.0, 4.0))
    path = tmp_path / "map.npz"
    g.save(path)
    h = OccupancyGrid.load(path)
    assert (h.cols, h.rows, h.cell) == (30, 20, CELL)
    assert h.model == g.model
    np.testing.assert_array_equal(h.p, g.p)
    np.testing.assert_array_equal(h.state, g.state)
    assert h.state.dtype == g.state.dtype
    if update == "logodds":
        np.testing.assert_array_equal(h.l, g.l)
    # The loaded grid goes on exactly as the saved one.
    more = random_readings(rng, 20, 6.0, 4.0)
    g.integrate_many(*more)
    h.integrate_many(*more)
    np.testing.assert_array_equal(h.p, g.p)


def test_load_names_the_file_it_cannot_read(tmp_path):
    missing = tmp_path / "missing.npz"
    with pytest.raises(KitError, match="missing.npz"):
        OccupancyGrid.load(missing)
    junk = tmp_path / "junk.npz"
    junk.write_text("not a grid")
    with pytest.raises(KitError, match="junk.npz"):
        OccupancyGrid.load(junk)
    partial = tmp_path / "partial.npz"
    np.savez(partial, p=np.zeros((2, 2)))
    with pytest.raises(KitError, match="partial.npz.*format"):
        OccupancyGrid.load(partial)


# --- the hysteresis comparator and its state flips (Fig 12) -----------------------


def _pmo_to(p, q):
    """The p(M|o) that takes a cell from p to q by eq. (13)."""
    return q * (1 - p) / (q * (1 - p) + p * (1 - q))


# A cell's certainty value after each measurement: occupied, then three dips
# into the band [T_E, T_O] = [0.1, 0.25] with climbs back above T_O, then a
# fall below T_E.  Fig 12's comparator holds "occupied" through the dips;
# plain thresholding at T_O drops it in each dip and takes it back after.
V_PATH = [0.5, 0.2, 0.6, 0.15, 0.4, 0.12, 0.3, -0.4]
HELD = [1, 1, 1, 1, 1, 1, 1, -1]
PLAIN = [1, -1, 1, -1, 1, -1, 1, -1]


@pytest.mark.parametrize(
    "hysteresis, states, flips", [(True, HELD, 1), (False, PLAIN, 7)]
)
def test_flips_count_each_change_of_state_along_a_hand_made_path(
    hysteresis, states, flips
):
    g = OccupancyGrid(3, 1, 0.2, hysteresis=hysteresis)
    seen, p = [], 0.5
    for v in V_PATH:
        q = (v + 1) / 2
        g._update(np.array([1]), np.array([_pmo_to(p, q)]))
        p = float(g.p[0, 1])
        assert g.v[0, 1] == pytest.approx(v, abs=1e-12)
        seen.append(int(g.state[0, 1]))
    assert seen == states
    assert int(g.flips[0, 1]) == flips
    # The untouched cells have neither a state nor a flip.
    assert g.flips[0, [0, 2]].tolist() == [0, 0]
    assert g.state[0, [0, 2]].tolist() == [0, 0]


def test_the_first_update_from_unknown_is_not_a_flip():
    g = OccupancyGrid(2, 1, 0.2)
    g._update(np.array([0, 1]), np.array([0.9, 0.1]))  # occupied, empty
    assert g.state.tolist() == [[1, -1]]
    assert g.flips.tolist() == [[0, 0]]


@pytest.mark.parametrize("update", ["paper", "logodds"])
def test_flips_are_the_same_one_reading_at_a_time_or_many(update):
    rng = np.random.default_rng(11)
    readings = random_readings(rng, 300, 6.0, 4.0)
    one, many = (OccupancyGrid(30, 20, CELL, update=update) for _ in range(2))
    for reading in zip(*readings, strict=True):
        one.integrate(*reading)
    many.integrate_many(*readings)
    np.testing.assert_array_equal(one.flips, many.flips)
    assert int(one.flips.sum()) > 0


def test_switching_the_hysteresis_off_leaves_p_alone_and_thresholds_v_at_t_o():
    rng = np.random.default_rng(12)
    readings = random_readings(rng, 300, 6.0, 4.0)
    # k = 0.5: a reading moves v less than the paper's k = 0.9 does, so some
    # cells end in the comparator's band [T_E, T_O].
    held = OccupancyGrid(30, 20, CELL, k=0.5)
    plain = OccupancyGrid(30, 20, CELL, k=0.5, hysteresis=False)
    held.integrate_many(*readings)
    plain.integrate_many(*readings)
    np.testing.assert_array_equal(held.p, plain.p)  # the update's arithmetic
    known = plain.state != 0
    np.testing.assert_array_equal(known, held.state != 0)
    threshold = np.where(plain.v > 0.25, 1, -1)
    np.testing.assert_array_equal(plain.state[known], threshold[known])
    # The comparator only ever keeps a cell occupied that plain thresholding drops:
    # occupied in the band [T_E, T_O].
    differ = held.state != plain.state
    assert differ.any()
    assert np.all(held.state[differ] == 1)
    assert np.all((held.v[differ] >= 0.1) & (held.v[differ] <= 0.25))
    assert plain.flips.sum() > held.flips.sum()


@pytest.mark.parametrize("bad", [1, 0, "yes", None, 0.5])
def test_hysteresis_must_be_a_bool(bad):
    with pytest.raises(ValueError, match="hysteresis must be True or False"):
        OccupancyGrid(3, 3, 0.2, hysteresis=bad)


def test_flips_and_the_switch_are_saved_and_an_older_file_still_loads(tmp_path):
    g = OccupancyGrid(30, 20, CELL, hysteresis=False)
    g.integrate_many(*random_readings(np.random.default_rng(13), 100, 6.0, 4.0))
    g.save(tmp_path / "g.npz")
    h = OccupancyGrid.load(tmp_path / "g.npz")
    assert h.hysteresis is False
    np.testing.assert_array_equal(h.flips, g.flips)
    # A file written before the switch and the counter existed.
    with np.load(tmp_path / "g.npz") as data:
        fields = {k: data[k] for k in data.files if k not in ("flips", "hysteresis")}
    np.savez(tmp_path / "old.npz", **fields)
    old = OccupancyGrid.load(tmp_path / "old.npz")
    assert old.hysteresis is True and not old.flips.any()
    np.testing.assert_array_equal(old.p, g.p)


def test_a_forged_flips_or_switch_field_is_refused_with_the_files_name(tmp_path):
    g = OccupancyGrid(30, 20, CELL)
    g.save(tmp_path / "g.npz")
    with np.load(tmp_path / "g.npz") as data:
        fields = {k: data[k] for k in data.files}
    np.savez(tmp_path / "flips.npz", **{**fields, "flips": np.zeros((3, 3))})
    with pytest.raises(KitError, match=r"flips\.npz: field 'flips' missing or not"):
        OccupancyGrid.load(tmp_path / "flips.npz")
    np.savez(tmp_path / "switch.npz", **{**fields, "hysteresis": np.asarray("yes")})
    with pytest.raises(KitError, match=r"switch\.npz: hysteresis must be True or"):
        OccupancyGrid.load(tmp_path / "switch.npz")


def test_free_footprint_keeps_the_cells_the_robot_drove_through_empty():
    for update in ("paper", "logodds"):
        g = OccupancyGrid(20, 10, 0.2, free_footprint=True, update=update)
        g.integrate(0.1, 1.1, 0.0, 2.0)  # an arc across x = 2.1 m
        col, row = g.w2g(2.1, 1.1)
        assert g.state[row, col] == 1
        g.visit(1.5, 1.1, 2.5, 1.1)
        low = (1 - g.k) / 2 if update == "paper" else g.p_min  # log-odds: clamped
        assert g.state[row, col] == -1 and g.p[row, col] == pytest.approx(low)
        for _ in range(3):  # later arcs across it...
            g.integrate(0.1, 1.1, 0.0, 2.0)
        assert g.state[row, col] == 1
        g.visit(2.5, 1.1, 2.5, 1.1)  # ...are undone at the next position
        assert g.state[row, col] == -1 and g.visited.sum() == 6
    plain = OccupancyGrid(20, 10, 0.2)
    plain.integrate(0.1, 1.1, 0.0, 2.0)
    before = plain.p.copy()
    plain.visit(1.5, 1.1, 2.5, 1.1)  # off by default: nothing changes
    assert np.array_equal(plain.p, before) and not plain.visited.any()
    with pytest.raises(ValueError, match="free_footprint"):
        OccupancyGrid(20, 10, 0.2, free_footprint="yes")


def test_free_footprint_survives_save_and_load(tmp_path):
    g = OccupancyGrid(20, 10, 0.2, free_footprint=True)
    g.save(tmp_path / "g.npz")
    assert OccupancyGrid.load(tmp_path / "g.npz").free_footprint is True


def test_k_e_weighs_the_empty_evidence_alone():
    # On the axis short of the arc only P_E speaks: p(M|o) = 1/2 - k_e P_E / 2.
    same, weak = OccupancyGrid(40, 30, CELL), OccupancyGrid(40, 30, CELL, k_e=0.1)
    assert same.k_e is None and weak.k_e == 0.1
    for g in (same, weak):
        g.integrate(0.1, 3.1, 0.0, 4.0)
    arc, axis = (15, 20), (15, 5)
    assert weak.p[arc] == same.p[arc]  # occupied evidence: k alone
    col, row = axis[1], axis[0]
    x, y = weak.g2w(col, row)
    pe = eq.p_empty(x - 0.1, 0.0, 4.0, weak.eps, weak.rmin, weak.omega)
    assert weak.p[axis] == pytest.approx(0.5 - 0.05 * pe, rel=1e-12)
    assert same.p[axis] == pytest.approx(0.5 - 0.45 * pe, rel=1e-12)
    for bad in (0.0, 1.0, float("nan"), "x"):
        with pytest.raises(ValueError, match="k_e"):
            OccupancyGrid(4, 4, CELL, k_e=bad)


def test_k_e_survives_save_and_load(tmp_path):
    for k_e in (None, 0.2):
        g = OccupancyGrid(20, 10, 0.2, k_e=k_e)
        g.save(tmp_path / "g.npz")
        assert OccupancyGrid.load(tmp_path / "g.npz").k_e == k_e
