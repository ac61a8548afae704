"""Ground truth (rasterisation) and the map scores."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from kit import metrics as km
from kit.errors import KitError
from kit.metrics import EXCLUDED, FREE, OCCUPIED, dilate, evaluate, rasterize
from kit.world import Obstacle, PolygonWorld, circle, rect


def test_codes_are_the_hysteresis_states():
    from kit.equations import EMPTY, UNKNOWN
    from kit.equations import OCCUPIED as OCC

    assert (FREE, EXCLUDED, OCCUPIED) == (EMPTY, UNKNOWN, OCC)


def test_rasterize_a_known_square():
    cell = 0.5
    room = [[0, 0], [5, 0], [5, 5], [0, 5]]  # 10 x 10 cells
    square = Obstacle(rect(1.5, 1.0, 1.5, 1.5))  # cells x 3..6, y 2..5
    truth = rasterize(PolygonWorld(room, [square]), 10, 10, cell)
    expected = np.full((10, 10), FREE, dtype=np.int8)
    expected[[0, -1], :] = OCCUPIED  # walls on the grid's border: border cells
    expected[:, [0, -1]] = OCCUPIED
    expected[2:5, 3:6] = EXCLUDED  # the inside of the square
    expected[2:5, 2] = OCCUPIED  # its left side, on x = 3 cells, seen from x < 3
    expected[2:5, 6] = OCCUPIED  # its right side, on x = 6 cells
    expected[1, 3:6] = OCCUPIED  # its bottom, on y = 2 cells
    expected[5, 3:6] = OCCUPIED  # its top, on y = 5 cells
    assert truth.dtype == np.int8 and truth.shape == (10, 10)
    np.testing.assert_array_equal(truth, expected)


def test_rasterize_a_square_off_the_grid_lines():
    room = [[0, 0], [10, 0], [10, 10], [0, 10]]
    square = Obstacle([[2.5, 2.5], [6.5, 2.5], [6.5, 6.5], [2.5, 6.5]])
    truth = rasterize(PolygonWorld(room, [square]), 10, 10, 1.0)
    # Its sides run through cells 2 and 6: a ring of occupied cells around
    # 3 x 3 excluded ones (whose centres are inside).
    ring = np.zeros((10, 10), dtype=bool)
    ring[2:7, 2:7] = True
    ring[3:6, 3:6] = False
    assert np.all(truth[ring] == OCCUPIED)
    assert np.all(truth[3:6, 3:6] == EXCLUDED)
    assert np.all(truth[1, 1:9] == FREE) and np.all(truth[7:9, 1:9] == FREE)


def test_outside_the_room_is_excluded():
    triangle = [[0, 0], [8, 0], [0, 8]]
    truth = rasterize(PolygonWorld(triangle), 8, 8, 1.0)
    rows, cols = np.indices((8, 8))
    beyond = cols + rows >= 9  # cells entirely past the hypotenuse x + y = 8
    assert np.all(truth[beyond] == EXCLUDED)
    assert np.all(truth[(cols + rows == 7)] == OCCUPIED)  # crossed by it
    assert truth[3, 3] == FREE


def test_a_circle_is_excluded_inside_and_occupied_around():
    room = [[0, 0], [40, 0], [40, 40], [0, 40]]
    pillar = Obstacle(circle((20, 20), 10, sides=96))
    truth = rasterize(PolygonWorld(room, [pillar]), 40, 40, 1.0)
    inside = (truth == EXCLUDED).sum()
    ring = (truth == OCCUPIED).sum() - (4 * 40 - 4)
    # The excluded cells fill the disc but for the ring its outline crosses.
    assert math.pi * 9.0**2 < inside < math.pi * 10.0**2
    # A closed outline enters one new cell per grid line it crosses: the 19
    # lines x = 11..29 and the 19 lines y = 11..29, twice each; the corners
    # touching x = 10, 30 and y = 10, 30 add at most two cells each.
    assert 4 * 19 <= ring <= 4 * 19 + 4 * 2


class Lines:
    """A stand-in world made only of surfaces."""

    def __init__(self, segs):
        self.segs = np.asarray(segs, dtype=float).reshape(-1, 2, 2)

    def segments(self):
        return self.segs

    def solids(self):
        return []


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.01, 11.99), min_size=4, max_size=4))
def test_occupied_cells_are_exactly_those_a_segment_crosses(c):
    a, b = np.array(c[:2]), np.array(c[2:])
    assume(np.hypot(*(b - a)) > 1e-3)
    truth = rasterize(Lines([[a, b]]), 12, 12, 1.0)
    occupied = truth == OCCUPIED
    # Dense samples along the segment, away from grid lines, fall in occupied
    # cells; and every occupied cell comes within a hair of the segment.
    s = np.linspace(0, 1, 20001)[:, None]
    pts = a + s * (b - a)
    clear = np.all(np.abs(pts - np.round(pts)) > 1e-6, axis=1)
    cells = np.floor(pts[clear]).astype(int)
    assert np.all(occupied[cells[:, 1], cells[:, 0]])
    for r, col in zip(*np.nonzero(occupied), strict=True):
        lo = np.array([col, r], dtype=float)
        closest = np.clip(pts, lo, lo + 1)
        assert np.min(np.hypot(*(pts - closest).T)) < 1e-3
    assert np.all(truth[~occupied] == FREE)


def test_rasterize_refuses_empty_grids():
    with pytest.raises(KitError, match="cols, rows and cell"):
        rasterize(Lines([]), 0, 3, 1.0)


# --- evaluate -----------------------------------------------------------------

TRUTH = np.array(
    [
        [1, 1, 1, 1, 1],
        [1, -1, -1, -1, 1],
        [1, -1, 0, -1, 1],
        [1, 1, 1, 1, 1],
    ],
    dtype=np.int8,
)


def stand_in(state, p=None):
    state = np.asarray(state)
    if p is None:
        p = np.where(state > 0, 0.9, np.where(state < 0, 0.1, 0.5))
    p = np.asarray(p, dtype=float)
    return SimpleNamespace(state=state, p=p, v=2 * p - 1)


def test_a_perfect_map():
    state = np.where(TRUTH == 0, 0, TRUTH)
    s = evaluate(stand_in(state), TRUTH)
    scored = 19
    assert s["cells"] == scored and s["occupied"] == 14 and s["free"] == 5
    assert s["coverage"] == 1.0 and s["free_accuracy"] == 1.0
    assert s["precision"] == s["recall"] == s["f1"] == 1.0
    assert s["murphy"] == pytest.approx(0.1 * scored)
    assert s["cross_entropy"] == pytest.approx(-math.log(0.9))


def test_an_empty_map():
    s = evaluate(stand_in(np.zeros_like(TRUTH)), TRUTH)
    assert s["coverage"] == 0.0
    assert math.isnan(s["free_accuracy"]) and math.isnan(s["precision"])
    assert s["recall"] == 0.0 and math.isnan(s["f1"])
    assert s["murphy"] == pytest.approx(0.5 * 19)
    assert s["cross_entropy"] == pytest.approx(math.log(2))


def test_coverage_and_free_accuracy_by_hand():
    state = np.zeros_like(TRUTH)
    state[1, 1:4] = [-1, 1, 0]  # two known free cells, one called occupied
    state[0, 0] = 1  # one known occupied cell
    state[2, 2] = -1  # an excluded cell: never scored
    s = evaluate(stand_in(state), TRUTH)
    assert s["coverage"] == pytest.approx(3 / 19)
    assert s["free_accuracy"] == pytest.approx(1 / 2)


def test_one_cell_tolerance():
    truth = np.full((7, 7), FREE, dtype=np.int8)
    truth[3, :] = OCCUPIED  # a wall along row 3
    one_off = np.full((7, 7), -1)
    one_off[4, :] = 1  # the map puts it one cell up
    s = evaluate(stand_in(one_off), truth)
    assert s["precision"] == 1.0 and s["recall"] == 1.0 and s["f1"] == 1.0
    two_off = np.full((7, 7), -1)
    two_off[5, :] = 1  # two cells up: wrong
    s = evaluate(stand_in(two_off), truth)
    assert s["precision"] == 0.0 and s["recall"] == 0.0 and s["f1"] == 0.0
    half = np.full((7, 7), -1)
    half[3, :3] = 1  # finds part of the wall, plus a false wall far away
    half[6, :] = 1
    s = evaluate(stand_in(half), truth)
    assert s["precision"] == pytest.approx(3 / 10)
    assert s["recall"] == pytest.approx(4 / 7)  # columns 0-3 are within one
    assert s["f1"] == pytest.approx(2 * 0.3 * (4 / 7) / (0.3 + 4 / 7))


def test_murphy_and_cross_entropy_by_hand():
    truth = np.array([[OCCUPIED, FREE, EXCLUDED]], dtype=np.int8)
    p = np.array([[0.8, 0.3, 0.99]])
    s = evaluate(stand_in(np.array([[1, -1, 1]]), p), truth)
    assert s["murphy"] == pytest.approx(0.2 + 0.3)
    assert s["cross_entropy"] == pytest.approx(-(math.log(0.8) + math.log(0.7)) / 2)
    s = evaluate(stand_in(np.array([[1, -1, 1]]), np.array([[1.0, 0.0, 0.5]])), truth)
    assert s["murphy"] == 0.0 and s["cross_entropy"] < 1e-5  # clipped, finite


def test_dilate_reaches_one_cell_each_way():
    m = np.zeros((5, 5), dtype=bool)
    m[2, 2] = True
    d = dilate(m)
    assert d.sum() == 9 and d[1:4, 1:4].all()


def test_shapes_must_match():
    with pytest.raises(KitError, match=r"\(2, 2\).*\(4, 5\)"):
        evaluate(stand_in(np.zeros((2, 2))), TRUTH)


def test_truth_of_a_room_scores_a_map_made_from_it():
    room = [[0, 0], [6, 0], [6, 4], [0, 4]]
    world = PolygonWorld(room, [Obstacle(rect(2, 1, 2, 2))])
    truth = rasterize(world, 12, 8, 0.5)
    state = np.where(truth == EXCLUDED, 0, truth)
    s = evaluate(stand_in(state), truth)
    assert s["coverage"] == 1.0 and s["f1"] == 1.0
    assert s["occupied"] == 2 * 12 + 2 * 6 + 4 * 4  # walls and the box's ring


# --- strict F1, unseeable cells, NN1's truth, the path ---------------------------


def test_strict_f1_takes_no_tolerance():
    truth = np.array([[1, -1, -1, -1]], dtype=np.int8)
    state = np.array([[-1, 1, -1, -1]])  # one cell off: right within one cell
    s = km.evaluate(SimpleNamespace(p=np.full((1, 4), 0.5), state=state), truth)
    assert s["f1"] == 1.0 and s["strict_f1"] == 0.0
    assert s["strict_precision"] == 0.0 and s["strict_recall"] == 0.0


def test_a_table_below_the_beam_is_unseeable_not_a_missed_wall():
    room = [[0, 0], [4, 0], [4, 3], [0, 3]]
    low = Obstacle(rect(1.0, 1.0, 1.0, 1.0), height=0.7, name="low table")
    tall = Obstacle(rect(1.0, 1.0, 1.0, 1.0), name="cabinet")
    t_low = km.rasterize(PolygonWorld(room, [low]), 8, 6, 0.5)
    t_tall = km.rasterize(PolygonWorld(room, [tall]), 8, 6, 0.5)
    assert (t_low == km.UNSEEABLE).sum() > 0 and (t_tall == km.UNSEEABLE).sum() == 0
    assert np.array_equal(t_low == km.UNSEEABLE, (t_tall == km.OCCUPIED) & (t_low != 1))
    s = km.evaluate(
        SimpleNamespace(p=np.full(t_low.shape, 0.5), state=0 * t_low), t_low
    )
    assert s["unseeable"] == (t_low == km.UNSEEABLE).sum()
    assert s["occupied"] == (t_low == km.OCCUPIED).sum()  # the room's walls only


def test_obstructed_sees_walls_the_sonar_cannot_hear():
    w = PolygonWorld([[0, 0], [4, 0], [4, 3], [0, 3]])
    ahead, left, right = 0.0, math.pi / 2, -math.pi / 2
    got = km.obstructed(w, 3.5, 1.5, [ahead, left, right], 0.6, math.radians(25))
    assert got.tolist() == [True, False, False]
    # Along a wall, at grazing incidence: the fan's edge meets it within 0.6 m.
    got = km.obstructed(w, 1.0, 0.1, [ahead], 0.6, math.radians(25))
    assert got.tolist() == [True]
    got = km.obstructed(w, 1.0, 0.1, [ahead], 0.6, math.radians(1))
    assert got.tolist() == [False]


def test_nn1_scores_count_against_the_truth():
    x = np.zeros((3, 12))
    x[1, :4] = 0.5
    x[2, :4] = 0.004
    truth = [[0, 0, 0], [1, 0, 0], [0, 0, 1]]
    nn = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
    rule = [[0, 0, 0], [1, 0, 0], [1, 0, 0]]
    s = km.nn1_scores(x, nn, rule, truth)
    assert s["decisions"] == 3 and s["distinct_inputs"] == 3
    assert s["accuracy"] == pytest.approx(8 / 9)
    assert s["baseline_accuracy"] == pytest.approx(7 / 9)
    assert s["decision_accuracy"] == pytest.approx(2 / 3)
    assert (s["disagreements"], s["nn1_right"]) == (1, 1)
    assert s["confusion"] == {
        "obstructed": {"obstructed": 1, "free": 1},
        "free": {"obstructed": 0, "free": 7},
    }
    empty = km.nn1_scores(np.zeros((0, 12)), [], [], [])
    assert empty["decisions"] == 0 and math.isnan(empty["accuracy"])


def test_path_cells_follow_each_scan_and_skip_the_jumps_between():
    traj = [[0, 0.5, 0.5, 0, 0], [1, 0.5, 2.5, 0, 0], [2, 3.5, 0.5, 0, 1]]
    cells = km.path_cells(traj, 4, 3, 1.0)
    assert cells[:, 0].all() and cells[0, 3] and cells.sum() == 4


def test_path_cells_of_no_position_and_of_one():
    assert not km.path_cells(np.zeros((0, 5)), 4, 3, 1.0).any()
    one = km.path_cells([[0, 2.5, 1.5, 0, 0]], 4, 3, 1.0)
    assert one[1, 2] and one.sum() == 1
    outside = km.path_cells([[0, 9.0, 1.5, 0, 0], [1, 9.0, 2.5, 0, 0]], 4, 3, 1.0)
    assert not outside.any()


def test_crossed_cells_match_the_grid_of_crossed_cells():
    # A diagonal through a grid vertex, one along a grid line, one outside.
    for a, b in [
        ((0.0, 0.0), (3.0, 3.0)),
        ((0.0, 1.0), (4.0, 1.0)),
        ((-2, 5), (-1, 6)),
    ]:
        cells = km._crossed_cells(a, b, 4, 3, 1.0)
        grid = km._crossed(a, b, 4, 3, 1.0)
        assert sorted(zip(*np.nonzero(grid), strict=True)) == sorted(cells)
    assert km._crossed_cells((0.0, 0.0), (3.0, 3.0), 4, 3, 1.0) == [
        (0, 0),
        (1, 1),
        (2, 2),
    ]
    assert km._crossed_cells((0.0, 1.0), (4.0, 1.0), 4, 3, 1.0) == [
        (1, 0),
        (1, 1),
        (1, 2),
        (1, 3),
    ]  # on the line y = 1, the cells on its left (above)
    assert km._crossed_cells((1, 1), (1, 1), 4, 3, 1.0) == []
