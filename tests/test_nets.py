"""Tests of kit.nets: back-propagation, NN1, NN2, pruning, the shipped weights."""

from __future__ import annotations

import numpy as np
import pytest

from kit import equations as eq
from kit import nets
from kit.cli import main
from kit.errors import KitError


def fitted(W1, W2, cls=nets.Backprop, classes=None, **params):
    """A network with the given weights, as if fitted."""
    net = cls(**params)
    net.W_hidden_ = np.array(W1, dtype=float)
    net.W_output_ = np.array(W2, dtype=float)
    net.mask_hidden_ = net.mask_output_ = None
    net.classes_ = None if classes is None else np.asarray(classes)
    net.n_features_in_ = net.W_hidden_.shape[1] - 1
    net.n_hidden_ = net.W_hidden_.shape[0]
    net.n_outputs_ = net.W_output_.shape[0]
    net.loss_curve_ = []
    net._set_rates()
    return net


def energy(net, x, d, alpha=0.0):
    """E(n) of eq. (12) for one pattern, plus alpha times the penalty."""
    y = net.decision_function(x[None, :])[0]
    c = 0.0
    if alpha:
        c = (
            nets.weight_elimination(net.W_hidden_[:, :-1], net.w0)[0]
            + nets.weight_elimination(net.W_output_[:, :-1], net.w0)[0]
        )
    return eq.error_energy(y, d) + alpha * c


# --- Back-propagation ------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.0, 0.05])
def test_backprop_matches_central_finite_differences(alpha):
    rng = np.random.default_rng(5)
    W1 = rng.normal(0, 1, (4, 3 + 1))
    W2 = rng.normal(0, 1, (2, 4 + 1))
    x = rng.uniform(-1, 1, 3)
    d = np.array([1.0, 0.0])
    # With eta = 1 and lambda = 0, eq. (10) gives dw = -dE/dw.  The penalty's
    # gradient is scaled by eta, so with eta = 1 it adds alpha dC/dw.
    net = fitted(W1, W2, eta_hidden=1.0, eta_output=1.0, lam=0.0, e0=0.0, alpha=alpha)
    _, (dw1, dw2) = net.update(x, d)
    # The penalty's gradient skips the biases: leave them out of C there too
    # (weight_elimination is called on the weights without the bias column).
    h = 1e-6
    for which, dw in enumerate((dw1, dw2)):
        W = (W1, W2)[which]
        num = np.empty_like(W)
        for idx in np.ndindex(W.shape):
            E = []
            for sign in (1.0, -1.0):
                layers = [W1, W2]
                layers[which] = W.copy()
                layers[which][idx] += sign * h
                E.append(energy(fitted(*layers, w0=net.w0), x, d, alpha))
            num[idx] = (E[0] - E[1]) / (2 * h)
        np.testing.assert_allclose(-dw, num, rtol=1e-6, atol=1e-9)


def test_weight_elimination_gradient_is_its_derivative():
    w = np.array([-3.0, -0.4, 0.0, 0.2, 1.0, 5.0])
    _, g = nets.weight_elimination(w, w0=1.5)
    h = 1e-6
    num = np.array(
        [
            (
                nets.weight_elimination(w + h * e, 1.5)[0]
                - nets.weight_elimination(w - h * e, 1.5)[0]
            )
            / (2 * h)
            for e in np.eye(len(w))
        ]
    )
    np.testing.assert_allclose(g, num, rtol=1e-6, atol=1e-10)


def test_one_update_step_worked_by_hand():
    # A 1-1-1 network: hidden w = 0.5, bias 0; output w = 1.0, bias 0.
    # eta_H = eta_O = 0.5, lambda = 0.8, previous Delta w of the output layer
    # (0.1, 0) (weight, bias), of the hidden layer (0, 0).  Pattern x = 1, d = 1.
    #   h = phi(0.5 * 1 + 0)              = 0.622459
    #   y = phi(1.0 * 0.622459 + 0)       = 0.650778
    #   e = d - y                         = 0.349222
    #   E(n) = e^2 / 2                    = 0.060978     (eq. 12)
    #   delta_O = e y (1 - y)             = 0.079366
    #   delta_H = h (1 - h) * 1.0 * delta_O = 0.018651
    # Eq. (10): Delta w = eta delta y_i + lambda Delta w(t)
    #   output weight: 0.5 * 0.079366 * 0.622459 + 0.8 * 0.1 = 0.104701
    #   output bias:   0.5 * 0.079366 * 1        + 0.8 * 0   = 0.039683
    #   hidden weight: 0.5 * 0.018651 * 1        + 0         = 0.009326
    #   hidden bias:   0.5 * 0.018651 * 1        + 0         = 0.009326
    # Eq. (11): w = w + Delta w
    #   output (1.104701, 0.039683), hidden (0.509326, 0.009326)
    net = fitted(
        [[0.5, 0.0]], [[1.0, 0.0]], eta_hidden=0.5, eta_output=0.5, lam=0.8, e0=0.0
    )
    E, (dw1, dw2) = net.update([1.0], [1.0], (np.zeros((1, 2)), np.array([[0.1, 0]])))
    assert E == pytest.approx(0.060978, abs=1e-6)
    np.testing.assert_allclose(dw2, [[0.104701, 0.039683]], atol=1e-6)
    np.testing.assert_allclose(dw1, [[0.009326, 0.009326]], atol=1e-6)
    np.testing.assert_allclose(net.W_output_, [[1.104701, 0.039683]], atol=1e-6)
    np.testing.assert_allclose(net.W_hidden_, [[0.509326, 0.009326]], atol=1e-6)


def test_a_pattern_below_e0_is_skipped():
    net = fitted([[0.5, 0.0]], [[1.0, 0.0]], e0=0.07)  # E(n) = 0.060978 < E0
    prev = (np.ones((1, 2)), np.ones((1, 2)))
    E, dw = net.update([1.0], [1.0], prev)
    assert E < 0.07 and dw is prev
    np.testing.assert_array_equal(net.W_output_, [[1.0, 0.0]])


@pytest.mark.parametrize("alpha", [0.0, 0.01])
def test_fast_training_loop_is_the_plain_update(alpha):
    rng = np.random.default_rng(2)
    X = rng.uniform(0, 1, (5, 3))
    Y = (X > 0.5).astype(int)
    W1 = rng.uniform(-0.5, 0.5, (4, 4))
    W2 = rng.uniform(-0.5, 0.5, (3, 5))
    params = dict(lam=0.8, e0=0.002, eg0=0.0, alpha=alpha, w0=0.7)
    fast = fitted(W1, W2, **params)
    fast.set_params(warm_start=True, max_epochs=7, random_state=11).fit(X, Y)
    plain = fitted(W1, W2, **params)
    orders = np.random.default_rng(11)
    dw = None
    energies = []
    for _ in range(7):
        es = np.empty(5)
        for p in orders.permutation(5):
            es[p], dw = plain.update(X[p], Y[p], dw)
        energies.append(eq.global_error(es))
    np.testing.assert_allclose(fast.W_hidden_, plain.W_hidden_, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fast.W_output_, plain.W_output_, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fast.loss_curve_, energies, rtol=1e-12)


def test_learning_rates_default_to_k_over_i():
    X, Y = nets.table1(1, rng=0)
    net = nets.NN1(4, max_epochs=1).fit(X, Y)
    assert net.eta_hidden_ == pytest.approx(2 / 12)  # 0.166 in the paper
    assert net.eta_output_ == pytest.approx(2 / 4)  # 0.50 in the paper
    net = nets.NN2(max_epochs=1).fit(*nets.nn2_training_set(2, rng=0))
    assert (net.eta_hidden_, net.eta_output_) == (0.22, 0.33)


# --- The estimator contract ----------------------------------------------------


def test_get_params_set_params_and_fit_returns_self():
    net = nets.NN2(n_hidden=5, eg0=1e-9, random_state=3)
    params = net.get_params()
    assert params["n_hidden"] == 5 and params["eg0"] == 1e-9
    assert params["eta_hidden"] == 0.22 and params["lam"] == 0.8
    assert set(params) == set(nets.Backprop().get_params())
    assert net.set_params(max_epochs=3, lam=0.5) is net
    assert (net.max_epochs, net.lam) == (3, 0.5)
    with pytest.raises(ValueError, match="no parameter 'momentum'"):
        net.set_params(momentum=0.9)
    v, c = nets.nn2_training_set(3, rng=0)
    assert net.fit(v, c) is net
    assert net.n_iter_ == 3 and len(net.loss_curve_) == 3
    assert net.stop_reason_.startswith("max_epochs")
    assert not hasattr(nets.NN2(), "W_hidden_")  # learned state only after fit


def test_hyper_parameters_are_validated_in_fit_not_init():
    X, Y = nets.table1(1, rng=0)
    for bad in [dict(lam=1.0), dict(n_hidden=0), dict(eta_hidden=-1.0),
                dict(max_epochs=2.5), dict(random_state=None)]:  # fmt: skip
        net = nets.NN1(**bad)  # stored as given
        with pytest.raises(ValueError):
            net.fit(X, Y)


def test_predict_before_fit_says_so():
    with pytest.raises(ValueError, match="not fitted"):
        nets.NN2().predict([0.5])


def test_predict_proba_and_score():
    net = nets.load_nn2()
    v = np.array([-0.8, 0.45])
    p = net.predict_proba(v)
    assert p.shape == (2, 6)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert net.classes_[np.argmax(p, axis=1)].tolist() == [-3, 2]
    assert net.score(v, [-3, 2]) == 1.0 and net.score(v, [-3, 1]) == 0.5
    nn1 = nets.load_nn1()
    X, Y = nets.table1(1, rng=4, p_low=0.1)
    assert nn1.predict_proba(X).shape == (8, 3)
    assert nn1.score(X, Y) == 1.0
    assert nn1.score(X, 1 - Y) == 0.0


def test_predictions_follow_the_weights_through_warm_fits():
    X, Y = nets.table1(2, rng=0)
    net = nets.NN1(3, max_epochs=5, random_state=0).fit(X, Y)
    y0 = net.decision_function(X)
    np.testing.assert_array_equal(net.predict(X), y0 > 0.5)
    h = nets.sigmoid(X @ net.W_hidden_[:, :-1].T + net.W_hidden_[:, -1])
    np.testing.assert_allclose(
        y0, nets.sigmoid(h @ net.W_output_[:, :-1].T + net.W_output_[:, -1])
    )
    net.set_params(warm_start=True).fit(X, Y)  # changes the weights in place
    h = nets.sigmoid(X @ net.W_hidden_[:, :-1].T + net.W_hidden_[:, -1])
    y1 = nets.sigmoid(h @ net.W_output_[:, :-1].T + net.W_output_[:, -1])
    assert not np.allclose(y0, y1)
    np.testing.assert_allclose(net.decision_function(X), y1)


def test_same_seed_same_weights_other_seed_other_weights():
    v, c = nets.nn2_training_set(10, rng=0)
    a = nets.NN2(max_epochs=20, random_state=7).fit(v, c)
    b = nets.NN2(max_epochs=20, random_state=7).fit(v, c)
    o = nets.NN2(max_epochs=20, random_state=8).fit(v, c)
    np.testing.assert_array_equal(a.W_hidden_, b.W_hidden_)
    np.testing.assert_array_equal(a.W_output_, b.W_output_)
    assert not np.array_equal(a.W_hidden_, o.W_hidden_)
    g = np.random.default_rng(7)
    d = nets.NN2(max_epochs=20, random_state=g).fit(v, c)
    np.testing.assert_array_equal(a.W_output_, d.W_output_)  # a Generator works too


def test_save_load_round_trip(tmp_path):
    X, Y = nets.table1(2, rng=0)
    net = nets.NN1(6, alpha=0.01, max_epochs=30, random_state=1).fit(X, Y)
    net.prune(0.05)
    path = net.save(tmp_path / "n.npz")
    back = nets.NN1.load(path)
    assert isinstance(back, nets.NN1) and back.get_params() == net.get_params()
    np.testing.assert_array_equal(back.decision_function(X), net.decision_function(X))
    np.testing.assert_array_equal(back.mask_hidden_, net.mask_hidden_)
    assert back.loss_curve_ == net.loss_curve_
    assert (back.n_iter_, back.stop_reason_) == (net.n_iter_, net.stop_reason_)
    v, c = nets.nn2_training_set(2, rng=0)
    nn2 = nets.NN2(max_epochs=2).fit(v, c)
    nn2.save(tmp_path / "m.npz")
    assert nets.load(tmp_path / "m.npz").classes_.tolist() == [-3, -2, -1, 1, 2, 3]


def test_load_errors_name_the_file(tmp_path):
    with pytest.raises(KitError, match="no-such.npz: no such file"):
        nets.load(tmp_path / "no-such.npz")
    (tmp_path / "junk.npz").write_text("not a network")
    with pytest.raises(KitError, match="junk.npz: not a saved kit network"):
        nets.load(tmp_path / "junk.npz")
    v, c = nets.nn2_training_set(2, rng=0)
    nets.NN2(max_epochs=1).fit(v, c).save(tmp_path / "nn2.npz")
    with pytest.raises(KitError, match="nn2.npz: holds a 'NN2', expected NN1"):
        nets.NN1.load(tmp_path / "nn2.npz")


# --- Bad input --------------------------------------------------------------------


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


def test_fit_rejects_bad_targets():
    X, Y = nets.table1(1, rng=0)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        nets.NN1().fit(X, Y[:, :2])
    with pytest.raises(ValueError, match="0 or 1"):
        nets.Backprop().fit(X, Y * 2)
    with pytest.raises(ValueError, match=r"y must have shape \(8,\)"):
        nets.Backprop().fit(X, Y[:5, 0])


# --- NN1 ---------------------------------------------------------------------------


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


def test_prune_folds_a_neurone_without_inputs_into_the_biases():
    W1 = [[0.0, 0.0, 0.7], [2.0, -1.0, 0.1], [1.5, 0.0, -0.2]]
    W2 = [[0.5, 1.0, 0.0, 0.3], [-2.0, 0.5, 0.0, 0.1]]  # neurone 2: no outputs
    net = fitted(W1, W2)
    X = np.random.default_rng(0).uniform(-1, 1, (20, 2))
    before = net.decision_function(X)
    net.prune(1e-9)
    assert net.architecture == (2, 1, 2)
    np.testing.assert_allclose(net.decision_function(X), before, rtol=1e-12)
    np.testing.assert_allclose(
        net.W_output_[:, -1],
        [0.3 + 0.5 * nets.sigmoid(0.7), 0.1 - 2 * nets.sigmoid(0.7)],
    )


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


# --- NN2 -----------------------------------------------------------------------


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


# --- kit train -----------------------------------------------------------------


def test_kit_train_is_deterministic(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(nets.NN2_RECIPE, "max_epochs", 30)
    outs = []
    for name in ("a", "b"):
        out = tmp_path / f"{name}.npz"
        assert (
            main(["train", "nn2", "--seed", "4", "--out", str(out), "--every", "10"])
            == 0
        )
        outs.append(np.load(out))
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "architecture 1-9-6" in printed and "stop: max_epochs (30)" in printed
    assert "epoch     20" in printed and "the 39 boundary patterns" in printed
    for key in ("W_hidden", "W_output", "loss_curve"):
        np.testing.assert_array_equal(outs[0][key], outs[1][key])


def test_kit_train_nn1_prints_the_architecture(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(nets.NN1_RECIPE, "max_epochs", 40)
    monkeypatch.setitem(nets.NN1_RECIPE, "n_draws", 2)
    assert main(["train", "nn1", "--out", str(tmp_path / "n.npz")]) == 0
    printed = capsys.readouterr().out
    assert "NN1: architecture 12-" in printed and "pruned |w| < 0.1" in printed
    assert isinstance(nets.load(tmp_path / "n.npz"), nets.NN1)


def test_kit_train_bad_out_exits_2(tmp_path, capsys):
    assert main(["train", "nn2", "--out", str(tmp_path / "w.txt")]) == 2
    assert main(["train", "nn2", "--out", str(tmp_path / "no" / "w.npz")]) == 2
    err = capsys.readouterr().err
    assert "must end in .npz" in err and "no folder" in err


#: The BLAS kernel the shipped weights were trained with.  Training is a long
#: chain of matrix products, and OpenBLAS's kernels for other CPUs sum them in
#: another order, so the weights replay bit for bit only on this kernel.
TRAINED_ON = "Haswell"


def _blas_kernel() -> str:
    from threadpoolctl import threadpool_info

    kernels = {
        i.get("architecture") for i in threadpool_info() if i["user_api"] == "blas"
    }
    return ", ".join(sorted(str(k) for k in kernels)) or "unknown"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nn1", "nn2"])
def test_shipped_weights_are_what_kit_train_makes(name):
    if _blas_kernel() != TRAINED_ON:
        pytest.skip(
            f"the weights were trained with OpenBLAS's {TRAINED_ON} kernel and this "
            f"machine's is {_blas_kernel()}: they replay bit for bit only there "
            "(test_kit_train_meets_the_shipped_nets_bars checks the training here)"
        )
    net, _ = (nets.train_nn1 if name == "nn1" else nets.train_nn2)(seed=0)
    shipped = nets.load_nn1() if name == "nn1" else nets.load_nn2()
    np.testing.assert_array_equal(net.W_hidden_, shipped.W_hidden_)
    np.testing.assert_array_equal(net.W_output_, shipped.W_output_)


@pytest.mark.slow
def test_kit_train_meets_the_shipped_nets_bars():
    """On any machine, kit train's nets pass the bars the shipped ones pass:
    NN1 answers every exact Table 1 pattern and at least 97 % of the graded
    check (the shipped NN1: 97.2 %), NN2 agrees with Table 3 on at least 99 %
    of the values 0.02 from a bound (the shipped NN2's own test)."""
    nn1, _ = nets.train_nn1(seed=0)
    X, Y = nets.table1()
    assert nn1.score(X, Y) == 1.0
    assert nets.nn1_check(nn1) >= 0.97 and nets.nn1_check(nets.load_nn1()) >= 0.97
    nn2, _ = nets.train_nn2(seed=0)
    assert nets.nn2_agreement(nn2) >= 0.99
