"""Tests of kit.nets.nn1: Table 1, NN1, choose_direction, the shipped NN1."""

from __future__ import annotations

import numpy as np
import pytest

from kit import nets


@pytest.mark.parametrize(
    "X, message",
    [
        (np.zeros((2, 11)), r"shape \(n, 12\)"),
        (np.zeros(12), r"shape \(n, 12\)"),
        (np.full((1, 12), np.nan), "NaN"),
        (np.full((1, 12), 1.5), r"\[0, 1\]"),
        ([["a"] * 12], "array of numbers"),
    ],
)
def test_nn1_rejects_bad_input(X, message):
    with pytest.raises(ValueError, match=message):
        nets.load_nn1().predict(X)


def test_table1_is_the_papers_table():
    X, Y = nets.table1(3, rng=0)
    assert X.shape == (24, 12) and Y.shape == (24, 3)
    # Rows k = 0..7 of Table 1: A = 00001111, L = 00110011, R = 01010101.
    assert Y[:8, 0].tolist() == [0, 0, 0, 0, 1, 1, 1, 1]
    assert Y[:8, 1].tolist() == [0, 0, 1, 1, 0, 0, 1, 1]
    assert Y[:8, 2].tolist() == [0, 1, 0, 1, 0, 1, 0, 1]
    cells = X.reshape(24, 3, 4)  # Vector 1 (A), 2 (L), 3 (R), 4 cells each
    np.testing.assert_array_equal(cells.min(axis=2) > 0, Y.astype(bool))
    np.testing.assert_array_equal(cells.max(axis=2) == 0, ~Y.astype(bool))
    assert X.max() <= 1.0
    X50 = nets.table1(50, rng=1, p_low=0.1)[0]
    assert X50[X50 > 0].min() >= 0.1


EXPECTED_DIRECTION = {
    (0, 0, 0): "ahead",  # scenario 1: nothing anywhere, ahead is favoured
    (0, 0, 1): "ahead",
    (0, 1, 0): "ahead",
    (0, 1, 1): "ahead",
    (1, 0, 0): "left",  # "turns 90 deg to the left"
    (1, 0, 1): "left",
    (1, 1, 0): "right",
    (1, 1, 1): "back",  # scenario 8: the kit's extension
}


@pytest.mark.parametrize("flags, direction", EXPECTED_DIRECTION.items())
def test_choose_direction_on_the_8_patterns(flags, direction):
    assert nets.choose_direction(np.array(flags, dtype=bool)) == direction
    assert nets.choose_direction(list(flags)) == direction


def test_choose_direction_on_a_batch_and_bad_shapes():
    flags = np.array(list(EXPECTED_DIRECTION), dtype=bool)
    assert nets.choose_direction(flags) == list(EXPECTED_DIRECTION.values())
    with pytest.raises(ValueError, match=r"shape \(3,\) or \(n, 3\)"):
        nets.choose_direction([True, False])
    with pytest.raises(ValueError, match="booleans"):
        nets.choose_direction([0.5, 0, 1])


def test_nn1_converges_on_table1_with_a_fixed_seed():
    X, Y = nets.table1(8, rng=0, p_low=0.05)
    net = nets.NN1(4, eg0=1e-4, max_epochs=2000, random_state=0).fit(X, Y)
    assert net.stop_reason_ == "E_G < EG0"
    assert net.loss_curve_[-1] < 1e-4 < net.loss_curve_[0]
    assert net.score(X, Y) == 1.0
    X2, Y2 = nets.table1(50, rng=1, p_low=0.1)
    assert net.score(X2, Y2) > 0.97


def test_pruning_keeps_table1_while_removing_hidden_units():
    net, report = nets.train_nn1(seed=0, n_draws=8, max_epochs=500)
    assert report.architecture[0] == 12 and report.architecture[2] == 3
    assert report.architecture[1] < 12 == net.n_hidden  # started with 12
    assert net.n_weights < 12 * 12 + 12 * 3
    assert report.accuracy["Table 1 (training set)"] == 1.0
    X, Y = nets.table1(8, rng=np.random.default_rng(0), p_low=0.05)  # its draws
    assert net.score(X, Y) == 1.0
    # Pruned weights stayed at zero through the retraining.
    assert np.all(net.W_hidden_[~net.mask_hidden_] == 0)
    assert np.all(net.W_output_[~net.mask_output_] == 0)


def test_shipped_nn1_classifies_any_p_in_0_1_to_1_and_all_zero():
    net = nets.load_nn1()
    assert net.architecture[0] == 12 and net.architecture[2] == 3
    assert net.n_hidden_ < 12  # pruned
    X, Y = nets.table1(2000, rng=12345, p_low=0.1)
    out = net.predict(X)
    assert out.dtype == bool and out.shape == (16000, 3)
    np.testing.assert_array_equal(out, Y.astype(bool))
    extremes = np.vstack([np.zeros(12), np.full(12, 0.1), np.ones(12)])
    assert net.predict(extremes).tolist() == [[False] * 3, [True] * 3, [True] * 3]
    for k, flags in enumerate(EXPECTED_DIRECTION):
        x = np.repeat(np.array(flags) * 0.1, 4)[None, :]
        assert net.predict(x)[0].tolist() == [bool(f) for f in flags], k
        assert nets.choose_direction(net.predict(x)[0]) == EXPECTED_DIRECTION[flags]


def test_shipped_nn1_on_the_simulators_inputs():
    """The 8 situations of Table 1 as kit.sim.cone_inputs gives them, any omega."""
    from kit import sim
    from kit.grid import OccupancyGrid

    net = nets.load_nn1()
    for omega in (20.0, 30.0):
        g = OccupancyGrid(10, 10, 0.2, omega=np.radians(omega))
        near = sim.cone_inputs(g, 1.0, 1.0, 0.0, 0.4, 0.6)  # an echo at 0.4 m
        far = sim.cone_inputs(g, 1.0, 1.0, 0.0, 0.8, 0.6)  # beyond the safety
        assert np.all(near > 0) and np.all(far == 0)
        k = np.arange(8)
        Y = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1).astype(bool)
        X = np.concatenate([np.where(Y[:, [j]], near, far) for j in range(3)], axis=1)
        assert net.predict(X).tolist() == Y.tolist()
