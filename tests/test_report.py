"""The paper's figures, drawn from synthetic arrays."""

from __future__ import annotations

import os

import numpy as np
import pytest

from kit import report


def synthetic_map():
    rng = np.random.default_rng(7)
    classes = rng.integers(-3, 4, size=(9, 14))
    classes[0, :3] = 0
    return classes


def test_map2d_draws_one_symbol_per_known_cell(tmp_path):
    classes = synthetic_map()
    traj = np.array([[0, 0.3, 0.3, 0, 0], [1, 0.5, 0.3, 0, 0], [2, 0.5, 0.9, 0, 1]])
    path = tmp_path / "m.png"
    fig = report.map2d(
        classes, 0.2, trajectory=traj, starts=[(0.3, 0.3)], stop=(1, 1), path=path
    )
    ax = fig.axes[0]
    counts = [len(c.get_offsets()) for c in ax.collections]
    assert sum(counts) == int((classes != 0).sum())
    assert sorted(counts) == sorted(
        int((classes == k).sum()) for k in report.SYMBOLS if (classes == k).any()
    )
    # One solid line per scan, in cells.
    lines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    assert len(lines) == 2
    assert np.allclose(lines[0].get_xydata(), [[1.5, 1.5], [2.5, 1.5]])
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_unknown_cells_are_white():
    classes = np.zeros((4, 5), dtype=int)
    fig = report.map2d(classes, 0.2)
    assert len(fig.axes[0].collections) == 0


def test_map3d_surface_is_v(tmp_path):
    v = np.zeros((6, 8))
    v[2, 3], v[4, 5] = 0.9, -0.7
    fig = report.map3d(v, path=tmp_path / "m3.png")
    ax = fig.axes[0]
    assert ax.name == "3d"
    assert ax.get_zlim() == (-1.0, 1.0)
    assert (tmp_path / "m3.png").stat().st_size > 1000


def test_matrix_text_values_and_orientation():
    v = np.arange(20, dtype=float).reshape(4, 5) / 20 - 0.5
    v[1, 2] = 0.0
    text = report.matrix_text(v, slice(1, 3), slice(1, 4))
    lines = text.splitlines()
    assert lines[1].split()[1:] == ["1", "2", "3"]
    # The top row printed first: row 2, then row 1.
    assert lines[2].split()[0] == "2" and lines[3].split()[0] == "1"
    assert [float(x) for x in lines[2].split()[1:]] == pytest.approx(v[2, 1:4])
    assert lines[3].split()[2] == "."


def test_matrix_window_is_clipped():
    rows, cols = report.matrix_window((45, 75), (44, 74), size=(12, 16))
    assert (rows.start, rows.stop, cols.start, cols.stop) == (33, 45, 59, 75)


def test_timeline_rows(tmp_path):
    t = np.array([0, 1500, 17000, 100000, 105000, 110000, 1_110_000])
    kinds = ["emit", "burst", "echo", "pan", "pan", "turn", "move"]
    fig = report.timeline(
        t, kinds, durations={"move": [1.0], "turn": [1.0]}, path=tmp_path / "t.png"
    )
    ax = fig.axes[0]
    labels = [lab.get_text() for lab in ax.get_yticklabels()]
    assert labels[::-1] == list(report.TIMELINE_ROWS)
    assert ax.get_xlim()[1] >= 1.11
    assert (tmp_path / "t.png").exists()


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def fail(tmp):
        with open(tmp, "w") as f:
            f.write("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        report.atomic_write(target, fail)
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["out.txt"]


def test_atomic_write_respects_umask(tmp_path):
    target = tmp_path / "f.txt"
    report.atomic_write(target, lambda tmp: open(tmp, "w").write("x"))
    old = os.umask(0o022)
    os.umask(old)
    assert target.stat().st_mode & 0o777 == 0o666 & ~old


# --- collisions, the hysteresis figure --------------------------------------------


def test_collisions_are_placed_where_the_robot_stood():
    from kit.rig.events import BLOCKED, MOVE, TURN

    # t_us, x, y, heading, scan: three positions, the last one of scan 2.
    traj = np.array(
        [[0, 1.0, 1.0, 0, 0], [100, 1.2, 1.0, 0, 0], [300, 1.2, 1.2, 1.57, 1]]
    )
    ev = {
        "t": np.array([90, 150, 150, 400]),
        "kind": np.array([MOVE, TURN, BLOCKED, BLOCKED]),
        "a": np.array([0.2, 1.57, 0.2, 0.25]),
        "b": np.array([0.0, 1.57, 1.57, 3.14]),
    }
    hits = report.collisions(traj, ev)
    assert hits.tolist() == [[1.2, 1.0, 1.57, 0.2, 0.0], [1.2, 1.2, 3.14, 0.25, 1.0]]
    none = dict(ev, kind=np.array([MOVE, TURN, TURN, MOVE]))
    assert report.collisions(traj, none).shape == (0, 5)


def test_map2d_marks_each_collision_and_its_refused_move():
    classes = synthetic_map()
    hits = np.array([[0.5, 0.3, 0.0, 0.2, 0], [1.1, 0.9, np.pi / 2, 0.2, 0]])
    fig = report.map2d(classes, 0.2, collisions=hits)
    ax = fig.axes[0]
    (marks,) = [ln for ln in ax.get_lines() if ln.get_marker() == "X"]
    np.testing.assert_allclose(marks.get_xydata(), [[2.5, 1.5], [5.5, 4.5]])
    assert marks.get_label() == "collision (2)"
    moves = [
        ln.get_xydata()
        for ln in ax.get_lines()
        if ln.get_color() == "red" and ln.get_marker() != "X"
    ]
    assert len(moves) == 2
    np.testing.assert_allclose(moves[0], [[2.5, 1.5], [3.5, 1.5]])
    np.testing.assert_allclose(moves[1], [[5.5, 4.5], [5.5, 5.5]], atol=1e-12)
    labels = ax.get_legend_handles_labels()[1]
    assert "collision (2)" in labels
    # Without collisions, no marker and no legend entry.
    ax = report.map2d(classes, 0.2).axes[0]
    assert not [ln for ln in ax.get_lines() if ln.get_marker() == "X"]


def test_hysteresis_figure_shows_the_state_the_flips_and_the_held_cells(tmp_path):
    state = np.array([[1, 1, -1, 0], [-1, 1, 1, 0]])
    v = np.array([[0.2, 0.9, -0.5, 0.0], [-0.3, 0.1, 0.3, 0.0]])
    flips = np.array([[2, 0, 1, 0], [0, 3, 0, 0]])
    path = tmp_path / "h.png"
    fig = report.hysteresis_figure(
        np.sign(v).astype(int), state, flips, 0.2, v=v, t_o=0.25, path=path
    )
    states, counts = fig.axes[1].images[0], fig.axes[2].images[0]
    np.testing.assert_array_equal(states.get_array(), state)
    shown = np.ma.filled(counts.get_array().astype(float), np.nan)
    np.testing.assert_array_equal(np.nan_to_num(shown), flips)
    assert np.isnan(shown[flips == 0]).all()  # no flip: left white
    # Held occupied by the comparator: state +1 with v <= T_O, (0, 0) and (1, 1).
    ringed = fig.axes[1].collections[0].get_offsets()
    np.testing.assert_allclose(sorted(map(tuple, ringed)), [(0.5, 0.5), (1.5, 1.5)])
    assert fig.axes[2].get_title() == "State flips: 6 in 3 cells"
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_hysteresis_figure_without_a_comparator_rings_nothing():
    state = np.array([[1, -1], [1, 0]])
    fig = report.hysteresis_figure(state, state, np.zeros((2, 2), int), 0.2)
    assert fig.axes[1].get_legend() is None and not fig.axes[1].collections
    assert fig.axes[2].get_title() == "State flips: 0 in 0 cells"


def test_write_map_keeps_the_grid_layers_and_refuses_to_replace_them(tmp_path):
    from kit.grid import OccupancyGrid

    grid = OccupancyGrid(6, 4, 0.2)
    grid.integrate(0.1, 0.5, 0.0, 0.8)
    path = report.write_map(tmp_path / "map.npz", grid, truth=np.ones((4, 6)))
    with np.load(path) as data:
        assert sorted(data.files) == ["flips", "p", "state", "truth", "v"]
        np.testing.assert_array_equal(data["p"], grid.p)
    with pytest.raises(TypeError, match="grid's own layers"):
        report.write_map(tmp_path / "other.npz", grid, p=np.zeros((4, 6)))
    assert not (tmp_path / "other.npz").exists()


def test_the_old_import_paths_of_the_figures_and_files_still_work():
    from kit import figures, files

    assert report.map2d is figures.map2d and report.atomic_write is files.atomic_write
    for name in report.__all__:
        assert getattr(report, name) is not None
