"""Benchmark of checking hostile scenario files: the cost is bounded by the file.

Run with ``.venv/bin/python benchmarks/bench_validate.py``.  For every file of
``tests/scenarios_bad/`` and the bombs of ``tests/test_scenario.py`` (an alias
bomb, 2000 circles of 720 sides, a 999-point polygon aliased 990 times, a
2000 x 2000 grid, 500 obstacles, a 90 kB name) plus dense YAML of the largest
size allowed, it measures :func:`kit.scenario.validate` in this process: CPU
time, wall time and the peak of Python allocations (``tracemalloc``), then
prints the worst of each beside the targets (2 s and 500 MB per file).

Then the same for hostile sweep files (:func:`kit.sweep.spec.load`): an axis
listing one value 10,000 times, 10,000 values out of range or not numbers, a
product of 90,000 settings each of which fails, 10,000 seeds with the repeat
last, and beside them a valid axis of 10,000 values (its cost is that of
checking each value, the one that grows with the file).
"""

from __future__ import annotations

import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from kit import scenario as ks  # noqa: E402
from kit.errors import KitError  # noqa: E402
from kit.scenario.fields import MAX_FILE_BYTES  # noqa: E402
from kit.sweep import spec  # noqa: E402

TINY = ROOT / "scenarios" / "tiny_room.yaml"


def files(tmp: Path) -> list[Path]:
    import test_scenario as t

    out = sorted((ROOT / "tests" / "scenarios_bad").glob("*.yaml"))
    for name, text in t._BOMBS.items():
        grid = "" if "grid" in text else "grid: {cols: 75, rows: 45}\n"
        (tmp / name).write_text(grid + text)
        out.append(tmp / name)
    n = (MAX_FILE_BYTES - 20) // 3
    (tmp / "dense_numbers.yaml").write_text("extra: [" + ", ".join(["1"] * n) + "]\n")
    (tmp / "dense_mappings.yaml").write_text("extra:\n" + "- {a: 1}\n" * (n // 3))
    return out + [tmp / "dense_numbers.yaml", tmp / "dense_mappings.yaml"]


def sweep_files(tmp: Path) -> list[Path]:
    """Hostile sweep files of the tiny room, and one large valid axis."""
    steps = [round(1.5 + 0.004 * i, 3) for i in range(300)]
    safeties = [round(1.1 + 0.001 * i, 3) for i in range(300)]
    bodies = {
        "one value 10,000 times": f"axes:\n  model.omega: {[20] * 10_000}\n",
        "10,000 values out of range": f"axes:\n  model.omega: {list(range(10_000))}\n",
        "10,000 strings": "axes:\n  model.omega: "
        + str([f"x{i}" for i in range(10_000)])
        + "\n",
        "90,000 settings that all fail": (
            f"axes:\n  robot.step: {steps}\n  robot.safety: {safeties}\n"
        ),
        "10,000 seeds, the repeat last": f"seeds: {list(range(9_999)) + [9_998]}\n",
        "valid: 10,000 values (k)": (
            "axes:\n  model.k: {from: 0.0001, to: 0.9999, num: 10000}\n"
        ),
    }
    out = []
    for i, (name, body) in enumerate(bodies.items()):
        path = tmp / f"sweep{i}.yaml"
        path.write_text(f"# {name}\nscenario: {TINY}\n{body}")
        out.append(path)
    return out


def _load(path: Path) -> None:
    try:
        spec.load(path)
    except KitError:
        pass


def sweeps() -> None:
    print("\nsweep files (kit.sweep.spec.load):")
    print(f"  {'file':34} {'bytes':>8} {'CPU s':>7} {'wall s':>7} {'peak MB':>8}")
    with tempfile.TemporaryDirectory() as d:
        for path in sweep_files(Path(d)):
            name = path.read_text().splitlines()[0][2:]
            c0, w0 = time.process_time(), time.perf_counter()
            _load(path)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            tracemalloc.start()  # (a second pass: tracing slows Python 2-3x)
            _load(path)
            peak = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
            size = path.stat().st_size
            print(f"  {name:34} {size:8d} {cpu:7.3f} {wall:7.3f} {peak:8.1f}")


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for path in files(Path(d)):
            tracemalloc.start()
            c0, w0 = time.process_time(), time.perf_counter()
            problems = ks.validate(path)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            peak = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
            rows.append(
                (cpu, wall, peak, path.stat().st_size, path.name, len(problems))
            )
    rows.sort(reverse=True)
    print(f"{len(rows)} files; the 8 costliest (CPU):")
    print(f"  {'file':34} {'bytes':>8} {'CPU s':>7} {'wall s':>7} {'peak MB':>8}")
    for cpu, wall, peak, size, name, _ in rows[:8]:
        print(f"  {name:34} {size:8d} {cpu:7.3f} {wall:7.3f} {peak:8.1f}")
    worst_cpu = max(r[0] for r in rows)
    worst_mem = max(r[2] for r in rows)
    print(f"worst CPU {worst_cpu:.3f} s (target < 2 s: {2 / worst_cpu:.1f}x margin)")
    print(f"worst peak {worst_mem:.1f} MB (target < 500 MB: {500 / worst_mem:.0f}x)")
    sweeps()


if __name__ == "__main__":
    main()
