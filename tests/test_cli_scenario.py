"""``kit validate`` and ``kit show``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from matplotlib.image import imread

from kit import scenario as ks
from kit.cli import main
from kit.cli.scenario import draw

ROOT = Path(__file__).resolve().parents[1]
GOOD = ROOT / "scenarios" / "tiny_room.yaml"
CLUTTERED = ROOT / "scenarios" / "cluttered_room.yaml"
BAD = Path(__file__).resolve().parent / "scenarios_bad"


def test_validate_good_files_exits_0(capsys):
    assert main(["validate", str(GOOD), str(CLUTTERED)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == [f"{GOOD}: ok", f"{CLUTTERED}: ok"]


def test_validate_a_bad_file_exits_2_and_lists_its_problems(capsys):
    bad = BAD / "several_problems.yaml"
    assert main(["validate", str(GOOD), str(bad)]) == 2
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{GOOD}: ok"
    assert out[1:] == ks.validate(bad)
    assert len(out[1:]) == 3
    assert out[1].startswith(f"{bad}:5: sensor.fov: ")


def test_validate_a_missing_file(capsys, tmp_path):
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert capsys.readouterr().out == f"{tmp_path / 'nope.yaml'}: no such file\n"


def test_validate_every_bad_file_fails(capsys):
    files = sorted(set(BAD.glob("*.yaml")) - {BAD / "world_no_class.yaml"})
    assert main(["validate", *map(str, files)]) == 2
    out = capsys.readouterr().out
    assert ": ok" not in out
    for f in files:
        assert f"{f}:" in out


def test_validate_in_a_subprocess_never_prints_a_traceback(tmp_path):
    files = [
        BAD / "python_tag.yaml",
        BAD / "binary.yaml",
        BAD / "world_unimportable.yaml",
    ]
    proc = subprocess.run(
        [sys.executable, "-m", "kit", "validate", *map(str, files), str(GOOD)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stdout + proc.stderr
    assert "is not allowed" in proc.stdout
    assert "is a binary file" in proc.stdout
    assert "cannot import 'no_such_package.rooms'" in proc.stdout
    assert f"{GOOD}: ok" in proc.stdout
    assert not (tmp_path / "KIT_TAG_WAS_RUN").exists()


def test_show_writes_a_png(tmp_path, capsys):
    out = tmp_path / "room.png"
    assert main(["show", str(CLUTTERED), "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(out)
    assert image.shape[0] > 200 and image.shape[1] > 400


def test_show_defaults_to_the_files_name_here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["show", str(GOOD)]) == 0
    assert (tmp_path / "tiny_room.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "phrase"),
    [
        ([str(BAD / "start_in_obstacle.yaml")], "inside obstacle 'box'"),
        ([str(GOOD), "--out", "room.jpg"], "writes PNG images"),
        ([str(GOOD), "--out", "no/such/dir/room.png"], "cannot be written"),
    ],
)
def test_show_errors_exit_2_with_one_message(
    args, phrase, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    assert main(["show", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kit show: ") and phrase in err
    assert list(tmp_path.iterdir()) == []


def test_the_drawing_shows_materials_starts_and_stop():
    s = ks.load(CLUTTERED)
    fig = draw(s)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"smooth", "rough", "cardboard", "stop"} <= set(labels)
    # one patch for the room and one for each obstacle
    assert len(ax.patches) == 1 + len(s.room.obstacles)
    # one arrow per scan start, in cell coordinates
    arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == len(s.robot.scans) == 4
    assert arrows[1].xy[1] == pytest.approx(44.0)  # (25, 44) heading 0
    assert arrows[1].xy[0] > 25.0
    assert ax.get_xlim() == (0, 75) and ax.get_ylim() == (0, 45)


def test_names_are_drawn_and_printed_as_text_not_markup(tmp_path, capsys):
    path = tmp_path / "odd.yaml"
    path.write_text(
        'name: "room $x^$"\ngrid: {cols: 20, rows: 15, cell: 0.2}\n'
        'room: {obstacles: [{name: "box $y_ \\e[31m",\n'
        "  rect: {x: 11, y: 5, w: 3, h: 4}}]}\n"
        "robot: {scans: [{start: [4, 4]}]}\n"
    )
    assert main(["validate", str(path)]) == 0
    assert main(["show", str(path), "--out", str(tmp_path / "odd.png")]) == 0
    texts = [t.get_text() for t in draw(ks.load(path)).axes[0].texts]
    assert any(t.startswith(r"box \$y_ \x1b[31m") for t in texts)
    bad = tmp_path / "esc.yaml"
    bad.write_text('name: "a"\nworld: "\\e[2J:X"\n')
    assert main(["validate", str(bad)]) == 2
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\\x1b[2J" in out


def test_a_scenario_with_its_own_world_class_still_has_a_room_to_draw(
    tmp_path, monkeypatch, capsys
):
    # Scenario.room is required: every way to a scenario (load, from_dict,
    # a world class named by a dotted path) builds the room from the file.
    (tmp_path / "plain_worlds.py").write_text(
        "from kit.world import PolygonWorld\nclass Plain(PolygonWorld):\n    pass\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    data = {"world": "plain_worlds:Plain", "grid": {"cols": 20, "rows": 15},
            "robot": {"scans": [{"start": [4, 4]}]}}  # fmt: skip
    s = ks.from_dict(data)
    assert type(s.world).__name__ == "Plain"
    assert s.room.boundary.shape == (4, 2)
    assert len(draw(s).axes[0].patches) == 1
    (tmp_path / "own.yaml").write_text(
        "world: plain_worlds:Plain\ngrid: {cols: 20, rows: 15}\n"
        "robot: {scans: [{start: [4, 4]}]}\n"
    )
    assert main(["show", "own.yaml"]) == 0
    assert imread(tmp_path / "own.png").shape[0] > 100
    with pytest.raises(TypeError, match="room"):
        ks.Scenario("x", 1, s.world, "box", s.grid, s.sensor, s.model, s.robot)
