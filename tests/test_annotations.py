"""Every public function and method of the kit says its types.

A function is public when neither it nor the class it belongs to starts with
an underscore (``__init__`` and the other dunders of a public class count as
public). Every parameter but ``self``/``cls`` has an annotation, and every
function but ``__init__`` has a return annotation. mypy
(``--check-untyped-defs``, run by ``make test``) then checks what they say.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

KIT = Path(__file__).resolve().parents[1] / "kit"
MODULES = sorted(KIT.rglob("*.py"))


def _public(name: str) -> bool:
    return not name.startswith("_") or (name.startswith("__") and name.endswith("__"))


def unannotated(source: str) -> list[str]:
    """``name: what is missing`` for each public function lacking annotations.

    >>> unannotated("def f(x, y: int) -> int: ...")
    ['f: x']
    >>> unannotated("def _f(x): ...\\nclass A:\\n    def g(self) -> None: ...")
    []
    >>> unannotated("class A:\\n    def __init__(self, n): ...")
    ['A.__init__: n']
    """
    missing: list[str] = []

    def check(fn: ast.FunctionDef | ast.AsyncFunctionDef, owner: str) -> None:
        a = fn.args
        params = a.posonlyargs + a.args + a.kwonlyargs
        if owner and params and params[0].arg in ("self", "cls"):
            params = params[1:]
        params += [p for p in (a.vararg, a.kwarg) if p is not None]
        what = [p.arg for p in params if p.annotation is None]
        if fn.returns is None and fn.name != "__init__":
            what.append("return")
        if what:
            missing.append(f"{owner}{fn.name}: {', '.join(what)}")

    def walk(body: list[ast.stmt], owner: str) -> None:
        for node in body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if _public(node.name):
                    check(node, owner)
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                walk(node.body, f"{owner}{node.name}.")

    walk(ast.parse(source).body, "")
    return missing


@pytest.mark.parametrize(
    "path", MODULES, ids=[str(p.relative_to(KIT.parent)) for p in MODULES]
)
def test_public_functions_are_annotated(path: Path) -> None:
    assert unannotated(path.read_text()) == []
