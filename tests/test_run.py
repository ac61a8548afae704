"""``kit run`` and :func:`kit.sim.run` end to end."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from kit import report, sim
from kit import scenario as ks
from kit.cli import main
from kit.cli.run import LOCK, MARKER

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "scenarios" / "tiny_room.yaml"

METRIC_KEYS = {
    "coverage",
    "occupied_precision",
    "occupied_recall",
    "occupied_f1",
    "free_accuracy",
    "murphy_score",
    "cross_entropy",
    "readings",
    "events",
    "scans",
    "sim_time_s",
    "wall_time_s",
    "realtime_factor",
    "seed",
    "kit_version",
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    status = main(["run", str(TINY), "--out", str(out), "--quiet"])
    return status, out


def test_kit_run_writes_every_file(tiny_run):
    status, out = tiny_run
    assert status == 0
    names = sorted(p.name for p in out.iterdir() if p.name != LOCK)
    assert names == sorted(report.OUTPUTS)
    with np.load(out / "map.npz") as m:
        assert {"p", "v", "state", "classes"} <= set(m.files)
        assert m["p"].shape == (15, 20)
        assert np.array_equal(m["v"], 2 * m["p"] - 1)
        assert set(np.unique(m["classes"])) <= {-3, -2, -1, 0, 1, 2, 3}
        # NN2 labels the known cells; the unknown ones stay 0.
        assert np.all((m["classes"] == 0) == (m["state"] == 0))
    for png in ("map2d.png", "map3d.png", "truth.png", "timeline.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_metrics_json(tiny_run):
    _, out = tiny_run
    m = json.loads((out / "metrics.json").read_text())
    assert METRIC_KEYS <= set(m)
    assert 0 <= m["coverage"] <= 1 and 0 <= m["occupied_f1"] <= 1
    assert m["seed"] == ks.load(TINY).seed
    assert m["scans"] == 1 and m["readings"] > 0
    assert m["realtime_factor"] == pytest.approx(m["sim_time_s"] / m["wall_time_s"])
    events = (out / "events.csv").read_text().splitlines()
    assert len(events) == m["events"] + 1
    assert m["readings"] == sum(1 for ln in events if ",emit," in ln)


def test_trajectory_and_events_csv(tiny_run):
    _, out = tiny_run
    traj = (out / "trajectory.csv").read_text().splitlines()
    assert traj[0].split(",")[:5] == ["t_us", "t_s", "x_m", "y_m", "heading_rad"]
    first = traj[1].split(",")
    start = ks.load(TINY).robot.scans[0].start
    assert (float(first[2]), float(first[3])) == pytest.approx(start)
    t = [int(ln.split(",")[0]) for ln in traj[1:]]
    assert t == sorted(t)
    kinds = {
        ln.split(",")[2] for ln in (out / "events.csv").read_text().splitlines()[1:]
    }
    assert {"emit", "burst", "echo", "pan", "move", "turn"} <= kinds


def test_matrix_txt(tiny_run):
    _, out = tiny_run
    text = (out / "matrix.txt").read_text().splitlines()
    with np.load(out / "map.npz") as m:
        v = m["v"]
    header = [ln for ln in text if ln.startswith("row\\col")][0]
    cols = [int(c) for c in header.split()[1:]]
    row_lines = [ln for ln in text if ln[:7].strip().isdigit()]
    r = int(row_lines[0].split()[0])
    values = row_lines[0].split()[1:]
    for c, s in zip(cols, values, strict=True):
        if s == ".":
            assert v[r, c] == 0
        else:
            assert float(s) == pytest.approx(v[r, c], abs=0.005)


def test_rerun_replaces_and_reports_a_killed_run(tiny_run, tmp_path, capsys):
    out = tmp_path / "again"
    out.mkdir()
    (out / "map2d.png").write_text("stale")
    (out / ".map.npz.x1.tmp").write_text("half-written")
    (out / MARKER).write_text(json.dumps({"pid": 1, "started": "earlier"}))
    assert main(["run", str(TINY), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "did not finish" in err and "earlier" in err
    assert not (out / MARKER).exists()
    assert sorted(p.name for p in out.iterdir() if p.name != LOCK) == sorted(
        report.OUTPUTS
    )
    assert (out / "map2d.png").read_bytes()[:4] == b"\x89PNG"


def test_default_out_is_runs_stem(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(TINY), "--quiet"]) == 0
    assert (tmp_path / "runs" / "tiny_room" / "metrics.json").exists()


def test_summary_table(tmp_path, capsys):
    assert main(["run", str(TINY), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "occupied_f1" in out and "coverage" in out and str(tmp_path / "o") in out


def test_bad_scenario_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {cols: -3}\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "Traceback" not in err
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2


def test_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["run", str(TINY), "--out", str(blocker / "sub"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(blocker / "sub") in err and "Traceback" not in err


def test_bad_realtime_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(TINY), "--out", str(tmp_path), "--realtime", "0"])
    assert exit_.value.code == 2
    assert "--realtime" in capsys.readouterr().err


def test_same_seed_same_map_bit_for_bit():
    a = sim.run(TINY)
    b = sim.run(TINY)
    c = sim.run(TINY, seed=12345)
    assert np.array_equal(a.grid.p, b.grid.p)
    assert np.array_equal(a.grid.state, b.grid.state)
    assert np.array_equal(a.classes, b.classes)
    assert np.array_equal(a.trajectory, b.trajectory)
    ea, eb = a.events.arrays(), b.events.arrays()
    assert all(np.array_equal(ea[k], eb[k], equal_nan=True) for k in ea)
    assert [r.range for r in a.readings] == [r.range for r in b.readings]
    # Another seed draws other noise.
    assert [r.range for r in a.readings] != [r.range for r in c.readings]


def test_run_result_for_notebooks():
    seen = []
    r = sim.run(ks.load(TINY), progress=seen.append)
    assert r.trajectory.shape[1] == 5 and len(r.trajectory) > 3
    assert r.metrics["events"] == len(r.events)
    assert r.metrics["readings"] == len(r.readings)
    assert seen and seen[-1]["scan_done"] and seen[-1]["scan"] == 1
    assert seen[-1]["readings"] == len(r.readings)
    assert r.classes.shape == r.grid.p.shape
    # Each position reads three cones, sensor.pings pings each.
    n_pos = r.metrics["positions"]
    assert len(r.readings) == 3 * r.scenario.sensor.pings * n_pos


def test_robot_never_enters_the_world():
    """The base stays clear of every surface (the safety rule)."""
    r = sim.run(TINY)
    segs = np.asarray(r.scenario.world.segments())
    cell = r.scenario.grid.cell
    for _, x, y, _, _ in r.trajectory:
        assert sim.path_clear(segs, (x, y), (x, y), 0.5 * cell - 1e-9)


def _paper_run(name):
    return sim.run(ks.load(ROOT / "scenarios" / f"{name}.yaml"))


def _assert_clear_of_walls(r):
    segs = np.asarray(r.scenario.world.segments())
    cell = r.scenario.grid.cell
    for _, x, y, _, _ in r.trajectory:
        assert sim.path_clear(segs, (x, y), (x, y), 0.5 * cell - 1e-9)


def _assert_issue_11_targets(m):
    """The paper's experiment with the kit's defaults (omega 30 deg, eps one
    cell): the map and NN1 against the truth.  (Not met, and reported in the
    README: nn1.distinct_inputs >= 20 in the divided room, nn1.accuracy >=
    0.95 in the cluttered room.)"""
    assert m["occupied_f1"] >= 0.75 and m["coverage"] >= 0.95
    assert m["strict_occupied_f1"] < m["occupied_f1"]
    n = m["nn1"]
    assert n["decisions"] == m["positions"]
    assert n["accuracy"] >= n["baseline_accuracy"]
    assert m["safety_overrides"] == 0


@pytest.mark.slow
def test_divided_room_meets_its_targets():
    r = _paper_run("divided_room")
    _assert_clear_of_walls(r)
    m = r.metrics
    assert m["scans"] == 1 and m["scan_ends"] == ["repeat"]
    _assert_issue_11_targets(m)
    assert m["nn1"]["accuracy"] >= 0.95


@pytest.mark.slow
def test_cluttered_room_meets_its_targets():
    r = _paper_run("cluttered_room")
    _assert_clear_of_walls(r)
    m = r.metrics
    assert m["scans"] == 4
    assert m["scan_ends"][-1] in ("stop", "repeat")
    cov = m["scan_coverage"]
    assert cov[-1] > cov[0]
    _assert_issue_11_targets(m)
    assert m["nn1"]["distinct_inputs"] >= 20
    if m["reached_stop"]:
        x, y = r.trajectory[-1, 1:3]
        sx, sy = r.scenario.robot.stop
        assert math.hypot(x - sx, y - sy) <= 0.5 * r.scenario.grid.cell


def test_kit_run_is_registered():
    from kit.cli import COMMANDS

    assert "run" in COMMANDS


def test_progress_bar_shows_scan_time_and_readings(capsys):
    from kit.cli.run import _Progress

    bar = _Progress(4, enabled=True)
    bar({"scan": 2, "scans": 4, "scan_done": False, "sim_time_s": 61.2, "readings": 36})
    bar({"scan": 2, "scans": 4, "scan_done": True, "sim_time_s": 70.0, "readings": 42})
    bar.close()
    err = capsys.readouterr().err
    assert "scan 2 of 4" in err and "42 readings" in err and "1/4" in err
    quiet = _Progress(4, enabled=False)
    quiet({"scan": 1, "scans": 4, "scan_done": True, "sim_time_s": 1, "readings": 1})
    quiet.close()
    assert capsys.readouterr().err == ""


def test_not_a_terminal_means_no_progress_bar(tmp_path, capsys):
    assert main(["run", str(TINY), "--out", str(tmp_path / "o")]) == 0
    assert "scan 1 of 1" not in capsys.readouterr().err


def test_seed_and_realtime_options(tmp_path):
    out = tmp_path / "rt"
    assert main(["run", str(TINY), "--out", str(out), "--quiet", "--seed", "5",
                 "--realtime", "0.001"]) == 0  # fmt: skip
    m = json.loads((out / "metrics.json").read_text())
    assert m["seed"] == 5
    # Paced: at least 1 ms of wall clock per simulated second.
    assert m["wall_time_s"] >= 0.001 * m["sim_time_s"]
    assert m["realtime_factor"] <= 1000


# --- the command line's errors: one message, exit 2 --------------------------------


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["run", str(TINY), "--seed", "-5"], "--seed"),
        (["run", str(TINY), "--seed", "1.5"], "--seed"),
        (["train", "nn2", "--seed", "-1"], "--seed"),
        (["rig", "emulate", str(TINY), "--seed", "-1"], "--seed"),
        (["rig", "emulate", str(TINY), "--fault-seed", "-3"], "--fault-seed"),
    ],
)
def test_a_negative_seed_is_refused_before_anything_runs(
    args, option, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    value = args[args.index(option) + 1]
    assert f"error: argument {option}: must be an integer >= 0, got '{value}'" in err
    assert "Traceback" not in err and "ValueError" not in err
    assert list(tmp_path.iterdir()) == []  # nothing trained, run or written


def test_seed_zero_is_a_seed():
    from kit.options import seed

    assert seed("0") == 0 and seed("12345") == 12345


def test_a_scenario_out_of_its_limits_stops_kit_run(tmp_path, capsys):
    bad = Path(__file__).resolve().parent / "scenarios_bad" / "speed_tiny.yaml"
    assert main(["run", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kit run: {bad}:6: robot.speed: must be in [0.001, 10] m/s")
    assert not (tmp_path / "o").exists()


def test_doctor_says_an_emulator_without_delays_has_no_timings(capsys):
    from kit.rig import emulator

    with emulator.from_scenario(ks.load(TINY), time_scale=0.0).start() as emu:
        assert main(["rig", "doctor", emu.port, "--timeout", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "no delays: the rig answers at once" in out
    assert "10000000" not in out and "steps/s," not in out  # no placeholder rate
    assert "emission period 0 ms" not in out
    assert "pan: 4076 steps/rev, travel" in out  # the Uno build's
    assert "the rig is ready" in out


def test_doctor_shows_the_timings_of_a_timed_rig(capsys):
    from kit.rig import emulator

    with emulator.from_scenario(ks.load(TINY), time_scale=1.0).start() as emu:
        assert main(["rig", "doctor", emu.port, "--timeout", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "pan: 4076 steps/rev at 400 steps/s" in out  # the Uno build's
    assert "emission period 100 ms" in out and "no delays" not in out


# --- the figures of each scan, collisions, the slanted wall ------------------------

SLANTED = ROOT / "scenarios" / "slanted_wall.yaml"


def _scenario(path, **sections):
    import yaml

    with open(path, encoding="utf-8") as f:
        data = yaml.load(f, Loader=ks.Loader)
    for name, values in sections.items():
        data[name] = {**(data.get(name) or {}), **values}
    return ks.from_dict(data, str(path))


@pytest.fixture(scope="module")
def two_scans(tmp_path_factory):
    """The tiny room scanned twice (the second from the top-left) and written."""
    scans = [{"start": [4.5, 4.5], "heading": 0}, {"start": [4.5, 11.5], "heading": 0}]
    sc = _scenario(TINY, robot={"scans": scans})
    result = sim.run(sc)
    out = tmp_path_factory.mktemp("two")
    return result, out, report.write_outputs(result, out)


def test_the_map_after_each_scan_but_the_last_is_written(two_scans):
    result, out, paths = two_scans
    assert result.metrics["scans"] == 2 and len(result.scan_maps) == 2
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([*report.OUTPUTS, "map2d_scan1.png", "matrix_scan1.txt"])
    assert set(paths) == set(names)
    assert (out / "map2d_scan1.png").read_bytes()[:4] == b"\x89PNG"
    # The snapshot is the map when scan 1 ended: the second scan changed it.
    first = result.scan_maps[0]
    assert not np.array_equal(first["p"], result.grid.p)
    assert (first["state"] != 0).sum() <= (result.grid.state != 0).sum()
    assert result.metrics["scan_coverage"][0] == pytest.approx(
        float(np.mean(first["state"][result.truth != 0] != 0))
    )


def test_the_matrix_of_each_scan_shows_the_final_window(two_scans):
    result, out, _ = two_scans
    final = (out / "matrix.txt").read_text().splitlines()
    scan1 = (out / "matrix_scan1.txt").read_text().splitlines()
    assert final[1] == scan1[1]  # the same rows and columns
    assert final[2] == scan1[2]
    v1 = 2 * result.scan_maps[0]["p"] - 1
    cols = [int(c) for c in scan1[2].split()[1:]]
    for line in scan1[3:]:
        row, *values = line.split()
        for c, s in zip(cols, values, strict=True):
            if s != ".":
                assert float(s) == pytest.approx(v1[int(row), c], abs=0.005)
    assert scan1[3:] != final[3:]


def test_one_scan_writes_no_scan_files(tiny_run):
    _, out = tiny_run
    assert not list(out.glob("*_scan*"))


def test_a_rerun_removes_an_earlier_runs_scan_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for stale in ("map2d_scan1.png", "matrix_scan12.txt"):
        (out / stale).write_text("from a run of many scans")
    (out / "notes_scan1.txt").write_text("the user's")
    assert main(["run", str(TINY), "--out", str(out), "--quiet"]) == 0
    assert not list(out.glob("map2d_scan*")) and not list(out.glob("matrix_scan*"))
    assert (out / "notes_scan1.txt").exists()


def test_flips_are_in_metrics_json(tiny_run):
    _, out = tiny_run
    m = json.loads((out / "metrics.json").read_text())
    with np.load(out / "map.npz") as saved:
        flips = saved["flips"]
    assert m["state_flips"] == int(flips.sum()) > 0
    assert m["cells_flipped"] == int((flips > 0).sum()) > 0
    assert (out / "hysteresis.png").read_bytes()[:4] == b"\x89PNG"


def test_hysteresis_off_changes_only_the_states_of_a_run_with_misreadings():
    misread = {"misread": 0.2}
    held = sim.run(_scenario(TINY, sensor=misread))
    plain = sim.run(_scenario(TINY, sensor=misread, model={"hysteresis": False}))
    # NN1 reads the cones, not the states: the same run, the same p.
    np.testing.assert_array_equal(held.trajectory, plain.trajectory)
    np.testing.assert_array_equal(held.grid.p, plain.grid.p)
    assert plain.metrics["state_flips"] > held.metrics["state_flips"]
    differ = held.grid.state != plain.grid.state
    assert np.all(held.grid.state[differ] == 1)  # held occupied in the band


@pytest.fixture(scope="module")
def slanted():
    return sim.run(SLANTED)


def test_the_robot_drives_into_the_slanted_wall_it_cannot_see(slanted):
    from kit.geometry import Walls
    from kit.rig.events import BLOCKED, HALF_PI

    result = slanted
    sc = result.scenario
    ev = result.events.arrays()
    hits = report.collisions(result.trajectory, ev)
    assert len(hits) == result.metrics["blocked_moves"] > 0
    segments = np.asarray(sc.world.segments())
    slanted_wall = np.all(np.abs(segments[:, 1] - segments[:, 0]) > 1e-9, axis=1)
    assert slanted_wall.any() and not slanted_wall.all()
    clearance = 0.5 * sc.grid.cell
    times = ev["t"][ev["kind"] == BLOCKED]
    for (x, y, h, d, _), t in zip(hits, times, strict=True):
        end = (x + d * np.cos(h), y + d * np.sin(h))
        # What stopped the move: slanted walls only.
        stopped = [
            i
            for i, seg in enumerate(segments)
            if not Walls(seg[None]).clear((x, y), end, clearance)
        ]
        assert stopped and all(slanted_wall[i] for i in stopped)
        # The cone looking that way, at this position, heard no echo within
        # the safety distance: NN1 was told the way was free.
        row = np.searchsorted(result.trajectory[:, 0], t, side="right") - 1
        since = result.trajectory[row, 0]
        looked = [
            r
            for r in result.readings
            if since <= r.t <= t
            and (r.x, r.y) == (x, y)
            and abs((r.heading + r.pan - HALF_PI - h + np.pi) % (2 * np.pi) - np.pi)
            < 1e-6
        ]
        assert looked
        assert all(r.range is None or r.range > sc.robot.safety for r in looked)


def test_the_slanted_rooms_collisions_are_marked_on_its_map(slanted, tmp_path):
    paths = report.write_outputs(slanted, tmp_path)
    assert paths["map2d.png"].read_bytes()[:4] == b"\x89PNG"
    hits = report.collisions(slanted.trajectory, slanted.events.arrays())
    fig = report.map2d(slanted.classes, slanted.scenario.grid.cell, collisions=hits)
    (marks,) = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "X"]
    np.testing.assert_allclose(
        marks.get_xydata(), hits[:, :2] / slanted.scenario.grid.cell
    )
    assert len(marks.get_xydata()) == slanted.metrics["blocked_moves"]


def test_the_slanted_walls_are_mapped_free_the_square_ones_occupied(slanted):
    """The other half of the failure: the walls the sonar cannot hear are free space."""
    sc, state, truth = slanted.scenario, slanted.grid.state, slanted.truth
    cell = sc.grid.cell
    segments = np.asarray(sc.world.segments())
    slanted_wall = np.all(np.abs(segments[:, 1] - segments[:, 0]) > 1e-9, axis=1)
    rows, cols = truth.shape
    yc, xc = (np.mgrid[0:rows, 0:cols] + 0.5) * cell

    def distance(segs):
        a, ab = segs[:, None, None, 0], segs[:, None, None, 1] - segs[:, None, None, 0]
        p = np.stack([xc, yc], axis=-1)[None]
        u = np.clip(((p - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
        return np.linalg.norm(p - (a + u[..., None] * ab), axis=-1).min(axis=0)

    d_slanted, d_square = (
        distance(segments[slanted_wall]),
        distance(segments[~slanted_wall]),
    )
    on_slanted = (truth == 1) & (d_slanted < 0.75 * cell) & (d_square > 1.5 * cell)
    on_square = (truth == 1) & (d_square < 0.75 * cell) & (d_slanted > 1.5 * cell)
    assert on_slanted.sum() >= 10 and on_square.sum() >= 10
    called = {w: float(np.mean(state[m] == 1)) for w, m in
              (("slanted", on_slanted), ("square", on_square))}  # fmt: skip
    assert called["slanted"] < 0.2 < 0.8 < called["square"]


# --- outputs locked, whole and valid ---------------------------------------------


def test_a_second_run_into_a_locked_folder_is_refused_with_the_holders_pid(tmp_path):
    import fcntl
    import os
    import subprocess
    import sys

    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(  # holds the lock as a running kit run does
        [sys.executable, "-c", "import fcntl, sys, time\n"
         f"f = open({str(out / LOCK)!r}, 'a+'); fcntl.flock(f, fcntl.LOCK_EX)\n"
         "f.write('4242\\n'); f.flush(); print('locked', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline() == "locked\n"
        proc = subprocess.run(
            [sys.executable, "-m", "kit", "run", str(TINY), "--out", str(out)],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 2
        assert "another kit run (pid 4242) is writing there" in proc.stderr
        assert "--wait" in proc.stderr and "Traceback" not in proc.stderr
        assert sorted(p.name for p in out.iterdir()) == [LOCK]
    finally:
        holder.kill()
        holder.wait()
    with open(out / LOCK) as f:  # released when its holder died
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    assert os.path.exists(out / LOCK)


def test_a_run_that_fails_writing_keeps_the_previous_outputs(
    tiny_run, tmp_path, monkeypatch
):
    import shutil

    _, done = tiny_run
    out = tmp_path / "keep"
    shutil.copytree(done, out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != LOCK}

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(report, "timeline", broken)  # the last figure fails
    assert main(["run", str(TINY), "--out", str(out), "--quiet"]) == 2
    after = {
        p.name: p.read_bytes() for p in out.iterdir() if p.name not in (LOCK, MARKER)
    }
    assert after == before  # nothing replaced, nothing deleted, no temporary left


def test_metrics_json_is_strict_json_with_null_where_undefined(tmp_path):
    result = sim.run(TINY)
    result.metrics["free_accuracy"] = math.nan  # a room with no free cell
    result.metrics["scan_coverage"] = [0.5, math.inf]
    report.write_outputs(result, tmp_path)
    text = (tmp_path / "metrics.json").read_text()
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert data["free_accuracy"] is None and data["scan_coverage"] == [0.5, None]


def test_a_name_with_mathtext_and_escapes_runs_and_prints_escaped(tmp_path, capsys):
    path = tmp_path / "odd.yaml"
    text = TINY.read_text().replace("name: Tiny room", 'name: "room $x^$ \\e]0;t\\a"')
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    printed = capsys.readouterr().out
    assert "room $x^$ \\x1b]0;t\\x07" in printed and "\x1b" not in printed
    assert (tmp_path / "o" / "map2d.png").read_bytes()[:4] == b"\x89PNG"
