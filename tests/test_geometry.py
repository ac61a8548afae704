"""kit.geometry: the base's collision test."""

from __future__ import annotations

import numpy as np
import pytest

from kit import scenario as ks
from kit.geometry import Walls, path_clear

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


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


def test_the_shipped_rooms_refuse_the_same_moves_as_before():
    """Every shipped room, moves from a seeded generator: the answers of the
    plain-Python test the small rooms once used, written out here."""
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        world = ks.load(path).world
        segs = world.segments()
        walls = Walls(segs)
        rng = np.random.default_rng(3)
        xmin, ymin, xmax, ymax = world.bounds()
        for p in rng.uniform([xmin, ymin], [xmax, ymax], (300, 2)):
            q = p + rng.normal(0, 0.3, 2)
            assert walls.clear(p, q, 0.3) == _clear_loop(segs, p, q, 0.3)


def _clear_loop(segs, p0, p1, clearance):
    """The collision test one surface at a time, in plain Python."""
    px, py = float(p0[0]), float(p0[1])
    qx, qy = float(p1[0]), float(p1[1])
    rx, ry = qx - px, qy - py
    rr = rx * rx + ry * ry
    c2 = clearance * clearance
    for (ax, ay), (bx_, by_) in segs.tolist():
        bx, by = bx_ - ax, by_ - ay
        ll = bx * bx + by * by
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
