"""The world before and after a change, side by side in one process.

Loads an older ``kit/world.py`` (a single module, as the kit had it before
issue 16 made ``kit.world`` a package) under another name next to the
installed :mod:`kit.world`, builds the same three worlds as
``benchmarks/bench_world.py`` in both, and times, interleaved, best of K:
``cast`` of 600 fans (with and without the wedge cull) and ``echo`` level and
tilted, per fan.  Both must give the same ranges (checked).

Usage::

    git archive caed0e5 kit/world.py | tar -x -C /tmp/before
    .venv/bin/python benchmarks/bench_world_ab.py /tmp/before/kit/world.py [--repeat K]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_world as bw  # noqa: E402

import kit.world as new  # noqa: E402


def _fresh(world):
    """``world`` with no ray ranges kept from earlier pings: the echo timed is
    the work of a pose read for the first time (a run reads about 3 in 4
    poses once), not a look-up."""
    kept = getattr(world, "_ranges_of", None)
    if kept:
        kept.clear()
    return world


def load_old(path: str):
    spec = importlib.util.spec_from_file_location("world_before", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["world_before"] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def rebuild(module, world):
    obstacles = [
        module.Obstacle(ob.polygon, ob.material, ob.height, ob.name)
        for ob in world.obstacles
    ]
    return module.PolygonWorld(world.boundary, obstacles)


def best(fn, current):
    t0 = time.process_time()
    out = fn()
    return min(current, time.process_time() - t0), out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", help="path of the older kit/world.py")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--fans", type=int, default=600)
    args = parser.parse_args(argv)
    old = load_old(args.before)
    print(
        f"numpy {np.__version__}; CPU times (time.process_time), best of {args.repeat}"
    )
    ops = ("cast", "cast, no cull", "echo, level", "echo, tilt -0.1")
    for name, make in (
        ("divided room", bw.divided_room),
        ("cluttered room", bw.cluttered_room),
        ("1,000-segment hall", bw.thousand_segments),
    ):
        world = make()
        worlds = {"before": rebuild(old, world), "after": rebuild(new, world)}
        offsets = worlds["after"]._offsets
        fans = [(x, y, b + offsets) for x, y, b in bw.poses(world, args.fans)]
        times = {(k, op): math.inf for k in worlds for op in ops}
        results = {}
        for _ in range(args.repeat):
            for k, w in worlds.items():
                jobs = {
                    "cast": lambda w=w, fans=fans: [
                        w.cast(x, y, a)[0] for x, y, a in fans
                    ],
                    "echo, level": lambda w=w, fans=fans: [
                        _fresh(w).echo(x, y, a[12]) for x, y, a in fans
                    ],
                    "echo, tilt -0.1": lambda w=w, fans=fans: [
                        _fresh(w).echo(x, y, a[12], -0.1) for x, y, a in fans
                    ],
                }
                for op, fn in jobs.items():
                    times[k, op], results[k, op] = best(fn, times[k, op])
                cull, w.cull_above = w.cull_above, 10**9
                times[k, ops[1]], results[k, ops[1]] = best(
                    jobs["cast"], times[k, ops[1]]
                )
                w.cull_above = cull
        for op in ops:
            a, b = results["before", op], results["after", op]
            if op.startswith("cast"):
                assert all(np.array_equal(p, q) for p, q in zip(a, b, strict=True))
            else:
                assert a == b, op
        print(
            f"\n{name}: {len(world.segments())} segments, {args.fans} fans of 25 rays"
        )
        for op in ops:
            b, a = (times[k, op] * 1e6 / args.fans for k in ("before", "after"))
            print(
                f"  {op:16s} before {b:7.1f} us  after {a:7.1f} us  ratio {a / b:5.2f}"
            )


if __name__ == "__main__":
    main()
