"""Grader of lesson 00: the kit and the paper (the two scales of a cell)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as ref
from kit.grading import agree, expect, same_signature

probabilities = st.lists(st.floats(0.0, 1.0), min_size=1, max_size=30)


@pytest.mark.points(1)
def test_certainty_worked(ex):
    """v = 2p - 1 on the cells the paper names: unknown, sure, empty."""
    same_signature(ex.certainty, ref.certainty)
    for p, word in ((0.5, "unknown"), (1.0, "surely occupied"), (0.0, "surely empty")):
        agree(
            ex.certainty,
            ref.certainty,
            p,
            hint=f"v = 2p - 1: a {word} cell has p = {p}, v = {2 * p - 1:g}",
        )


@pytest.mark.points(2)
@given(ps=probabilities)
def test_certainty_arrays(ex, ps):
    """v = 2p - 1 on a whole array of cells at once, within [-1, 1]."""
    p = np.array(ps)
    v = agree(
        ex.certainty,
        ref.certainty,
        p,
        hint="certainty must work on an array of probabilities (no loop, "
        "no if): 2 * p - 1",
    )
    expect(np.all(np.abs(v) <= 1), "v must lie in [-1, 1] when p lies in [0, 1]")
