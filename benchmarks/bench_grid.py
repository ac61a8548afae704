"""Benchmark of the occupancy grid's cone integration.

Run with ``.venv/bin/python benchmarks/bench_grid.py`` (``--quick`` for a short
run).  Side by side in one run, it measures

1. ``OccupancyGrid.integrate`` against :func:`loop_integrate`, a tight per-cell
   Python loop with the same arithmetic written out (target: >= 100x), and
   ``integrate``'s fixed price, that of 0.5 m readings of a few cells: the
   loop's time over it is the ratio's bound were the cells free;
2. readings per second into the paper's 75 x 45 grid (cell 0.19812 m) with 8 m
   readings, one ``integrate`` call per reading and by ``integrate_many``
   (target: >= 10,000 readings/s on one core);
3. the per-reading cost on a grid 10x larger in each direction (750 x 450),
   for the same readings (target: the same cost).

It prints the figures and their ratios; docs/benchmarks.md records them.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # one core: keep threaded libraries on one thread
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from kit.grid import OccupancyGrid  # noqa: E402

COLS, ROWS, CELL = 75, 45, 0.19812  # the paper's grid, sec. 8
RANGE = 8.0  # m, the readings' range (R_max)


def loop_integrate(grid, x, y, bearing, r):
    """Integrate one reading with a tight per-cell Python loop.

    The straightforward reference for :meth:`kit.grid.OccupancyGrid.integrate`:
    every cell of the grid, its centre's (delta, theta), eqs. (4)-(9),
    p(M|o) and the grid's update rule, with the arithmetic of
    :mod:`kit.equations` written out in the loop (no function call per cell
    but ``math``'s), as a plain-Python programmer would.  The benchmark
    checks that ``integrate`` gives the same grid.
    """
    if r is None or not r <= grid.rmax:  # no echo (None, NaN or beyond R_max)
        if grid.no_echo == "skip":
            return
        echo, r_pe = False, grid.rmax + grid.eps
    elif r <= grid.rmin:
        return
    else:
        echo, r_pe = True, r
    sqrt, atan2, log, log1p, exp = math.sqrt, math.atan2, math.log, math.log1p, math.exp
    pi, two_pi = math.pi, 2 * math.pi
    cell, eps, rmin, omega, k = grid.cell, grid.eps, grid.rmin, grid.omega, grid.k
    half, span, near = omega / 2, r_pe - eps - rmin, r_pe - eps
    paper = grid.update in ("bayes", "paper")
    t_o, t_e, l_min, l_max = grid.t_o, grid.t_e, grid.l_min, grid.l_max
    ps, states, ls = grid.p, grid.state, grid.l
    for row in range(grid.rows):
        dy = (row + 0.5) * cell - y
        p_row, s_row = ps[row], states[row]
        for col in range(grid.cols):
            dx = (col + 0.5) * cell - x
            delta = sqrt(dy * dy + dx * dx)
            theta = (atan2(dy, dx) + (pi - bearing)) % two_pi - pi
            if abs(theta) > half:
                continue  # outside the beam: eqs. (6) and (9) vanish
            p_theta = 1.0 - (2.0 * theta / omega) ** 2  # eqs. (6), (9)
            pe = po = 0.0
            if rmin <= delta <= near and span > 0:
                pe = (1.0 - ((delta - rmin) / span) ** 2) * p_theta  # eqs. (4), (5)
            if echo and abs(delta - r_pe) <= eps:
                po = (1.0 - ((delta - r_pe) / eps) ** 2) * p_theta  # eqs. (7), (8)
            if pe + po <= 0:
                continue  # no evidence: the cell is not in the cone
            p_m_o = 0.5 + 0.5 * k * (po - pe)
            if paper:
                p = p_row[col]
                num = p_m_o * p
                p = num / (num + (1.0 - p_m_o) * (1.0 - p))  # eq. (13)
                p_row[col] = p
                v = 2.0 * p - 1.0
                occupied = v >= t_e if s_row[col] == 1 else v > t_o  # Fig 12
                s_row[col] = 1 if occupied else -1
            else:
                lo = ls[row, col] + (log(p_m_o) - log1p(-p_m_o))
                lo = min(max(lo, l_min), l_max)
                ls[row, col] = lo
                p_row[col] = 1.0 / (1.0 + exp(-lo))
                s_row[col] = 1 if lo > 0 else -1


def readings(n, rng, width=COLS * CELL, height=ROWS * CELL, r=RANGE):
    """``n`` readings of range ``r`` from random poses inside the room."""
    xs = rng.uniform(0.5, width - 0.5, n)
    ys = rng.uniform(0.5, height - 0.5, n)
    bs = rng.uniform(-np.pi, np.pi, n)
    return xs, ys, bs, np.full(n, float(r))


#: The clock: CPU time of this process by default, so that other jobs sharing
#: the machine's cores do not count (``--wall`` for wall-clock time).
CLOCK = time.process_time


def best_time(make, work, repeats):
    """Best time over ``repeats`` runs of ``work(grid)``, each on a fresh grid, s."""
    best = math.inf
    for _ in range(repeats):
        grid = make()
        t0 = CLOCK()
        work(grid)
        best = min(best, CLOCK() - t0)
    return best


def one_by_one(xs, ys, bs, rs):
    """One ``integrate`` call per reading."""
    readings = list(
        zip(xs.tolist(), ys.tolist(), bs.tolist(), rs.tolist(), strict=True)
    )

    def work(grid):
        for reading in readings:
            grid.integrate(*reading)

    return work


def batch(xs, ys, bs, rs):
    """One ``integrate_many`` call for all the readings."""

    def work(grid):
        grid.integrate_many(xs, ys, bs, rs)

    return work


def cells_per_reading(make, xs, ys, bs, rs):
    """Mean number of cells one reading updates."""
    total = 0
    for reading in zip(xs, ys, bs, rs, strict=True):
        grid = make()
        grid.integrate(*reading)
        total += int((grid.state != 0).sum())
    return total / len(xs)


def inside_small_grid(xs, ys, bs, rs, eps=CELL):
    """The readings whose whole cone lies inside the 75 x 45 grid."""
    omega = OccupancyGrid(COLS, ROWS, CELL).omega
    keep = np.zeros(len(xs), dtype=bool)
    for i, (x, y, b, r) in enumerate(zip(xs, ys, bs, rs, strict=True)):
        a = b + np.linspace(-omega / 2, omega / 2, 65)
        px, py = x + (r + eps) * np.cos(a), y + (r + eps) * np.sin(a)
        keep[i] = ((px > 0) & (px < COLS * CELL) & (py > 0) & (py < ROWS * CELL)).all()
    return xs[keep], ys[keep], bs[keep], rs[keep]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run")
    parser.add_argument("--wall", action="store_true", help="time by wall clock")
    args = parser.parse_args(argv)
    global CLOCK
    CLOCK = time.perf_counter if args.wall else time.process_time
    n_loop, n_one, n_many, repeats = (
        (2, 300, 2000, 2) if args.quick else (5, 2000, 20000, 7)
    )
    rng = np.random.default_rng(2)

    def small():
        return OccupancyGrid(COLS, ROWS, CELL)

    def big():
        return OccupancyGrid(10 * COLS, 10 * ROWS, CELL)

    flags = " --quick" * args.quick + " --wall" * args.wall
    clock = "wall-clock" if args.wall else "CPU (time.process_time)"
    print(f"kit.grid benchmark: benchmarks/bench_grid.py{flags}")
    print(f"Python {platform.python_version()}, NumPy {np.__version__}, one process")
    print(f"grid {COLS} x {ROWS} cells of {CELL} m, readings of {RANGE} m from random")
    print(f"poses in the room; {clock} times, the best of {repeats} runs")

    # 1. integrate against the per-cell loop, on the same readings.
    xs, ys, bs, rs = readings(n_loop, rng)
    g_loop = small()
    t0 = CLOCK()
    for reading in zip(xs, ys, bs, rs, strict=True):
        loop_integrate(g_loop, *reading)
    t_loop = (CLOCK() - t0) / n_loop
    g_fast = small()
    one_by_one(xs, ys, bs, rs)(g_fast)
    same = np.array_equal(g_fast.state, g_loop.state)
    diff = float(np.max(np.abs(g_fast.p - g_loop.p)))
    t_fast = best_time(small, one_by_one(xs, ys, bs, rs), 20 * repeats) / n_loop
    print("\n1. integrate against a tight per-cell Python loop, arithmetic inlined")
    print(f"   loop        {t_loop * 1e3:9.1f} ms per reading ({n_loop} readings)")
    print(f"   integrate   {t_fast * 1e6:9.1f} us per reading")
    print(f"   ratio       {t_loop / t_fast:9.0f} x  (target >= 100 x)")
    print(f"   same map: states equal {same}, largest |p difference| {diff:.1e}")
    # The price of a reading whatever its cells: short readings of a few cells.
    few = readings(n_loop, rng, r=0.5)
    t_few = best_time(small, one_by_one(*few), 20 * repeats) / n_loop
    n_few = cells_per_reading(small, *few)
    print(
        f"   integrate of 0.5 m readings ({n_few:.0f} cells each) "
        f"{t_few * 1e6:.1f} us: were the cells free, the ratio would be "
        f"{t_loop / t_few:.0f} x"
    )

    # 2. readings per second into the 75 x 45 grid.
    xs, ys, bs, rs = readings(n_many, rng)
    head = (xs[:n_one], ys[:n_one], bs[:n_one], rs[:n_one])
    t_one = best_time(small, one_by_one(*head), repeats) / n_one
    t_many = best_time(small, batch(xs, ys, bs, rs), repeats) / n_many
    cells = cells_per_reading(small, *(a[:200] for a in head))
    print(f"\n2. readings per second into the {COLS} x {ROWS} grid")
    print(f"   cells updated per reading   {cells:6.0f}")
    for label, t in (("integrate", t_one), ("integrate_many", t_many)):
        print(
            f"   {label:15s} {1 / t:8.0f} readings/s ({t * 1e6:5.1f} us each), "
            f"{1 / t / 1e4:.2f} x the target of 10,000/s"
        )

    # 3. the same readings on a grid 10x larger in each direction.
    print(
        f"\n3. per-reading cost, {COLS} x {ROWS} grid against {10 * COLS} x {10 * ROWS}"
    )
    sets = {
        "readings whose cones lie inside the small grid": inside_small_grid(
            *readings(20 * n_one, rng)
        ),
        "all readings (the small grid's walls clip many cones)": head,
    }
    for label, reading_set in sets.items():
        m = len(reading_set[0])
        sample = tuple(a[:100] for a in reading_set)
        c_small = cells_per_reading(small, *sample)
        c_big = cells_per_reading(big, *sample)
        print(f"   {label}: {m} readings, {c_small:.0f} and {c_big:.0f} cells each")
        for name, how in (("integrate", one_by_one), ("integrate_many", batch)):
            t_s = t_b = math.inf
            for _ in range(repeats):  # interleaved, so that load hits both alike
                t_s = min(t_s, best_time(small, how(*reading_set), 1) / m)
                t_b = min(t_b, best_time(big, how(*reading_set), 1) / m)
            per_cell = (t_b / c_big) / (t_s / c_small)
            print(
                f"     {name:15s} {t_s * 1e6:6.1f} and {t_b * 1e6:6.1f} us per reading,"
                f" big / small {t_b / t_s:.2f} (target 1), per cell {per_cell:.2f}"
            )


if __name__ == "__main__":
    main()
