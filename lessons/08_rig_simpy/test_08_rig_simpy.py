"""Grader of lesson 08: the rig's time base and NN1's cone inputs."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import rig
from kit import sim as ref
from kit.grading import agree, expect, same_signature
from kit.grid import OccupancyGrid


@pytest.mark.points(1)
def test_ticks_worked(ex):
    """The paper's timings in microseconds."""
    same_signature(ex.ticks, rig.ticks)
    for s, what in (
        (0.1, "the 100 ms period"),
        (0.0015, "the 1.5 ms burst"),
        (58.31e-6, "one counter period"),
    ):
        got = agree(ex.ticks, rig.ticks, s, hint=f"{what}: seconds * 1e6, rounded")
        expect(isinstance(got, int), "ticks must return a Python int (int(round(...)))")


@pytest.mark.points(1)
@given(s=st.floats(0.0, 1e5))
def test_ticks_any(ex, s):
    """Rounded to the nearest microsecond, never truncated."""
    agree(
        ex.ticks,
        rig.ticks,
        s,
        hint="round to the nearest microsecond: int(round(seconds * 1e6))",
    )


def _wall_grid(eps=0.2):
    g = OccupancyGrid(20, 12, 0.2, eps=eps)
    for y in (0.9, 1.2, 1.5):
        g.integrate(0.3, y, 0.0, 2.0)
    g.integrate(2.6, 2.0, np.pi, 1.2)  # some empty evidence in the way
    return g


@pytest.mark.points(2)
def test_cone_inputs_worked(ex):
    """A wall 2 m ahead: within the safety distance, beyond it, no echo."""
    same_signature(ex.cone_inputs, ref.cone_inputs)
    g = _wall_grid()
    got = agree(
        ex.cone_inputs,
        ref.cone_inputs,
        g,
        0.3,
        1.2,
        0.0,
        2.0,
        3.0,
        hint="within the safety distance: eq. (7) at delta = R, P_O(theta_i) at "
        "the middle of each of the n sectors of the arc (grid.omega)",
    )
    expect(np.shape(got) == (4,), "four inputs per cone")
    agree(
        ex.cone_inputs,
        ref.cone_inputs,
        g,
        0.3,
        1.2,
        0.0,
        2.0,
        1.5,
        hint="an echo beyond the safety distance gives zeros: the way is free",
    )
    agree(
        ex.cone_inputs,
        ref.cone_inputs,
        g,
        0.3,
        1.2,
        0.0,
        None,
        3.0,
        hint="no echo (r is None) gives zeros",
    )


@pytest.mark.points(2)
@given(
    x=st.floats(0.2, 3.8),
    y=st.floats(0.2, 2.2),
    bearing=st.floats(-np.pi, np.pi),
    r=st.floats(0.05, 3.0),
    n=st.integers(1, 6),
)
def test_cone_inputs_any(ex, x, y, bearing, r, n):
    """Any place, any bearing, any number of arc cells."""
    g = _wall_grid()
    agree(
        ex.cone_inputs,
        ref.cone_inputs,
        g,
        x,
        y,
        bearing,
        r,
        2.5,
        n=n,
        hint="n sectors across the beam, theta_i = -omega/2 + (i + 1/2) omega/n; "
        "zeros beyond the safety distance",
    )


@pytest.mark.points(1)
def test_cone_inputs_leaves_the_grid(ex):
    """Reading the inputs does not change the map."""
    g = _wall_grid()
    before = g.p.copy()
    ex.cone_inputs(g, 0.3, 1.2, 0.0, 2.0, 3.0)
    expect(np.array_equal(g.p, before), "cone_inputs must not change the grid")
