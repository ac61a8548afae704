"""Grader of lesson 07: NN1 and navigation (Tables 1-3, pruning)."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import nets as ref
from kit.grading import agree, expect, same_signature

COMBOS = list(itertools.product([False, True], repeat=3))


@pytest.mark.points(1)
def test_sigmoid(ex):
    """The logistic function, and no overflow far from 0."""
    same_signature(ex.sigmoid, ref.sigmoid)
    agree(ex.sigmoid, ref.sigmoid, 0.0, hint="the logistic function is 1/2 at 0")
    agree(
        ex.sigmoid,
        ref.sigmoid,
        np.linspace(-8, 8, 33),
        hint="y = 1 / (1 + exp(-z)) on an array",
    )
    with np.errstate(all="raise"):
        got = agree(
            ex.sigmoid,
            ref.sigmoid,
            np.array([-1000.0, 1000.0]),
            hint="far from 0 it is 0 and 1: use (1 + tanh(z/2)) / 2",
        )
    expect(np.all(np.isfinite(got)), "sigmoid must stay finite for |z| = 1000")


@pytest.mark.points(2)
def test_table1_targets(ex):
    """The 8 combinations of Table 1, in order, for each draw."""
    same_signature(ex.table1, ref.table1)
    X, Y = ex.table1(3, rng=0)
    expect(
        np.shape(X) == (24, 12) and np.shape(Y) == (24, 3),
        "table1(3) returns X of shape (24, 12) and Y of shape (24, 3)",
    )
    want = np.tile(np.array(COMBOS, dtype=int), (3, 1))
    expect(
        np.array_equal(np.asarray(Y), want),
        "row k of each block of 8: ahead = bit 2 of k, left = bit 1, right = bit 0",
    )
    expect(np.asarray(Y).dtype.kind in "iu", "Y holds integers 0 and 1")


@pytest.mark.points(2)
@given(n=st.integers(1, 6), p_low=st.floats(0.0, 0.9), seed=st.integers(0, 2**32 - 1))
def test_table1_inputs(ex, n, p_low, seed):
    """Free ways read 0, obstructed ones a P in (p_low, 1]."""
    X, Y = (np.asarray(a) for a in ex.table1(n, rng=seed, p_low=p_low))
    blocked = np.repeat(Y, 4, axis=1).astype(bool)
    expect(np.all(X[~blocked] == 0), "the four cells of a free way are 0")
    expect(
        np.all((X[blocked] > p_low) & (X[blocked] <= 1)),
        f"an obstructed way's cells lie in (p_low, 1] = ({p_low:.3g}, 1]",
    )


@pytest.mark.points(1)
def test_table1_seeded(ex):
    """The same seed, the same table; another seed, another table."""
    a, _ = ex.table1(2, rng=7)
    b, _ = ex.table1(2, rng=7)
    c, _ = ex.table1(2, rng=np.random.default_rng(8))
    expect(
        np.array_equal(a, b),
        "table1 with the same seed must give the same X "
        "(draw from np.random.default_rng(rng))",
    )
    expect(not np.array_equal(a, c), "another seed must give other P values")


@pytest.mark.points(2)
def test_choose_direction_all(ex):
    """Tables 2-3 on all 8 scenarios: ahead, then left, then right, else back."""
    same_signature(ex.choose_direction, ref.choose_direction)
    for combo in COMBOS:
        agree(
            ex.choose_direction,
            ref.choose_direction,
            np.array(combo),
            hint="favour the first free way in the order ahead, left, right; "
            "'back' when none is free",
        )


@pytest.mark.points(1)
def test_choose_direction_batch(ex):
    """Shape (n, 3), and 0/1 flags, give a list."""
    flags = np.array(COMBOS, dtype=int)
    got = agree(
        ex.choose_direction,
        ref.choose_direction,
        flags,
        hint="for shape (n, 3) return a list of n directions",
    )
    expect(isinstance(got, list), "for shape (n, 3) return a Python list")


@pytest.mark.points(1)
def test_choose_direction_rejects(ex):
    """Four flags is not a scenario of Table 2."""
    try:
        ex.choose_direction(np.array([True, False, True, False]))
    except ValueError:
        return
    expect(False, "choose_direction must raise ValueError unless the last axis has 3")


@pytest.mark.points(2)
@given(
    w=st.lists(st.floats(-5.0, 5.0), min_size=1, max_size=20), w0=st.floats(0.1, 3.0)
)
def test_weight_elimination(ex, w, w0):
    """The penalty and its gradient."""
    same_signature(ex.weight_elimination, ref.weight_elimination)
    w = np.array(w)
    got = ex.weight_elimination(w, w0)
    expect(
        isinstance(got, tuple) and len(got) == 2,
        "weight_elimination returns the pair (C, dC)",
    )

    def penalty(*a):
        return ex.weight_elimination(*a)[0]

    def gradient(*a):
        return ex.weight_elimination(*a)[1]

    agree(
        penalty,
        lambda *a: ref.weight_elimination(*a)[0],
        w,
        w0,
        hint="C = sum r^2 / (1 + r^2) with r = w / w0",
    )
    agree(
        gradient,
        lambda *a: ref.weight_elimination(*a)[1],
        w,
        w0,
        hint="dC/dw = (2 w / w0^2) / (1 + r^2)^2, one value per weight",
    )
