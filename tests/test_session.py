"""Reading session logs: every record checked, a damaged line skipped."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kit import scenario as ks
from kit import sim
from kit.cli import main
from kit.errors import KitError
from kit.rig.session import check_reading, header_of, read_session, replay

TINY = Path(__file__).resolve().parents[1] / "scenarios" / "tiny_room.yaml"


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """A real run's header and readings as session-log lines."""
    sc = ks.load(TINY)
    result = sim.run(sc)
    lines = [json.dumps(header_of(sc))]
    lines += [json.dumps({"type": "reading", **r.to_dict()}) for r in result.readings]
    return lines, result


def _write(tmp_path, lines, name="s.jsonl"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


FORGED = [
    ('{"type": "reading", "t": 1}', "no x, y, heading"),
    ('{"type": "reading", "t": -5, "x": 1, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": 1, "range": 1}', "t must be a whole number"),
    ('{"type": "reading", "t": 5, "x": NaN, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": 1, "range": 1}', "x must be a finite number"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1e400, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": 1, "range": 1}', "y must be a finite number"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1, "heading": "0", "pan": 0, '
     '"tilt": 0, "counts": 1, "range": 1}', "heading must be a finite number"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": "1", "range": 1}', "counts must be None or a whole"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": 1, "range": -1}', "range must be None or a finite"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": null, "range": -0.0}', "both None (no echo) or both"),
    ('{"type": "reading", "t": 5, "x": 1, "y": 1, "heading": 0, "pan": 0, '
     '"tilt": 0, "counts": 90, "range": null}', "both None (no echo) or both"),
    ("[" * 100_000 + "]" * 100_000, "bad record"),
    ('{"t": 1' + "1" * 5000 + "}", "bad record"),
    ("\xff garbage", "bad record"),
    ("[1, 2]", "not a JSON object"),
]  # fmt: skip


def test_a_damaged_line_is_skipped_with_its_line_and_the_rest_replayed(
    session, tmp_path
):
    lines, result = session
    middle = len(lines) // 2
    for bad, phrase in FORGED:
        forged = [*lines[:middle], bad, *lines[middle:]]
        warnings = []
        header, readings, ended = read_session(
            _write(tmp_path, forged), warnings.append
        )
        assert readings == result.readings, bad[:40]
        assert len(warnings) == 1 and f"s.jsonl:{middle + 1}: " in warnings[0]
        assert phrase in warnings[0] and len(warnings[0]) < 400


def test_a_forged_header_grid_is_refused_before_anything_is_allocated(
    session, tmp_path
):
    lines, _ = session
    header = json.loads(lines[0])
    for grid, phrase in [
        ({"cols": 10**6, "rows": 10**6, "cell": 0.2}, "beyond a scenario's limits"),
        ({"cols": 10**40, "rows": 1, "cell": 0.2}, "at most 19 digits"),
        ({"cols": 20, "rows": 15, "cell": 0}, "grid.cell: must be in"),
        ({"cols": "20", "rows": 15, "cell": 0.2}, "grid.cols: must be an integer"),
    ]:
        path = _write(tmp_path, [json.dumps({**header, "grid": grid}), *lines[1:]])
        with pytest.raises(KitError, match=phrase):
            replay(path)
    path = _write(tmp_path, [json.dumps({**header, "model": {"omega": [1]}})])
    with pytest.raises(KitError, match="model is not a mapping of plain values"):
        replay(path)
    path = _write(tmp_path, [json.dumps({**header, "model": {"k": 7}})])
    with pytest.raises(KitError, match=re.escape("header model.k: must be in (0, 1)")):
        replay(path)
    path = _write(tmp_path, [json.dumps({**header, "model": {"kk": 7}})])
    with pytest.raises(KitError, match="no usable grid/model"):
        replay(path)
    # each model value within its row's limits, in SI units
    for model, phrase in [
        ({"eps": "1e308"}, "model.eps: must be a number"),
        ({"eps": 1e308}, "model.eps: must be in [0.001, 10] m"),
        ({"omega": 3.0}, "model.omega: must be in [0.0174533, 2.0944] rad"),
        ({"update": "guess"}, "model.update: must be one of bayes, logodds"),
        ({"rmax": 1e9}, "model.rmax: must be in [0.01, 50] m"),
    ]:
        path = _write(tmp_path, [json.dumps({**header, "model": model})])
        with pytest.raises(KitError, match=re.escape(phrase)):
            replay(path)
    # an integer beyond float range, as JSON allows (up to 4300 digits)
    path = _write(tmp_path, [json.dumps({**header, "model": {"eps": 10**400}})])
    with pytest.raises(KitError, match="header model.eps: must be a number of at most"):
        replay(path)


def test_only_a_regular_file_is_read_as_a_log(tmp_path):
    fifo = tmp_path / "fifo.jsonl"
    os.mkfifo(fifo)
    for path, phrase in [(fifo, "is a FIFO"), (Path("/dev/zero"), "character device"),
                         (tmp_path, "is a directory")]:  # fmt: skip
        with pytest.raises(KitError, match=phrase):
            read_session(path)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.text(max_size=40), st.binary(max_size=40).map(
    lambda b: b.decode("latin-1"))), max_size=6))  # fmt: skip
def test_kit_replay_never_gives_a_traceback(tmp_path_factory, junk):
    tmp = tmp_path_factory.mktemp("junk")
    path = tmp / "s.jsonl"
    path.write_text("\n".join(junk), encoding="utf-8", errors="surrogateescape")
    try:
        status = main(["replay", str(path), "--out", str(tmp / "o")])
    except SystemExit as err:  # pragma: no cover - would be a bug
        raise AssertionError(err) from None
    assert status == 2  # no header in junk


def test_kit_replay_of_an_echo_without_its_count_gives_no_traceback(session, tmp_path):
    """A reading whose range has no counter value (or the other way round) is
    not a reading any rig makes: skipped with a warning, the rest replayed."""
    lines, result = session
    forged = json.loads(lines[3])
    forged.update(counts=None, range=0.5)
    path = _write(tmp_path, [*lines[:3], json.dumps(forged), *lines[4:]])
    assert main(["replay", str(path), "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "events.csv").exists()


def test_check_reading_keeps_a_good_reading(session):
    _, result = session
    r = result.readings[0]
    assert check_reading(r.to_dict()) == r


#: Values a forged or damaged log may hold where a field is expected.
JSON_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(),
    st.sampled_from(["1e308", "nan", "-1", "0", "", "\x1b[2J", "$x^$"]),
    st.text(max_size=30),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


@settings(max_examples=25, deadline=None)
@given(st.data())
def test_kit_replay_of_a_real_session_with_fields_forged_never_gives_a_traceback(
    session, tmp_path_factory, data
):
    """A real log, one to four of its fields (the header's and the readings',
    nested ones too) replaced by anything JSON can hold: kit replay rebuilds
    the map or refuses with a message, never a traceback."""
    lines, _ = session
    records = [json.loads(line) for line in lines[:30]]
    for _ in range(data.draw(st.integers(1, 4))):
        rec = records[data.draw(st.integers(0, len(records) - 1))]
        nested = [k for k, v in rec.items() if isinstance(v, dict) and v]
        if nested and data.draw(st.booleans()):
            rec = rec[data.draw(st.sampled_from(nested))]
        rec[data.draw(st.sampled_from(sorted(rec)))] = data.draw(JSON_VALUES)
    tmp = tmp_path_factory.mktemp("forged")
    path = _write(tmp, [json.dumps(r) for r in records])
    assert main(["replay", str(path), "--out", str(tmp / "o")]) in (0, 2)
