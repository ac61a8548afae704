"""Sweep files: which scenarios, seeds and settings a sweep runs.

A sweep file is YAML, read with :class:`kit.scenario.Loader` (PyYAML's safe
loader: plain data only), and checked whole before anything runs.  Every
problem is one message naming the sweep file, its line and the field path
(``axes.model.omega[2]``), like a scenario file's.  The fields::

    scenario: ../tiny_room.yaml        # or scenarios: [a.yaml, b.yaml]
    seeds: [1, 2]                      # or "1..8", or 3; default: each scenario's
    set:                               # the baseline: overrides of every run
      robot.max_time: 300
    axes:                              # the cartesian product of these
      model.omega: [20, 30]
      model.update: [paper, logodds]
      model.eps: {from: 0.2, to: 0.3, step: 0.05}   # or {from:, to:, num:}
    zip:                               # groups that vary together (optional)
      - {sensor.fov: [20, 25], sensor.rays: [21, 25]}
    variants:                          # one at a time against the baseline
      baseline: {}                     # (variants may change set:'s fields)
      log-odds: {model.update: logodds}
    keep: [metrics, map.npz]           # metrics always; map.npz per run
    show: [occupied_f1, coverage]      # the metrics of the pictures and summary
    best: occupied_f1                  # the metric the summary ranks by

Scenario paths are relative to the sweep file.  A field path is dotted, with
``[i]`` for an item of a list (``robot.scans[0].heading``), in the scenario
file's units.  The runs are every scenario x variant x combination of the axes
(the zip groups each count as one axis) x seed.

Every override is checked by :func:`resolve`: it is applied to the scenario's
raw mapping and the whole resulting scenario is validated by
:func:`kit.scenario.from_dict`.  Each value is first tried alone (so that a bad
value names its own line; a value its row of the table refuses builds no
scenario), then each combination of a run.  The cost stays bounded by the
file: a step listed again is one problem, and a scenario's check stops after
:data:`MAX_FAILED` failing settings.  Field paths on
a scenario's mapping (:func:`apply`, :func:`resolve`, :func:`scenario_hash`)
are :mod:`kit.sweep.paths`; seeds and axis values (:func:`seeds_of`,
:func:`values_of`) are :mod:`kit.sweep.values`.
"""

from __future__ import annotations

import difflib
import itertools
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from tqdm import tqdm

from kit import scenario as ks
from kit.errors import KitError
from kit.scenario.values import describe, show
from kit.sweep.paths import (
    apply,
    lookup,
    overridden,
    resolve,
    scenario_hash,
    steps_of,
    value_key,
)
from kit.sweep.reader import MAX_FILE_BYTES, Problems, read
from kit.sweep.values import alone, distinct, seeds_of, values_of

__all__ = [
    "Run",
    "Sweep",
    "load",
    "resolve",
    "apply",
    "lookup",
    "scenario_hash",
    "seeds_of",
    "values_of",
    "MAX_RUNS",
    "MAX_FAILED",
    "MAX_FILE_BYTES",
]

#: Most runs in one sweep (scenarios x variants x combinations x seeds).
MAX_RUNS = 100_000
#: Settings of one scenario that may fail before its check stops (the rest
#: would fail alike; the cost of refusing a file stays bounded).
MAX_FAILED = 50
#: The outputs a sweep can keep (``metrics`` always).
KEEP = ("metrics", "map.npz")
#: The fields of a sweep file.
FIELDS: tuple[str, ...] = ("name", "scenario", "scenarios", "seeds", "set", "axes")
FIELDS += ("zip", "variants", "keep", "show", "best")
#: Default metrics of the pictures and the summary.
SHOW = ("occupied_f1", "coverage")

_kind = describe  # "a string ('x')", "a list", ... as the scenario checker says
_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*|\[\d+\])*$")


@dataclass(frozen=True)
class Run:
    """One run of a sweep: a resolved scenario and a seed.

    ``params`` maps each swept field path (and ``variant`` when the sweep has
    variants) to this run's value; ``raw`` is the scenario's mapping with the
    overrides applied; ``hash`` its content hash (:func:`scenario_hash`).
    """

    scenario: str
    seed: int
    params: dict
    raw: dict = field(repr=False)
    hash: str = ""

    @property
    def key(self) -> tuple[str, int]:
        """What identifies a run in the results table: (hash, seed)."""
        return self.hash, self.seed


@dataclass
class Sweep:
    """A checked sweep file: its runs and what to keep and show."""

    path: Path
    name: str
    runs: list[Run]
    columns: list[str]  # the parameter columns, in order
    keep_map: bool = False
    show: list[str] = field(default_factory=lambda: list(SHOW))
    best: str = "occupied_f1"
    axes: list[str] = field(default_factory=list)  # swept paths (not variants)


# --- the sweep ------------------------------------------------------------------------


def _check_path(problems, key, where) -> bool:
    if not isinstance(key, str) or not _PATH.match(key):
        problems.add(where, f"{key!r} is not a field path such as model.omega")
        return False
    head = steps_of(key)[0]
    if head not in ks.SECTIONS:
        close = difflib.get_close_matches(str(head), list(ks.SECTIONS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        problems.add(
            where,
            f"{head!r} is not a scenario section{hint} "
            f"(known: {', '.join(ks.SECTIONS)})",
        )
        return False
    return True


def _overrides(problems, data, key) -> dict:
    """A mapping of field path -> value (``set:`` or one variant)."""
    value = data if key is None else data.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        problems.add(
            key, f"must be a mapping of field paths to values, got {_kind(value)}"
        )
        return {}
    out = {}
    for path, v in value.items():
        where = f"{key}.{path}" if key else str(path)
        if _check_path(problems, path, where):
            out[path] = v
    return out


def load(path: str | os.PathLike[str], progress: bool = False) -> Sweep:
    """Read and check the sweep file ``path``; every run's scenario is validated.

    ``progress``: a progress bar (on stderr) while the settings are checked.

    Raises
    ------
    KitError
        Listing every problem, each with the sweep file's line and field path;
        nothing has run.
    """
    path = Path(path)
    data, lines = read(path)
    problems = Problems(str(path), lines)
    for key in data:
        if key not in FIELDS:
            close = difflib.get_close_matches(str(key), list(FIELDS), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            problems.add(
                str(key),
                f"unknown field {str(key)!r}{hint} (known: {', '.join(FIELDS)})",
            )
    bases = _scenarios(problems, data, path)
    seeds = None
    if data.get("seeds") is not None:
        seeds = problems.catch("seeds", seeds_of, data["seeds"], "seeds")
    fixed = _overrides(problems, data, "set")
    axes = _axes(problems, data)
    variants = _variants(problems, data)
    keep_map, show, best = _outputs(problems, data)

    swept = [p for group in axes for p in group[0]]
    varied = [p for ov in variants.values() for p in ov if p not in swept]
    varied = list(dict.fromkeys(varied))
    for p in swept:  # variants may change set: (the baseline), axes may not
        if p in fixed:
            problems.add(f"set.{p}", "is also swept (in axes: or zip:)")
    for name, ov in variants.items():
        for p in ov:
            if p in swept:
                problems.add(
                    f"variants.{name}.{p}", "is also an axis; vary it in one place"
                )
    columns = (["variant"] if variants else []) + swept + varied

    combos = [dict(c) for c in _product(axes)]
    n_runs = len(bases) * max(len(variants), 1) * len(combos)
    n_runs *= len(seeds) if seeds else 1
    if n_runs > MAX_RUNS:
        raise KitError(
            f"{path}: makes {n_runs} runs; at most {MAX_RUNS} (kit.sweep.spec.MAX_RUNS)"
        )

    runs: list[Run] = []
    for label, raw, where in bases:
        base = problems.catch(where, resolve, raw, {}, label)
        if base is None:
            continue
        # Each value alone first, so that a bad value names its own line: the
        # baseline's (set:) on the scenario, then the others on the baseline.
        bad = False
        for p, v in fixed.items():
            bad |= _try(problems, f"set.{p}", raw, {p: v}, label) is None
        if bad or _try(problems, "set", raw, fixed, label, together=fixed) is None:
            continue
        single = []
        for paths, values, wheres in axes:
            for vs, ws in zip(values, wheres, strict=True):
                single += [(w, {p: v}) for p, v, w in zip(paths, vs, ws, strict=True)]
        for name, ov in variants.items():
            single += [(f"variants.{name}.{p}", {p: v}) for p, v in ov.items()]
        settings = max(len(variants), 1) * len(combos)
        bar = tqdm(
            total=len(single) + settings,
            desc=f"checking the values, then the settings, of {label}",
            unit="check",
            disable=not progress or len(single) + settings < 20,
            leave=False,
            file=sys.stderr,
        )
        tried: dict[tuple[str, str], str | None] = {}  # (path, value) -> problem
        valid: dict[str, dict] = {}  # the scenarios checked whole and found valid
        for where_v, ov in single:
            bar.update(1)
            ((p, v),) = ov.items()
            pv = (p, value_key(v))
            if pv not in tried:
                tried[pv] = alone(p, v, label)
                if tried[pv] is None:
                    over = {**fixed, **ov}
                    mapping, tried[pv] = _whole(raw, over, label, one=ov)
                    if mapping is not None:  # a setting of its own when alone
                        valid[scenario_hash(mapping)] = mapping
            if (text := tried[pv]) is not None:
                problems.add(where_v, text)
                bad = True
        if bad:
            bar.close()
            continue
        seen: dict[str, str] = {}
        failed = 0
        for vname, ov in (variants or {"": {}}).items():
            for combo in combos:
                if failed >= MAX_FAILED:  # a sweep that fails all over: enough said
                    break
                bar.update(1)
                over = {**fixed, **{p: v for p, (v, _) in combo.items()}, **ov}
                at = [w for _, w in combo.values()] or [where]
                if vname:
                    at = [f"variants.{vname}", *at]
                # The same scenario twice is found before it is checked again.
                h = scenario_hash(overridden(raw, over))
                desc = (
                    ", ".join(f"{p}={v!r}" for p, v in over.items()) or "the baseline"
                )
                if h in seen:
                    problems.add(
                        at[0],
                        f"{desc} gives the same {label} scenario as {seen[h]}",
                    )
                    failed += 1
                    continue
                seen[h] = desc
                mapping = valid.get(h) or _try(
                    problems, at[0], raw, over, label, together=over
                )
                if mapping is None:
                    failed += 1
                    continue
                params = {"variant": vname} if variants else {}
                for col in columns[1 if variants else 0 :]:
                    params[col] = over[col] if col in over else lookup(mapping, col)
                for s in seeds or [int(mapping.get("seed") or 0)]:
                    runs.append(Run(label, s, params, mapping, h))
        bar.close()
        if failed >= MAX_FAILED:
            problems.add(
                where,
                f"checking {label}'s settings stopped after {MAX_FAILED} that fail "
                "(kit.sweep.spec.MAX_FAILED): mend these and check again",
            )
    problems.raise_if_any()
    return Sweep(
        path=path,
        name=str(data.get("name") or path.stem),
        runs=runs,
        columns=columns,
        keep_map=keep_map,
        show=show,
        best=best,
        axes=swept,
    )


def _try(problems, where, raw, overrides, label, together=None, one=None):
    """:func:`_whole`, its problem added under ``where``; the mapping or None."""
    mapping, problem = _whole(raw, overrides, label, together, one)
    if problem is not None:
        problems.add(where, problem)
    return mapping


def _whole(raw, overrides, label, together=None, one=None):
    """``(mapping, None)`` when :func:`resolve` accepts the overrides, else
    ``(None, message)``.  ``one``: the single override tried (named in the
    message); ``together``: the overrides of a combination."""
    try:
        mapping, _ = resolve(raw, overrides, label)
        return mapping, None
    except KitError as err:
        text = str(err)
        one = one or (overrides if len(overrides) == 1 else None)
        if one:
            text = f"{next(iter(one.values()))!r}: {text}"
        elif together and len(together) > 1:
            desc = ", ".join(f"{p}={v!r}" for p, v in together.items())
            text = f"{desc} together: {text}"
        return None, text.replace("\n", "\n    ")


def _scenarios(problems, data, path: Path):
    """[(label, raw mapping, field)] of the base scenarios."""
    one, many = data.get("scenario"), data.get("scenarios")
    if one is not None and many is not None:
        problems.add("scenarios", "give scenario: or scenarios:, not both")
        return []
    if one is None and many is None:
        problems.add("", f"{path}: needs scenario: FILE or scenarios: [FILE, ...]")
        return []
    items = [("scenario", one)] if one is not None else None
    if items is None:
        if not isinstance(many, list) or not many:
            problems.add(
                "scenarios",
                f"must be a non-empty list of scenario files, got {_kind(many)}",
            )
            return []
        items = [(f"scenarios[{i}]", s) for i, s in enumerate(many)]
    out, labels = [], dict[str, str]()
    for where, name in items:
        if not isinstance(name, str) or not name.strip():
            problems.add(where, f"must be a scenario file's path, got {_kind(name)}")
            continue
        try:
            file = (
                (path.parent / name).resolve()
                if not Path(name).is_absolute()
                else Path(name)
            )
            special = file.exists() and not file.is_dir() and not file.is_file()
        except (OSError, ValueError) as err:  # a NUL byte, a name too long
            why = getattr(err, "strerror", None) or err
            problems.add(where, f"{show(name)} is not a usable file name ({why})")
            continue
        label = file.stem
        if label in labels:
            problems.add(
                where,
                f"{show(name)}: a scenario named {show(label)} is already in the "
                f"sweep ({show(labels[label])})",
            )
            continue
        labels[label] = name
        if special:
            problems.add(
                where, f"{show(name)} is not a regular file (a FIFO, a device?)"
            )
            continue
        problems_of = ks.validate(file)
        if problems_of:
            lines = "\n    ".join(problems_of)
            problems.add(where, f"{show(name)} is not a valid scenario:\n    {lines}")
            continue
        raw = yaml.load(file.read_text(encoding="utf-8-sig"), Loader=ks.Loader)
        out.append((label, raw, where))
    return out


#: One axis or zip group: its paths, a tuple of values per step, and the
#: fields (for messages) each tuple's values come from.
Axis = tuple[list[str], list[tuple[Any, ...]], list[tuple[str, ...]]]


def _axes(problems: Problems, data: dict[str, Any]) -> list[Axis]:
    """[(paths, [value tuples], [field of each tuple])]: one per axis or zip group."""
    out: list[Axis] = []
    axes = data.get("axes")
    if axes is not None and not isinstance(axes, dict):
        problems.add(
            "axes", f"must be a mapping of field paths to values, got {_kind(axes)}"
        )
        axes = None
    for p, spec in (axes or {}).items():
        where = f"axes.{p}"
        if not _check_path(problems, p, where):
            continue
        values = problems.catch(where, values_of, spec, where)
        if values is not None:
            ws = [
                f"{where}[{i}]" if isinstance(spec, list) else where
                for i in range(len(values))
            ]
            kept = distinct(problems, [p], [(v,) for v in values], [(w,) for w in ws])
            out.append(([p], *kept))
    groups = data.get("zip")
    if groups is not None and not isinstance(groups, list):
        problems.add(
            "zip",
            f"must be a list of mappings {{path: [values], ...}}, got {_kind(groups)}",
        )
        groups = None
    for g, group in enumerate(groups or []):
        where = f"zip[{g}]"
        if not isinstance(group, dict) or len(group) < 2:
            problems.add(
                where,
                "must be a mapping of two or more field paths to lists of equal length",
            )
            continue
        paths, columns = [], []
        for p, spec in group.items():
            if not _check_path(problems, p, f"{where}.{p}"):
                continue
            values = problems.catch(f"{where}.{p}", values_of, spec, f"{where}.{p}")
            if values is not None:
                paths.append(p)
                columns.append(values)
        if len(paths) != len(group):
            continue
        if len({len(c) for c in columns}) != 1:
            sizes = ", ".join(
                f"{p}: {len(c)}" for p, c in zip(paths, columns, strict=True)
            )
            problems.add(
                where, f"the lists of a zip group have the same length, got {sizes}"
            )
            continue
        wheres = [
            tuple(f"{where}.{p}[{i}]" for p in paths) for i in range(len(columns[0]))
        ]
        tuples = list(zip(*columns, strict=True))
        out.append((paths, *distinct(problems, paths, tuples, wheres)))
    seen = set()
    for paths, _, wheres in out:
        for p, w in zip(paths, wheres[0], strict=True):
            if p in seen:
                problems.add(w, "is swept twice (in axes: and zip:, or two zip groups)")
            seen.add(p)
    return out


def _product(axes):
    """Each combination as [(path, (value, field))]."""
    if not axes:
        yield []
        return
    choices = [
        [
            list(zip(paths, zip(vs, ws, strict=True), strict=True))
            for vs, ws in zip(values, wheres, strict=True)
        ]
        for paths, values, wheres in axes
    ]
    for combo in itertools.product(*choices):
        yield [item for part in combo for item in part]


def _variants(problems, data) -> dict[str, dict]:
    value = data.get("variants")
    if value is None:
        return {}
    if not isinstance(value, dict) or not value:
        problems.add(
            "variants",
            "must be a mapping of variant names to overrides "
            "(baseline: {}, log-odds: {model.update: logodds}), "
            f"got {_kind(value)}",
        )
        return {}
    out: dict[str, dict[str, Any]] = {}
    for name, ov in value.items():
        if not isinstance(name, str) or not name.strip():
            problems.add("variants", f"a variant's name is a string, got {_kind(name)}")
            continue
        if ov is not None and not isinstance(ov, dict):
            problems.add(
                f"variants.{name}",
                f"must be a mapping of field paths to values, got {_kind(ov)}",
            )
            continue
        out[name] = {}
        for p, v in (ov or {}).items():
            if _check_path(problems, p, f"variants.{name}.{p}"):
                out[name][p] = v
    return out


def _outputs(problems, data):
    keep = data.get("keep", ["metrics"])
    keep_map = False
    if isinstance(keep, str):
        keep = [keep]
    if not isinstance(keep, list):
        problems.add(
            "keep",
            f"must be a list of outputs ({', '.join(KEEP)}), got {_kind(keep)}",
        )
        keep = []
    for i, k in enumerate(keep):
        if k not in KEEP and k != "map":
            problems.add(
                f"keep[{i}]", f"unknown output {k!r} (known: {', '.join(KEEP)})"
            )
        keep_map |= k in ("map", "map.npz")
    show = data.get("show", list(SHOW))
    if isinstance(show, str):
        show = [show]
    if (
        not isinstance(show, list)
        or not show
        or not all(isinstance(s, str) for s in show)
    ):
        problems.add("show", f"must be a list of metric names, got {_kind(show)}")
        show = list(SHOW)
    best = data.get("best", "occupied_f1")
    if not isinstance(best, str):
        problems.add("best", f"must be a metric name, got {_kind(best)}")
        best = "occupied_f1"
    return keep_map, show, best
