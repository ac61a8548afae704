"""Tests of kit.nets.nn2: Table 3's training set, boundary patterns, the shipped NN2."""

from __future__ import annotations

import numpy as np
import pytest

from kit import equations as eq
from kit import nets


@pytest.mark.parametrize(
    "v, message",
    [
        (np.zeros((3, 2)), r"shape \(n,\) or \(n, 1\)"),
        (np.zeros((2, 1, 1)), r"shape \(n,\) or \(n, 1\)"),
        ([0.5, np.nan], "NaN"),
        ([0.5, 1.01], r"\[-1, 1\]"),
        ([-1.5], r"\[-1, 1\]"),
    ],
)
def test_nn2_rejects_bad_input(v, message):
    with pytest.raises(ValueError, match=message):
        nets.load_nn2().predict(v)


def test_nn2_training_set_covers_the_six_classes():
    v, c = nets.nn2_training_set(40, rng=3)
    assert v.shape == (240,) and np.all(c != 0)
    assert np.bincount(c + 3).tolist() == [40, 40, 40, 0, 40, 40, 40]
    np.testing.assert_array_equal(c, eq.classify(v))
    assert not np.all(np.diff(c) >= 0)  # shuffled


def test_boundary_patterns():
    v, c = nets.boundary_patterns()
    assert v.shape == (39,) and len(np.unique(v)) == 39
    dist = np.min(np.abs(v[:, None] - np.array(nets.NN2_BOUNDS)), axis=1)
    assert dist.max() <= 0.05 and np.sum(dist == 0) == 4
    assert np.all(c != 0)
    np.testing.assert_array_equal(v, nets.boundary_patterns()[0])  # always the same


def test_nn2_converges_with_a_fixed_seed():
    net, report = nets.train_nn2(seed=3)
    assert report.stop_reason == "E_G < EG0"
    assert net.loss_curve_[-1] < nets.NN2_RECIPE["eg0"] < net.loss_curve_[0]
    assert nets.nn2_agreement(net) >= 0.99
    assert report.accuracy["values >= 0.02 from a class bound"] >= 0.99


def test_shipped_nn2_agrees_with_classify():
    net = nets.load_nn2()
    assert net.architecture == (1, 9, 6)
    assert (net.eta_hidden_, net.eta_output_, net.lam) == (0.22, 0.33, 0.8)
    assert nets.nn2_agreement(net) >= 0.99
    v = np.random.default_rng(0).uniform(-1, 1, 20000)
    far = np.min(np.abs(v[:, None] - np.array(nets.NN2_BOUNDS)), axis=1) >= 0.02
    assert np.mean(net.predict(v[far]) == eq.classify(v[far])) >= 0.99
    out = net.predict(np.linspace(-1, 1, 2001)[:, None])  # (n, 1) works too
    assert out.dtype.kind == "i" and not np.any(out == 0)
    assert set(out.tolist()) == {-3, -2, -1, 1, 2, 3}
    vb, cb = nets.boundary_patterns()
    assert 0.5 < net.score(vb, cb) <= 1.0
