"""The ray caster and the echo model give, bit for bit, what they gave before
kit.world became a package with one caster.

``tests/fixtures/cast_before.npz`` was written by this file's :func:`record`
(``python tests/test_cast_before.py``) on the kit's code before that change:
the worlds of every shipped scenario, a 1,000-surface hall (the wedge-culled
path), a piston sensor and a one-ray sensor; from each, poses the rig takes
(headings a multiple of 90 deg, every pan step, level and tilted beams), rays
grazing the surfaces, rays aimed exactly at vertices, rays from outside the
room (misses) and sensors at 0 to 5 cm from a wall.  For each pose it keeps
:meth:`PolygonWorld.cast` of the fan (``t``, ``j``), each ray's range after
the echo model (``_ranges``), and the echo with and without a generator (two
pings from one pose).  Do not re-record it to make a change pass.
"""

from __future__ import annotations

import functools
import math
import os
import sys
from dataclasses import replace
from pathlib import Path

if __name__ == "__main__":  # as the tests run NumPy (see the root conftest.py)
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")

import numpy as np
import pytest

from kit import scenario as ks
from kit.world import Obstacle, PolygonWorld, cast_rays, circle, rect

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "cast_before.npz"
STEP = math.radians(1.8)  # robot.pan_step and robot.tilt_step


def hall(seed=0) -> PolygonWorld:
    """benchmarks/bench_world.py's 30 m x 20 m hall: 40 pillars, 10 boxes."""
    rng = np.random.default_rng(seed)
    placed, obstacles = [], []
    while len(obstacles) < 50:
        c = rng.uniform([1.5, 1.5], [28.5, 18.5])
        if all(np.hypot(*(c - p)) > 2.2 for p in placed):
            placed.append(c)
            if len(obstacles) < 40:
                obstacles.append(Obstacle(circle(c, rng.uniform(0.3, 0.9))))
            else:
                w, h = rng.uniform(0.4, 1.2, 2)
                low = rng.uniform(0.3, 0.9) if len(obstacles) % 2 else None
                obstacles.append(
                    Obstacle(rect(*(c - 0.5), w, h, rng.uniform(0, 3)), height=low)
                )
    return PolygonWorld([[0, 0], [30, 0], [30, 20], [0, 20]], obstacles)


@functools.cache
def worlds() -> dict[str, PolygonWorld]:
    out = {}
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        out[path.stem] = ks.load(path).world
    out["hall"] = hall()
    cl = out["cluttered_room"]
    out["piston"] = PolygonWorld(
        cl.boundary,
        cl.obstacles,
        materials=cl.materials,
        sensor=replace(cl.sensor, pattern="piston"),
    )
    out["one_ray"] = PolygonWorld(
        cl.boundary,
        cl.obstacles,
        materials=cl.materials,
        sensor=replace(cl.sensor, rays=1, fov=0.0),
    )
    return out


def poses(world: PolygonWorld, seed: int) -> np.ndarray:
    """``(n, 4)`` poses ``x, y, bearing, tilt`` of every kind the module names."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = world.bounds()
    seg = world.segments()
    a, b = seg[:, 0], seg[:, 1]
    e = b - a
    n = np.column_stack([-e[:, 1], e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
    tilts = [0.0] * 6 + [k * STEP for k in range(-6, 7) if k]
    out = []
    # The rig: headings a multiple of 90 deg, every pan step (bearing h + pan - pi/2).
    for _ in range(120):
        x, y = rng.uniform([xmin, ymin], [xmax, ymax])
        h = rng.integers(4) * 0.5 * math.pi
        pan = rng.integers(101) * STEP
        out.append((x, y, h + pan - 0.5 * math.pi, rng.choice(tilts)))
    # Grazing: from a point on a surface's line, along it (and a hair off it).
    for _ in range(30):
        j = rng.integers(len(seg))
        u = rng.choice([-0.5, -1e-9, 0.0, 0.3, 1.0])
        p = a[j] + u * e[j] + rng.choice([0.0, 1e-12, -1e-12, 1e-9]) * n[j]
        ang = math.atan2(e[j, 1], e[j, 0]) + rng.choice([0.0, math.pi])
        out.append((p[0], p[1], ang, rng.choice([0.0, 0.0, STEP])))
    # Corners: the fan's centre (or its edge) exactly at a vertex.
    half = 0.5 * world.sensor.fov
    for _ in range(30):
        v = seg[rng.integers(len(seg)), rng.integers(2)]
        x, y = rng.uniform([xmin, ymin], [xmax, ymax])
        off = rng.choice([0.0, half, -half, 0.5 * world._half_spacing])
        out.append((x, y, math.atan2(v[1] - y, v[0] - x) + off, rng.choice(tilts)))
    # Misses: from outside the room, facing away (and some facing in).
    for _ in range(10):
        x, y = rng.choice([xmin - 1, xmax + 1]), rng.uniform(ymin - 1, ymax + 1)
        ang = math.atan2(y - 0.5 * (ymin + ymax), x - 0.5 * (xmin + xmax))
        out.append((x, y, ang + rng.choice([0.0, 0.3, math.pi]), 0.0))
    # Near walls: 0 to 5 cm from a surface, on its free side, facing it or not.
    for _ in range(30):
        j = rng.integers(len(seg))
        d = rng.choice([0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.05])
        p = a[j] + rng.uniform(0, 1) * e[j] + d * n[j]
        face = math.atan2(-n[j, 1], -n[j, 0])
        out.append((p[0], p[1], face + rng.uniform(-1.5, 1.5), rng.choice(tilts)))
    return np.array(out, dtype=float)


def measure(world: PolygonWorld, pose: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Everything the fixture keeps of one world at ``pose``."""
    ts, js, rs, e0, e1 = [], [], [], [], []
    rng = np.random.default_rng(seed)
    for x, y, bearing, tilt in pose:
        alpha = bearing + world._offsets
        t, j = world.cast(x, y, alpha, tilt)
        ts.append(t)
        js.append(j)
        rs.append(world._ranges(x, y, bearing, tilt))
        r = world.echo(x, y, bearing, tilt)
        e0.append(np.nan if r is None else r)
        for _ in range(2):  # a cone's two pings, the second from the kept ranges
            r = world.echo(x, y, bearing, tilt, rng)
            e1.append(np.nan if r is None else r)
    # A full circle of rays (no wedge cull) from the first poses.
    circle_t, circle_j = [], []
    ring = np.linspace(-math.pi, math.pi, 240, endpoint=False)
    for x, y, _, tilt in pose[:4]:
        t, j = world.cast(x, y, ring, tilt)
        circle_t.append(t)
        circle_j.append(j)
    seg = world.segments()
    lesson = [
        cast_rays(x, y, ring[::3], seg[:, 0], seg[:, 1]) for x, y, _, _ in pose[4:8]
    ]
    t = np.array(ts)
    r = np.array(rs)
    differ = r != t  # the ranges are mostly the cast's: keep where they are not
    return {
        "pose": pose,
        "t": t,
        "j": np.array(js, dtype=np.int16),
        "r_at": np.packbits(differ),
        "r_val": r[differ],
        "echo": np.array(e0),
        "echo_rng": np.array(e1),
        "circle_t": np.array(circle_t),
        "circle_j": np.array(circle_j, dtype=np.int16),
        "lesson_t": np.array([p[0] for p in lesson]),
        "lesson_j": np.array([p[1] for p in lesson], dtype=np.int16),
    }


def record(path: Path = FIXTURE) -> None:
    data = {}
    assert list(worlds()) == NAMES
    for k, (name, world) in enumerate(worlds().items()):
        for key, value in measure(world, poses(world, 100 + k), 200 + k).items():
            data[f"{name}/{key}"] = value
    np.savez_compressed(path, **data)


@pytest.fixture(scope="module")
def before():
    with np.load(FIXTURE) as f:
        return {k: f[k] for k in f.files}


NAMES = [p.stem for p in sorted((ROOT / "scenarios").glob("*.yaml"))]
NAMES += ["hall", "piston", "one_ray"]


@pytest.mark.parametrize("name", NAMES)
def test_cast_and_echo_are_bit_for_bit_as_before(name, before):
    world = worlds()[name]
    k = NAMES.index(name)
    pose = before[f"{name}/pose"]
    np.testing.assert_array_equal(poses(world, 100 + k), pose)
    got = measure(world, pose, 200 + k)
    for key, value in got.items():
        np.testing.assert_array_equal(value, before[f"{name}/{key}"], err_msg=key)


if __name__ == "__main__":
    record(Path(sys.argv[1]) if len(sys.argv) > 1 else FIXTURE)
    print(FIXTURE, FIXTURE.stat().st_size, "bytes")
