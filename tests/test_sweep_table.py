"""The results table (kit.sweep.table): rows as they arrive, durable, read back
whatever a killed sweep or a forged file left."""

from __future__ import annotations

import csv
import math
import os

import pytest

from kit.errors import KitError
from kit.sweep.table import Table, decode, encode, flatten, read, write_parquet


def row(seed, h="h1", **metrics):
    return {
        "scenario": "tiny",
        "seed": seed,
        "model.omega": 20,
        "status": "ok",
        **metrics,
        "wall_time_s": 0.5,
        "kit_version": "0.1.0",
        "scenario_hash": h,
    }


def test_rows_come_back_with_their_types(tmp_path):
    path = tmp_path / "results.csv"
    with Table(path, ["model.omega"]) as t:
        t.append(
            row(
                1,
                occupied_f1=0.75,
                scan_ends=["repeat"],
                timed_out=False,
                error_free=None,
                nan_metric=math.nan,
            )
        )
    (back,) = read(path)
    assert back["occupied_f1"] == 0.75 and back["seed"] == 1
    assert back["scan_ends"] == ["repeat"] and back["timed_out"] is False
    assert "error_free" not in back and math.isnan(back["nan_metric"])
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    # scenario and seed first, then the parameters, status, metrics, bookkeeping.
    assert header[:4] == ["scenario", "seed", "model.omega", "status"]
    assert header[-3:] == ["wall_time_s", "kit_version", "scenario_hash"]  # (no cpu)


def test_floats_survive_the_text_file_bit_for_bit(tmp_path):
    values = [0.1 + 0.2, 1 / 3, 1e-300, 123456789.123456789]
    with Table(tmp_path / "r.csv") as t:
        for i, v in enumerate(values):
            t.append(row(i, x=v))
    assert [r["x"] for r in read(tmp_path / "r.csv")] == values


def test_a_new_column_rewrites_the_table_with_the_wider_header(tmp_path):
    path = tmp_path / "results.csv"
    with Table(path) as t:
        t.append({**row(1), "status": "failed", "error": "RuntimeError: no"})
        t.append(row(2, occupied_f1=0.5, **{"nn1.accuracy": 0.9}))
    rows = read(path)
    assert [r["seed"] for r in rows] == [1, 2]
    assert rows[0]["error"] == "RuntimeError: no" and "occupied_f1" not in rows[0]
    assert rows[1]["nn1.accuracy"] == 0.9
    assert [p.name for p in tmp_path.iterdir()] == [".sweep.lock", "results.csv"] or {
        p.name for p in tmp_path.iterdir()
    } == {".sweep.lock", "results.csv"}


def test_a_torn_last_line_is_ignored_and_cut_before_the_next_row(tmp_path):
    path = tmp_path / "results.csv"
    with Table(path) as t:
        t.append(row(1, f1=0.5))
        t.append(row(2, f1=0.6))
    whole = path.read_bytes()
    path.write_bytes(whole[:-7])  # killed while writing the second row
    assert [r["seed"] for r in read(path)] == [1]
    with Table(path) as t:
        assert t.done() == {("h1", 1)}
        t.append(row(2, f1=0.6))
    assert path.read_bytes() == whole  # no half line left in the middle


def test_malformed_and_forged_rows_are_skipped_and_counted(tmp_path):
    path = tmp_path / "results.csv"
    with Table(path) as t:
        t.append(row(1, f1=0.5))
    with open(path, "a") as f:
        f.write("tiny,2,20\n")  # too few fields
        f.write("tiny,not-a-seed,20,ok,0.5,0.5,0.1.0,h1\n")
        f.write('"tiny",3,20,ok,"=cmd|calc!A1",0.5,0.1.0,h1\n')  # a formula: only text
    with Table(path) as t:
        assert t.malformed == 2
        assert t.done() == {("h1", 1), ("h1", 3)}
        assert t.rows[1]["f1"] == "=cmd|calc!A1"


@pytest.mark.parametrize(
    "content",
    [b"name,value\nx,1\n", b"seed,seed,scenario_hash\n", b"\xff\xfe\x00binary"],
)
def test_a_file_that_is_not_a_results_table_is_refused(tmp_path, content):
    path = tmp_path / "results.csv"
    path.write_bytes(content)
    for _ in range(2):  # the refusal leaves the folder's lock free
        with pytest.raises(KitError, match="results table"):
            Table(path).__enter__()
    assert path.read_bytes() == content  # left alone


def test_a_results_table_that_is_a_fifo_or_a_folder_is_refused(tmp_path):
    os.mkfifo(tmp_path / "results.csv")  # reading it would wait for ever
    with pytest.raises(KitError, match="is not a regular file"):
        Table(tmp_path / "results.csv").__enter__()
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "results.csv").mkdir()
    with pytest.raises(KitError, match="is not a regular file"):
        read(tmp_path / "d" / "results.csv")


def test_two_sweeps_cannot_write_one_table(tmp_path):
    with Table(tmp_path / "results.csv") as t:
        t.append(row(1))
        with pytest.raises(KitError, match="another kit sweep is writing"):
            with Table(tmp_path / "results.csv"):
                pass
    with Table(tmp_path / "results.csv") as t:  # free again
        assert len(t.rows) == 1


def test_failed_rows_can_be_dropped_to_run_again(tmp_path):
    with Table(tmp_path / "r.csv") as t:
        t.append(row(1))
        t.append({**row(2), "status": "failed", "error": "x"})
        assert t.done(failed=False) == {("h1", 1)}
        assert t.drop_failed() == 1
    assert [r["seed"] for r in read(tmp_path / "r.csv")] == [1]


def test_cells_are_one_line_and_round_trip():
    assert encode("Traceback\n  line 2\r\n") == "Traceback line 2"
    for value in (1, -2.5, True, None, [1, [2, 3]], {"a": 1}, "logodds", math.inf):
        assert decode(encode(value)) == value
    assert flatten({"nn1": {"accuracy": 1.0, "per_cone": {"left": 2}}, "f1": 0}) == {
        "nn1.accuracy": 1.0,
        "nn1.per_cone.left": 2,
        "f1": 0,
    }


def test_text_cells_are_never_formulas_and_come_back_as_they_were(tmp_path):
    """A spreadsheet opening results.csv reads no cell as a formula (a name
    or a swept value such as "=1+1"), and the kit reads every one back."""
    texts = ["=1+1", "+3", "-x", "@SUM(A1)", "'quoted", "plain"]
    path = tmp_path / "results.csv"
    with Table(path) as t:
        for i, text in enumerate(texts):
            t.append({"scenario": text, "seed": i, "scenario_hash": "ab", "n": -1})
    with open(path, newline="") as f:
        cells = [row[0] for row in csv.reader(f)][1:]
    assert cells == ["'=1+1", "'+3", "'-x", "'@SUM(A1)", "''quoted", "plain"]
    assert [r["scenario"] for r in read(path)] == texts
    assert {r["n"] for r in read(path)} == {-1}  # numbers stay numbers


def test_parquet_when_pyarrow_is_there(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed")
    with Table(tmp_path / "r.csv") as t:
        t.append(row(1, f1=0.5, ends=["repeat"]))
        t.append({**row(2), "status": "failed", "error": "x"})
    write_parquet(tmp_path / "r.csv", tmp_path / "r.parquet")
    table = pq.read_table(tmp_path / "r.parquet").to_pylist()
    assert table[0]["f1"] == 0.5 and math.isnan(table[1]["f1"])
    assert table[0]["ends"] == '["repeat"]'


def test_parquet_keeps_large_integers_exact(tmp_path):
    # Integer columns went through float first: a seed above 2**53 lost digits.
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed")
    big = 2**62 + 1
    with Table(tmp_path / "r.csv") as t:
        t.append(row(big))
        t.append(row(3))
    write_parquet(tmp_path / "r.csv", tmp_path / "r.parquet")
    seeds = [r["seed"] for r in pq.read_table(tmp_path / "r.parquet").to_pylist()]
    assert seeds == [big, 3]


def test_a_table_that_is_not_open_says_so(tmp_path):
    t = Table(tmp_path / "r.csv")
    with pytest.raises(RuntimeError, match="the table is not open"):
        t.append(row(1))
