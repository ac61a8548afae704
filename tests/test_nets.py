"""Tests of kit.nets: back-propagation, the estimator, pruning, files, kit train.

NN1 and NN2 themselves: tests/test_nets_nn1.py and tests/test_nets_nn2.py.
"""

from __future__ import annotations

import json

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


# --- Bad targets, pruning -----------------------------------------------------------


def test_fit_rejects_bad_targets():
    X, Y = nets.table1(1, rng=0)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        nets.NN1().fit(X, Y[:, :2])
    with pytest.raises(ValueError, match="0 or 1"):
        nets.Backprop().fit(X, Y * 2)
    with pytest.raises(ValueError, match=r"y must have shape \(8,\)"):
        nets.Backprop().fit(X, Y[:5, 0])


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


# --- Hyper-parameters, warm starts, damaged files ---------------------------------


def test_verbose_must_be_a_whole_number_of_epochs():
    # verbose=0.5 passed the checks and then divided by int(0.5) == 0.
    X, Y = nets.table1(1, rng=0)
    for bad in (0.5, 2.5, -1, True):
        with pytest.raises(ValueError, match="verbose must be an int >= 0"):
            nets.NN1(2, max_epochs=1, verbose=bad).fit(X, Y)


def test_warm_start_keeps_the_kind_of_targets():
    # Labels then a 0/1 matrix of as many columns: the classes of the first
    # fit stayed and predict answered labels for a net trained on flags.
    X = np.array([[0.0], [1.0], [0.2], [0.8]])
    labels = np.array([0, 1, 0, 1])
    net = nets.Backprop(2, max_epochs=2).fit(X, labels)
    with pytest.raises(ValueError, match="the fitted classes"):
        net.set_params(warm_start=True).fit(X, np.eye(2)[labels])
    flags = nets.Backprop(2, max_epochs=2).fit(X, np.eye(2)[labels])
    with pytest.raises(ValueError, match="0/1 desired outputs"):
        flags.set_params(warm_start=True).fit(X, labels)


def _resave(src, dst, drop=(), **change):
    """``src``'s arrays and meta with ``drop`` left out and ``change`` set."""
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files if k not in drop and k != "meta"}
        meta = json.loads(str(z["meta"]))
    meta.update(change.pop("meta", {}))
    arrays.update(change)
    np.savez(dst, meta=np.array(json.dumps(meta)), **arrays)
    return dst


@pytest.mark.parametrize(
    "drop, change, message",
    [
        (("loss_curve",), {}, "missing 'loss_curve'"),
        (("W_output",), {}, "missing 'W_output'"),
        (("mask_output",), {}, "one pruning mask"),
        ((), {"mask_hidden": np.ones((1, 13), bool)}, "masks do not fit"),
        ((), {"meta": {"class": ["NN1"]}}, r"holds a \['NN1'\]"),
        ((), {"meta": {"n_iter": None}}, "not a saved kit network"),
        ((), {"W_output": np.zeros((3, 2))}, "do not fit together"),
    ],
)
def test_load_rejects_damaged_files_naming_them(tmp_path, drop, change, message):
    # Each of these raised a bare KeyError or TypeError, or loaded a network
    # that failed later (one mask without the other).
    X, Y = nets.table1(1, rng=0)
    net = nets.NN1(4, alpha=0.01, max_epochs=3).fit(X, Y).prune(0.05)
    src = net.save(tmp_path / "good.npz")
    bad = _resave(src, tmp_path / "bad.npz", drop, **change)
    with pytest.raises(KitError, match=f"bad.npz: .*{message}"):
        nets.load(bad)


def test_load_rejects_classes_that_do_not_fit_the_outputs(tmp_path):
    v, c = nets.nn2_training_set(2, rng=0)
    src = nets.NN2(max_epochs=1).fit(v, c).save(tmp_path / "good.npz")
    bad = _resave(src, tmp_path / "bad.npz", classes=np.arange(4))
    with pytest.raises(KitError, match="4 classes for 6 outputs"):
        nets.load(bad)
    meta = _resave(src, tmp_path / "list.npz")
    np.savez(meta, meta=np.array("[1, 2]"), W_hidden=np.zeros((1, 2)))
    with pytest.raises(KitError, match="list.npz: not a saved kit network"):
        nets.load(meta)


def test_nn2_params_and_repr_show_its_own_defaults():
    # NN2 sets three defaults of its own (the paper's) and passes the rest on:
    # get_params and repr report them, and kit.nets still has its old alias.
    assert nets.NN2().get_params()["n_hidden"] == 9
    assert repr(nets.NN2()) == "NN2()"
    assert repr(nets.NN2(eta_hidden=None, lam=0.5)) == "NN2(eta_hidden=None, lam=0.5)"
    assert repr(nets.NN1(4)) == "NN1(n_hidden=4)"
    assert nets.classify is eq.classify


def test_a_misspelt_recipe_setting_is_an_error_not_ignored():
    # train_nn2(max_epoch=5) used to train the full 3000-epoch recipe.
    with pytest.raises(ValueError, match="no recipe setting 'max_epoch'"):
        nets.train_nn2(max_epoch=5)
    with pytest.raises(ValueError, match="no recipe setting 'hidden'"):
        nets.train_nn1(hidden=4)
    net, report = nets.train_nn2(max_epochs=2)
    assert report.epochs == 2 == net.n_iter_
