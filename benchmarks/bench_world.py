"""Ray casting: the kit's vectorised NumPy caster against shapely 2.

Side by side in one run, on the same fans (25 rays across 25 deg, the default
sensor) from the same poses, in three worlds: the paper's divided room, a
cluttered room, and a world of about 1,000 segments.  For each it prints the
time per fan, the ray-segment tests per second (rays x segments / time) and
the ratio, after checking that both find the same nearest surfaces.

shapely (a benchmark-only extra, ``pip install -e '.[bench]'``) runs as it is
best used: an ``STRtree`` of the segments built once, then per fan one
vectorised query of the rays against the tree and one vectorised
intersection of the candidate pairs.  A second shapely column queries all
fans at once, its best case, which a simulator asking one fan at a time
cannot use.

Usage::

    .venv/bin/python benchmarks/bench_world.py [--fans N] [--repeat K] [--wall]

Targets (issue 4): the kit >= 5x faster than shapely, >= 20 million ray-segment
tests per second.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import shapely
from matplotlib.path import Path

from kit.sensor import Sensor
from kit.world import Obstacle, PolygonWorld, circle, rect

CELL = 0.19812  # 0.65 ft, the paper's cells


def cells(points):
    return np.asarray(points, dtype=float) * CELL


def divided_room() -> PolygonWorld:
    room = cells([[0, 0], [75, 0], [75, 45], [0, 45]])
    walls = [
        Obstacle(cells([[30, 0], [31, 0], [31, 28], [30, 28]]), name="divider"),
        Obstacle(cells([[50, 17], [51, 17], [51, 45], [50, 45]]), name="divider 2"),
    ]
    return PolygonWorld(room, walls)


def cluttered_room() -> PolygonWorld:
    room = cells([[0, 0], [75, 0], [75, 45], [0, 45]])
    obstacles = [
        Obstacle(cells([[30, 0], [31, 0], [31, 28], [30, 28]]), name="divider"),
        Obstacle(cells([[50, 17], [51, 17], [51, 45], [50, 45]]), name="divider 2"),
        Obstacle(rect(*cells([12, 30]), 6 * CELL, 4 * CELL, math.radians(30))),
        Obstacle(rect(*cells([40, 8]), 5 * CELL, 3 * CELL, math.radians(-20))),
        Obstacle(rect(*cells([60, 6]), 4 * CELL, 4 * CELL)),
        Obstacle(circle(cells([60, 32]), 2.5 * CELL), material="rough"),
        Obstacle(circle(cells([20, 12]), 1.5 * CELL, sides=12)),
        Obstacle(cells([[36, 36], [44, 40], [40, 43]]), name="tilted"),
    ]
    return PolygonWorld(room, obstacles)


def thousand_segments(seed=0) -> PolygonWorld:
    """A 30 m x 20 m hall of 40 round pillars (24 sides each) and 10 boxes."""
    rng = np.random.default_rng(seed)
    room = [[0, 0], [30, 0], [30, 20], [0, 20]]
    placed, obstacles = [], []
    while len(obstacles) < 50:
        c = rng.uniform([1.5, 1.5], [28.5, 18.5])
        if all(np.hypot(*(c - p)) > 2.2 for p in placed):
            placed.append(c)
            if len(obstacles) < 40:
                obstacles.append(Obstacle(circle(c, rng.uniform(0.3, 0.9))))
            else:
                w, h = rng.uniform(0.4, 1.2, 2)
                obstacles.append(Obstacle(rect(*(c - 0.5), w, h, rng.uniform(0, 3))))
    return PolygonWorld(room, obstacles)


def poses(world, n, seed=1):
    """``n`` seeded sensor poses in free space (x, y, bearing)."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = world.bounds()
    solids = [Path(p) for p in world.solids()]
    out = []
    while len(out) < n:
        x, y = rng.uniform([xmin + 0.1, ymin + 0.1], [xmax - 0.1, ymax - 0.1])
        if not any(s.contains_point((x, y), radius=0.05) for s in solids):
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return out


#: The clock: CPU time of this process (steadier on a shared machine than the
#: wall clock; ``--wall`` switches).
CLOCK = time.process_time


def best_of(repeat, fn):
    times = []
    for _ in range(repeat):
        t0 = CLOCK()
        result = fn()
        times.append(CLOCK() - t0)
    return min(times), result


def run(name, world, n_fans, repeat, sensor):
    offsets = np.linspace(-sensor.fov / 2, sensor.fov / 2, sensor.rays)
    fans = [(x, y, b + offsets) for x, y, b in poses(world, n_fans)]
    seg = world.segments()
    m, rays = len(seg), sensor.rays
    xmin, ymin, xmax, ymax = world.bounds()
    reach = 2.0 * math.hypot(xmax - xmin, ymax - ymin)

    def kit_cast():
        return [world.cast(x, y, a)[0] for x, y, a in fans]

    def kit_echo():
        # Each pose read for the first time: the world keeps the ray ranges of
        # the poses it has read, and a repeat would time the look-up.
        kept = getattr(world, "_ranges_of", None)
        if kept:
            kept.clear()
        return [world.echo(x, y, a[rays // 2]) for x, y, a in fans]

    lines = shapely.linestrings(seg)
    tree = shapely.STRtree(lines)

    def shapely_fan(x, y, a):
        ends = np.stack(
            [
                np.broadcast_to([x, y], (len(a), 2)),
                np.column_stack([x + reach * np.cos(a), y + reach * np.sin(a)]),
            ],
            axis=1,
        )
        ray = shapely.linestrings(ends)
        i, j = tree.query(ray, predicate="intersects")
        hits = shapely.intersection(ray[i], lines[j])
        d = shapely.distance(shapely.points(x, y), hits)
        out = np.full(len(a), np.inf)
        np.minimum.at(out, i, d)
        return out

    def shapely_cast():
        return [shapely_fan(x, y, a) for x, y, a in fans]

    def shapely_batch():
        xs = np.repeat([f[0] for f in fans], rays)
        ys = np.repeat([f[1] for f in fans], rays)
        a = np.concatenate([f[2] for f in fans])
        ends = np.stack(
            [
                np.column_stack([xs, ys]),
                np.column_stack([xs + reach * np.cos(a), ys + reach * np.sin(a)]),
            ],
            axis=1,
        )
        ray = shapely.linestrings(ends)
        i, j = tree.query(ray, predicate="intersects")
        hits = shapely.intersection(ray[i], lines[j])
        d = shapely.distance(shapely.points(xs[i], ys[i]), hits)
        out = np.full(len(a), np.inf)
        np.minimum.at(out, i, d)
        return out

    t_kit, ours = best_of(repeat, kit_cast)
    # The raw caster: every ray against every segment, no wedge cull.
    cull, world.cull_above = world.cull_above, 10**9
    t_raw, raw = best_of(repeat, kit_cast)
    world.cull_above = cull
    same = all(np.array_equal(p, q) for p, q in zip(raw, ours, strict=True))
    t_echo, _ = best_of(repeat, kit_echo)
    t_shp, theirs = best_of(repeat, shapely_cast)
    t_batch, batch = best_of(repeat, shapely_batch)
    ours, theirs = np.concatenate(ours), np.concatenate(theirs)
    # Rays grazing a vertex may be told apart by the two at 1e-9 m: compare
    # where both met something, and count the rays where only one did.
    both = np.isfinite(ours) & np.isfinite(theirs)
    worst = float(np.max(np.abs(ours[both] - theirs[both]))) if both.any() else 0.0
    differ = int(np.sum(np.isfinite(ours) != np.isfinite(theirs)))
    agree = np.allclose(theirs, batch, equal_nan=True)
    tests = m * rays * n_fans
    per = 1e6 / n_fans
    print(f"\n{name}: {m} segments, {n_fans} fans of {rays} rays")
    rate = tests / t_raw / 1e6
    culled = "wedge cull on" if m > world.cull_above else "no cull below"
    print(f"  kit cast        {t_kit * per:9.1f} us/fan  ({culled} {world.cull_above})")
    print(f"  kit cast, raw   {t_raw * per:9.1f} us/fan  {rate:8.1f} M tests/s")
    print(f"  kit echo        {t_echo * per:9.1f} us/fan  (whole echo model)")
    print(
        f"  shapely per fan {t_shp * per:9.1f} us/fan  "
        f"{tests / t_shp / 1e6:8.1f} M tests/s  ratio {t_shp / t_kit:6.1f}x"
    )
    print(
        f"  shapely batched {t_batch * per:9.1f} us/fan  "
        f"{tests / t_batch / 1e6:8.1f} M tests/s  ratio {t_batch / t_kit:6.1f}x"
    )
    print(
        f"  agreement: max |kit - shapely| = {worst:.1e} m, rays hit by one only:"
        f" {differ}, batched == per fan: {agree}, cull == raw: {same}"
    )
    return t_shp / t_kit, tests / t_raw


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fans", type=int, default=600, help="fans per world")
    parser.add_argument("--repeat", type=int, default=3, help="best of K runs")
    parser.add_argument("--wall", action="store_true", help="time by the wall clock")
    args = parser.parse_args(argv)
    global CLOCK
    if args.wall:
        CLOCK = time.perf_counter
    sensor = Sensor()
    clock = "wall-clock" if args.wall else "CPU (time.process_time)"
    print(
        f"numpy {np.__version__}, shapely {shapely.__version__}; "
        f"{clock} times, best of {args.repeat} runs"
    )
    results = {}
    for name, make in (
        ("divided room", divided_room),
        ("cluttered room", cluttered_room),
        ("1,000-segment hall", thousand_segments),
    ):
        results[name] = run(name, make(), args.fans, args.repeat, sensor)
    print("\nsummary (targets: >= 5x shapely per fan, >= 20 M raw tests/s)")
    for name, (ratio, rate) in results.items():
        speed = "ok" if ratio >= 5 else "BELOW 5x"
        rate_ok = "ok" if rate >= 20e6 else "below 20 M (per-call overhead bound)"
        print(
            f"  {name:20s} {ratio:6.1f}x {speed:8s}  {rate / 1e6:8.1f} M tests/s "
            f"{rate_ok}"
        )


if __name__ == "__main__":
    main()
