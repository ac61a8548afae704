"""Scenario files: the shipped ones, defaults, units, and a corpus of bad files."""

from __future__ import annotations

import inspect
import math
import os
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
        ("sensor.fov", "in [1, 180] deg"),
        ("model.omega", "must be a number, got a string ('thirty')"),
        ("robot.scans[0].start", "outside the room"),
    ],
    "not_a_mapping": [(None, "must be a mapping of sections")],
    # problems of the whole file: no field, no line
    "empty": [(None, "is empty")],
    "binary": [(None, "is a binary file")],
}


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
        assert f.read_bytes().startswith(b"# What is wrong: "), f.name


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_bad_file_gives_its_clear_error(stem):
    path = BAD / f"{stem}.yaml"
    problems = ks.validate(path)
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


_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-5, 100)
    | st.floats()
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
_FIELDS = sorted(
    {k for d in ks.DEFAULTS.values() if isinstance(d, dict) for k in d}
    | {"boundary", "obstacles", "polygon", "rect", "circle", "start", "heading"}
)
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
        "eps": 0.2,
        "k": 0.9,
        "update": "paper",
        "no_echo": "skip",
        "t_o": 0.25,
        "t_e": 0.1,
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
