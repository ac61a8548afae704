"""Grader of lesson 09: the map's metrics and the paper's matrix window."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kit import metrics, report
from kit.grading import agree, expect, same_signature


@pytest.mark.points(1)
def test_dilate_worked(ex):
    """One cell in a corner, one in the middle."""
    same_signature(ex.dilate, metrics.dilate)
    m = np.zeros((4, 5), dtype=bool)
    m[0, 0] = True
    agree(
        ex.dilate,
        metrics.dilate,
        m,
        hint="a corner cell grows to a 2 x 2 block: nothing wraps around",
    )
    m = np.zeros((5, 5), dtype=bool)
    m[2, 2] = True
    got = agree(
        ex.dilate,
        metrics.dilate,
        m,
        hint="a middle cell grows to its 3 x 3 block (the 8 neighbours)",
    )
    expect(np.asarray(got).dtype == bool, "dilate returns a boolean array")


@pytest.mark.points(2)
@given(m=arrays(bool, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_dilate_any(ex, m):
    """Any mask, any shape (a single row or column too)."""
    agree(
        ex.dilate,
        metrics.dilate,
        m,
        hint="OR of the nine shifted views of np.pad(mask, 1)",
    )


@pytest.mark.points(1)
def test_window_worked(ex):
    """A window inside the grid, and one clipped at its corner."""
    same_signature(ex.matrix_window, report.matrix_window)
    agree(
        ex.matrix_window,
        report.matrix_window,
        (45, 75),
        (20, 30),
        size=(4, 6),
        hint="r0 = row - h // 2, c0 = col - w // 2: slices (r0, r0 + h), (c0, c0 + w)",
    )
    agree(
        ex.matrix_window,
        report.matrix_window,
        (45, 75),
        (0, 74),
        hint="near a border the window moves back inside the grid",
    )


@pytest.mark.points(2)
@given(rows=st.integers(1, 60), cols=st.integers(1, 90), data=st.data())
def test_window_any(ex, rows, cols, data):
    """Any grid, centre and size."""
    centre = (data.draw(st.integers(0, rows - 1)), data.draw(st.integers(0, cols - 1)))
    size = (data.draw(st.integers(1, 70)), data.draw(st.integers(1, 100)))
    agree(
        ex.matrix_window,
        report.matrix_window,
        (rows, cols),
        centre,
        size=size,
        hint="clip the window into the grid; h and w are at most rows and cols",
    )
