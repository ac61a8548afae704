"""The results table of a sweep: ``results.csv``, one row per run.

A tidy table: a ``scenario`` and a ``seed`` column, one column per swept
parameter named by its field path (``model.omega``), a ``status`` (``ok`` or
``failed``) and the run's one-line ``error``, every metric of the run's
``metrics.json`` (nested ones flattened by dotted names, ``nn1.accuracy``;
lists as JSON text), the run's ``wall_time_s`` and ``cpu_time_s`` (on its
worker), the ``kit_version`` that ran it
and ``scenario_hash``, the content hash of the resolved scenario.

**Rows are written as they arrive, and none is lost.**  Each row is one line,
appended, flushed and fsync'ed before the next; a sweep killed half-way
leaves at worst a torn last line, which :func:`read` ignores (and
:class:`Table` cuts off before it appends).  When a row brings a column the
header lacks (the first successful run after failures, a metric of a newer
kit), the file is rewritten whole with the wider header, atomically
(:func:`kit.report.atomic_write`).  A lock (``.sweep.lock``, ``flock``) keeps
two sweeps from writing one table.

Examples
--------
>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "results.csv"
>>> with Table(path) as t:
...     t.append({"scenario": "tiny", "seed": 1, "scenario_hash": "ab", "f1": 0.5})
>>> read(path)[0]
{'scenario': 'tiny', 'seed': 1, 'f1': 0.5, 'scenario_hash': 'ab'}
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, BinaryIO, TextIO

from kit.errors import KitError
from kit.files import from_spreadsheet_text, spreadsheet_text

__all__ = ["Table", "Row", "read", "flatten", "encode", "decode", "write_parquet"]

#: Columns every row has, in this order, before the parameters and metrics.
FIRST = ("scenario", "seed")
#: Columns after the parameters.
STATUS = ("status", "error")
#: The last columns.
LAST = ("wall_time_s", "cpu_time_s", "kit_version", "scenario_hash")
#: Longest error message kept, characters.
MAX_ERROR = 500

#: One row of the table: column -> value (None, bool, int, float, str, or a
#: list or mapping as :func:`decode` reads JSON back); a metric of a newer kit
#: may be anything :func:`encode` writes.
Row = dict[str, Any]


def flatten(metrics: Mapping[str, object], prefix: str = "") -> dict[str, object]:
    """Nested mappings flattened by dotted names; lists and others kept.

    Examples
    --------
    >>> flatten({"f1": 0.5, "nn1": {"accuracy": 0.9, "n": 3}})
    {'f1': 0.5, 'nn1.accuracy': 0.9, 'nn1.n': 3}
    """
    out = {}
    for k, v in metrics.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def encode(value: object) -> str:
    """A cell of the CSV file: JSON for lists, ``repr`` precision for floats.

    Examples
    --------
    >>> [encode(v) for v in (None, True, 3, 0.1, [1, 2], "a\\nb", "=1+1")]
    ['', 'true', '3', '0.1', '[1, 2]', 'a b', "'=1+1"]
    """
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value) if isinstance(value, float) else str(int(value))
    if isinstance(value, list | tuple | dict):
        return json.dumps(value, allow_nan=True)
    if hasattr(value, "item"):  # a NumPy scalar
        return encode(value.item())
    # one line, never read as a formula by a spreadsheet
    return spreadsheet_text(" ".join(str(value).split()))


def decode(text: str) -> Any:
    """The value of a CSV cell written by :func:`encode`.

    Examples
    --------
    >>> [decode(t) for t in ("", "true", "3", "0.1", "nan", "[1, 2]", "'-1")]
    [None, True, 3, 0.1, nan, [1, 2], '-1']
    """
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            pass
    return from_spreadsheet_text(text)


def _lines(path: Path) -> tuple[list[str], int]:
    """The complete lines of ``path`` and the byte length they cover."""
    if path.exists() and not path.is_file():
        raise KitError(f"{path}: is not a regular file; give another --out folder")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return [], 0
    except OSError as err:
        raise KitError(f"{path}: cannot be read ({err.strerror or err})") from None
    end = data.rfind(b"\n") + 1  # a torn last line (no newline) is ignored
    if data and not end:  # the header is written whole (atomically), never torn
        raise KitError(f"{path}: is not a results table (no header line)")
    try:
        text = data[:end].decode("utf-8")
    except UnicodeDecodeError:
        raise KitError(f"{path}: is not a results table (not UTF-8 text)") from None
    return text.splitlines(), end


def _parse(path: Path, lines: list[str]) -> tuple[list[str], list[Row], int]:
    """(header, rows of decoded values, malformed rows skipped)."""
    if not lines:
        return [], [], 0
    header = next(csv.reader([lines[0]]))
    if not {"seed", "scenario_hash"} <= set(header) or len(set(header)) != len(header):
        raise KitError(
            f"{path}: is not a sweep's results table (its header lacks seed and "
            "scenario_hash, or repeats a column); give another --out folder"
        )
    rows, bad = [], 0
    for fields in csv.reader(lines[1:]):
        if len(fields) != len(header):
            bad += 1
            continue
        row = {k: decode(v) for k, v in zip(header, fields, strict=True) if v != ""}
        if not isinstance(row.get("seed"), int) or not row.get("scenario_hash"):
            bad += 1
            continue
        rows.append(row)
    return header, rows, bad


def read(path: str | os.PathLike[str]) -> list[Row]:
    """The rows of a results table (empty cells left out); a torn last line
    and malformed rows are ignored."""
    path = Path(path)
    lines, _ = _lines(path)
    return _parse(path, lines)[1]


def _order(names: Iterable[str], params: Iterable[str] = ()) -> list[str]:
    """Column order: FIRST, parameters, STATUS, metrics (as they came), LAST."""
    names = list(dict.fromkeys(names))
    head = [c for c in FIRST if c in names]
    head += [c for c in params if c in names and c not in head]
    head += [c for c in STATUS if c in names and c not in head]
    tail = [c for c in LAST if c in names and c not in head]
    return head + [c for c in names if c not in head and c not in tail] + tail


def _csv_line(values: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


class Table:
    """An open results table: read what is there, append rows, durably.

    Use it as a context manager; it holds the folder's lock while open.
    ``params`` is the order of the parameter columns.
    """

    def __init__(self, path: str | os.PathLike[str], params: Iterable[str] = ()):
        self.path = Path(path)
        self.params = list(params)
        self.header: list[str] = []
        self.rows: list[Row] = []
        self.malformed = 0
        self._file: BinaryIO | None = None
        self._lock: TextIO | None = None

    def _out(self) -> BinaryIO:
        """The open file, or an error saying the table is not open."""
        if self._file is None:
            raise RuntimeError(
                f"{self.path}: the table is not open (use it as `with Table(...)`)"
            )
        return self._file

    def __enter__(self) -> Table:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        lock = self.path.parent / ".sweep.lock"
        self._lock = open(lock, "a+")  # noqa: SIM115 - held until __exit__
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            self._lock = None
            raise KitError(
                f"{self.path.parent}: another kit sweep is writing this folder "
                "(it holds .sweep.lock); wait for it or give another --out"
            ) from None
        try:
            lines, end = _lines(self.path)
            self.header, self.rows, self.malformed = _parse(self.path, lines)
        except BaseException:
            self._lock.close()  # (not a table: leave the folder free)
            self._lock = None
            raise
        self._file = open(self.path, "ab")  # noqa: SIM115 - closed in __exit__
        if self._file.tell() != end:  # cut off a torn last line
            self._file.truncate(end)
            self._file.seek(end)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._file is not None:
            self._file.close()
        if self._lock is not None:
            self._lock.close()

    def done(self, failed: bool = True) -> set[tuple[str, int]]:
        """The (scenario_hash, seed) of the rows in the table (``failed``:
        counting failed runs too)."""
        return {
            (str(r["scenario_hash"]), r["seed"])
            for r in self.rows
            if failed or r.get("status") != "failed"
        }

    def drop_failed(self) -> int:
        """Remove the failed rows (to run them again); how many there were."""
        keep = [r for r in self.rows if r.get("status") != "failed"]
        dropped = len(self.rows) - len(keep)
        if dropped:
            self.rows = keep
            self._rewrite(self.header)
        return dropped

    def append(self, row: Row) -> None:
        """Append one row and make it durable (flush and fsync) before returning."""
        self.rows.append(dict(row))
        if not self.header or not set(row) <= set(self.header):
            self._rewrite(_order([*self.header, *row], self.params))
            return
        line = _csv_line([encode(row.get(c)) for c in self.header])
        out = self._out()
        out.write(line.encode("utf-8"))
        out.flush()
        os.fsync(out.fileno())

    def _rewrite(self, header: list[str]) -> None:
        from kit.report import atomic_write

        text = _csv_line(header) + "".join(
            _csv_line([encode(r.get(c)) for c in header]) for r in self.rows
        )

        def write(tmp: str) -> None:
            with open(tmp, "w", encoding="utf-8", newline="") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())

        self._out().close()
        atomic_write(self.path, write)
        self.header = header
        self._file = open(self.path, "ab")  # noqa: SIM115


def write_parquet(
    csv_path: str | os.PathLike[str], parquet_path: str | os.PathLike[str]
) -> Path | None:
    """``results.parquet`` from the table when pyarrow is importable, else None."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    from kit.report import atomic_write

    rows = read(csv_path)
    names = _order([k for r in rows for k in r])
    columns: dict[str, list[Any]] = {}
    for name in names:
        values = [r.get(name) for r in rows]
        kinds = {type(v) for v in values if v is not None}
        if kinds == {int} and None not in values:
            columns[name] = list(values)  # ints as they are (a float loses digits)
        elif kinds <= {int, float} and kinds:
            columns[name] = [math.nan if v is None else float(v) for v in values]
        elif kinds - {str}:
            columns[name] = [None if v is None else encode(v) for v in values]
        else:
            columns[name] = values
    table = pa.table(columns)
    return atomic_write(parquet_path, lambda tmp: pq.write_table(table, tmp))
