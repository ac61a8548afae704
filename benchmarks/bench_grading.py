"""What the graders' watch on the kit's own functions costs (kit.grading.guard).

While a student's function runs under ``kit.grading.guard``, a profile function
sees every call it makes, to catch a call to the kit function it re-implements.
This script measures, side by side in one run:

1. a NumPy-style student function (lesson 01's counter_counts on 1,000 times of
   flight) and a loop-heavy one (a pure-Python hysteresis over 1,000 cells),
   called plainly and guarded;
2. the graders of lessons 01 and 05 on a correct submission, in fresh
   processes, with the guard and with it switched off (best of four each; the
   tests' run, collection and imports left out).

Run: ``.venv/bin/python benchmarks/bench_grading.py``
"""

from __future__ import annotations

import os
import subprocess
import sys
import timeit
from pathlib import Path

import numpy as np

from kit import equations as eq
from kit import grading

ROOT = Path(__file__).resolve().parents[1]
LESSONS = ROOT / "lessons"
ALICE = ROOT / "tests" / "fixtures" / "submissions" / "alice"


def counter_counts(tof, period):
    n = np.floor(np.asarray(tof, dtype=float) / period * (1 + 1e-12))
    n = n.astype(np.int64)
    return int(n) if n.ndim == 0 else n


def hysteresis_loop(state, v, t_o=0.25, t_e=0.1):
    out = []
    for s, x in zip(state, v, strict=True):
        occupied = x >= t_e if s == 1 else x > t_o
        out.append(1 if occupied else -1)
    return np.array(out, dtype=np.int8)


def per_call(fn, ref, args, number):
    guarded = grading.guard(fn, ref)
    plain = min(timeit.repeat(lambda: fn(*args), number=number, repeat=5)) / number
    watched = min(timeit.repeat(lambda: guarded(*args), number=number, repeat=5))
    return plain, watched / number


GRADERS = """
import sys, time
import kit.grading as g
if sys.argv[1] == "off":
    g.guard = lambda student, ref, **kwargs: student
import pytest
cmd = g._pytest_command(g.Path(sys.argv[2]), sys.argv[3:], 10.0)[3:]


class Clock:  # the tests' run, from the end of collection to the end of the session
    def pytest_collection_finish(self, session):
        self.t = time.perf_counter()

    def pytest_sessionfinish(self, session):
        self.seconds = time.perf_counter() - self.t


clock = Clock()
status = pytest.main(cmd, plugins=[clock])
print(f"SECONDS {clock.seconds:.4f} STATUS {int(status)}", file=sys.stderr)
"""


def graders(mode: str) -> float:
    env = dict(os.environ, KIT_SUBMISSION=str(ALICE), KIT_LESSONS=str(LESSONS))
    env.pop("KIT_GRADE", None)
    env.pop("KIT_RESULTS", None)
    targets = [str(LESSONS / "01_time_of_flight"), str(LESSONS / "05_hysteresis")]
    run = subprocess.run(
        [sys.executable, "-c", GRADERS, mode, str(LESSONS), *targets],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    line = [w for w in run.stderr.splitlines() if w.startswith("SECONDS")][-1]
    words = line.split()
    assert words[3] == "0", run.stdout[-2000:]  # alice passes every test
    return float(words[1])


def main() -> None:
    rng = np.random.default_rng(0)
    T = eq.counter_period()
    tof = rng.uniform(0.0, 0.05, 1000)
    state = rng.choice([-1, 0, 1], 1000)
    v = rng.uniform(-1.0, 1.0, 1000)

    print("1. one call of a student's function, plain and guarded")
    print(f"{'function':<34} {'plain us':>9} {'guarded us':>11} {'ratio':>6}")
    for label, fn, ref, args, number in (
        (
            "counter_counts, 1,000 times",
            counter_counts,
            eq.counter_counts,
            (tof, T),
            2000,
        ),
        (
            "counter_counts, one time",
            counter_counts,
            eq.counter_counts,
            (0.01, T),
            20000,
        ),
        (
            "hysteresis, Python loop, 1,000",
            hysteresis_loop,
            eq.hysteresis,
            (state, v),
            200,
        ),
    ):
        plain, watched = per_call(fn, ref, args, number)
        print(
            f"{label:<34} {plain * 1e6:>9.2f} {watched * 1e6:>11.2f} "
            f"{watched / plain:>6.2f}"
        )

    print("\n2. the tests of lessons 01 and 05 on a correct submission (best of 4)")
    times = {"off": [], "on": []}
    for i in range(4):  # the two in turn, each first every other round
        for mode in ("off", "on") if i % 2 == 0 else ("on", "off"):
            times[mode].append(graders(mode))
    off, on = min(times["off"]), min(times["on"])
    print(f"guard off {off:.2f} s, guard on {on:.2f} s, ratio {on / off:.3f}")


if __name__ == "__main__":
    main()
