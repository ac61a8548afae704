"""Speed of the SimPy rig and of ``kit run``, side by side in one run.

Prints, for the paper's cluttered room (four scans, stopped at (71, 16)):

1. ``kit run scenarios/cluttered_room.yaml`` in a child process pinned to one
   core, figures included: wall time and CPU time (target: <= 10 s wall);
2. the run's ``realtime_factor``, simulated seconds per wall second (target:
   >= 100);
3. SimPy events per second: a bare ``yield env.timeout(1)`` loop, the kit's
   process model alone (the same SimRig, steppers, ping clock and controller
   with NN1, on an analytic box room and a grid that records nothing), and the
   whole run (with the world's ray casting and the grid's cone projection);
   ratios to the bare loop (target: the process model >= 30 %).

Events per second are per CPU second of this process (``time.process_time``),
each the best of a few interleaved repeats, so that other work on a shared
machine counts as little as it can; ``kit run`` is timed twice (wall clock),
its CPU time beside it shows what contention added.

Run: ``.venv/bin/python benchmarks/bench_sim.py`` (``make bench`` runs it too).
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import simpy

from kit import nets, sim
from kit import scenario as ks
from kit.grid import OccupancyGrid

ROOT = Path(__file__).resolve().parents[1]
CLUTTERED = ROOT / "scenarios" / "cluttered_room.yaml"


def bare_loop(n: int = 300_000) -> float:
    """Events per second of a bare SimPy timeout loop (per CPU second)."""
    env = simpy.Environment()

    def proc(env):
        timeout = env.timeout
        for _ in range(n):
            yield timeout(1)

    env.process(proc(env))
    t0 = time.process_time()
    env.run()
    dt = time.process_time() - t0
    return sim.sim_events(env) / dt


class Box:
    """An analytic rectangular room: one ray along the beam's axis."""

    def __init__(self, w, h):
        self.w, self.h = w, h

    def echo(self, x, y, bearing, tilt=0.0, rng=None):
        c, s = math.cos(bearing), math.sin(bearing)
        ts = []
        if c > 1e-12:
            ts.append((self.w - x) / c)
        if c < -1e-12:
            ts.append(-x / c)
        if s > 1e-12:
            ts.append((self.h - y) / s)
        if s < -1e-12:
            ts.append(-y / s)
        r = min(ts)
        return r if r <= 8.0 else None

    def segments(self):
        w, h = self.w, self.h
        return np.array(
            [[[0, 0], [w, 0]], [[w, 0], [w, h]], [[w, h], [0, h]], [[0, h], [0, 0]]]
        )


class NoGrid:
    """A grid that records nothing: the controller's map calls cost ~0."""

    def __init__(self, rows, cols, omega, eps):
        self.v = np.zeros((rows, cols))
        self.omega, self.eps = omega, eps  # what NN1's "pings" reading reads

    def integrate(self, x, y, bearing, r):
        pass

    def visit(self, x0, y0, x1, y1):
        pass

    def arc_cells(self, x, y, bearing, r, n=4):
        return np.zeros(n, dtype=int), np.zeros(n, dtype=int)

    def g2w(self, cols, rows):
        return np.zeros(len(cols)), np.zeros(len(rows))


def process_model(sc) -> tuple[float, int, float]:
    """Events per CPU second of the process model alone (and its realtime factor)."""
    g = sc.grid
    # The beam width and band NN1's reading takes from the run's grid.
    real = OccupancyGrid(int(g.cols), int(g.rows), float(g.cell), **dict(sc.model))
    world = Box(g.cols * g.cell, g.rows * g.cell)
    plan = sim.plan_of(sc)
    env = simpy.Environment()
    rig = sim.SimRig(
        env, world, sc.sensor, sc.robot, pose=plan.scans[0], clearance=0.5 * g.cell
    )
    proc = env.process(
        sim.controller(
            rig,
            NoGrid(g.rows, g.cols, real.omega, real.eps),
            nets.load_nn1(),
            nets.choose_direction,
            plan,
            place=rig.place,
        )
    )
    t0 = time.process_time()
    env.run(until=proc)
    dt = time.process_time() - t0
    n = sim.sim_events(env)
    return n / dt, n, env.now / 1e6 / dt


def kit_run_one_core() -> tuple[float, float, dict]:
    """Wall and CPU seconds of ``kit run`` on the cluttered room, one core."""
    out = Path(tempfile.mkdtemp(prefix="bench_sim_"))
    cpu = sorted(os.sched_getaffinity(0))[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "kit", "run", str(CLUTTERED), "--out", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
        preexec_fn=lambda: os.sched_setaffinity(0, {cpu}),
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    metrics = json.loads((out / "metrics.json").read_text())
    return wall, cpu_s, metrics


def main(repeats: int = 5) -> int:
    sc = ks.load(CLUTTERED)
    nets.load_nn1()  # loaded once, outside the timings
    process_model(sc)  # warm-up: first calls of NumPy and the nets
    # Side by side, interleaved, best of `repeats` (the machine may be shared).
    bares, models = [], []
    for _ in range(repeats):
        bares.append(bare_loop())
        models.append(process_model(sc))
    bare = max(bares)
    model, model_events, model_rt = max(models)
    runs = [kit_run_one_core() for _ in range(2)]
    wall, cpu_s, m = min(runs, key=lambda r: r[0])
    run_events = m["simpy_events"] / m["wall_time_s"]
    print(f"bench_sim: {CLUTTERED.relative_to(ROOT)}, {os.cpu_count()} cpus seen")
    print(
        f"  kit run (one core, figures included)  {wall:6.2f} s wall, "
        f"{cpu_s:6.2f} s cpu   (target <= 10 s wall)"
    )
    print(
        f"  realtime factor of the run             {m['realtime_factor']:6.0f}x "
        f"({m['sim_time_s']:.0f} s simulated in {m['wall_time_s']:.2f} s)  "
        "(target >= 100x)"
    )
    print(f"  SimPy events/s, bare timeout loop      {bare:10.0f}   1.00")
    print(
        f"  SimPy events/s, kit process model      {model:10.0f}   "
        f"{model / bare:.2f}  ({model_events} events, realtime {model_rt:.0f}x)  "
        "(target >= 0.30)"
    )
    print(
        f"  SimPy events/s, whole run              {run_events:10.0f}   "
        f"{run_events / bare:.2f}  ({m['simpy_events']} events, per wall second; "
        "world echoes and grid included)"
    )
    ok = wall <= 10 and m["realtime_factor"] >= 100 and model / bare >= 0.30
    print("  targets met" if ok else "  TARGETS NOT MET")
    return 0


if __name__ == "__main__":
    sys.exit(main())
