"""kit.geometry: the base's collision test."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kit import geometry
from kit import scenario as ks
from kit.geometry import Walls, path_clear

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("n", [1, 3, 8, 24, 25, 40])
def test_a_path_is_clear_of_all_surfaces_iff_of_each(n):
    rng = np.random.default_rng(n)
    segs = rng.uniform(0, 4, size=(n, 2, 2))
    walls = Walls(segs)
    for _ in range(200):
        p = rng.uniform(0, 4, 2)
        q = p + rng.normal(0, 0.3, 2)
        each = all(Walls(segs[i : i + 1]).clear(p, q, 0.1) for i in range(n))
        assert walls.clear(p, q, 0.1) == each == path_clear(segs, p, q, 0.1)


def test_no_surfaces_and_a_standing_still_path():
    assert Walls(np.empty((0, 2, 2))).clear((0, 0), (1, 1), 0.5)
    assert path_clear(None, (0, 0), (1, 1), 0.5)
    assert path_clear([], (0, 0), (1, 1), 0.5)
    wall = [[[1.0, -1.0], [1.0, 1.0]]]
    assert path_clear(wall, (0.5, 0), (0.5, 0), 0.1)
    assert not path_clear(wall, (0.95, 0), (0.95, 0), 0.1)


def test_the_loop_and_the_vectorised_test_agree_on_the_shipped_rooms(monkeypatch):
    """Walls.clear runs a plain-Python loop up to geometry._SMALL surfaces
    and NumPy above: on every shipped room's moves, both give one answer."""
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        world = ks.load(path).world
        walls = Walls(world.segments())
        rng = np.random.default_rng(3)
        xmin, ymin, xmax, ymax = world.bounds()
        for p in rng.uniform([xmin, ymin], [xmax, ymax], (300, 2)):
            q = p + rng.normal(0, 0.3, 2)
            monkeypatch.setattr(geometry, "_SMALL", 10**9)
            loop = walls.clear(p, q, 0.3)
            monkeypatch.setattr(geometry, "_SMALL", 0)
            assert walls.clear(p, q, 0.3) == loop


def test_the_box_of_the_path_skips_only_the_surfaces_beyond_the_clearance():
    # 30 surfaces far away (the NumPy test), and one wall at x = 1.
    far = [[[10.0 + i, 10.0], [10.0 + i, 11.0]] for i in range(30)]
    walls = Walls(np.array([[[1.0, -1.0], [1.0, 1.0]], *far]))
    assert walls.n > geometry._SMALL
    assert walls.clear((0.0, 0.0), (0.899, 0.0), 0.1)
    assert not walls.clear((0.0, 0.0), (0.901, 0.0), 0.1)
    # Along the wall's end: its box is within the clearance of the path's.
    assert not walls.clear((1.05, 1.05), (1.05, 1.5), 0.1)
    assert walls.clear((1.15, 1.05), (1.15, 1.5), 0.1)
