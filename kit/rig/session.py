"""Session logs of a serial rig, and replaying them into a map.

A session log is a JSON-lines file: a ``header`` record first (the scenario,
the grid and the model, the sensor, the port and the device), then one
``reading`` record per intact ping, written and flushed as each arrives, before
anything else uses it, so a pulled cable or a killed program loses nothing
that came in; then an ``end`` record when the run ends normally, or an
``abort`` record with the reason when it fails (neither when it was killed).
A log is never overwritten: a session whose file exists already (the rerun of
a crashed run into the same folder) gets the next free name,
``session-2.jsonl``, ``session-3.jsonl``, ...

:func:`replay` folds the readings into a map the way the controller does (per
position, the pings of each cone averaged, cones fused right, ahead, left), so a
complete log gives the run's map back and a cut one the map so far.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kit.errors import KitError
from kit.rig import Reading

if TYPE_CHECKING:
    from kit.grid import OccupancyGrid
    from kit.scenario import Scenario

#: ``warn(message)``: where :func:`read_session` says what it skipped.
Warn = Callable[[str], None]
Pose = tuple[float, float, float]

__all__ = ["SessionLog", "read_session", "replay", "Replay", "header_of"]

FORMAT = "kit-session"
VERSION = 1
_READING_FIELDS = ("t", "x", "y", "heading", "pan", "tilt", "counts", "range")


def header_of(scenario: Scenario, **extra: Any) -> dict[str, Any]:
    """The header record of a session for ``scenario`` (plus ``extra`` fields)."""
    g = scenario.grid
    sensor = {
        k: (float(v) if isinstance(v, float | np.floating) else v)
        for k, v in asdict(scenario.sensor).items()
    }
    return {
        "type": "header",
        "format": FORMAT,
        "version": VERSION,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "scenario": (
            str(Path(scenario.path).resolve()) if scenario.path is not None else None
        ),
        "name": scenario.name,
        "seed": int(scenario.seed),
        "grid": {"cols": int(g.cols), "rows": int(g.rows), "cell": float(g.cell)},
        "model": dict(scenario.model),
        "sensor": sensor,
        **extra,
    }


class SessionLog:
    """Append-only JSON-lines log; every record is flushed as it is written.

    Parameters
    ----------
    path : str or Path
        The ``.jsonl`` file wanted (its folder is created).  When it exists,
        the log goes to the next free ``STEM-k.jsonl`` beside it; ``self.path``
        says which.
    header : dict
        The first record (see :func:`header_of`).
    """

    def __init__(self, path: str | os.PathLike[str], header: dict[str, Any]) -> None:
        wanted = Path(path)
        try:
            wanted.parent.mkdir(parents=True, exist_ok=True)
            for k in range(1, 100_000):
                self.path = wanted if k == 1 else wanted.with_stem(f"{wanted.stem}-{k}")
                try:  # "x": created here, never an older session truncated
                    self._f = open(self.path, "x", encoding="utf-8")  # noqa: SIM115
                    break
                except FileExistsError:
                    continue
            else:
                raise OSError("no free session file name left")
        except OSError as err:
            raise KitError(f"{wanted}: cannot write the session log ({err})") from None
        self.count = 0
        self._write(dict(header, type="header"))

    def _write(self, record: dict) -> None:
        self._f.write(json.dumps(record, allow_nan=True) + "\n")
        self._f.flush()

    def reading(self, reading: Reading, **raw: int | None) -> None:
        """Append one intact reading (``raw``: the wire's fields, e.g. seq, counts)."""
        self._write({"type": "reading", **reading.to_dict(), "raw": raw})
        self.count += 1

    def event(self, kind: str, **fields: Any) -> None:
        """Append one record of type ``kind`` with ``fields`` (JSON values)."""
        self._write({"type": kind, **fields})

    def close(self, reason: str = "done", complete: bool = True) -> None:
        """The last record: ``end`` (a normal end) or, with ``complete=False``,
        ``abort`` with the reason (:func:`read_session` then says not ended)."""
        if self._f.closed:
            return
        kind = "end" if complete else "abort"
        self._write({"type": kind, "reason": reason, "readings": self.count})
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()


#: Largest session log read, bytes (an hour of readings is a few MB).
MAX_SESSION_BYTES = 50_000_000
#: Longest line of a session log, bytes.
MAX_LINE_BYTES = 100_000
_MODEL_VALUE = (str, bool, int, float, type(None))
#: The rows of the scenario table for the model's keys not named model.KEY.
_MODEL_ROW = {"rmin": "sensor.range_min", "rmax": "sensor.range_max"}


def _finite(value, lo=-1e9, hi=1e9) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and (not isinstance(value, int) or abs(value) < 2**63)
        and math.isfinite(value)
        and lo <= value <= hi
    )


def check_reading(rec: dict) -> Reading:
    """The :class:`Reading` of a ``reading`` record, every field checked:
    ``t`` a whole number of microseconds >= 0; ``x, y, heading, pan, tilt``
    finite (within +-1e9); ``counts`` None or a whole number >= 0; ``range``
    None or a finite number of metres >= 0, None exactly when ``counts`` is.
    Raises ValueError saying which field is wrong.

    Examples
    --------
    >>> rec = dict(t=0, x=1.0, y=1.0, heading=0.0, pan=0.0, tilt=0.0, counts=None)
    >>> check_reading(dict(rec, range=None)).range is None
    True
    >>> check_reading(dict(rec, range=float("nan")))
    Traceback (most recent call last):
    ...
    ValueError: range must be None or a finite number >= 0, got nan
    """
    missing = [k for k in _READING_FIELDS if k not in rec]
    if missing:
        raise ValueError(f"no {', '.join(missing)}")
    t, counts, r = rec["t"], rec["counts"], rec["range"]
    if not (_finite(t, 0, 2**62) and isinstance(t, int)):
        raise ValueError(f"t must be a whole number of us >= 0, got {_shown(t)}")
    for k in ("x", "y", "heading", "pan", "tilt"):
        if not _finite(rec[k]):
            raise ValueError(f"{k} must be a finite number, got {_shown(rec[k])}")
    if counts is not None and not (isinstance(counts, int) and _finite(counts, 0)):
        raise ValueError(
            f"counts must be None or a whole number >= 0, got {_shown(counts)}"
        )
    if r is not None and not _finite(r, 0):
        raise ValueError(f"range must be None or a finite number >= 0, got {_shown(r)}")
    if (counts is None) != (r is None):  # every rig sets both or neither
        raise ValueError(
            "counts and range are both None (no echo) or both set, got counts "
            f"{_shown(counts)} and range {_shown(r)}"
        )
    x, y, heading, pan, tilt = (
        float(rec[k]) for k in ("x", "y", "heading", "pan", "tilt")
    )
    return Reading(t, x, y, heading, pan, tilt, counts, None if r is None else float(r))


def _shown(value) -> str:
    from kit.scenario.values import show

    return show(value)


def check_header(rec: dict, where: str) -> dict:
    """The header record, its ``name`` and ``scenario`` made text or None;
    KitError naming ``where`` if it is not a kit session's."""
    if rec.get("format") != FORMAT:
        raise KitError(f"{where}: not a kit session log")
    if not isinstance(rec.get("name", ""), str):
        rec["name"] = _shown(rec.get("name"))
    if not isinstance(rec.get("scenario"), str | None):
        rec["scenario"] = None
    return rec


def check_grid(rec: dict, where: str) -> None:
    """Check the header's grid against the scenarios' limits (before anything
    is allocated), and its model: a mapping of plain values, each within its
    row's limits in the table (in SI units); KitError if not."""
    from kit.scenario import fields as kf
    from kit.scenario.values import check

    g = rec.get("grid")
    if not isinstance(g, dict):
        raise KitError(f"{where}: the header has no grid")
    for key in ("cols", "rows", "cell"):
        _, problem = check(kf.FIELD[f"grid.{key}"], g.get(key), False)
        if problem:
            raise KitError(f"{where}: header grid.{key}: {problem}")
    cells = g["cols"] * g["rows"]
    need = kf.RUN_BASE_BYTES + cells * kf.BYTES_PER_CELL
    if cells > kf.MAX_CELLS or need > kf.MAX_RUN_BYTES:
        raise KitError(
            f"{where}: header grid of {g['cols']} x {g['rows']} cells is beyond a "
            "scenario's limits (kit.scenario.MAX_CELLS, MAX_RUN_BYTES)"
        )
    model = rec.get("model", {})
    if not isinstance(model, dict) or not all(
        isinstance(k, str) and isinstance(v, _MODEL_VALUE) for k, v in model.items()
    ):
        raise KitError(f"{where}: the header's model is not a mapping of plain values")
    for key, value in model.items():  # in SI units: the table's limits converted
        f = kf.FIELD.get(_MODEL_ROW.get(key, f"model.{key}"))
        if f is None or value is None:
            continue  # (a key the grid does not take: it refuses it)
        if f.si:
            lo, hi = (None if b is None else kf.to_si(f, b) for b in (f.lo, f.hi))
            f = replace(f, lo=lo, hi=hi, unit=f.si)
        _, problem = check(f, value, False)
        if problem:
            raise KitError(f"{where}: header model.{key}: {problem}")


def read_session(
    path: str | os.PathLike[str], warn: Warn | None = None
) -> tuple[dict[str, Any], list[Reading], bool]:
    """Read a session log: ``(header, readings, ended)``.

    Only a regular file is read, at most :data:`MAX_SESSION_BYTES`.  Every
    field of every record is checked before use (:func:`check_header`,
    :func:`check_reading`): a damaged line (cut short by a kill, garbled,
    forged) is skipped with a warning naming its line, given to ``warn``
    (default: printed to stderr), and the rest is read.  A log with no usable
    header raises :class:`KitError`.
    """
    from kit.files import open_regular

    if warn is None:

        def warn(message: str) -> None:
            print(f"warning: {message}", file=sys.stderr)

    path = Path(path)
    header = None
    readings: list[Reading] = []
    ended = False
    size = 0
    with open_regular(path, "session log") as f:
        for i, raw in enumerate(iter(lambda: f.readline(MAX_LINE_BYTES + 1), b""), 1):
            size += len(raw)
            while len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
                rest = f.readline(MAX_LINE_BYTES + 1)  # the rest of a long line
                size += len(rest)
                if not rest or size > MAX_SESSION_BYTES:
                    break
                raw = raw[:MAX_LINE_BYTES] + b"." + rest[-1:]
            if size > MAX_SESSION_BYTES:
                raise KitError(
                    f"{path}: is more than {MAX_SESSION_BYTES} bytes; a session log "
                    "is at most that (kit.rig.session.MAX_SESSION_BYTES)"
                )
            if not raw.strip():
                continue
            try:
                if len(raw) > MAX_LINE_BYTES:
                    raise ValueError(f"longer than {MAX_LINE_BYTES} bytes")
                rec = json.loads(raw.decode("utf-8"))
                if not isinstance(rec, dict):
                    raise ValueError("not a JSON object")
                kind = rec.get("type")
                if kind == "header" and header is None:
                    header = check_header(rec, f"{path}:{i}")
                elif kind == "reading":
                    readings.append(check_reading(rec))
                elif kind == "end":
                    ended = True
            except (ValueError, RecursionError, UnicodeDecodeError) as err:
                what = "cut short" if not raw.endswith(b"\n") else f"bad record ({err})"
                warn(f"{path}:{i}: {what}; line skipped")
    if header is None:
        raise KitError(f"{path}: no header record: not a kit session log")
    return header, readings, ended


class Replay:
    """What :func:`replay` returns: ``grid``, ``header``, ``readings``,
    ``positions`` (one ``(x, y, heading)`` per position) and ``ended``."""

    def __init__(
        self,
        grid: OccupancyGrid,
        header: dict[str, Any],
        readings: list[Reading],
        positions: list[Pose],
        ended: bool,
    ) -> None:
        self.grid = grid
        self.header = header
        self.readings = readings
        self.positions = positions
        self.ended = ended


def _cone_name(pan: float) -> str:
    from kit.rig.events import PAN

    return min(PAN, key=lambda name: abs(PAN[name] - pan))


def fold(grid: OccupancyGrid, readings: Sequence[Reading]) -> list[Pose]:
    """Integrate ``readings`` into ``grid`` as the controller does; the positions.

    Consecutive readings at one pose make a position; at each, the readings of
    each cone (pan right, ahead, left) have their ranges averaged (no-echo
    pings left out; no echo if none came back), with the bearing of the last
    ping that had an echo, and the cones are integrated right, ahead, left.
    """
    from kit.rig.events import HALF_PI, PAN

    positions: list[tuple[float, float, float]] = []
    i = 0
    n = len(readings)
    while i < n:
        pose = (readings[i].x, readings[i].y, readings[i].heading)
        cones: dict[str, list[Reading]] = {}
        while i < n and (readings[i].x, readings[i].y, readings[i].heading) == pose:
            cones.setdefault(_cone_name(readings[i].pan), []).append(readings[i])
            i += 1
        positions.append(pose)
        x, y, h = pose
        for name in ("right", "ahead", "left"):
            if name not in cones:
                continue
            rs = [r.range for r in cones[name] if r.range is not None]
            bearing = h + PAN[name] - HALF_PI
            for r in cones[name]:
                if r.range is not None:
                    bearing = r.bearing
            grid.integrate(x, y, bearing, (sum(rs) / len(rs)) if rs else None)
    return positions


def replay(path: str | os.PathLike[str], warn: Warn | None = None) -> Replay:
    """Rebuild the map of a session log (complete, or cut short); damaged
    lines are skipped with a warning (:func:`read_session`)."""
    from kit.grid import OccupancyGrid

    header, readings, ended = read_session(path, warn)
    check_grid(header, str(path))
    try:
        g = header["grid"]
        grid = OccupancyGrid(
            int(g["cols"]), int(g["rows"]), float(g["cell"]), **header["model"]
        )
    except (KeyError, TypeError, ValueError) as err:
        raise KitError(
            f"{path}: the header has no usable grid/model ({_shown(str(err))})"
        ) from None
    positions = fold(grid, readings)
    return Replay(grid, header, readings, positions, ended)


def trajectory_of(positions: Sequence[Pose], readings: Sequence[Reading]) -> np.ndarray:
    """A trajectory array (``t_us, x, y, heading, scan``) from replayed positions."""
    rows = []
    i = 0
    for pose in positions:
        while (
            i < len(readings)
            and (readings[i].x, readings[i].y, readings[i].heading) != pose
        ):
            i += 1
        t = readings[i].t if i < len(readings) else 0
        rows.append((t, *pose, 0))
    return np.array(rows, dtype=float).reshape(-1, 5)
