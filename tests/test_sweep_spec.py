"""Sweep files (kit.sweep.spec): the runs they make, and every bad input refused
with one message naming the sweep file's line and the field, before anything
runs."""

from __future__ import annotations

import os
import tempfile
import textwrap
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from kit import scenario as ks
from kit.cli import main
from kit.errors import KitError
from kit.sweep import spec

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "scenarios" / "tiny_room.yaml"


def write(tmp_path, text, name="sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip(), encoding="utf-8")
    return path


def sweep_of(tmp_path, text) -> spec.Sweep:
    return spec.load(write(tmp_path, f"scenario: {TINY}\n" + textwrap.dedent(text)))


def problem(tmp_path, text) -> str:
    with pytest.raises(KitError) as err:
        spec.load(write(tmp_path, textwrap.dedent(text)))
    return str(err.value)


# --- the runs a file makes ------------------------------------------------------------


def test_the_issues_example_makes_every_combination_of_axes_and_seeds():
    sweep = spec.load(ROOT / "scenarios" / "sweeps" / "tiny.yaml")
    assert len(sweep.runs) == 2 * 2 * 2
    assert sweep.columns == ["model.omega", "model.update"]
    settings = {(r.params["model.omega"], r.params["model.update"]) for r in sweep.runs}
    assert settings == {(20, "bayes"), (20, "logodds"), (30, "bayes"), (30, "logodds")}
    assert {r.seed for r in sweep.runs} == {1, 2}
    # The resolved scenario carries the override; the hash tells settings apart.
    run = next(
        r
        for r in sweep.runs
        if r.params == {"model.omega": 20, "model.update": "logodds"}
    )
    assert run.raw["model"] == {"omega": 20, "update": "logodds"}
    assert run.raw["grid"] == {"cols": 20, "rows": 15, "cell": 0.2}  # the rest kept
    assert len({r.hash for r in sweep.runs}) == 4
    assert len({r.key for r in sweep.runs}) == 8


def test_scenario_paths_are_relative_to_the_sweep_file(tmp_path, monkeypatch):
    (tmp_path / "rooms").mkdir()
    (tmp_path / "rooms" / "a.yaml").write_text(TINY.read_text())
    sub = tmp_path / "sweeps"
    sub.mkdir()
    path = write(sub, "scenarios: [../rooms/a.yaml]\nseeds: '3..5'\n")
    monkeypatch.chdir(ROOT)  # not where the sweep file is
    sweep = spec.load(path)
    assert [(r.scenario, r.seed) for r in sweep.runs] == [("a", 3), ("a", 4), ("a", 5)]


def test_without_seeds_each_scenario_runs_with_its_own_seed(tmp_path):
    sweep = sweep_of(tmp_path, "axes: {model.omega: [20, 30]}\n")
    assert [r.seed for r in sweep.runs] == [0, 0]  # tiny_room.yaml has seed: 0


def test_ranges_and_zip_groups(tmp_path):
    sweep = sweep_of(
        tmp_path,
        """
        seeds: 1
        axes:
          model.eps: {from: 0.2, to: 0.3, step: 0.05}
        zip:
          - {sensor.fov: [20, 25], sensor.rays: [21, 25]}
        """,
    )
    got = {
        (r.params["model.eps"], r.params["sensor.fov"], r.params["sensor.rays"])
        for r in sweep.runs
    }
    assert got == {(e, f, n) for e in (0.2, 0.25, 0.3) for f, n in ((20, 21), (25, 25))}
    assert sweep.columns == ["model.eps", "sensor.fov", "sensor.rays"]


def test_variants_switch_one_setting_at_a_time_against_the_baseline(tmp_path):
    sweep = sweep_of(
        tmp_path,
        """
        seeds: [1, 2]
        set: {model.omega: 30, sensor.misread: 0.0}
        variants:
          baseline: {}
          log-odds: {model.update: logodds}
          omega 20: {model.omega: 20}
          misreadings: {sensor.misread: 0.05}
        """,
    )
    assert sweep.columns == ["variant", "model.update", "model.omega", "sensor.misread"]
    by_name = {r.params["variant"]: r for r in sweep.runs if r.seed == 1}
    # Each row shows the value in force of every varied field, the baseline's
    # where the variant leaves it (model.update from the scenario's defaults).
    assert by_name["baseline"].params == {
        "variant": "baseline",
        "model.update": "bayes",
        "model.omega": 30,
        "sensor.misread": 0.0,
    }
    assert by_name["omega 20"].params["model.omega"] == 20
    assert by_name["omega 20"].params["model.update"] == "bayes"
    # An override equal to the value in force (omega 30 is the default) leaves
    # the mapping as it is, so that equal scenarios have equal hashes.
    assert by_name["log-odds"].raw["model"] == {"update": "logodds"}
    assert len(sweep.runs) == 4 * 2


def test_an_override_inside_a_list_of_the_scenario(tmp_path):
    sweep = sweep_of(tmp_path, "axes:\n  robot.scans[0].heading: [0, 90]\n")
    assert [r.raw["robot"]["scans"][0] for r in sweep.runs] == [
        {"start": [4.5, 4.5], "heading": 0},
        {"start": [4.5, 4.5], "heading": 90},
    ]


def test_resolve_validates_the_whole_resolved_scenario():
    raw = {
        "grid": {"cols": 20, "rows": 15, "cell": 0.2},
        "robot": {"scans": [{"start": [5, 5]}]},
    }
    mapping, scenario = spec.resolve(raw, {"model.omega": 25}, "box")
    assert mapping["model"] == {"omega": 25} and "model" not in raw  # raw untouched
    assert isinstance(scenario, ks.Scenario)
    assert round(scenario.model["omega"], 6) == round(25 * 3.141592653589793 / 180, 6)
    # A value fine alone can break the scenario as a whole: the step must stay
    # shorter than the safety distance.
    with pytest.raises(KitError, match=r"box: robot.step: one step \(4 cells\)"):
        spec.resolve(raw, {"robot.step": 4}, "box")


def test_the_paper_ablation_file():
    path = ROOT / "scenarios" / "sweeps" / "paper_ablation.yaml"
    data, lines = spec.read(path)
    assert [Path(s).stem for s in data["scenarios"]] == [
        "divided_room",
        "cluttered_room",
    ]
    assert spec.seeds_of(data["seeds"], "seeds") == list(range(1, 9))
    variants = data["variants"]
    assert variants["baseline"] == {}
    # One ingredient per variant, each a field of the baseline (set:) or the rooms'.
    assert all(len(v) == 1 for name, v in variants.items() if name != "baseline")
    switched = {p for v in variants.values() for p in v}
    assert switched == {
        "robot.navigator",
        "model.hysteresis",
        "model.update",
        "room.material",
        "model.omega",
        "sensor.misread",
    }
    sweep = spec.load(path)
    assert len(sweep.runs) == 2 * 7 * 8


# --- bad input: one message with the line and the field, nothing runs ---------------


def test_a_bad_value_names_the_sweep_files_line_and_field(tmp_path):
    msg = problem(
        tmp_path,
        f"""
        scenario: {TINY}
        seeds: [1, 2]
        axes:
          model.omega: [20, 500]
        """,
    )
    assert msg.startswith(f"{tmp_path / 'sweep.yaml'}:4: axes.model.omega[1]: 500: ")
    assert "model.omega: must be in [1, 120] deg, got 500" in msg
    assert "\n" not in msg  # one message


def test_every_problem_is_listed_each_with_its_line(tmp_path):
    msg = problem(
        tmp_path,
        f"""
        scenario: {TINY}
        axes:
          model.updat: [paper]
          room.material: [smooth, rouhg]
        variants:
          strange: {{sensr.fov: 20}}
        """,
    )
    assert "3 problems" in msg
    assert (
        ":3: axes.model.updat[0]: 'paper': tiny_room: model.updat: "
        "unknown key 'updat'; did you mean 'update'?" in msg
    )
    assert (
        ":4: axes.room.material[1]: 'rouhg': " in msg and "did you mean 'rough'?" in msg
    )
    assert (
        ":6: variants.strange.sensr.fov: 'sensr' is not a scenario section; "
        "did you mean 'sensor'?" in msg
    )


def test_a_combination_that_fails_together_is_named(tmp_path):
    msg = problem(
        tmp_path,
        f"""
        scenario: {TINY}
        axes:
          robot.step: [1, 2.5]
          robot.safety: [3, 2]
        """,
    )
    # Each value is fine alone; step 2.5 with safety 2 is not.
    assert ":3: axes.robot.step[1]: robot.step=2.5, robot.safety=2 together: " in msg
    assert "must be shorter than robot.safety" in msg


@pytest.mark.parametrize(
    "text, expected",
    [
        ("seeds: [1]\n", "needs scenario: FILE or scenarios: [FILE, ...]"),
        (
            f"scenario: {TINY}\nscenarios: [{TINY}]\n",
            "give scenario: or scenarios:, not both",
        ),
        ("scenario: nowhere.yaml\n", "'nowhere.yaml' is not a valid scenario:"),
        ('scenario: "\\0"\n', "'\\x00' is not a usable file name (embedded null byte)"),
        (
            f"scenario: {'x' * 5000}\n",
            "xxx' is not a usable file name (File name too long)",
        ),
        (f"scenario: {TINY}\nseeds: '8..1'\n", "seeds: '8..1' is empty"),
        (
            f"scenario: {TINY}\nseeds: [1, -2]\n",
            "seeds[1]: a seed is an integer >= 0, got -2",
        ),
        (f"scenario: {TINY}\nseeds: [1, 1]\n", "seed 1 is listed twice"),
        (f"scenario: {TINY}\nseeds: 1.5\n", "seeds: must be a list of integers"),
        (
            f"scenario: {TINY}\naxes: {{model.omega: 20}}\n",
            "must be a list of values or a range",
        ),
        (f"scenario: {TINY}\naxes: {{model.omega: []}}\n", "got an empty list"),
        (f"scenario: {TINY}\naxes: {{'model..omega': [1]}}\n", "is not a field path"),
        (
            f"scenario: {TINY}\naxes: {{model.omega: {{from: 1, to: 5}}}}\n",
            "give one of step: or num:",
        ),
        (
            f"scenario: {TINY}\naxes: {{model.omega: {{from: 1, to: .inf, num: 3}}}}\n",
            "must be a finite number",
        ),
        (
            f"scenario: {TINY}\naxes: {{model.omega: {{from: 30, to: 20, step: 5}}}}\n",
            "does not lead from 30 to 20",
        ),
        (
            f"scenario: {TINY}\naxes: {{model.omega: {{from: 0, to: 1e9, step: 1}}}}\n",
            "at most 10000",
        ),
        (
            f"scenario: {TINY}\nzip: [{{model.omega: [20, 30], model.eps: [0.2]}}]\n",
            "the same length",
        ),
        (
            f"scenario: {TINY}\naxes: {{model.omega: [20]}}\n"
            "zip: [{model.omega: [20, 30], model.eps: [0.2, 0.3]}]\n",
            "is swept twice",
        ),
        (
            f"scenario: {TINY}\nset: {{model.omega: 20}}\n"
            "axes: {model.omega: [20]}\n",
            "is also swept",
        ),
        (
            f"scenario: {TINY}\naxes: {{model.omega: [20, 20.0]}}\n",
            "axes.model.omega[1]: 20.0 is listed twice (also axes.model.omega[0])",
        ),
        (
            f"scenario: {TINY}\nvariants: {{a: {{}}, b: {{model.update: bayes}}}}\n",
            "gives the same tiny_room scenario as the baseline",
        ),
        (
            f"scenario: {TINY}\nkeep: [metrics, movie]\n",
            "keep[1]: unknown output 'movie'",
        ),
        (
            f"scenario: {TINY}\naxis: {{model.omega: [20]}}\n",
            "unknown field 'axis'; did you mean 'axes'?",
        ),
        (f"scenario: {TINY}\nseeds: [1]\nseeds: [2]\n", "seeds: duplicate key"),
        (
            f"scenario: {TINY}\nseeds: !!python/object/apply:os.system [echo hi]\n",
            "is not allowed",
        ),
        ("- a\n- b\n", "a sweep file is a mapping"),
        ("scenario: [unclosed\n", "YAML syntax error"),
    ],
)
def test_bad_sweep_files(tmp_path, text, expected):
    assert expected in problem(tmp_path, text)


def test_special_files_are_refused(tmp_path):
    with pytest.raises(KitError, match="is a directory"):
        spec.load(tmp_path)
    with pytest.raises(KitError, match="no such file"):
        spec.load(tmp_path / "missing.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"scenario: \0\x01")
    with pytest.raises(KitError, match="binary file"):
        spec.load(tmp_path / "bin.yaml")
    (tmp_path / "huge.yaml").write_text("# " + "x" * spec.MAX_FILE_BYTES)
    with pytest.raises(KitError, match="at most"):
        spec.load(tmp_path / "huge.yaml")
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(KitError, match="is empty"):
        spec.load(tmp_path / "empty.yaml")
    # the scenario reader's messages: "is a character device, not a regular file"
    with pytest.raises(KitError, match="is a character device, not a regular file"):
        spec.load(Path("/dev/zero"))  # would never end
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(KitError, match=r"is a FIFO \(named pipe\), not a regular file"):
        spec.load(fifo)
    room = write(tmp_path, f"scenarios: [{fifo}]\n", "fifo_room.yaml")
    with pytest.raises(KitError, match="is not a regular file"):
        spec.load(room)
    (tmp_path / "deep.yaml").write_text("a: " + "[" * 200 + "]" * 200)
    with pytest.raises(KitError, match="nested too deeply"):
        spec.load(tmp_path / "deep.yaml")


def test_too_many_runs_are_refused_before_any_check(tmp_path):
    msg = problem(
        tmp_path,
        f"""
        scenario: {TINY}
        seeds: "0..9999"
        axes: {{model.omega: {{from: 20, to: 30, num: 11}}}}
        """,
    )
    assert "makes 110000 runs; at most 100000" in msg


def test_kit_sweep_with_a_bad_value_exits_2_and_runs_nothing(tmp_path, capsys):
    path = write(tmp_path, f"scenario: {TINY}\naxes:\n  sensor.misread: [0, 1.5]\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kit sweep: {path}:3: axes.sensor.misread[1]: 1.5: ")
    assert "Traceback" not in err
    assert not out.exists()


def test_kit_sweep_check_counts_the_runs_and_runs_nothing(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    assert (
        main(["sweep", str(ROOT / "scenarios" / "sweeps" / "tiny.yaml"), "--check"])
        == 0
    )
    out = capsys.readouterr().out
    assert (
        "8 runs (1 scenario(s), 4 settings, 2 seed(s)); every override checked" in out
    )
    assert list(tmp_path.iterdir()) == []  # no runs/ folder


# --- hostile sweep files: refused at a cost bounded by the file, not its product ---


@pytest.fixture
def builds(monkeypatch):
    """How many scenarios the sweep check builds (each a whole scenario check)."""
    from kit.sweep import paths

    count = [0]
    real = paths.ks.from_dict

    def counted(*args, **kwargs):
        count[0] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(paths.ks, "from_dict", counted)
    return count


def test_an_axis_listing_one_value_ten_thousand_times_is_one_problem(tmp_path, builds):
    msg = problem(
        tmp_path, f"scenario: {TINY}\naxes:\n  model.omega: {[20] * 10_000}\n"
    )
    assert msg.endswith(
        "sweep.yaml:3: axes.model.omega[1]: 20 is listed twice "
        "(also axes.model.omega[0]); 9999 steps repeat an earlier one"
    )
    assert "\n" not in msg  # one problem, one line
    # the baseline, with set: (empty), and the value alone, its one setting
    assert builds[0] == 3


def test_a_zip_group_and_a_range_that_repeat_a_step_are_named(tmp_path):
    msg = problem(
        tmp_path,
        f"""
        scenario: {TINY}
        zip:
          - {{model.omega: [20, 30, 20], model.eps: [0.2, 0.3, 0.2]}}
        axes:
          model.k: {{from: 0, to: 1.0e-12, step: 1.0e-14}}
        """,
    )
    assert (
        "zip[0].model.omega[2]: model.omega=20, model.eps=0.2 is listed twice "
        "(also zip[0].model.omega[0])" in msg
    )
    # 101 steps of 1e-14 rounded to 12 decimals: 0.0 and 1e-12 only
    assert "axes.model.k: 0.0 is listed twice (in the range); 99 steps repeat" in msg


def test_ten_thousand_bad_values_are_refused_without_building_them(tmp_path, builds):
    values = [f"x{i}" for i in range(10_000)]
    msg = problem(tmp_path, f"scenario: {TINY}\naxes:\n  model.omega: {values}\n")
    assert "10000 problems" in msg
    assert (
        "axes.model.omega[9999]: 'x9999': tiny_room: model.omega: must be a number, "
        "got a string ('x9999')" in msg
    )
    # the baseline and with set: (empty): every value failed by its row alone
    assert builds[0] == 2


def test_a_bad_value_alone_reads_the_same_by_its_row_as_by_the_whole_check():
    """The cheap check of one value (its row of the table) refuses exactly what
    checking the whole scenario refuses, in the same words."""
    from hypothesis import given
    from hypothesis import strategies as st

    from kit.sweep.spec import _whole
    from kit.sweep.values import BY_ROW, PLAIN, alone

    rows = [f for f in ks.FIELDS if f.section in BY_ROW and f.kind in PLAIN]
    raw = {"grid": {"cols": 20, "rows": 15, "cell": 0.2}}
    values = st.one_of(
        st.none(),
        st.booleans(),
        st.integers(),
        st.floats(),
        st.text(max_size=300),
        st.sampled_from(["bayes", "logodds", "cone", "map", "nn1", "rule", "20"]),
        st.lists(st.integers(), max_size=2),
    )

    assert alone("model.omega", "x", "room") == (
        "'x': room: model.omega: must be a number, got a string ('x')"
    )
    assert alone("model.omega", 25, "room") is None  # fine by its row: checked whole

    @given(st.sampled_from(rows), values)
    def agree(f, v):
        _, full = _whole(raw, {f.path: v}, "room", one={f.path: v})
        cheap = alone(f.path, v, "room")
        if cheap is not None:
            assert full == cheap

    agree()


def test_a_sweep_whose_every_setting_fails_stops_after_max_failed(tmp_path, builds):
    # Each value is fine alone; every step is too long for every safety distance.
    steps = [round(1.5 + 0.004 * i, 3) for i in range(300)]
    safeties = [round(1.1 + 0.001 * i, 3) for i in range(300)]
    msg = problem(
        tmp_path,
        f"scenario: {TINY}\naxes:\n  robot.step: {steps}\n  robot.safety: {safeties}\n",
    )
    assert f"{spec.MAX_FAILED + 1} problems" in msg
    assert f"stopped after {spec.MAX_FAILED} that fail" in msg
    # the baseline, with set:, each value alone, then MAX_FAILED settings
    assert builds[0] == 2 + 600 + spec.MAX_FAILED  # not the 90,000 settings


def test_a_seed_listed_again_at_the_end_of_a_long_list_is_named(tmp_path):
    seeds = list(range(9_999)) + [9_998]
    assert "seed 9998 is listed twice" in problem(
        tmp_path, f"scenario: {TINY}\nseeds: {seeds}\n"
    )


def test_checking_a_sweep_runs_no_code_of_a_world_module(tmp_path, monkeypatch):
    """Like ``kit validate``, ``kit sweep --check`` imports no world module: its
    runs do (each worker builds the world of its run)."""
    (tmp_path / "noisy_world.py").write_text(
        "import pathlib\npathlib.Path('IMPORTED').write_text('yes')\n"
        "from kit.world import PolygonWorld as World\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "room.yaml").write_text(
        "world: noisy_world:World\ngrid: {cols: 20, rows: 15}\n"
        "robot: {scans: [{start: [4, 4]}]}\n"
    )
    write(tmp_path, "scenario: room.yaml\naxes: {model.omega: [20, 30]}\n")
    assert main(["sweep", str(tmp_path / "sweep.yaml"), "--check"]) == 0
    assert not (tmp_path / "IMPORTED").exists()


#: Values a hostile sweep file may hold where a field is expected.
YAML_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(),
    st.text(max_size=30),
    st.lists(st.one_of(st.integers(-5, 200), st.floats(), st.text(max_size=5))),
    st.dictionaries(st.text(max_size=12), st.integers(-5, 50), max_size=3),
    st.sampled_from(["1..8", "8..1", "1..99999999", "model.omega", "logodds"]),
)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_a_sweep_file_with_fields_forged_is_run_or_refused_never_a_traceback(data):
    """The shipped tiny sweep, one to three of its fields (nested ones too)
    replaced by anything YAML can hold: a sweep, or one KitError."""
    sweep = {
        "scenario": str(TINY),
        "seeds": [1, 2],
        "axes": {"model.omega": [20, 30], "model.update": ["bayes", "logodds"]},
        "zip": [{"sensor.fov": [20, 25], "sensor.rays": [21, 25]}],
    }
    for _ in range(data.draw(st.integers(1, 3))):
        node = sweep
        while isinstance(node, dict) and node and data.draw(st.booleans()):
            key = data.draw(st.sampled_from(sorted(node, key=str)))
            if not isinstance(node[key], dict):
                break
            node = node[key]
        if isinstance(node, dict):
            new = st.one_of(st.text(max_size=12), st.integers())
            keys = st.sampled_from(sorted(node, key=str)) if node else new
            key = data.draw(st.one_of(keys, new))
            node[key] = data.draw(YAML_VALUES)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sweep.yaml"
        path.write_text(yaml.safe_dump(sweep), encoding="utf-8")
        try:
            spec.load(path)
        except KitError as err:
            assert str(err)  # a message
