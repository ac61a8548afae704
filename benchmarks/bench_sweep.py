"""Throughput of ``kit sweep`` on Dask against a plain serial loop, side by side.

Run with ``.venv/bin/python benchmarks/bench_sweep.py`` (``--quick`` for 16
runs instead of 64).  In one run it measures

1. a 64-run sweep of the divided room (16 seeds x omega 20, 30 deg x the two
   update rules): a plain serial loop of ``kit.sim.run`` in this process, then
   ``kit sweep`` with 2 workers (the embedded ``LocalCluster``, its start
   included); runs per minute and their ratio (target: >= 1.7x on 2 cores);
   beside them the machine's own ceiling: the same runs split between two
   bare processes (``multiprocessing``, started and warm before the clock
   starts), each a plain loop of ``kit.sim.run``: no Dask, no cluster start,
   no table, no figures, so no sweep engine can beat its ratio here;
2. the engine's own cost per run (submitting the task, sending the job and the
   row, writing the row to results.csv with its fsync): ``kit sweep``'s
   machinery on 200 jobs that do nothing but return a row of the same size, on
   one worker (target: < 50 ms per run);
3. ``kit.sim.run`` of the cluttered room (4 scans): CPU seconds, best of 5
   (target: <= 0.5 s).

Wall-clock figures depend on what else the machine runs: the load average is
printed beside them.  docs/benchmarks.md records the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import re
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DIVIDED = ROOT / "scenarios" / "divided_room.yaml"
CLUTTERED = ROOT / "scenarios" / "cluttered_room.yaml"


def sweep_file(folder: Path, seeds: int) -> Path:
    path = folder / "bench.yaml"
    path.write_text(
        textwrap.dedent(
            f"""
            scenario: {DIVIDED}
            seeds: "1..{seeds}"
            axes:
              model.omega: [20, 30]
              model.update: [paper, logodds]
            """
        )
    )
    return path


def serial(sweep) -> tuple[float, float]:
    """Wall and CPU seconds of a plain loop of kit.sim.run over the sweep's runs."""
    from kit import scenario as ks
    from kit import sim

    t0, c0 = time.perf_counter(), time.process_time()
    for run in sweep.runs:
        sim.run(ks.from_dict(run.raw, run.scenario), seed=run.seed)
    return time.perf_counter() - t0, time.process_time() - c0


def _start() -> None:
    """A bare process set up as Dask's nanny sets up a worker (threaded
    libraries on one thread), its kit imported as :func:`serial`'s is."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"  # before NumPy is imported
    from kit import scenario, sim  # noqa: F401


def _warm(_) -> None:
    time.sleep(0.3)  # long enough for each process to take one


def _loop(jobs) -> float:
    """CPU seconds of a plain loop of kit.sim.run over ``jobs`` in this process."""
    from kit import scenario as ks
    from kit import sim

    c0 = time.process_time()
    for raw, name, seed in jobs:
        sim.run(ks.from_dict(raw, name), seed=seed)
    return time.process_time() - c0


def ceiling(sweep, processes: int = 2) -> tuple[float, float]:
    """Wall seconds of the sweep's runs split between ``processes`` bare
    processes (every other run to each), and their CPU seconds in all."""
    import multiprocessing as mp

    jobs = [(run.raw, run.scenario, run.seed) for run in sweep.runs]
    with mp.get_context("spawn").Pool(processes, _start) as pool:
        pool.map(_warm, range(processes), chunksize=1)
        t0 = time.perf_counter()
        cpu = pool.map(_loop, [jobs[i::processes] for i in range(processes)], 1)
        return time.perf_counter() - t0, sum(cpu)


def on_dask(path: Path, out: Path, workers: int) -> tuple[float, float]:
    """Wall seconds of ``kit sweep`` (cluster start, runs, table, figures), and
    of its runs alone (from the cluster ready to the last row, as it prints)."""
    from kit.cli import main

    args = ["sweep", str(path), "--out", str(out), "--workers", str(workers)]
    t0 = time.perf_counter()
    text = io.StringIO()
    with contextlib.redirect_stdout(text):  # its summary table
        code = main([*args, "--quiet"])
    wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(f"kit sweep failed with status {code}")
    runs = float(re.search(r"run\(s\) in ([0-9.]+) s", text.getvalue()).group(1))
    return wall, runs


def null_job(job):
    """A job that does no work and returns a row of a real run's size."""
    return {
        "metrics": {f"metric_{i}": 0.5 for i in range(30)},
        "error": None,
        "map": None,
        "kit_version": "bench",
        "wall_time_s": 0.0,
    }


def engine_overhead(n: int, folder: Path) -> float:
    """Seconds per run of the engine alone (task, transfer, row written)."""
    from kit.sweep import engine, spec
    from kit.sweep.table import Table

    run = spec.Run("null", 0, {"model.omega": 20}, {"name": "x"}, "0" * 16)
    runs = [spec.Run("null", s, run.params, run.raw, run.hash) for s in range(n)]
    with engine.cluster(None, 1) as (client, _):
        client.submit(null_job, {}).result()  # the worker is up
        with Table(folder / "null.csv", ["model.omega"]) as table:
            t0 = time.perf_counter()
            engine.run_all(
                client, runs, False, lambda r, row, m: table.append(row), fn=null_job
            )
            return (time.perf_counter() - t0) / n


def run_cpu(repeats: int = 5) -> float:
    """Best CPU seconds of kit.sim.run on the cluttered room."""
    from kit import nets, sim
    from kit import scenario as ks

    nets.load_nn1()
    nets.load_nn2()
    sim.run(ks.load(CLUTTERED))  # warm-up
    best = float("inf")
    for _ in range(repeats):
        # A scenario read anew for each run, as a sweep's runs are: the world
        # keeps the ray ranges of the poses it has read.
        sc = ks.load(CLUTTERED)
        t0 = time.process_time()
        sim.run(sc)
        best = min(best, time.process_time() - t0)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="16 runs, not 64")
    args = parser.parse_args(argv)
    from kit.sweep import spec

    seeds = 4 if args.quick else 16
    print(f"kit sweep benchmark: benchmarks/bench_sweep.py{' --quick' * args.quick}")
    print(
        f"Python {platform.python_version()}, {os.cpu_count()} cpus, "
        f"load average {os.getloadavg()[0]:.1f} at the start"
    )
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        folder = Path(tmp)
        path = sweep_file(folder, seeds)
        sweep = spec.load(path)
        n = len(sweep.runs)
        t_serial, cpu_serial = serial(sweep)
        t_dask, t_runs = on_dask(path, folder / "out", 2)
        t_bare, cpu_bare = ceiling(sweep)
        load = os.getloadavg()[0]
        from kit.sweep.table import read

        cpu_dask = sum(r["cpu_time_s"] for r in read(folder / "out" / "results.csv"))
        print(f"\n1. {n} runs of {DIVIDED.name} (seeds 1..{seeds} x omega x update)")
        print(
            f"   serial loop of kit.sim.run   {t_serial:7.1f} s   "
            f"{n / t_serial * 60:6.1f} runs/min"
        )
        print(
            f"   kit sweep, 2 workers          {t_dask:7.1f} s   "
            f"{n / t_dask * 60:6.1f} runs/min (cluster start included)"
        )
        print(
            f"   ratio                         {t_serial / t_dask:7.2f} x  "
            f"(target >= 1.7 x; load average {load:.1f})"
        )
        print(
            f"   the runs alone (cluster ready to last row) {t_runs:.1f} s: "
            f"{t_serial / t_runs:.2f} x"
        )
        print(
            f"   the machine's ceiling: two bare processes, half the runs each "
            f"{t_bare:.1f} s: {t_serial / t_bare:.2f} x"
        )
        fixed = t_dask - t_runs
        print(
            f"   that ceiling with kit sweep's fixed costs ({fixed:.1f} s: imports, "
            f"spec, cluster start and close, table, figures) added: "
            f"{t_serial / (t_bare + fixed):.2f} x"
        )
        print(
            f"   CPU per run: serial {cpu_serial / n:.3f} s, on the workers "
            f"{cpu_dask / n:.3f} s, in the bare processes {cpu_bare / n:.3f} s "
            "(the work of a run, whatever the load)"
        )
        per = engine_overhead(200, folder)
        print("\n2. the engine's cost per run (200 jobs doing nothing, 1 worker)")
        print(f"   {per * 1e3:7.1f} ms per run (target < 50 ms)")
    cpu = run_cpu()
    print(f"\n3. kit.sim.run of {CLUTTERED.name} (4 scans)")
    print(f"   {cpu:7.3f} s CPU, best of 5 (target <= 0.5 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
