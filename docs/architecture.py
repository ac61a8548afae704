"""The kit's layers, read from its imports: docs/architecture.png and the
table between the ``layers`` markers of docs/ARCHITECTURE.md.

    python docs/architecture.py        # remake both from the code

``tests/test_imports.py`` checks, from the same :func:`import_graph`, that the
imports form no cycle, that no module imports one of a higher layer, and that
the table in docs/ARCHITECTURE.md is the one this script writes.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KIT = ROOT / "kit"
DOC = ROOT / "docs" / "ARCHITECTURE.md"
PICTURE = ROOT / "docs" / "architecture.png"

#: Bottom to top: a module may import its own layer's modules and those below.
#: Each entry is a component: a top-level module, a package, or (for the one
#: table every layer reads) ``scenario.fields``.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    (
        "paper and parts",
        (
            "kit",
            "errors",
            "files",
            "options",
            "params",
            "ranging",
            "equations",
            "learning",
        )
        + ("scenario.fields", "geometry"),
    ),
    ("the model", ("sensor", "world", "cells", "gridfile", "grid", "nets", "metrics")),
    ("scenario files", ("scenario",)),
    ("the rig", ("rig",)),
    ("the run", ("controller", "sim")),
    (
        "what a run makes",
        ("figures", "report", "animation", "sweep", "grading", "lessons", "book"),
    ),
    ("the command", ("cli", "__main__")),
]

#: The plug-in points: a protocol and the implementations the kit ships.
PLUG_INS = {
    "World (kit.world)": "PolygonWorld; any package.module:Class",
    "Rig (kit.rig)": "SimRig (SimPy), SerialRig (a board, kitemu://, simavr)",
}

#: Components nearly every other imports: the picture leaves out their arrows.
EVERYWHERE = ("kit", "errors", "files")

#: The data a run carries, in the one direction it flows.
DATA_FLOW = (
    "scenario",
    "world + rig",
    "controller",
    "readings",
    "grid",
    "nets, figures",
)


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """``module -> the kit modules it imports`` for every module of kit/.

    Imports are read with :mod:`ast`, at module level and inside functions
    alike (a function-level import is still a dependency, only a late one).
    """
    modules = {_module_name(p): p for p in KIT.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                # ``from kit.rig import serial`` imports the module kit.rig.serial.
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                    for a in node.names
                ]
            else:
                continue
            deps |= {t for t in targets if t in modules and t != name}
        graph[name] = deps
    return graph


def component(module: str) -> str:
    """The component of a kit module: ``kit.world.cast`` -> ``world``."""
    parts = module.split(".")[1:]
    if not parts:
        return "kit"
    if parts[:2] == ["scenario", "fields"]:
        return "scenario.fields"
    return parts[0]


def layer_of(comp: str) -> int:
    for i, (_, comps) in enumerate(LAYERS):
        if comp in comps:
            return i
    raise KeyError(f"{comp}: in no layer of docs/architecture.py's LAYERS")


def component_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """``component -> components it imports`` (its own left out)."""
    out: dict[str, set[str]] = {}
    for module, deps in graph.items():
        c = component(module)
        out.setdefault(c, set()).update(component(d) for d in deps)
        out[c].discard(c)
    return out


def upward(graph: dict[str, set[str]]) -> list[str]:
    """Every import of a module from a higher layer, as ``a -> b`` lines."""
    return [
        f"{m} -> {d}"
        for m, deps in sorted(graph.items())
        for d in sorted(deps)
        if layer_of(component(d)) > layer_of(component(m))
    ]


def table(graph: dict[str, set[str]]) -> str:
    """The Markdown table of the layers, top first, as the code has them."""
    present = {component(m) for m in graph}
    rows = ["| layer | components (bottom layers first in the picture) |", "|---|---|"]
    for name, comps in reversed(LAYERS):
        names = ", ".join(f"`{c}`" for c in comps if c in present)
        rows.append(f"| {name} | {names} |")
    return "\n".join(rows)


def write_table(text: str) -> None:
    doc = DOC.read_text()
    new = re.sub(
        r"(<!-- layers: made by python docs/architecture.py -->\n)"
        r".*?(<!-- layers: end -->)",
        lambda m: m.group(1) + text + "\n" + m.group(2),
        doc,
        flags=re.S,
    )
    DOC.write_text(new)


def draw(graph: dict[str, set[str]], path: Path = PICTURE) -> None:
    """The layers as bands of boxes, the imports between components as arrows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comps = component_graph(graph)
    fig, ax = plt.subplots(figsize=(11, 7.5))
    where: dict[str, tuple[float, float]] = {}
    for i, (name, members) in enumerate(LAYERS):
        present = [c for c in members if c in comps]
        y = i * 1.0
        ax.add_patch(
            plt.Rectangle((-0.2, y - 0.35), 10.4, 0.7, color="#f2f2f2", zorder=0)
        )
        ax.text(-0.3, y, name, ha="right", va="center", fontsize=9, style="italic")
        for j, c in enumerate(present):
            x = (j + 0.5) * 10.0 / max(len(present), 1)
            where[c] = (x, y)
            ax.text(
                x,
                y,
                c,
                ha="center",
                va="center",
                fontsize=9,
                zorder=3,
                bbox={"boxstyle": "round", "fc": "white", "ec": "#4c72b0"},
            )
    for c, deps in comps.items():
        for d in deps - set(EVERYWHERE):
            if c in where and d in where:
                (x0, y0), (x1, y1) = where[c], where[d]
                side = y0 == y1
                ax.annotate(
                    "",
                    xy=(x1, y1 + (0.0 if side else 0.18)),
                    xytext=(x0, y0 - (0.0 if side else 0.18)),
                    arrowprops={
                        "arrowstyle": "->",
                        "color": "#999999",
                        "lw": 0.6,
                        "shrinkA": 12,
                        "shrinkB": 12,
                        "connectionstyle": f"arc3,rad={-0.35 if side else 0.0}",
                    },
                    zorder=1,
                )
    top = len(LAYERS) - 0.2
    ax.text(5, top + 0.35, "  ->  ".join(DATA_FLOW), ha="center", fontsize=10)
    ax.text(
        5,
        top + 0.05,
        "data flow of a run; below, the imports between components, downwards only"
        f" (those of {', '.join(EVERYWHERE)}, imported everywhere, left out)",
        ha="center",
        fontsize=8,
        color="#555555",
    )
    plugs = "   ".join(f"{k}: {v}" for k, v in PLUG_INS.items())
    ax.text(5, -0.75, "plug-in points:  " + plugs, ha="center", fontsize=8)
    ax.set_xlim(-2.2, 10.4)
    ax.set_ylim(-1.0, top + 0.6)
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    graph = import_graph()
    bad = upward(graph)
    if bad:
        print("imports from a higher layer:\n  " + "\n  ".join(bad), file=sys.stderr)
        return 1
    write_table(table(graph))
    draw(graph)
    print(
        f"wrote {PICTURE.relative_to(ROOT)} and the layers of {DOC.relative_to(ROOT)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
