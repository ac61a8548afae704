"""Pictures of a sweep: each metric against each swept parameter, heat maps.

- ``sweep_<axis>.png`` (``sweep_model.omega.png``, ``sweep_variant.png``): one
  panel per metric; for each scenario the mean over the runs at each value of
  the parameter (over seeds, and over the other axes if there are any) with
  error bars of one standard deviation, and each run as a faint dot;
- ``sweep_<a>__<b>.png``: for two swept axes, the mean of the ranking metric
  on every pair of values, one heat map per scenario.

Numeric parameters are placed by value, others (``paper``/``logodds``,
variants) in the order they appear.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kit.sweep.summary import mean_sd, numeric
from kit.sweep.table import Row

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["axis_figure", "heat_map", "draw_all"]


def _numbers(values: Iterable[object]) -> list[float]:
    """The finite numbers among ``values`` (:func:`numeric`)."""
    return [y for y in map(numeric, values) if y is not None]


def _name(axis: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", axis)


def _values(rows: Sequence[Row], axis: str) -> tuple[list[Any], dict[str, float], bool]:
    """The distinct values of ``axis`` and each one's x position."""
    seen = list(dict.fromkeys(repr(r.get(axis)) for r in rows))
    raw: dict[str, Any] = {repr(r.get(axis)): r.get(axis) for r in rows}
    values = [raw[k] for k in seen]
    if all(numeric(v) is not None for v in values):
        values = sorted(values)
        return values, {repr(v): float(v) for v in values}, False
    return values, {repr(v): float(i) for i, v in enumerate(values)}, True


def _save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Lay out ``fig``, write it to ``path`` (110 dpi) and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def axis_figure(
    rows: Sequence[Row],
    axis: str,
    metrics: Sequence[str],
    path: str | os.PathLike[str],
    title: str = "",
) -> Path | None:
    """``path``: each of ``metrics`` against ``axis`` (mean ± sd per scenario)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") != "failed"]
    # A metric no run has (a metric of a newer kit, a typo) gets no panel.
    metrics = [m for m in metrics if any(numeric(r.get(m)) is not None for r in ok)]
    if not metrics:
        return None
    values, pos, categorical = _values(ok, axis)
    scenarios = list(dict.fromkeys(r["scenario"] for r in ok))
    fig, axes = plt.subplots(
        1, len(metrics), figsize=(4.2 * len(metrics), 3.6), squeeze=False
    )
    width = 0.6 / max(len(scenarios), 1)
    for ax, metric in zip(axes[0], metrics, strict=True):
        for i, sc in enumerate(scenarios):
            shift = (i - (len(scenarios) - 1) / 2) * width if categorical else 0.0
            xs, means, sds = [], [], []
            for v in values:
                ys = _numbers(
                    r.get(metric)
                    for r in ok
                    if r["scenario"] == sc and repr(r.get(axis)) == repr(v)
                )
                if not ys:
                    continue
                x = pos[repr(v)] + shift
                ax.plot([x] * len(ys), ys, ".", color=f"C{i}", alpha=0.3, ms=4)
                mean, sd = mean_sd(ys)
                xs.append(x)
                means.append(mean)
                sds.append(sd)
            if xs:
                ax.errorbar(
                    xs,
                    means,
                    yerr=sds,
                    fmt="o" if categorical else "o-",
                    color=f"C{i}",
                    capsize=3,
                    label=sc,
                )
        ax.set_xlabel(axis)
        ax.set_ylabel(metric)
        if categorical:
            ax.set_xticks([pos[repr(v)] for v in values])
            tilt = len(values) > 3  # long names: tilted, ending under their tick
            ax.set_xticklabels(
                [str(v) for v in values],
                rotation=30 if tilt else 0,
                ha="right" if tilt else "center",
                rotation_mode="anchor",
            )
            ax.set_xlim(-0.5, len(values) - 0.5)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize="small")
    fig.suptitle(title or f"{', '.join(metrics)} against {axis} (mean ± sd over seeds)")
    return _save(fig, path)


def heat_map(
    rows: Sequence[Row],
    a: str,
    b: str,
    metric: str,
    path: str | os.PathLike[str],
    title: str = "",
) -> Path:
    """``path``: the mean ``metric`` over seeds on each pair of values of a, b."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    ok = [r for r in rows if r.get("status") != "failed"]
    va, pa, _ = _values(ok, a)
    vb, pb, _ = _values(ok, b)
    scenarios = list(dict.fromkeys(r["scenario"] for r in ok))
    fig, axes = plt.subplots(
        1, len(scenarios), figsize=(4.5 * len(scenarios), 3.8), squeeze=False
    )
    for ax, sc in zip(axes[0], scenarios, strict=True):
        grid = np.full((len(vb), len(va)), np.nan)
        for i, y in enumerate(vb):
            for j, x in enumerate(va):
                ys = _numbers(
                    r.get(metric)
                    for r in ok
                    if r["scenario"] == sc
                    and repr(r.get(a)) == repr(x)
                    and repr(r.get(b)) == repr(y)
                )
                if ys:
                    grid[i, j] = sum(ys) / len(ys)
        im = ax.imshow(grid, origin="lower", cmap="viridis", aspect="auto")
        for i in range(len(vb)):
            for j in range(len(va)):
                if np.isfinite(grid[i, j]):
                    ax.text(
                        j,
                        i,
                        f"{grid[i, j]:.3f}",
                        ha="center",
                        va="center",
                        color="w",
                        fontsize=8,
                    )
        ax.set_xticks(range(len(va)), [str(v) for v in va])
        ax.set_yticks(range(len(vb)), [str(v) for v in vb])
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_title(sc)
        fig.colorbar(im, ax=ax, label=metric)
    fig.suptitle(title or f"mean {metric} over seeds")
    return _save(fig, path)


def draw_all(
    rows: Sequence[Row],
    axes: Sequence[str],
    metrics: Sequence[str],
    metric: str,
    out: str | os.PathLike[str],
) -> list[Path]:
    """Every picture of a sweep into the folder ``out``; their paths."""
    out = Path(out)
    if not any(r.get("status") != "failed" for r in rows):
        return []
    paths = []
    for axis in axes:
        paths.append(axis_figure(rows, axis, metrics, out / f"sweep_{_name(axis)}.png"))
    swept = [a for a in axes if a != "variant"]
    if not any(numeric(r.get(metric)) is not None for r in rows):
        swept = []  # no heat map of a metric no run has
    for i, a in enumerate(swept):
        for b in swept[i + 1 :]:
            name = f"sweep_{_name(a)}__{_name(b)}.png"
            paths.append(heat_map(rows, a, b, metric, out / name))
    return [p for p in paths if p is not None]
