"""Benchmark of the occupancy grid's cone integration.

Run with ``.venv/bin/python benchmarks/bench_grid.py`` (``--quick`` for a short
run).  Side by side in one run, it measures

1. ``OccupancyGrid.integrate`` against :func:`loop_integrate`, a straightforward
   per-cell Python loop over the same equations (target: >= 100x);
2. readings per second into the paper's 75 x 45 grid (cell 0.19812 m) with 8 m
   readings, one ``integrate`` call per reading and by ``integrate_many``
   (target: >= 10,000 readings/s on one core);
3. the per-reading cost on a grid 10x larger in each direction (750 x 450),
   for the same readings (target: the same cost).

It prints the figures and their ratios; docs/benchmarks.md records them.
"""

from __future__ import annotations

import os

# One core: keep any threaded library on a single thread.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from kit import equations as eq  # noqa: E402
from kit.grid import OccupancyGrid  # noqa: E402

COLS, ROWS, CELL = 75, 45, 0.19812  # the paper's grid, sec. 8
RANGE = 8.0  # m, the readings' range (R_max)


def loop_integrate(grid, x, y, bearing, r):
    """Integrate one reading with a plain per-cell Python loop.

    The straightforward reference for :meth:`kit.grid.OccupancyGrid.integrate`:
    every cell of the grid, its centre's (delta, theta), eqs. (4)-(9) and p(M|o)
    from :mod:`kit.equations`, then the grid's update rule.  The tests check
    that ``integrate`` gives the same grid.
    """
    if r is None or not r <= grid.rmax:  # no echo (None, NaN or beyond R_max)
        if grid.no_echo == "skip":
            return
        echo, r_pe = False, grid.rmax + grid.eps
    elif r <= grid.rmin:
        return
    else:
        echo, r_pe = True, r
    for row in range(grid.rows):
        for col in range(grid.cols):
            dx = (col + 0.5) * grid.cell - x
            dy = (row + 0.5) * grid.cell - y
            delta = math.sqrt(dx * dx + dy * dy)
            theta = (math.atan2(dy, dx) - bearing + math.pi) % (2 * math.pi) - math.pi
            pe = eq.p_empty(delta, theta, r_pe, grid.eps, grid.rmin, grid.omega)
            po = eq.p_occupied(delta, theta, r_pe, grid.eps, grid.omega) if echo else 0
            if pe == 0 and po == 0:
                continue  # no evidence: the cell is not in the cone
            p_m_o = eq.measurement_likelihood(pe, po, grid.k)
            if grid.update == "paper":
                p = eq.bayes_update(grid.p[row, col], p_m_o)
                grid.p[row, col] = p
                grid.state[row, col] = eq.hysteresis(
                    grid.state[row, col], eq.certainty(p), grid.t_o, grid.t_e
                )
            else:
                lo = grid.l[row, col] + math.log(p_m_o) - math.log1p(-p_m_o)
                lo = min(max(lo, grid.l_min), grid.l_max)
                grid.l[row, col] = lo
                grid.p[row, col] = 1.0 / (1.0 + math.exp(-lo))
                grid.state[row, col] = eq.OCCUPIED if lo > 0 else eq.EMPTY


def readings(n, rng, width=COLS * CELL, height=ROWS * CELL, r=RANGE):
    """``n`` readings of range ``r`` from random poses inside the room."""
    xs = rng.uniform(0.5, width - 0.5, n)
    ys = rng.uniform(0.5, height - 0.5, n)
    bs = rng.uniform(-np.pi, np.pi, n)
    return xs, ys, bs, np.full(n, float(r))


def per_reading(make, work, repeats):
    """Best time over ``repeats`` runs of ``work(grid)`` on a fresh grid, s."""
    best = math.inf
    for _ in range(repeats):
        grid = make()
        t0 = time.perf_counter()
        work(grid)
        best = min(best, time.perf_counter() - t0)
    return best


def one_by_one(xs, ys, bs, rs):
    def work(grid):
        for reading in zip(xs, ys, bs, rs, strict=True):
            grid.integrate(*reading)

    return work


def batch(xs, ys, bs, rs):
    def work(grid):
        grid.integrate_many(xs, ys, bs, rs)

    return work


def cone_cells(make, xs, ys, bs, rs):
    """Mean number of cells a reading updates."""
    total = 0
    for reading in zip(xs, ys, bs, rs, strict=True):
        grid = make()
        grid.integrate(*reading)
        total += int((grid.state != 0).sum())
    return total / len(xs)


def inside_small_grid(xs, ys, bs, rs, eps=CELL):
    """Readings whose whole cone lies inside the 75 x 45 grid."""
    grid = OccupancyGrid(COLS, ROWS, CELL)
    keep = []
    for reading in zip(xs, ys, bs, rs, strict=True):
        _, _, b, r = reading
        a = b + np.linspace(-grid.omega / 2, grid.omega / 2, 33)
        px = reading[0] + (r + eps) * np.cos(a)
        py = reading[1] + (r + eps) * np.sin(a)
        keep.append(
            bool(np.all((px > 0) & (px < COLS * CELL) & (py > 0) & (py < ROWS * CELL)))
        )
    keep = np.array(keep)
    return xs[keep], ys[keep], bs[keep], rs[keep]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer readings")
    args = parser.parse_args(argv)
    n_loop, n_one, n_many, repeats = (
        (2, 300, 2000, 2) if args.quick else (5, 3000, 20000, 5)
    )
    rng = np.random.default_rng(2)

    def small():
        return OccupancyGrid(COLS, ROWS, CELL)

    def big():
        return OccupancyGrid(10 * COLS, 10 * ROWS, CELL)

    print(
        f"kit.grid benchmark; Python {platform.python_version()}, NumPy {np.__version__}"
    )
    print(f"grid {COLS} x {ROWS} cells of {CELL} m, {RANGE} m readings, one core")

    # 1. integrate against the per-cell loop, on the same readings.
    xs, ys, bs, rs = readings(n_loop, rng)
    g_loop = small()
    t0 = time.perf_counter()
    for reading in zip(xs, ys, bs, rs, strict=True):
        loop_integrate(g_loop, *reading)
    t_loop = (time.perf_counter() - t0) / n_loop
    g_fast = small()
    one_by_one(xs, ys, bs, rs)(g_fast)
    same = np.array_equal(g_fast.state, g_loop.state)
    diff = float(np.max(np.abs(g_fast.p - g_loop.p)))
    t_fast = per_reading(small, one_by_one(xs, ys, bs, rs), repeats * 20) / n_loop
    print("\n1. integrate vs a per-cell Python loop over the same equations")
    print(f"   loop       {t_loop * 1e3:10.2f} ms/reading   ({n_loop} readings)")
    print(f"   integrate  {t_fast * 1e6:10.1f} us/reading")
    print(f"   ratio      {t_loop / t_fast:10.0f} x   (target >= 100 x)")
    print(f"   same grid: states equal {same}, max |p difference| {diff:.1e}")

    # 2. readings per second into the 75 x 45 grid.
    xs, ys, bs, rs = readings(n_many, rng)
    t_one = (
        per_reading(
            small, one_by_one(xs[:n_one], ys[:n_one], bs[:n_one], rs[:n_one]), repeats
        )
        / n_one
    )
    t_many = per_reading(small, batch(xs, ys, bs, rs), repeats) / n_many
    cells = cone_cells(small, xs[:200], ys[:200], bs[:200], rs[:200])
    print("\n2. readings per second into the 75 x 45 grid (8 m readings)")
    print(f"   cells updated per reading  {cells:8.0f}")
    print(
        f"   integrate       {1 / t_one:10.0f} readings/s  ({t_one * 1e6:.1f} us each)"
    )
    print(
        f"   integrate_many  {1 / t_many:10.0f} readings/s  ({t_many * 1e6:.1f} us each)"
    )
    print(f"   ratio to target (10,000/s): integrate {1 / t_one / 1e4:.2f}, "
          f"integrate_many {1 / t_many / 1e4:.2f}")  # fmt: skip

    # 3. the same readings on a grid 10x larger in each direction.
    print("\n3. per-reading cost, 75 x 45 grid vs 750 x 450 grid (same readings)")
    sets = {
        "all readings": (xs[:n_one], ys[:n_one], bs[:n_one], rs[:n_one]),
        "cones inside the small grid": inside_small_grid(*readings(20 * n_one, rng)),
    }
    for label, (x, y, b, r) in sets.items():
        m = len(x)
        c_small = cone_cells(small, x[:100], y[:100], b[:100], r[:100])
        c_big = cone_cells(big, x[:100], y[:100], b[:100], r[:100])
        t_s = per_reading(small, one_by_one(x, y, b, r), repeats) / m
        t_b = per_reading(big, one_by_one(x, y, b, r), repeats) / m
        tm_s = per_reading(small, batch(x, y, b, r), repeats) / m
        tm_b = per_reading(big, batch(x, y, b, r), repeats) / m
        print(
            f"   {label} ({m} readings; cells per reading {c_small:.0f} vs {c_big:.0f})"
        )
        print(f"     integrate       {t_s * 1e6:7.1f} vs {t_b * 1e6:7.1f} us/reading,"
              f" big/small {t_b / t_s:.2f}")  # fmt: skip
        print(f"     integrate_many  {tm_s * 1e6:7.1f} vs {tm_b * 1e6:7.1f} us/reading,"
              f" big/small {tm_b / tm_s:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
