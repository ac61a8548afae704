"""Scenario files: the shipped ones, defaults, units, and a corpus of bad files."""

from __future__ import annotations

import hashlib
import inspect
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kit import scenario as ks
from kit import world as kw
from kit.errors import KitError
from kit.grid import OccupancyGrid
from kit.scenario import fields
from kit.sensor import Sensor

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
BAD = Path(__file__).resolve().parent / "scenarios_bad"
PAPER_CELL = 0.19812

# file -> [(field path, a key phrase of its message), ...], one per expected problem.
# The line of each problem is the line marked "# <- problem" in the file.
EXPECTED = {
    "unknown_key": [("gird", "did you mean 'grid'")],
    "unknown_nested_key": [("robot.scans[0].headng", "did you mean 'heading'")],
    "cols_string": [("grid.cols", "must be an integer, got a string")],
    "cols_float": [("grid.cols", "must be an integer")],
    "cell_negative": [("grid.cell", "must be in [0.001, 10] m")],
    "rows_zero": [("grid.rows", "must be > 0")],
    "grid_huge": [("grid", "too large")],
    "polygon_two_points": [("room.obstacles[0].polygon", "at least 3 points")],
    "polygon_self_intersecting": [("room.obstacles[0].polygon", "self-intersecting")],
    "boundary_self_intersecting": [("room.boundary", "self-intersecting")],
    "boundary_outside_grid": [("room.boundary[1]", "outside the grid")],
    "obstacle_outside": [("room.obstacles[0].rect", "outside the room boundary")],
    "obstacle_crosses_boundary": [
        ("room.obstacles[0].polygon", "crosses the room boundary")
    ],
    "start_in_obstacle": [("robot.scans[1].start", "inside obstacle 'box'")],
    "start_outside": [("robot.scans[0].start", "outside the room")],
    "default_start_outside": [("robot.scans[0].start", "the default start")],
    "stop_in_obstacle": [("robot.stop", "inside obstacle 'pillar'")],
    "unknown_material": [
        ("room.obstacles[0].material", "unknown material 'glas'; did you mean 'glass'")
    ],
    "critical_angle_too_large": [("materials.felt.critical_angle", "(0, 90] deg")],
    "range_max_below_min": [("sensor.range_max", "greater than sensor.range_min")],
    "world_unimportable": [("world", "cannot import 'no_such_package.rooms'")],
    # found by kit run and kit show only: kit validate imports no world module
    "world_no_class": [("world", "has no 'NoSuchWorld'")],
    "world_unknown_name": [("world", "did you mean 'polygon'")],
    "python_tag": [("name", "tag '!!python/object/apply:os.system' is not allowed")],
    "python_tag_nested": [("robot.scans[0].start", "nothing was run")],
    "duplicate_key": [("robot", "duplicate key")],
    "update_boolean": [("model.update", "booleans")],
    "scans_empty": [("robot.scans", "non-empty list")],
    "noise_nan": [("sensor.noise", "finite")],
    "obstacle_two_shapes": [("room.obstacles[0]", "exactly one of polygon:, rect:")],
    "circle_radius_negative": [("room.obstacles[0].circle.radius", "must be > 0")],
    "thresholds_crossed": [("model.t_e", "must not exceed model.t_o")],
    "step_not_below_safety": [("robot.step", "shorter than robot.safety")],
    "pan_step_not_dividing": [("robot.pan_step", "does not divide 90 deg")],
    "point_one_number": [("robot.scans[0].start", "point [x, y] of two numbers")],
    "k_out_of_range": [("model.k", "in (0, 1)")],
    "yaml_syntax": [(None, "YAML syntax error")],
    "two_documents": [(None, "several YAML documents")],
    "several_problems": [
        ("sensor.fov", "in [1, 120] deg"),
        ("model.omega", "must be a number, got a string ('thirty')"),
        ("robot.scans[0].start", "outside the room"),
    ],
    "not_a_mapping": [(None, "must be a mapping of sections")],
    # physical limits (kit.scenario.LIMITS) and a run that can end
    "cell_tiny": [("grid.cell", "must be in [0.001, 10] m, got 1e-09")],
    "speed_tiny": [("robot.speed", "must be in [0.001, 10] m/s, got 1e-09")],
    "move_longer_than_max_time": [
        ("robot.speed", "takes 200 s, not less than robot.max_time (100 s)")
    ],
    "pan_longer_than_max_time": [
        ("robot.pan_rate", "a 90 deg pan (1800 steps at 1 steps/s) takes 1800 s")
    ],
    "too_many_emissions": [("robot.max_time", "kit.scenario.MAX_EMISSIONS")],
    "period_shorter_than_echo": [("sensor.period", "before the echo is back")],
    "safety_within_range_min": [("robot.safety", "within sensor.range_min")],
    "step_tiny": [("robot.step", "a move is at least 1 mm")],
    "temperature_too_hot": [("sensor.temperature", "in [-50, 70] degC, got 300")],
    "burst_too_short": [("sensor.burst", "in [2.5e-05, 1] s, got 1e-06")],
    "noise_quoted": [
        ("sensor.noise", "got a string ('1e-2') (write it without quotes)")
    ],
    # problems of the whole file: no field, no line
    "empty": [(None, "is empty")],
    "binary": [(None, "is a binary file")],
    "utf16": [(None, "is UTF-16 text; save it as UTF-8")],
    # numbers checked as numbers, whatever YAML makes of them
    "seed_huge": [("seed", "must be an integer, got an integer of 401 digits")],
    "heading_huge": [("robot.scans[0].heading", "an integer of 401 digits")],
    "int_5000_digits": [("grid.cols", "got an integer of 5000 digits")],
    "int_tag_not_int": [("grid.cols", "got 'abc' tagged !!int (not one)")],
    "float_tag_not_float": [("grid.cell", "got 'wide' tagged !!float (not one)")],
    "bool_tag_not_bool": [("sensor.misread", "got 'maybe' tagged !!bool (not one)")],
    "coordinates_huge": [
        ("room.obstacles[0].polygon[0]", "two finite numbers, got [1e+200, 1]")
    ],
    "seed_float": [("seed", "must be an integer, got 1.5")],
    "heading_infinite": [("robot.scans[0].heading", "must be a finite number")],
    "update_misspelt": [("model.update", "did you mean 'bayes'?")],
    # names are text
    "name_surrogate": [(None, "found invalid Unicode character escape code")],
    "name_too_long": [("name", "is 300 characters long; at most 200")],
    "string_very_long": [("world", "is 90000 characters long; at most 200")],
    "world_not_a_dotted_path": [("world", "is not package.module:Class")],
    # cost bounded by the file, not by its expansion
    "alias_bomb_point": [("robot.scans[0].start", "point [x, y] of two numbers")],
    "too_many_aliases": [(None, "more than 1000 aliases")],
    "aliased_polygons": [("room.obstacles[62].polygon", "at most 10000 in all")],
    "circles_too_many_vertices": [
        ("room.obstacles[13].circle", "at most 10000 in all")
    ],
    "grid_beyond_memory": [("grid", "a run would need about 851 MB")],
    # odd YAML
    "merge_not_a_mapping": [(None, "expected a mapping")],
    "non_string_key": [("grid.1", "unknown key 1 (known: cols, rows, cell)")],
    "unhashable_key": [(None, "found unhashable key")],
    "control_character": [(None, "characters are not allowed (character #x0007)")],
    "bom": [("gird", "did you mean 'grid'")],
    "crlf": [("sensor.fov", "must be in [1, 120] deg")],
    "cr_only": [("sensor.fov", "must be in [1, 120] deg")],
}

LOAD_ONLY = {"world_no_class"}


def marked_lines(path: Path) -> list[int]:
    """Line numbers (1-based) of the lines marked ``# <- problem``."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        return []
    return [i for i, line in enumerate(text.splitlines(), 1) if "# <- problem" in line]


def test_the_corpus_is_large_and_every_file_says_what_is_wrong():
    files = sorted(BAD.glob("*.yaml"))
    assert len(files) >= 20
    assert {f.stem for f in files} == set(EXPECTED)
    for f in files:
        raw = f.read_bytes()
        text = raw.decode(
            "utf-16" if raw[:2] == b"\xff\xfe" else "utf-8-sig", "replace"
        )
        assert text.startswith("# What is wrong: "), f.name


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_bad_file_gives_its_clear_error(stem):
    path = BAD / f"{stem}.yaml"
    problems = ks.validate(path)
    if stem in LOAD_ONLY:
        assert problems == []
        with pytest.raises(KitError) as err:
            ks.load(path)
        problems = err.value.problems
    expected = EXPECTED[stem]
    assert len(problems) == len(expected), problems
    lines = marked_lines(path)
    if lines:
        assert len(lines) == len(expected)
    for k, (message, (field, phrase)) in enumerate(
        zip(problems, expected, strict=True)
    ):
        where = f"{path}:{lines[k]}: " if lines else f"{path}: "
        assert message.startswith(where), message
        if field is not None:
            assert message.startswith(f"{where}{field}: "), message
        assert phrase in message, message
    # load() raises one KitError that lists them all.
    with pytest.raises(KitError) as err:
        ks.load(path)
    for message in problems:
        assert message in str(err.value)


def test_a_line_is_given_for_every_field_problem():
    for stem, expected in EXPECTED.items():
        if expected[0][0] is not None:
            assert marked_lines(BAD / f"{stem}.yaml"), stem


@pytest.mark.parametrize("stem", ["python_tag", "python_tag_nested"])
def test_python_tags_run_nothing(stem, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = BAD / f"{stem}.yaml"
    assert ks.validate(path)
    with pytest.raises(KitError, match="is not allowed"):
        ks.load(path)
    assert not (tmp_path / "KIT_TAG_WAS_RUN").exists()


def test_the_python_tag_fixture_would_really_run_something(tmp_path, monkeypatch):
    # Control for the test above: an unsafe loader does run the command.
    monkeypatch.chdir(tmp_path)
    yaml.unsafe_load((BAD / "python_tag.yaml").read_text())
    assert (tmp_path / "KIT_TAG_WAS_RUN").exists()


def test_missing_directory_large_and_non_utf8_files(tmp_path):
    assert ks.validate(tmp_path / "nope.yaml") == [
        f"{tmp_path / 'nope.yaml'}: no such file"
    ]
    assert "is a directory" in ks.validate(tmp_path)[0]
    big = tmp_path / "big.yaml"
    big.write_text("# padding\n" * (ks.MAX_FILE_BYTES // 10 + 1))
    assert "MAX_FILE_BYTES" in ks.validate(big)[0]
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: caf\xe9\n".encode("latin-1"))
    assert "is not UTF-8" in ks.validate(latin)[0]
    with pytest.raises(KitError, match="no such file"):
        ks.load(tmp_path / "nope.yaml")


def test_alias_bomb_is_cheap(tmp_path):
    # "Billion laughs": aliases refer to one object; nothing is expanded.
    rows = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    rows += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    path = tmp_path / "bomb.yaml"
    path.write_text("name: bomb\nextra:\n" + "\n".join("  " + r for r in rows) + "\n")
    problems = ks.validate(path)
    assert len(problems) == 1 and "unknown key 'extra'" in problems[0]


def test_deep_nesting_is_refused_with_its_line(tmp_path):
    # The one YAML reading path (scenario and sweep files) bounds the depth.
    path = tmp_path / "deep.yaml"
    path.write_text("name: deep\nextra:\n  " + "[" * 200 + "]" * 200 + "\n")
    with pytest.raises(
        KitError, match=r"deep.yaml:3: is nested too deeply to be a scenario"
    ):
        ks.load(path)
    ok = tmp_path / "ok.yaml"
    ok.write_text("name: ok\nextra: " + "[" * fields.MAX_DEPTH + "]" * fields.MAX_DEPTH)
    assert any("unknown key 'extra'" in p for p in ks.validate(ok))


# --- special files, encodings, cost --------------------------------------------


def _special_files(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    loop = tmp_path / "loop.yaml"
    loop.symlink_to(tmp_path / "loop2.yaml")
    (tmp_path / "loop2.yaml").symlink_to(loop)
    return {
        fifo: "is a FIFO (named pipe), not a regular file",
        Path("/dev/zero"): "is a character device, not a regular file",
        Path("/dev/urandom"): "is a character device, not a regular file",
        tmp_path: "is a directory, not a regular file",
        loop: "cannot be read (Too many levels of symbolic links)",
    }


def test_only_regular_files_are_read_at_once(tmp_path):
    # a FIFO would block for ever, /dev/zero read until memory runs out
    for path, phrase in _special_files(tmp_path).items():
        assert ks.validate(path) == [
            f"{path}: {phrase}: a scenario file must be a file"
            if "regular" in phrase
            else f"{path}: {phrase}"
        ]
        with pytest.raises(KitError, match="regular file|cannot be read"):
            ks.load(path)
    # a name no file can have (from a sweep file, say): one message too
    assert ks.validate("a\0b.yaml") == [
        "'a\\x00b.yaml': is not a file name (it holds a NUL byte)"
    ]


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_an_unreadable_file_is_one_message(tmp_path):
    path = tmp_path / "secret.yaml"
    path.write_text("name: x\n")
    path.chmod(0)
    assert ks.validate(path) == [f"{path}: cannot be read (Permission denied)"]


def test_merge_keys_and_line_endings_are_read_as_yaml_says(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_bytes(
        b"grid: {cols: 20, rows: 15, cell: 0.2}\r\n"
        b"robot:\r\n  scans:\r\n    - &s {start: [4, 4], heading: 0}\r\n"
        b"    - {<<: *s, heading: 90}\r\n"
    )
    s = ks.load(path)
    assert [scan.start for scan in s.robot.scans] == [(0.8, 0.8)] * 2
    assert s.robot.scans[1].heading == pytest.approx(math.pi / 2)


def test_a_name_is_text_that_any_file_can_hold():
    with pytest.raises(KitError, match="name: holds a lone surrogate"):
        ks.from_dict({"name": "room \ud800"})
    with pytest.raises(KitError, match=r"obstacles\[0\].name: holds a lone surrogate"):
        ks.from_dict({"room": {"obstacles": [{"name": "\udfff", "polygon": []}]}})


def test_the_papers_update_rule_is_bayes_and_paper_is_its_old_name():
    for word in ("bayes", "paper"):
        assert ks.from_dict({"model": {"update": word}}).model["update"] == "bayes"
    assert OccupancyGrid(3, 3, 1.0, update="paper").update == "bayes"


def test_validate_imports_no_world_module_and_load_does(tmp_path, monkeypatch):
    (tmp_path / "noisy_world.py").write_text(
        "import pathlib\npathlib.Path('IMPORTED').write_text('yes')\n"
        "from kit.world import PolygonWorld as World\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text("world: noisy_world:World\ngrid: {cols: 20, rows: 15}\n"
                    "robot: {scans: [{start: [4, 4]}]}\n")  # fmt: skip
    assert ks.validate(path) == []
    assert not (tmp_path / "IMPORTED").exists()
    assert type(ks.load(path).world).__name__ == "PolygonWorld"
    assert (tmp_path / "IMPORTED").exists()


_BOMBS = {
    # 9**9 numbers from 800 bytes, under a known key
    "bomb_point.yaml": "robot:\n  scans:\n    - start:\n"
    + "".join(
        f"        - &a{i} [{', '.join([f'*a{i - 1}'] * 9) if i else '1, 1'}]\n"
        for i in range(9)
    ),
    "circles.yaml": "room:\n  obstacles:\n"
    + "    - {circle: {center: [10, 7], radius: 2, sides: 720}}\n" * 2000,
    "polygons.yaml": "room:\n  obstacles:\n    - &p {polygon: ["
    + ", ".join(f"[{10 + math.cos(k / 160):.4f}, {7 + math.sin(k / 160):.4f}]"
                for k in range(999))
    + "]}\n" + "    - *p\n" * 990,
    "big_grid.yaml": "grid: {cols: 2000, rows: 2000}\n",
    "many_obstacles.yaml": "room:\n  obstacles:\n"
    + "    - {rect: {x: 30, y: 20, w: 1, h: 1}}\n" * 500,
    "long.yaml": "name: " + "x" * 90_000 + "\n",
}  # fmt: skip


def test_any_file_is_refused_within_500_mb(tmp_path):
    # Every bad file of the corpus and the bombs above, in one process whose
    # address space is capped at 500 MB: one message each, exit 2, no
    # traceback (a hang is caught by the timeout).
    for name, text in _BOMBS.items():
        grid = "" if "grid" in text else "grid: {cols: 75, rows: 45}\n"
        (tmp_path / name).write_text(grid + text)
    files = sorted(BAD.glob("*.yaml")) + sorted(tmp_path.glob("*.yaml"))
    (tmp_path / "special").mkdir()
    files += list(_special_files(tmp_path / "special"))
    code = (
        "import resource, sys\n"
        "resource.setrlimit(resource.RLIMIT_AS, (500 * 2**20, 500 * 2**20))\n"
        "from kit.cli import main\n"
        "sys.exit(main(['validate', *sys.argv[1:]]))\n"
    )
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    argv = [sys.executable, "-c", code, *map(str, files)]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == ""
    out = proc.stdout.splitlines()
    for f in files:
        mine = [line for line in out if line.startswith(f"{f}:")]
        assert mine and all(len(line) < 400 for line in mine), f
    bomb = f"{tmp_path / 'bomb_point.yaml'}:4: robot.scans[0].start: must be"
    assert any(line.startswith(bomb) for line in out)


def test_deep_nesting_is_an_error_not_a_crash(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("name: " + "[" * 5000 + "]" * 5000 + "\n")
    problems = ks.validate(path)
    assert len(problems) == 1 and str(path) in problems[0]


def test_odd_keys_are_reported_not_looped_on(tmp_path):
    path = tmp_path / "odd.yaml"
    path.write_text('"a]": 1\ngrid: {"x[": 2, "": 3}\n')
    problems = ks.validate(path)
    assert [p.split(": ")[1] for p in problems] == ["a]", "grid.x[", "grid."]
    assert [p.split(": ")[0] for p in problems] == [f"{path}:{n}" for n in (1, 2, 2)]


def test_from_dict_names_its_source_and_gives_no_line():
    with pytest.raises(KitError) as err:
        ks.from_dict({"grid": {"cols": -3}}, source="lesson 2")
    assert str(err.value) == "lesson 2: grid.cols: must be > 0 cells, got -3"
    with pytest.raises(KitError, match="must be a mapping"):
        ks.from_dict([1, 2])


# Numbers across their whole range (huge integers, every float), strings with
# control characters and lone surrogates.
_text = st.text(st.characters(codec=None, exclude_categories=()), max_size=8)
_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.integers(-(10**400), 10**400)
    | st.floats()
    | st.sampled_from([0, 1, 4, 10, 20, 0.2, 1e-300, 1e300, 2**63])
    | _text,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
_FIELDS = sorted({f.key for f in ks.FIELDS} | {"start", "heading", "center"})
_fields = st.dictionaries(st.sampled_from(_FIELDS), _json, max_size=4)
_sections = st.dictionaries(
    st.sampled_from(list(ks.SECTIONS) + ["rows", "scans"]), _json | _fields, max_size=5
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_sections)
def test_any_data_gives_a_scenario_or_a_kit_error(data):
    try:
        s = ks.from_dict(data)
    except KitError as err:
        assert str(err).startswith("<dict>")
    else:
        assert isinstance(s, ks.Scenario)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_sections, st.data())
def test_any_yaml_with_aliases_gives_a_scenario_or_one_message_each(data, draw):
    # Shared values are written once with an anchor and then as aliases.
    shared = draw.draw(_json)
    for section in list(data)[:2]:
        if isinstance(data[section], dict):
            data[section] = {**data[section], "scans": [shared, shared]}
    try:
        text = yaml.safe_dump(data, allow_unicode=True)
    except (yaml.YAMLError, UnicodeEncodeError, OverflowError):
        return  # not representable as YAML text
    from kit.scenario.build import Builder
    from kit.scenario.read import parse

    try:
        parsed, lines = parse(text, "<fuzz>")
        Builder("<fuzz>", lines, "fuzz", build_world=False).build(parsed)
    except KitError as err:
        for line in getattr(err, "problems", [str(err)]):
            assert line.startswith("<fuzz>") and len(line) < 1000, line


# --- the shipped scenarios -----------------------------------------------------


def test_the_required_scenarios_are_shipped():
    names = {p.name for p in SCENARIOS}
    assert {"divided_room.yaml", "cluttered_room.yaml", "tiny_room.yaml"} <= names
    assert len(names) >= 4  # and at least one room of the kit's own design


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_validate(path):
    assert ks.validate(path) == []
    s = ks.load(path)
    assert isinstance(s.world, kw.World)
    assert s.path == path
    OccupancyGrid(s.grid.cols, s.grid.rows, s.grid.cell, **s.model)


def test_divided_room_is_the_papers_first_run():
    s = ks.load(ROOT / "scenarios" / "divided_room.yaml")
    assert (s.grid.cols, s.grid.rows, s.grid.cell) == (75, 45, PAPER_CELL)
    assert s.robot.scans == [ks.Scan((10.5 * PAPER_CELL, 10.5 * PAPER_CELL), 0.0)]
    assert len(s.room.obstacles) >= 2


def test_cluttered_room_is_the_papers_second_run():
    s = ks.load(ROOT / "scenarios" / "cluttered_room.yaml")
    c = PAPER_CELL
    assert (s.grid.cols, s.grid.rows, s.grid.cell) == (75, 45, c)
    starts = [scan.start for scan in s.robot.scans]
    paper = [(10.5, 10.5), (25, 44), (72, 4), (53, 4)]
    assert starts == [(x * c, y * c) for x, y in paper]
    assert s.robot.stop == (71 * c, 16 * c)
    kinds = {o.kind for o in s.room.obstacles}
    assert kinds == {"polygon", "rect", "circle"}
    # surfaces tilted to the beam, and a circular pillar
    angles = [
        math.degrees(math.atan2(*(o.polygon[1] - o.polygon[0])[::-1])) % 90
        for o in s.room.obstacles
        if o.kind == "rect"
    ]
    assert any(10 < a < 80 for a in angles)


def test_tiny_room_is_tiny():
    s = ks.load(ROOT / "scenarios" / "tiny_room.yaml")
    assert s.grid.cols * s.grid.rows <= 20 * 15


def _follow(s, max_moves=5000):
    """The navigation rule of sec. 5 on the scenario's world: straight on until an
    echo is within the safety distance, then left, else right, else back.  Returns
    the positions (m) and the index where the trajectory starts to repeat."""
    rng = np.random.default_rng(0)
    scan = s.robot.scans[0]
    x, y, h = *scan.start, scan.heading
    seen, path = {}, []
    for _ in range(max_moves):
        key = (
            round(2 * x / s.robot.step),  # half steps: no ties at .5
            round(2 * y / s.robot.step),
            round(h / (math.pi / 2)) % 4,
        )
        if key in seen:
            return np.array(path), seen[key]
        seen[key] = len(path)
        path.append((x, y))
        for turn in (0.0, math.pi / 2, -math.pi / 2, math.pi):
            r = s.world.echo(x, y, h + turn, 0.0, rng=rng)
            if turn == math.pi or r is None or r > s.robot.safety:
                h = (h + turn) % (2 * math.pi)
                break
        x, y = x + s.robot.step * math.cos(h), y + s.robot.step * math.sin(h)
    raise AssertionError("the trajectory never repeats")


def test_wall_following_goes_round_the_whole_divided_room():
    s = ks.load(ROOT / "scenarios" / "divided_room.yaml")
    path, loop = _follow(s)
    cycle = path[loop:] / s.grid.cell  # the repeating part: one full scan
    assert len(cycle) > 100
    # the loop goes round the room, near all four walls ...
    assert cycle[:, 0].min() < 5 and cycle[:, 0].max() > s.grid.cols - 5
    assert cycle[:, 1].min() < 5 and cycle[:, 1].max() > s.grid.rows - 5
    # ... and through the passages at both ends of the partition
    part = (
        next(o for o in s.room.obstacles if o.name == "partition").polygon / s.grid.cell
    )
    x0, x1 = part[:, 0].min(), part[:, 0].max()
    between = (cycle[:, 0] > x0 - 1) & (cycle[:, 0] < x1 + 1)
    assert np.any(between & (cycle[:, 1] < part[:, 1].min()))
    assert np.any(between & (cycle[:, 1] > part[:, 1].max()))


def test_the_simulated_rig_maps_the_divided_room_in_one_full_scan():
    # The paper's claim for its first run (sec. 8), with the whole simulator.
    from kit import sim

    result = sim.run(ROOT / "scenarios" / "divided_room.yaml")
    assert result.metrics["scan_ends"] == ["repeat"]
    assert result.metrics["coverage"] >= 0.95
    xy = result.trajectory[:, 1:3] / result.scenario.grid.cell
    assert xy[:, 0].min() < 5 and xy[:, 0].max() > 70


# --- defaults and units ----------------------------------------------------------


def test_defaults_are_the_papers():
    s = ks.from_dict({"name": "Empty"})
    assert s.name == "Empty" and s.seed == 0 and s.world_name == "polygon"
    assert s.grid == ks.Grid(75, 45, PAPER_CELL)
    assert s.sensor == Sensor()
    assert s.sensor.fov == pytest.approx(math.radians(25))
    assert (s.sensor.range_min, s.sensor.range_max) == (0.00945, 8.0)
    assert s.model == {
        "omega": pytest.approx(math.radians(30)),
        "eps": None,  # one cell side: kit.grid's default
        "k": 0.9,
        "free_footprint": False,
        "k_e": None,
        "update": "bayes",
        "no_echo": "skip",
        "t_o": 0.25,
        "t_e": 0.1,
        "hysteresis": True,
        "rmin": 0.00945,
        "rmax": 8.0,
    }
    assert s.robot == ks.Robot()
    assert s.robot.step == pytest.approx(PAPER_CELL)
    assert s.robot.safety == pytest.approx(3 * PAPER_CELL)
    assert s.robot.pan_step == pytest.approx(math.radians(1.8))
    assert s.robot.scans == [ks.Scan((10.5 * PAPER_CELL, 10.5 * PAPER_CELL), 0.0)]
    assert s.robot.stop is None
    rect = np.array([[0, 0], [75, 0], [75, 45], [0, 45]]) * PAPER_CELL
    np.testing.assert_allclose(s.room.boundary, rect)
    assert s.room.material == "smooth" and s.room.height == 2.5
    assert s.room.obstacles == []


def test_model_holds_exactly_occupancy_grid_keywords():
    s = ks.from_dict({})
    params = inspect.signature(OccupancyGrid).parameters
    keyword_only = {n for n, p in params.items() if p.kind is p.KEYWORD_ONLY}
    assert set(s.model) <= keyword_only
    assert s.name == "unnamed"


def test_name_defaults_to_the_file_stem(tmp_path):
    path = tmp_path / "my_room.yaml"
    path.write_text("grid: {cols: 20, rows: 15, cell: 0.2}\n"
                    "robot: {scans: [{start: [4, 4]}]}\n")  # fmt: skip
    assert ks.load(path).name == "my_room"


def test_cells_and_degrees_become_metres_and_radians():
    s = ks.from_dict(
        {
            "grid": {"cols": 16, "rows": 20, "cell": 0.5},
            "room": {
                "obstacles": [
                    {"rect": {"x": 8, "y": 14, "w": 2, "h": 1, "angle": 90}},
                    {"circle": {"center": [12, 16], "radius": 2}, "height": 0.5},
                    {"polygon": [[2, 14], [4, 14], [3, 16]], "material": "rough"},
                ]
            },
            "sensor": {"fov": 30, "noise": 0.0, "range_max": 7.5},
            "model": {"omega": 20, "eps": 0.3},
            "robot": {
                "step": 1,
                "safety": 3,
                "pan_step": 0.9,
                "scans": [{"start": [4, 2], "heading": 90}, {"start": [3, 3]}],
                "stop": [14, 2],
            },
        }
    )
    assert s.sensor.fov == pytest.approx(math.pi / 6)
    assert s.model["omega"] == pytest.approx(math.radians(20))
    assert s.model["eps"] == 0.3 and s.model["rmax"] == 7.5
    assert s.robot.scans[0] == ks.Scan((2.0, 1.0), pytest.approx(math.pi / 2))
    assert s.robot.scans[1] == ks.Scan((1.5, 1.5), 0.0)
    assert s.robot.stop == (7.0, 1.0)
    assert (s.robot.step, s.robot.safety) == (0.5, 1.5)
    assert s.robot.pan_step == pytest.approx(math.radians(0.9))
    rect, disc, tri = s.room.obstacles
    np.testing.assert_allclose(rect.polygon, kw.rect(4.0, 7.0, 1.0, 0.5, math.pi / 2))
    np.testing.assert_allclose(disc.polygon, kw.circle((6.0, 8.0), 1.0))
    np.testing.assert_allclose(tri.polygon, [[1, 7], [2, 7], [1.5, 8]])
    assert (disc.height, rect.height, tri.material) == (0.5, 2.5, "rough")
    np.testing.assert_allclose(s.room.boundary, [[0, 0], [8, 0], [8, 10], [0, 10]])
    # the world is in metres: from (1.5, 1.5) m the right wall is 6.5 m away
    r = s.world.echo(1.5, 1.5, 0.0, 0.0, rng=np.random.default_rng(0))
    assert abs(r - 6.5) <= s.sensor.resolution


def test_materials_are_added_and_overridden():
    s = ks.from_dict(
        {
            "grid": {"cols": 20, "rows": 15, "cell": 0.2},
            "materials": {
                "felt": {"critical_angle": 60},
                "smooth": {"critical_angle": 10},
            },
            "room": {"obstacles": [{"rect": {"x": 10, "y": 5, "w": 2, "h": 2},
                                    "material": "felt"}]},
            "robot": {"scans": [{"start": [4, 4]}]},
        }
    )  # fmt: skip
    assert s.room.materials == {"smooth": 10.0, "rough": 90.0, "felt": 60.0}
    assert s.world.materials["felt"].critical_angle == pytest.approx(math.radians(60))
    assert s.world.materials["smooth"].critical_angle == pytest.approx(math.radians(10))


def test_a_world_class_by_dotted_path(tmp_path, monkeypatch):
    (tmp_path / "my_worlds.py").write_text(
        "from kit.world import PolygonWorld\n"
        "class Echoless(PolygonWorld):\n"
        "    def echo(self, x, y, bearing, tilt=0.0, rng=None):\n"
        "        return None\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    s = ks.from_dict({"world": "my_worlds:Echoless", "grid": {"cols": 20, "rows": 15},
                      "robot": {"scans": [{"start": [4, 4]}]}})  # fmt: skip
    assert type(s.world).__name__ == "Echoless" and s.world_name == "my_worlds:Echoless"
    assert s.world.echo(1.0, 1.0, 0.0) is None


def test_a_world_class_that_fails_is_reported(tmp_path, monkeypatch):
    (tmp_path / "bad_worlds.py").write_text(
        "class Broken:\n"
        "    echo = segments = solids = bounds = lambda self: None\n"
        "    def __init__(self, **kw):\n"
        "        raise ValueError('no')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(KitError, match=r"world: .*ValueError: no"):
        ks.from_dict({"world": "bad_worlds:Broken"})


def test_load_takes_str_and_path():
    path = ROOT / "scenarios" / "tiny_room.yaml"
    assert ks.load(os.fspath(path)).grid == ks.load(path).grid


# --- YAML 1.2 floats ---------------------------------------------------------------


def test_exponent_floats_are_numbers_as_in_yaml_1_2(tmp_path):
    # PyYAML alone (YAML 1.1) reads all three as strings.
    assert yaml.safe_load("[1e-2, 1e9, 1.0e12]") == ["1e-2", "1e9", "1.0e12"]
    path = tmp_path / "floats.yaml"
    path.write_text(
        "grid: {cols: 20, rows: 15, cell: 2e-1}\n"
        "sensor: {noise: 1e-2, burst: 15E-4, period: 1.0e-1, range_max: 8e0}\n"
        "robot: {max_time: 1e3, scans: [{start: [4, 4], heading: -.5}]}\n"
    )
    s = ks.load(path)
    assert s.sensor.noise == 0.01 and isinstance(s.sensor.noise, float)
    assert (s.grid.cell, s.sensor.burst, s.sensor.period) == (0.2, 0.0015, 0.1)
    assert (s.sensor.range_max, s.robot.max_time) == (8.0, 1000.0)
    assert s.robot.scans[0].heading == pytest.approx(math.radians(-0.5))
    # integers stay integers
    assert s.grid.cols == 20 and isinstance(s.grid.cols, int)


def test_a_big_exponent_float_is_a_number_out_of_its_limits(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text("sensor: {range_max: 1.0e12}\n")
    (problem,) = ks.validate(path)
    assert problem == (
        f"{path}:1: sensor.range_max: must be in [0.01, 50] m, "
        "got 1000000000000.0 (kit.scenario.LIMITS)"
    )


def test_the_quotes_hint_is_given_only_for_quoted_values(tmp_path):
    path = tmp_path / "strings.yaml"
    path.write_text('sensor: {noise: "1e-2", range_max: inf}\n')
    rmax, noise = ks.validate(path)  # in the order the sensor is checked
    assert noise.endswith(
        "sensor.noise: must be a number, got a string ('1e-2') (write it without "
        "quotes)"
    )
    # inf unquoted is a YAML string too, but not because of quotes
    assert rmax.endswith("sensor.range_max: must be a number, got a string ('inf')")
    # from a Python mapping the kit cannot tell, and gives the hint
    with pytest.raises(KitError, match=r"\('1e-2'\) \(write it without quotes\)"):
        ks.from_dict({"sensor": {"noise": "1e-2"}})


def test_the_loader_is_still_a_safe_loader(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert issubclass(ks.Loader, yaml.constructor.SafeConstructor)
    text = (BAD / "python_tag.yaml").read_text()
    with pytest.raises(yaml.constructor.ConstructorError, match="python/object"):
        yaml.load(text, Loader=ks.Loader)
    assert not (tmp_path / "KIT_TAG_WAS_RUN").exists()
    # and PyYAML's own safe loader is left as it was
    assert yaml.safe_load("1e-2") == "1e-2"


# --- physical limits -----------------------------------------------------------------

_BASE = {"grid": {"cols": 20, "rows": 15, "cell": 0.2},
         "robot": {"scans": [{"start": [4, 4]}]}}  # fmt: skip
# What else a field at one of its limits needs to make a valid scenario.
_AT_LIMIT_NEEDS = {
    ("grid.cell", "lo"): {"robot": {"safety": 10}},  # 1 cm: beyond range_min
    ("grid.cell", "hi"): {"sensor": {"range_max": 50, "period": 0.3}},
    ("sensor.range_max", "lo"): {
        "grid": {"cell": 0.001},
        "sensor": {"range_min": 0.001},
        "robot": {"safety": 5},
    },
    ("sensor.range_max", "hi"): {"sensor": {"period": 0.3}},  # echo from 50 m
    ("sensor.period", "lo"): {
        "grid": {"cell": 0.02},
        "sensor": {"burst": 0.0005, "range_max": 0.15},
    },
    ("sensor.burst", "hi"): {"sensor": {"period": 2}},
    ("robot.max_time", "lo"): {"robot": {"speed": 1, "turn_time": 0.5}},
}


def _with(field, value, end):
    data = {k: dict(v) for k, v in _BASE.items()}
    for section, values in _AT_LIMIT_NEEDS.get((field, end), {}).items():
        data.setdefault(section, {}).update(values)
    section, key = field.split(".")
    data.setdefault(section, {})[key] = value
    return data


@pytest.mark.parametrize("field", sorted(ks.LIMITS))
def test_each_size_and_rate_has_physical_limits(field):
    lo, hi, unit = ks.LIMITS[field]
    for end, value in (("lo", lo), ("hi", hi)):
        ks.from_dict(_with(field, value, end))  # both ends are allowed
    integer = isinstance(lo, int) and isinstance(hi, int)
    outside = (
        (lo - 1, hi + 1)
        if integer
        else (lo - max(abs(lo), 1) * 1e-3, hi + max(abs(hi), 1) * 1e-3)
    )
    for end, value in zip(("lo", "hi"), outside, strict=True):
        with pytest.raises(KitError) as err:
            ks.from_dict(_with(field, value, end))
        u = f" {unit}" if unit else ""
        assert (
            f"<dict>: {field}: must be in [{lo:g}, {hi:g}]{u}, got {value!r} "
            "(kit.scenario.LIMITS)"
        ) in str(err.value)


def test_an_obstacle_height_has_the_rooms_limits():
    obstacle = {"rect": {"x": 10, "y": 5, "w": 2, "h": 2}, "height": 1e-4}
    with pytest.raises(KitError, match=r"room.obstacles\[0\].height: must be in "):
        ks.from_dict({**_BASE, "room": {"obstacles": [obstacle]}})


def test_every_action_must_end_within_max_time():
    fast = {"speed": 1.0, "turn_time": 0.5}  # a move of 0.2 m takes 0.2 s
    ks.from_dict({**_BASE, "robot": {**_BASE["robot"], **fast, "max_time": 1}})
    cases = {
        "robot.speed": {"speed": 0.2},  # 1 s
        "robot.turn_time": {"turn_time": 1.0},
        "robot.pan_rate": {"pan_rate": 50},  # 50 steps of 1.8 deg
        "robot.tilt_rate": {"tilt_rate": 50},
    }
    for field, change in cases.items():
        robot = {**_BASE["robot"], **fast, **change, "max_time": 1}
        with pytest.raises(KitError) as err:
            ks.from_dict({**_BASE, "robot": robot})
        assert str(err.value).startswith(f"<dict>: {field}: "), str(err.value)
        assert "not less than robot.max_time (1 s)" in str(err.value)
    robot = {**_BASE["robot"], **fast, "max_time": 1}
    with pytest.raises(KitError, match=r"sensor.pings: a cone's 10 pings .* takes 1 s"):
        ks.from_dict({**_BASE, "robot": robot, "sensor": {"pings": 10}})


def _limits_room(end):
    """A scenario with as many sizes and rates as can be at one end of LIMITS."""
    lo = {k: v[0] for k, v in ks.LIMITS.items()}
    hi = {k: v[1] for k, v in ks.LIMITS.items()}
    v = lo if end == "lo" else hi
    data = {"room": {"height": v["room.height"]}, "sensor": {}, "model": {},
            "robot": {"step": 1, "safety": 3}}  # fmt: skip
    for field, value in v.items():
        section, key = field.split(".")
        data.setdefault(section, {})[key] = value
    data["grid"] = {"cols": 20, "rows": 15, "cell": v["grid.cell"]}
    if end == "lo":  # a 1 s move at 1 mm/s, a 90 deg pan of 1800 steps
        data["robot"].update(max_time=60, pan_rate=100_000, tilt_rate=100_000)
        data["sensor"]["range_min"] = 0.0
        data["robot"]["scans"] = [{"start": [10, 7], "heading": 0}]
    else:  # a 1000 s cone of 100 pings, and an obstacle to map
        data["sensor"].update(range_min=0.5, misread=1.0)
        data["robot"]["scans"] = [{"start": [5, 5], "heading": 0}]
        box = {"rect": {"x": 12, "y": 5, "w": 3, "h": 3}, "height": 100}
        data["room"]["obstacles"] = [box]
    return data


@pytest.mark.parametrize("end", ["lo", "hi"])
def test_a_room_at_the_limits_runs_to_its_end(end):
    from kit import sim

    s = ks.from_dict(_limits_room(end))
    result = sim.run(s)
    assert result.metrics["scan_ends"] in (["repeat"], ["max_time"])
    assert result.metrics["sim_time_s"] <= 8 * s.robot.max_time
    assert result.metrics["readings"] > 0


@pytest.mark.parametrize(
    "value, expected", [(True, True), (False, False), (None, True)]
)
def test_model_hysteresis_switches_the_comparator(value, expected):
    s = ks.from_dict({"model": {"hysteresis": value}})
    assert s.model["hysteresis"] is expected
    g = s.grid
    assert OccupancyGrid(g.cols, g.rows, g.cell, **s.model).hysteresis is expected


@pytest.mark.parametrize("value", ["no", "false", 0, 1, 0.0, [True], {"on": True}])
def test_model_hysteresis_is_true_or_false_only(value, tmp_path):
    with pytest.raises(KitError, match=r"model\.hysteresis: must be true or false"):
        ks.from_dict({"model": {"hysteresis": value}}, "room.yaml")
    path = tmp_path / "room.yaml"
    path.write_text(f"model:\n  hysteresis: {value!r}   # <- problem\n")
    assert any("model.hysteresis" in p and ":2:" in p for p in ks.validate(path))


# --- the table of fields, overrides ------------------------------------------------


def test_the_docs_list_every_field_of_the_table():
    doc = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    assert fields.docs_with_table(doc) == doc, "run: python -m kit.scenario"
    for f in ks.FIELDS:
        assert f"| `{f.path}` |" in doc


def test_every_default_is_the_tables():
    s = ks.from_dict({})
    for f in ks.FIELDS:
        section, _, key = f.path.rpartition(".")
        if section in ("sensor", "model") and f.kind != "list":
            got = getattr(s.sensor, key) if section == "sensor" else s.model[key]
            assert got == fields.si_default(f.path), f.path
    assert Sensor().fov == math.radians(fields.FIELD["sensor.fov"].default)
    assert OccupancyGrid(3, 3, 1.0).k == fields.FIELD["model.k"].default


def test_the_tables_notes_state_no_material_angle_but_the_worlds():
    # The notes once said smooth walls turn away echoes beyond 10 deg while the
    # world used 22.5 deg: a value written twice drifts.
    for f in ks.FIELDS:
        for name, deg in re.findall(r"(\w+) \(([0-9.]+) deg\)", f.notes):
            if name in kw.MATERIALS:
                angle = math.degrees(kw.MATERIALS[name].critical_angle)
                assert float(deg) == pytest.approx(angle), (f.path, name)
    assert "kit.world.MATERIALS" in fields.FIELD["materials"].notes


def test_a_new_field_is_one_line_of_the_table(monkeypatch):
    row = fields._row("model.switch | bool | true | | | | a switch for this test")
    monkeypatch.setattr(fields, "FIELDS", (*fields.FIELDS, row))
    monkeypatch.setitem(fields.FIELD, row.path, row)
    assert ks.from_dict({}).model["switch"] is True
    assert ks.from_dict({"model": {"switch": False}}).model["switch"] is False
    with pytest.raises(KitError, match="model.switch: must be true or false"):
        ks.from_dict({"model": {"switch": "maybe"}})


def test_a_dotted_override_is_checked_by_the_same_table():
    assert ks.check_override("model.omega", 25) == 25
    assert ks.check_override("model.update", "paper") == "bayes"
    assert ks.check_override("robot.scans[0].start", [4, 4]) == [4, 4]
    for path, value, phrase in [
        ("model.omega", 500, "model.omega=500: must be in [1, 120] deg"),
        ("model.omega", float("nan"), "must be a finite number"),
        ("model.omegaa", 25, "did you mean 'model.omega'"),
        ("sensor.pattern", "cone", "must be one of rays, piston"),
        ("seed", 10**400, "at most 19 digits, got one of 401 digits"),
        # beyond Python's own limit of 4300 digits for str() of an integer
        ("seed", 10**5000, "seed=an integer of over 3900 digits: must be an"),
        ("robot.stop", [1], "must be a point of numbers"),
    ]:
        with pytest.raises(KitError, match=re.escape(phrase)):
            ks.check_override(path, value)
    data = {"grid": {"cols": 20, "rows": 15, "cell": 0.2}}
    out = ks.apply_overrides(data, {"model.omega": 25})
    assert out["model"] == {"omega": 25} and data == {"grid": data["grid"]}
    assert ks.from_dict(out).model["omega"] == pytest.approx(math.radians(25))


# Maps of the shipped scenarios, recorded on the code before the table of
# fields: the same bytes of p, state, classes and truth.  Recorded again when
# the paper rooms took the grid's default beam (30 deg, one cell), with the
# code before the table and after it giving the same digests, and again when
# NN2 was retrained (kit train nn2: the classes; p, state and truth kept),
# and again when NN1's default reading became ``pings`` (the cluttered room and
# the L-shaped flat: new trajectories; the other three rooms kept theirs).
SHIPPED_MAPS = {
    "tiny_room": "a30fa833b0674d23beb17dcefbcd10bd88eeceef6184ac3522257fb50071ebba",
    "divided_room": "afdd957e1b3f2cce83fc7914da4497856d191658c53bc08c9cae3c91d4be7d10",
    "cluttered_room": "98901310fc311f12e6aa9ac03f10096bb165354c52176ee4560a398a9d3ae78e",  # noqa: E501
    "l_shaped_flat": "71a91aa9f3aa6f3bac24f0ea466c64ec7a0042f213d921cd8d79e7ec60aadf28",
    "slanted_wall": "e4d24daf2973778a067782b2ad0135cc71ce3836d8efbc699723949b6f6717e8",
}


@pytest.mark.parametrize("stem", sorted(SHIPPED_MAPS))
def test_every_shipped_scenario_makes_the_same_map_bit_for_bit(stem):
    from kit import sim

    r = sim.run(ROOT / "scenarios" / f"{stem}.yaml")
    h = hashlib.sha256()
    for a in (r.grid.p, r.grid.state, r.classes, r.truth):
        h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest() == SHIPPED_MAPS[stem]


def test_one_setter_of_a_dotted_path_for_overrides_and_sweeps():
    from kit.scenario.values import set_path
    from kit.sweep import paths

    assert paths.apply is set_path
    data = {"robot": {"scans": [{"start": [4, 4]}, {"start": [6, 6]}]}}
    out = ks.apply_overrides(data, {"robot.scans[1].heading": 90})
    assert out["robot"]["scans"][1] == {"start": [6, 6], "heading": 90}
    assert "heading" not in data["robot"]["scans"][1]  # data is left as it was
    for overrides, phrase in [
        ({"robot.scans[2].heading": 90}, "robot.scans has no item [2]"),
        ({"robot.scans[0].heading": "north"}, "must be a number"),
    ]:
        with pytest.raises(KitError, match=re.escape(phrase)):
            ks.apply_overrides(data, overrides)
    with pytest.raises(KitError, match="model is not a mapping, cannot set 'omega'"):
        ks.apply_overrides({"model": 5}, {"model.omega": 25})
    value = [[1, 1], [2, 1], [2, 2]]
    out = ks.apply_overrides({}, {"room.boundary": value})
    assert out == {"room": {"boundary": value}} and out["room"]["boundary"] is not value
