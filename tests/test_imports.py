"""The kit's import graph: no cycle, layers imported downwards only, the rig
below the simulator, and docs/ARCHITECTURE.md's table of layers current.

Imports are read from the source with :mod:`ast`, at module level and inside
functions alike (a function-level import is still a dependency, only a late
one), so a cycle cannot hide behind a deferred import.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The one reading of the kit's imports, shared with the script that draws them.
_spec = importlib.util.spec_from_file_location(
    "architecture", ROOT / "docs" / "architecture.py"
)
architecture = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(architecture)
import_graph = architecture.import_graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of modules (first == last), or None."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return path[path.index(dep) :] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_find_cycle_finds_a_cycle_and_only_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_graph_reads_function_level_and_relative_imports():
    graph = import_graph()
    # kit/cli/rig.py imports kit.sim inside run_rig only.
    assert "kit.sim" in graph["kit.cli.rig"]
    assert "kit.rig.protocol" in graph["kit.rig.serial"]


def test_the_kit_has_no_import_cycle():
    assert find_cycle(import_graph()) is None


def test_the_rig_imports_nothing_of_the_simulator_or_the_controller():
    graph = import_graph()
    below = {m: deps for m, deps in graph.items() if m.split(".")[:2] == ["kit", "rig"]}
    assert below, "no kit.rig modules found"
    for module, deps in below.items():
        bad = {d for d in deps if d in ("kit.sim", "kit.controller", "kit.cli")}
        bad |= {d for d in deps if d.startswith("kit.cli.")}
        assert not bad, f"{module} imports {sorted(bad)}"


def test_no_module_imports_from_a_higher_layer():
    assert architecture.upward(import_graph()) == []


def test_every_component_is_in_a_layer():
    for module in import_graph():
        architecture.layer_of(architecture.component(module))


def test_an_upward_import_is_found():
    graph = {"kit.equations": {"kit.cli.run"}, "kit.cli.run": set()}
    assert architecture.upward(graph) == ["kit.equations -> kit.cli.run"]


def test_the_architecture_doc_lists_the_layers_as_the_code_has_them():
    doc = architecture.DOC.read_text()
    table = architecture.table(import_graph())
    assert f"-->\n{table}\n<!-- layers: end -->" in doc, (
        "docs/ARCHITECTURE.md's layers are out of date: run python docs/architecture.py"
    )
