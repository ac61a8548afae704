"""Grader of lesson 05: the hysteresis comparator (Fig 12)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as ref
from kit.grading import agree, expect, same_signature

states = st.sampled_from([-1, 0, 1])
values = st.floats(-1.0, 1.0)


@pytest.mark.points(1)
def test_worked(ex):
    """The four cases of Fig 12 (T_O = 0.25, T_E = 0.1)."""
    same_signature(ex.hysteresis, ref.hysteresis)
    cases = (
        (0, 0.2, "an unknown cell with v = 0.2 < T_O becomes empty"),
        (-1, 0.3, "an empty cell with v = 0.3 > T_O becomes occupied"),
        (1, 0.2, "an occupied cell with v = 0.2 >= T_E stays occupied"),
        (1, 0.05, "an occupied cell with v = 0.05 < T_E becomes empty"),
    )
    for s, v, what in cases:
        got = agree(ex.hysteresis, ref.hysteresis, s, v, hint=f"Fig 12: {what}")
        expect(int(got) in (-1, 1), "a state is -1 (empty) or +1 (occupied)")


@pytest.mark.points(2)
def test_thresholds_exactly(ex):
    """At the thresholds: becoming occupied needs v > T_O, staying needs v >= T_E."""
    agree(
        ex.hysteresis,
        ref.hysteresis,
        -1,
        0.25,
        hint="v equal to T_O is not enough to become occupied (v > T_O)",
    )
    agree(
        ex.hysteresis,
        ref.hysteresis,
        1,
        0.1,
        hint="an occupied cell with v equal to T_E stays occupied (v >= T_E)",
    )


@pytest.mark.points(2)
@given(
    s=st.lists(states, min_size=1, max_size=30),
    data=st.data(),
    t_e=st.floats(-0.5, 0.5),
    gap=st.floats(0.0, 0.5),
)
def test_arrays(ex, s, data, t_e, gap):
    """Whole grids of cells at once, for any thresholds T_E <= T_O."""
    v = data.draw(st.lists(values, min_size=len(s), max_size=len(s)))
    got = agree(
        ex.hysteresis,
        ref.hysteresis,
        np.array(s),
        np.array(v),
        t_o=t_e + gap,
        t_e=t_e,
        hint="use np.where on the whole array: occupied cells compare v "
        "with t_e, the others with t_o",
    )
    expect(np.asarray(got).dtype.kind in "iu", "return integer states (astype)")


@pytest.mark.points(1)
def test_bad_thresholds(ex):
    """T_E above T_O is an error."""
    try:
        ex.hysteresis(0, 0.0, t_o=0.1, t_e=0.25)
    except ValueError:
        return
    expect(False, "hysteresis must raise ValueError when t_e > t_o")


@pytest.mark.points(2)
def test_misreadings(ex):
    """A wall cell read 20 times, with two misreadings, stays occupied."""
    rng = np.random.default_rng(5)
    v = np.clip(0.6 + 0.1 * rng.standard_normal(20), -1, 1)
    v[[6, 13]] = [0.15, 0.12]  # two bad reflections
    s_student, s_kit = 0, 0
    for i, vi in enumerate(v):
        s_student = ex.hysteresis(s_student, vi)
        s_kit = ref.hysteresis(s_kit, vi)
        expect(
            int(s_student) == int(s_kit),
            f"after reading {i + 1} (v = {vi:.2f}) the state should be "
            f"{int(s_kit):+d}: the misreadings must not flip a wall cell",
        )
