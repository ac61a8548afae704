"""The world's echoes, the grid's updates and whole runs are bit for bit what
they were before the speed-ups of kit.world and OccupancyGrid.integrate.

The digests were recorded on the kit's code before those changes.  A change
that alters a digest changes the kit's results: if it is meant to (a new echo
model, a new controller), record the new digests with this file's
``digests()`` and say why in the commit.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from kit import scenario as ks
from kit import sim
from kit.grid import OccupancyGrid
from kit.scenario.read import read

ROOT = Path(__file__).resolve().parents[1]
CLUTTERED = ROOT / "scenarios" / "cluttered_room.yaml"


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def echoes() -> tuple[str, int]:
    """3000 echoes in the cluttered room from random poses, level and tilted,
    with and without noise; each pose read twice, as a cone's two pings are."""
    world = ks.load(CLUTTERED).world
    rng, poses = np.random.default_rng(5), np.random.default_rng(11)
    out = []
    for i in range(3000):
        x, y = poses.uniform(0.3, 14.5), poses.uniform(0.3, 8.6)
        b = poses.uniform(-np.pi, np.pi)
        tilt = poses.choice([0.0, 0.0, 0.1, -0.2, 0.5])
        r = world.echo(x, y, b, tilt, rng if i % 2 else None)
        out.append(np.nan if r is None else r)
    return digest(np.array(out)), int(np.isnan(out).sum())


def twice() -> str:
    """Pairs of pings from one pose (the second from the kept ranges)."""
    world = ks.load(CLUTTERED).world
    rng, poses = np.random.default_rng(8), np.random.default_rng(9)
    out = []
    for _ in range(500):
        pose = (poses.uniform(0.3, 14.5), poses.uniform(0.3, 8.6), poses.uniform(-4, 4))
        for _ in range(2):
            r = world.echo(*pose, 0.0, rng)
            out.append(np.nan if r is None else r)
    return digest(np.array(out))


def integrations(update) -> str:
    """2000 readings (some without echo) into the paper's grid."""
    g = OccupancyGrid(75, 45, 0.19812, omega=np.radians(20), eps=0.3, update=update)
    rng = np.random.default_rng(3)
    for i in range(2000):
        x, y, b, r = (
            rng.uniform(0, 15),
            rng.uniform(0, 9),
            rng.uniform(-4, 4),
            rng.uniform(0, 9),
        )
        g.integrate(x, y, b, None if i % 17 == 0 else r)
    return digest(g.p, g.state)


def run(path, seed, update=None) -> tuple[str, str]:
    """(map, events) digests of kit.sim.run."""
    raw, _ = read(Path(path), str(path))
    if update:
        raw.setdefault("model", {})["update"] = update
    res = sim.run(ks.from_dict(raw, str(path)), seed=seed)
    events = res.events.arrays()
    return digest(res.grid.p, res.grid.state, res.classes), digest(
        *(events[k] for k in sorted(events))
    )


def test_echoes_are_unchanged():
    assert echoes() == ("bc816a3943fa0b48", 1192)


def test_pings_from_one_pose_are_unchanged():
    assert twice() == "a48266f118426d84"


def test_the_second_ping_from_a_pose_draws_its_own_noise():
    world = ks.load(CLUTTERED).world
    rng = np.random.default_rng(1)
    readings = {world.echo(7.0, 4.0, 0.3, 0.0, rng) for _ in range(20)}
    assert len(readings) > 1  # the same rays, new noise each time
    assert max(readings) - min(readings) < 0.1
    # Without noise the kept ranges give the first answer again.
    assert world.echo(7.0, 4.0, 0.3) == world.echo(7.0, 4.0, 0.3)


def test_integrate_is_unchanged():
    assert integrations("paper") == "8cc8c365fe829d3d"
    assert integrations("logodds") == "4e5ba0b94299cbb8"


@pytest.mark.slow
def test_whole_runs_are_unchanged():
    # Recorded with the controller of the time: a new controller (NN1 inputs,
    # the navigator) changes these, not the world or the grid.  The cluttered
    # room's map was recorded again when its beam took the grid's defaults
    # (30 deg, one cell): the code before and after the echo's speed-up gave
    # the same digests for all three runs; and again for NN2's classes when
    # NN2 was trained again (the events' digests did not move); and again for
    # the cluttered room when NN1's default reading became ``pings`` (the
    # tiny room's runs did not move).
    assert run(CLUTTERED, 1) == ("09b246d6b4a61269", "6c76fea60961cf6e")
    tiny = ROOT / "scenarios" / "tiny_room.yaml"
    assert run(tiny, 7) == ("cfac4963708533b4", "0bb35ea2f1be4f77")
    assert run(tiny, 1, "logodds") == ("5a3438a4278ca76d", "d70f6d378bfdb36a")
