"""Grader of lesson 04: the Bayesian update (eq. (13))."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kit import equations as ref
from kit.grading import agree, expect, same_signature

unit = st.floats(0.0, 1.0)
prob = st.floats(0.001, 0.999)
conf = st.floats(0.05, 0.95)


@pytest.mark.points(1)
def test_likelihood_worked(ex):
    """p(M|o) on the arc, inside the empty region and outside the beam."""
    same_signature(ex.measurement_likelihood, ref.measurement_likelihood)
    for pe, po, what in (
        (0.0, 1.0, "on the arc (PO = 1) it is 0.95"),
        (1.0, 0.0, "well inside the empty region it is 0.05"),
        (0.0, 0.0, "where the beam says nothing it is 0.5"),
    ):
        agree(
            ex.measurement_likelihood,
            ref.measurement_likelihood,
            pe,
            po,
            hint=f"p(M|o) = 1/2 + (k/2)(PO - PE) with k = 0.9: {what}",
        )


@pytest.mark.points(2)
@given(pe=st.lists(unit, min_size=1, max_size=20), k=conf, data=st.data())
def test_likelihood_any(ex, pe, k, data):
    """p(M|o) on arrays, for any confidence k."""
    po = data.draw(st.lists(unit, min_size=len(pe), max_size=len(pe)))
    agree(
        ex.measurement_likelihood,
        ref.measurement_likelihood,
        np.array(pe),
        np.array(po),
        k=k,
        hint="p(M|o) = 1/2 + (k/2)(PO - PE): use the k you are given",
    )


@pytest.mark.points(1)
def test_bayes_worked(ex):
    """Eq. (13) on the worked values of the lesson."""
    same_signature(ex.bayes_update, ref.bayes_update)
    for p, m, what in (
        (0.5, 0.95, "from the prior 0.5 the cell takes p(M|o): 0.95"),
        (0.95, 0.95, "the same evidence again gives 0.9972"),
        (0.3, 0.5, "p(M|o) = 0.5 carries no information: p stays"),
    ):
        agree(ex.bayes_update, ref.bayes_update, p, m, hint=f"eq. (13): {what}")


@pytest.mark.points(2)
@given(p=st.lists(prob, min_size=1, max_size=20), data=st.data())
def test_bayes_any(ex, p, data):
    """Eq. (13) on arrays of cells."""
    m = data.draw(st.lists(prob, min_size=len(p), max_size=len(p)))
    agree(
        ex.bayes_update,
        ref.bayes_update,
        np.array(p),
        np.array(m),
        hint="eq. (13): p(M|o) p / (p(M|o) p + (1 - p(M|o)) (1 - p))",
    )


@pytest.mark.points(1)
@given(p=prob, a=prob, b=prob)
def test_order_does_not_matter(ex, p, a, b):
    """Two readings give the same cell whatever their order."""
    ab = ex.bayes_update(ex.bayes_update(p, a), b)
    ba = ex.bayes_update(ex.bayes_update(p, b), a)
    expect(
        np.isclose(ab, ba, rtol=1e-9, atol=1e-12),
        "updating with a then b must give what b then a gives: check eq. (13)",
    )


@pytest.mark.points(1)
@given(m=st.floats(0.55, 0.99), n=st.integers(2, 8))
def test_repeated_evidence(ex, m, n):
    """Repeated occupied evidence raises p every time and never reaches 1."""
    p, seen = 0.5, []
    for _ in range(n):
        p = ex.bayes_update(p, m)
        seen.append(float(p))
    expect(
        all(b > a for a, b in zip([0.5] + seen, seen, strict=False)),
        "each reading with p(M|o) > 0.5 must raise p",
    )
    expect(seen[-1] < 1.0, "p must stay below 1 (no cell locks)")
    agree(
        ex.bayes_update,
        ref.bayes_update,
        seen[-2],
        m,
        hint="eq. (13) applied again to its own output",
    )
