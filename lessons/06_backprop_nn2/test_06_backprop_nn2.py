"""Grader of lesson 06: back-propagation and NN2 (eqs. (10)-(12), Table 3)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as ref
from kit.grading import agree, expect, same_signature

small = st.floats(-2.0, 2.0)


@pytest.mark.points(1)
def test_learning_rate_paper(ex):
    """eta = K / I gives the paper's NN1 rates 0.166 and 0.50."""
    same_signature(ex.learning_rate, ref.learning_rate)
    agree(
        ex.learning_rate,
        ref.learning_rate,
        12,
        hint="eta = K / I with K = 2: NN1's hidden neurones have I = 12 inputs",
    )
    agree(
        ex.learning_rate,
        ref.learning_rate,
        4,
        hint="eta = K / I with K = 2: NN1's output neurones have I = 4 inputs",
    )
    agree(
        ex.learning_rate,
        ref.learning_rate,
        np.array([1, 9]),
        k=3.0,
        hint="learning_rate must use the K it is given and work on arrays",
    )


@pytest.mark.points(2)
@given(n=st.integers(1, 6), m=st.integers(1, 5), data=st.data())
def test_error_energy(ex, n, m, data):
    """Eq. (12) for one pattern and for a (patterns, outputs) array."""
    same_signature(ex.error_energy, ref.error_energy)
    agree(
        ex.error_energy,
        ref.error_energy,
        [0.9, 0.1, 0.2],
        [1, 0, 0],
        hint="eq. (12): E = 1/2 sum (y - d)^2 gives 0.03 here",
    )
    y = np.array(data.draw(st.lists(small, min_size=n * m, max_size=n * m)))
    d = np.array(data.draw(st.lists(small, min_size=n * m, max_size=n * m)))
    agree(
        ex.error_energy,
        ref.error_energy,
        y.reshape(n, m),
        d.reshape(n, m),
        hint="sum over the last axis only (axis=-1): one energy per pattern",
    )


@pytest.mark.points(1)
@given(e=st.lists(st.floats(0.0, 5.0), min_size=1, max_size=40))
def test_global_error(ex, e):
    """E_G is the mean of the epoch's energies."""
    same_signature(ex.global_error, ref.global_error)
    got = agree(
        ex.global_error,
        ref.global_error,
        np.array(e),
        hint="E_G = (1/N) sum E(n): the mean, not the sum",
    )
    expect(np.ndim(got) == 0, "global_error returns one number")


@pytest.mark.points(2)
def test_momentum_worked(ex):
    """Eq. (10) on a worked layer of one neurone with two inputs."""
    same_signature(ex.momentum_step, ref.momentum_step)
    agree(
        ex.momentum_step,
        ref.momentum_step,
        np.array([[0.1, 0.0]]),
        0.5,
        np.array([0.2]),
        np.array([1.0, 0.5]),
        hint="eq. (10): 0.5 * 0.2 * [1, 0.5] + 0.8 * [0.1, 0] = [0.18, 0.05]",
    )


@pytest.mark.points(2)
@given(
    j=st.integers(1, 9),
    i=st.integers(1, 12),
    eta=st.floats(0.01, 1.0),
    lam=st.floats(0.0, 0.95),
    data=st.data(),
)
def test_momentum_any(ex, j, i, eta, lam, data):
    """Eq. (10) for layers of any shape J x I."""
    delta = np.array(data.draw(st.lists(small, min_size=j, max_size=j)))
    y = np.array(data.draw(st.lists(small, min_size=i, max_size=i)))
    dw = np.array(data.draw(st.lists(small, min_size=j * i, max_size=j * i)))
    agree(
        ex.momentum_step,
        ref.momentum_step,
        dw.reshape(j, i),
        eta,
        delta,
        y,
        lam=lam,
        hint="eq. (10): the (J, I) table eta * outer(delta, y) plus lam times "
        "the previous change",
    )


@pytest.mark.points(1)
@given(w=st.lists(small, min_size=1, max_size=12), data=st.data())
def test_apply_step(ex, w, data):
    """Eq. (11): add the change to the weights."""
    same_signature(ex.apply_step, ref.apply_step)
    dw = data.draw(st.lists(small, min_size=len(w), max_size=len(w)))
    agree(
        ex.apply_step,
        ref.apply_step,
        np.array(w),
        np.array(dw),
        hint="eq. (11): w(t+1) = w(t) + Delta w(t+1)",
    )


@pytest.mark.points(2)
def test_classify_bounds(ex):
    """Table 3 on the class bounds themselves (the 39 patterns of the paper
    come from there)."""
    same_signature(ex.classify, ref.classify)
    v = np.array(
        [-1.0, -0.6, -0.3, -0.0001, 0.0, 0.0001, 0.3, 0.3001, 0.6, 0.6001, 1.0]
    )
    got = agree(
        ex.classify,
        ref.classify,
        v,
        hint="Table 3's brackets: -0.6 and -0.3 open an empty class, "
        "0.3 and 0.6 close an occupied one, 0 is unknown",
    )
    expect(np.asarray(got).dtype.kind in "iu", "classify must return integers")


@pytest.mark.points(1)
@given(v=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=40))
def test_classify_any(ex, v):
    """Table 3 on arrays of certainty values."""
    agree(
        ex.classify,
        ref.classify,
        np.array(v),
        hint="classify must work on arrays (np.searchsorted or np.select)",
    )


@pytest.mark.points(1)
def test_classify_rejects(ex):
    """A certainty value outside [-1, 1] is an error."""
    try:
        ex.classify(np.array([0.5, 1.5]))
    except ValueError:
        return
    expect(False, "classify must raise ValueError for v outside [-1, 1]")
