"""What a sweep found: runs grouped by setting, their means over seeds, the best.

:func:`groups` gathers the rows of the results table by scenario and setting
(every parameter column); each group has its runs' count, failures, and the
mean and standard deviation over seeds of each metric.  :func:`best` picks the
setting with the highest mean of a metric for each scenario, :func:`text` is the
summary ``kit sweep`` prints and :func:`markdown` the report it writes with
``--report`` (``docs/ablation.md``).

Examples
--------
>>> rows = [{"scenario": "a", "seed": s, "x": x, "status": "ok", "f1": x + s / 10}
...         for x in (1, 2) for s in (1, 3)]
>>> g = groups(rows, ["x"], ["f1"])
>>> [(r["x"], r["n"], round(r["f1"][0], 2)) for r in g]
[(1, 2, 1.2), (2, 2, 2.2)]
>>> best(g, "f1")["a"]["x"]
2
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from kit.sweep.table import Row

__all__ = ["groups", "best", "text", "markdown", "numeric", "mean_sd", "Group", "Stat"]

#: A metric over the seeds of one setting: (mean, standard deviation, count).
Stat = tuple[float, float, int]
#: One setting of :func:`groups`: ``scenario``, each parameter column, ``n``,
#: ``failed``, ``errors`` (list of str) and each metric's :data:`Stat` or None.
Group = dict[str, Any]


def numeric(value: object) -> float | None:
    """A finite float for a number, None for anything else."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def mean_sd(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value) of ``values``."""
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return mean, sd


def groups(
    rows: Iterable[Row], columns: Sequence[str], metrics: Sequence[str]
) -> list[Group]:
    """One dict per (scenario, setting), in the order they first appear:
    the parameter values, ``n`` runs, ``failed``, ``errors`` (distinct), and
    ``metric -> (mean, sd, count)`` over the successful runs."""
    out: dict[tuple[object, ...], Group] = {}
    for r in rows:
        key = (r.get("scenario"), *(repr(r.get(c)) for c in columns))
        g = out.setdefault(
            key,
            {
                "scenario": r.get("scenario"),
                **{c: r.get(c) for c in columns},
                "n": 0,
                "failed": 0,
                "errors": [],
                "_values": {m: [] for m in metrics},
            },
        )
        g["n"] += 1
        if r.get("status") == "failed":
            g["failed"] += 1
            if r.get("error") and r["error"] not in g["errors"]:
                g["errors"].append(r["error"])
            continue
        for m in metrics:
            v = numeric(r.get(m))
            if v is not None:
                g["_values"][m].append(v)
    for g in out.values():
        for m, values in g.pop("_values").items():
            g[m] = (*mean_sd(values), len(values)) if values else None
    return list(out.values())


def best(grouped: Iterable[Group], metric: str) -> dict[str, Group]:
    """Scenario -> the group with the highest mean ``metric`` (ties: first)."""
    out: dict[str, Group] = {}
    for g in grouped:
        if g.get(metric) is None:
            continue
        top = out.get(g["scenario"])
        if top is None or g[metric][0] > top[metric][0]:
            out[g["scenario"]] = g
    return out


def _setting(g: Group, columns: Sequence[str]) -> str:
    if "variant" in columns:  # the other columns follow from the variant
        return f"variant {g['variant']!r}"
    return ", ".join(f"{c}={g[c]}" for c in columns) or "(the scenario as it is)"


def _cell(stat: Stat | None) -> str:
    if stat is None:
        return "-"
    mean, sd, n = stat
    return f"{mean:.3f} ± {sd:.3f}" if n > 1 else f"{mean:.3f}"


def text(
    grouped: Sequence[Group],
    columns: Sequence[str],
    metrics: Sequence[str],
    metric: str,
) -> str:
    """The summary table (one line per setting) and the best setting per scenario."""
    head = ["scenario", *columns, "runs", "failed", *metrics]
    body = [
        [str(g["scenario"]), *(str(g[c]) for c in columns), str(g["n"])]
        + [str(g["failed"]), *(_cell(g[m]) for m in metrics)]
        for g in grouped
    ]
    widths = [max(len(h), *(len(r[i]) for r in body)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines += [
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in body
    ]
    if any(g[m] is not None and g[m][2] > 1 for g in grouped for m in metrics):
        lines.append("(mean ± standard deviation over seeds)")
    tops = best(grouped, metric)
    for scenario, g in tops.items():
        lines.append(
            f"best {metric} in {scenario}: {_cell(g[metric])} "
            f"with {_setting(g, columns)}"
        )
    if not tops:
        lines.append(f"no successful run has a numeric {metric}")
    for g in grouped:
        for e in g["errors"][:1]:
            lines.append(f"failed in {g['scenario']}, {_setting(g, columns)}: {e}")
    return "\n".join(lines)


def markdown(
    grouped: Sequence[Group],
    columns: Sequence[str],
    metrics: Sequence[str],
    metric: str,
    *,
    title: str,
    command: str,
    figures: Iterable[str | os.PathLike[str]] = (),
) -> str:
    """A Markdown report: the table with differences to the baseline (the first
    setting of each scenario), the best settings, the figures."""
    lines = [
        f"# {title}",
        "",
        f"Made by `{command}`; rerun it to regenerate this page.",
        "",
    ]
    head = ["scenario", *columns, "runs", *metrics]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    first: dict[str, Group] = {}
    for g in grouped:
        base = first.setdefault(g["scenario"], g)
        cells = [str(g["scenario"]), *(f"`{g[c]}`" for c in columns), str(g["n"])]
        for m in metrics:
            cell = _cell(g[m])
            if g is not base and g[m] is not None and base[m] is not None:
                cell += f" ({g[m][0] - base[m][0]:+.3f})"
            cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Mean ± standard deviation over seeds; in brackets the difference to the "
        "first setting of the same scenario.",
        "",
    ]
    for scenario, g in best(grouped, metric).items():
        lines.append(
            f"- best {metric} in {scenario}: {_cell(g[metric])}, {_setting(g, columns)}"
        )
    failed = sum(g["failed"] for g in grouped)
    if failed:
        lines.append(f"- {failed} run(s) failed; see the error column of results.csv")
    lines.append("")
    for fig in figures:
        lines += [f"![{Path(fig).stem}]({fig})", ""]
    return "\n".join(lines)
