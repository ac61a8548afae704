"""The ray caster's own checks (its results: tests/test_cast_before.py)."""

from __future__ import annotations

import ast
import inspect
import textwrap

import numpy as np
import pytest

from kit.world import cast


def _assigned(fn: ast.FunctionDef) -> set[str]:
    """The attributes ``self.NAME`` that ``fn`` assigns (plainly or by tuple)."""
    names = set()
    for node in ast.walk(fn):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        for target in targets:
            for t in ast.walk(target):
                if (
                    isinstance(t, ast.Attribute)
                    and isinstance(t.value, ast.Name)
                    and t.value.id == "self"
                ):
                    names.add(t.attr)
    return names


@pytest.mark.parametrize("cls", [cast.Surfaces, cast.Caster])
def test_attributes_are_created_in_init(cls):
    """Every attribute a method sets is first set in ``__init__`` itself, so
    that an instance has all of them from the start (not only once a method
    that happens to be called from ``__init__`` has run)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    methods = {f.name: f for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)}
    created = _assigned(methods["__init__"])
    for name, fn in methods.items():
        late = _assigned(fn) - created
        assert not late, f"{cls.__name__}.{name} creates {sorted(late)}"


def test_a_tilted_cast_after_load_uses_the_new_heights():
    """``load`` makes the next tilted cast copy the heights again."""
    low = cast.Surfaces.of([[2.0, -1.0]], [[2.0, 1.0]], heights=[0.5])
    tall = cast.Surfaces.of([[2.0, -1.0]], [[2.0, 1.0]], heights=[3.0])
    caster = cast.Caster(low, 1)
    assert caster.heights_loaded is False
    up = np.array([0.0])
    # From 0.3 m, tilted up 20 deg: 1.03 m high at 2 m, over the low surface.
    assert caster.cast(0.0, 0.0, up, tilt=0.35, h0=0.3).row.tolist() == [0]
    caster.load(tall)
    assert caster.cast(0.0, 0.0, up, tilt=0.35, h0=0.3).row.tolist() == [1]


def test_the_denominator_is_kept_only_when_asked():
    """``incidence`` keeps ``d x e`` of each ray's surface (0 for none), which
    the specular dropout needs; a plain cast leaves it out."""
    s = cast.Surfaces.of([[2.0, -1.0]], [[2.0, 1.0]])
    alpha = np.array([0.0, 0.4, np.pi])
    plain = cast.Caster(s, 3).cast(0.0, 0.0, alpha)
    assert plain.denom is None
    hits = cast.Caster(s, 3).cast(0.0, 0.0, alpha, incidence=True)
    assert hits.denom is not None
    # d x e with e = (0, 2): 2 cos(alpha), and 0 where no surface is met.
    np.testing.assert_array_equal(hits.denom, [2.0, 2.0 * np.cos(0.4), 0.0])
    np.testing.assert_array_equal(hits.t, plain.t)
    nowhere = cast.Caster(s, 3).cast(np.nan, 0.0, alpha, incidence=True)
    assert nowhere.denom is not None and not nowhere.denom.any()


def test_the_rewritten_bounds_agree_with_the_strict_tests():
    """The caster tests ``-s`` as ``hi <= -s`` and ``-s <= lo``: around each
    bound, and for nan and the infinities, the same outcome as the strict
    ``-s > eps`` and ``-s < -(1 + eps)``."""
    eps = cast.S_EPS
    near = []
    for bound in (eps, -(1.0 + eps)):
        v = bound
        for _ in range(4):
            v = np.nextafter(v, -np.inf)
        for _ in range(9):
            near.append(v)
            v = np.nextafter(v, np.inf)
    ns = np.array(near + [0.0, -0.5, np.nan, np.inf, -np.inf])
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(cast._NS_HI <= ns, ns > eps)
        np.testing.assert_array_equal(ns <= cast._NS_LO, ns < -(1.0 + eps))
