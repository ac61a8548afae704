"""The paper's two neural networks, NN1 (navigation) and NN2 (map classes).

Sec. 5 of Achour, Toumi and M'sirdi builds two small feed-forward classifiers
of logistic units, trained by back-propagation with momentum (eqs 10-11) in
stochastic mode, with the learning rate eta = K/I of sec. 5-1 and the two stop
rules E(n) < E0 (skip the pattern) and E_G < EG0 (stop).  This module builds
them in plain NumPy on :mod:`kit.equations`:

* :class:`Backprop`, one hidden layer, with the scikit-learn estimator
  contract (``fit``, ``predict``, ``predict_proba``, ``decision_function``,
  ``score``, ``get_params``, ``set_params``) and weight-elimination pruning
  (:meth:`Backprop.prune`, the paper's ref. [18]);
* :class:`NN1` (12 arc cells in, obstructed ahead / left / right out) and its
  training set :func:`table1`, with :func:`choose_direction`;
* :class:`NN2` (one certainty value in, one of six classes out), its training
  set :func:`nn2_training_set` and its 39 check patterns
  :func:`boundary_patterns`;
* :func:`load_nn1`, :func:`load_nn2`: the trained networks shipped in
  ``kit/data/`` (made by ``kit train nn1`` and ``kit train nn2``).

Conventions.  A layer's weights are one array ``W`` of shape (J, I + 1): row j
holds the weights w_ji of neurone j from its I inputs, and the last column is
its bias (a weight from a constant input 1; it is not counted in I, neither
penalised nor pruned).  The local gradient of an output neurone is
delta_j = (d_j - y_j) y_j (1 - y_j), so eq. (10) descends E(n).
"""

from __future__ import annotations

import inspect
import json
import time
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from kit import equations as eq
from kit.errors import KitError

__all__ = [
    "Backprop",
    "NN1",
    "NN2",
    "sigmoid",
    "weight_elimination",
    "table1",
    "nn1_patterns",
    "nn2_training_set",
    "boundary_patterns",
    "nn2_agreement",
    "choose_direction",
    "DIRECTIONS",
    "train_nn1",
    "train_nn2",
    "TrainingReport",
    "load_nn1",
    "load_nn2",
    "load",
]

#: NN1's outputs, in the order of Table 1.
DIRECTIONS = ("ahead", "left", "right")

#: NN2's classes, those of :func:`kit.equations.classify` except 0 (unknown).
NN2_CLASSES = (-3, -2, -1, 1, 2, 3)

#: Interval [low, high] of each of NN2's classes (Table 3).
NN2_INTERVALS = dict(
    zip(
        NN2_CLASSES,
        zip((-1.0, *eq.CLASS_BOUNDS), (*eq.CLASS_BOUNDS, 1.0), strict=True),
        strict=True,
    )
)

#: The inner class bounds of Table 3.
NN2_BOUNDS = eq.CLASS_BOUNDS


# --- Units and the complexity penalty -------------------------------------------


def sigmoid(z):
    """The logistic activation of every neurone.

    .. math:: y = \\varphi(z) = \\frac{1}{1 + e^{-z}}, \\qquad
              \\varphi'(z) = y (1 - y)

    Achour et al., sec. 5 (logistic units of the BP networks), computed as
    (1 + tanh(z/2))/2, which never overflows.

    Parameters
    ----------
    z : float or array
        Net input of the neurone (weighted sum plus bias).

    Returns
    -------
    y : float or array, in (0, 1)

    Examples
    --------
    >>> sigmoid(0.0)
    0.5
    >>> round(sigmoid(2.0), 6)
    0.880797
    """
    z = np.asarray(z, dtype=float)
    return eq._result(0.5 + 0.5 * np.tanh(0.5 * z))


def weight_elimination(w, w0=1.0):
    """The weight-elimination complexity penalty and its gradient.

    .. math:: C(w) = \\sum \\frac{(w/w_0)^2}{1 + (w/w_0)^2}, \\qquad
              \\frac{\\partial C}{\\partial w} =
              \\frac{2 w / w_0^2}{\\left(1 + (w/w_0)^2\\right)^2}

    A weight much smaller than w0 costs about (w/w0)^2 (it is driven to 0), a
    weight much larger costs about 1 whatever its size (it is kept).  The
    complexity penalty of the paper's ref. [18] (Weigend, Rumelhart and
    Huberman, 1991), used for NN1's pruning (Achour et al., sec. 5-1).

    Parameters
    ----------
    w : array
        Weights (without the biases).
    w0 : float
        Scale of a "large" weight (> 0).

    Returns
    -------
    C : float
        The penalty, summed over ``w``.
    dC : array
        Its gradient, the shape of ``w``.

    Examples
    --------
    >>> c, g = weight_elimination([0.0, 1.0, -1.0])
    >>> round(c, 6), g.tolist()
    (1.0, [0.0, 0.5, -0.5])
    """
    w0 = float(eq._positive("w0", w0))
    r = np.asarray(w, dtype=float) / w0
    r2 = r * r
    return float(np.sum(r2 / (1.0 + r2))), 2.0 * r / (w0 * (1.0 + r2) ** 2)


# --- The estimator ----------------------------------------------------------------


def _rng(random_state):
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, int | np.integer) and not isinstance(
        random_state, bool
    ):
        return np.random.default_rng(int(random_state))
    raise ValueError(
        "random_state must be an int seed or a numpy.random.Generator, "
        f"got {random_state!r}"
    )


class Backprop:
    """A one-hidden-layer network of logistic units trained by back-propagation.

    Stochastic (pattern-by-pattern) training, the patterns in a new random
    order at each epoch, with momentum (Achour et al., eqs. (10)-(11)):

    .. math:: \\Delta w_{ji}(t+1) = \\eta\\, \\delta_j(t)\\, y_i(t)
              + \\lambda\\, \\Delta w_{ji}(t), \\qquad
              w_{ji}(t+1) = w_{ji}(t) + \\Delta w_{ji}(t+1)

    and the steps of sec. 5-1: (1) E(n) of eq. (12) for the pattern; if
    E(n) < E0 skip it, else (2) update both layers; (3) at the end of the
    epoch stop if the global error E_G (the mean of the E(n) met during the
    epoch, :func:`kit.equations.global_error`) is below EG0.  With
    ``alpha > 0`` the weights also descend ``alpha`` times the
    weight-elimination penalty (:func:`weight_elimination`, ref. [18]).

    ``y`` given to :meth:`fit` is either a 1-D array of class labels (one
    output neurone per class, desired output 1 for the pattern's class and 0
    for the others, as Table 3) or a 2-D 0/1 array, one column per output
    neurone (several may be 1, as Table 1).

    Parameters
    ----------
    n_hidden : int
        Neurones of the hidden layer.
    eta_hidden, eta_output : float or None
        Learning rates of the hidden and output layers; None gives
        eta = K/I (:func:`kit.equations.learning_rate`), I being the inputs of
        one neurone of the layer.
    k : float
        K of eta = K/I (the paper: 2).
    lam : float
        Momentum constant lambda, in [0, 1) (the paper: 0.8).
    e0 : float
        E0: a pattern whose E(n) < E0 is skipped.
    eg0 : float
        EG0: training stops when E_G < EG0.
    max_epochs : int
        Training stops after this many epochs in any case.
    alpha : float
        Strength of the weight-elimination penalty (0: none).
    w0 : float
        Weight scale w0 of the penalty.
    init_range : float
        Initial weights are drawn uniformly in [-init_range, init_range].
    warm_start : bool
        If True and the network is fitted, :meth:`fit` goes on from the
        current weights (and pruning masks) instead of drawing new ones.
    verbose : int
        If > 0, print a progress line every ``verbose`` epochs.
    random_state : int or numpy.random.Generator
        Seed (or generator) of the initial weights and of the orders of
        presentation.

    Attributes
    ----------
    W_hidden_ : array, shape (n_hidden_, n_features_in_ + 1)
    W_output_ : array, shape (n_outputs_, n_hidden_ + 1)
        Weights, the bias in the last column.
    mask_hidden_, mask_output_ : array of bool or None
        After :meth:`prune`, the weights kept (the others stay 0).
    eta_hidden_, eta_output_ : float
        The learning rates used.
    classes_ : array or None
        The class labels (None for a 0/1 matrix ``y``).
    n_features_in_, n_hidden_, n_outputs_ : int
    loss_curve_ : list of float
        E_G of each epoch.
    n_iter_ : int
        Epochs run by the last :meth:`fit`.
    stop_reason_ : str
        Why the last :meth:`fit` stopped.
    n_updates_ : int
        Weight updates (patterns not skipped) in the last :meth:`fit`.

    Examples
    --------
    >>> X = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    >>> net = Backprop(n_hidden=3, eta_hidden=0.5, eta_output=0.5, eg0=0.005,
    ...                max_epochs=5000, random_state=1).fit(X, [0, 1, 1, 0])
    >>> net.predict(X).tolist(), net.stop_reason_
    ([0, 1, 1, 0], 'E_G < EG0')
    """

    def __init__(
        self,
        n_hidden=12,
        *,
        eta_hidden=None,
        eta_output=None,
        k=2.0,
        lam=0.8,
        e0=1e-4,
        eg0=1e-3,
        max_epochs=2000,
        alpha=0.0,
        w0=1.0,
        init_range=0.5,
        warm_start=False,
        verbose=0,
        random_state=0,
    ):
        self.n_hidden = n_hidden
        self.eta_hidden = eta_hidden
        self.eta_output = eta_output
        self.k = k
        self.lam = lam
        self.e0 = e0
        self.eg0 = eg0
        self.max_epochs = max_epochs
        self.alpha = alpha
        self.w0 = w0
        self.init_range = init_range
        self.warm_start = warm_start
        self.verbose = verbose
        self.random_state = random_state

    # -- scikit-learn contract ------------------------------------------------

    @classmethod
    def _param_names(cls):
        sig = inspect.signature(cls.__init__)
        return sorted(p for p in sig.parameters if p != "self")

    def get_params(self, deep=True):
        """The hyper-parameters, as given to ``__init__`` (scikit-learn contract)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params):
        """Set hyper-parameters by name; returns self (scikit-learn contract)."""
        valid = self._param_names()
        for name, value in params.items():
            if name not in valid:
                raise ValueError(
                    f"{type(self).__name__} has no parameter {name!r}; "
                    f"expected one of {', '.join(valid)}"
                )
            setattr(self, name, value)
        return self

    def __repr__(self):
        default = {
            p.name: p.default
            for p in inspect.signature(type(self).__init__).parameters.values()
        }
        args = [
            f"{k}={v!r}"
            for k, v in self.get_params().items()
            if not (isinstance(v, int | float | bool | None) and v == default[k])
        ]
        return f"{type(self).__name__}({', '.join(args)})"

    # -- validation ---------------------------------------------------------------

    def _check_params(self):
        def number(name, low, high=np.inf, low_open=False, high_open=False):
            v = getattr(self, name)
            ok = isinstance(v, int | float | np.number) and not isinstance(v, bool)
            if ok:
                v = float(v)
                ok = (v > low if low_open else v >= low) and (
                    v < high if high_open else v <= high
                )
            if not ok:
                lo = "(" if low_open else "["
                hi = ")" if high_open or high == np.inf else "]"
                raise ValueError(f"{name} must be a number in {lo}{low}, {high}{hi}")

        n = self.n_hidden
        if not (isinstance(n, int | np.integer) and not isinstance(n, bool) and n > 0):
            raise ValueError(f"n_hidden must be an int > 0, got {n!r}")
        m = self.max_epochs
        if not (isinstance(m, int | np.integer) and not isinstance(m, bool) and m > 0):
            raise ValueError(f"max_epochs must be an int > 0, got {m!r}")
        for name in ("eta_hidden", "eta_output"):
            if getattr(self, name) is not None:
                number(name, 0.0, low_open=True)
        number("k", 0.0, low_open=True)
        number("lam", 0.0, 1.0, high_open=True)
        number("e0", 0.0)
        number("eg0", 0.0)
        number("alpha", 0.0)
        number("w0", 0.0, low_open=True)
        number("init_range", 0.0, low_open=True)
        number("verbose", 0)
        _rng(self.random_state)

    def _check_X(self, X, n_features=None):
        """X as a C-contiguous float (n, I) array; ValueError if it is not one."""
        try:
            X = np.asarray(X, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("X must be an array of numbers, shape (n, I)") from None
        expected = "(n, I)" if n_features is None else f"(n, {n_features})"
        if X.ndim != 2 or X.shape[0] == 0:
            raise ValueError(f"X must have shape {expected}, got {X.shape}")
        if n_features is not None and X.shape[1] != n_features:
            raise ValueError(f"X must have shape {expected}, got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X must not contain NaN or infinite values")
        return np.ascontiguousarray(X)

    def _check_fitted(self):
        if getattr(self, "W_hidden_", None) is None:
            raise ValueError(
                f"this {type(self).__name__} is not fitted yet: call fit(X, y) first"
            )

    def _targets(self, y, n):
        """Desired outputs D (n, outputs) and classes (None for a 0/1 matrix)."""
        y = np.asarray(y)
        if y.shape[:1] != (n,) or y.ndim not in (1, 2):
            raise ValueError(
                f"y must have shape ({n},) (class labels) or ({n}, outputs) "
                f"(0/1 desired outputs), got {y.shape}"
            )
        if y.ndim == 2:
            if y.dtype.kind not in "biuf" or not np.all((y == 0) | (y == 1)):
                raise ValueError("a 2-D y must hold desired outputs 0 or 1")
            return np.ascontiguousarray(y, dtype=float), None
        if y.dtype.kind == "f" and not np.all(np.isfinite(y)):
            raise ValueError("y must not contain NaN or infinite labels")
        classes, index = np.unique(y, return_inverse=True)
        if len(classes) < 2:
            raise ValueError(f"y must hold at least 2 classes, got {classes.tolist()}")
        return np.eye(len(classes))[index.ravel()], classes

    # -- training -------------------------------------------------------------------

    def fit(self, X, y):
        """Train on patterns X (n, I) with desired outputs y; returns self.

        Parameters
        ----------
        X : array, shape (n, I)
        y : array, shape (n,) of class labels, or (n, outputs) of 0/1
        """
        self._check_params()
        X = self._check_X(X)
        D, classes = self._targets(y, X.shape[0])
        n_in, n_out = X.shape[1], D.shape[1]
        rng = _rng(self.random_state)
        warm = self.warm_start and getattr(self, "W_hidden_", None) is not None
        if warm:
            if (n_in, n_out) != (self.n_features_in_, self.n_outputs_):
                raise ValueError(
                    f"warm_start: X, y must have {self.n_features_in_} features "
                    f"and {self.n_outputs_} outputs, as the fitted network"
                )
            if classes is not None and not np.array_equal(classes, self.classes_):
                raise ValueError("warm_start: y must hold the fitted classes")
        else:
            a = float(self.init_range)
            h = int(self.n_hidden)
            self.W_hidden_ = rng.uniform(-a, a, (h, n_in + 1))
            self.W_output_ = rng.uniform(-a, a, (n_out, h + 1))
            self.mask_hidden_ = self.mask_output_ = None
            self.classes_ = classes
            self.n_features_in_ = n_in
            self.n_outputs_ = n_out
            self.n_hidden_ = h
            self.loss_curve_ = []
        self._set_rates()
        self._train(X, D, rng)
        return self

    def _set_rates(self):
        # eta = K/I: the bias is not counted among a neurone's I inputs (sec. 5-1).
        self.eta_hidden_ = float(
            self.eta_hidden
            if self.eta_hidden is not None
            else eq.learning_rate(self.n_features_in_, self.k)
        )
        self.eta_output_ = float(
            self.eta_output
            if self.eta_output is not None
            else eq.learning_rate(max(self.n_hidden_, 1), self.k)
        )

    def _train(self, X, D, rng):
        """The epochs of sec. 5-1, in place on the weights.

        The inner loop does eqs. (10)-(11) with preallocated arrays and no
        allocation per pattern; :meth:`update` is the same step written with
        :func:`kit.equations.momentum_step` and :func:`kit.equations.apply_step`
        (the tests check that both agree).
        """
        self._packed_cache = None  # the weights change in place below
        W1, W2 = self.W_hidden_, self.W_output_
        H, I1 = W1.shape
        n_out = W2.shape[0]
        eta_h, eta_o, lam = self.eta_hidden_, self.eta_output_, float(self.lam)
        e0, eg0 = float(self.e0), float(self.eg0)
        alpha, w0 = float(self.alpha), float(self.w0)
        m1, m2 = self.mask_hidden_, self.mask_output_
        n = X.shape[0]
        # Inputs with a constant 1 appended for the biases.
        Xb = np.ones((n, I1))
        Xb[:, :-1] = X
        # Preallocated work arrays.
        a1 = np.ones(H + 1)  # hidden outputs y_i of the output layer, and 1
        h = a1[:H]
        z1 = np.empty(H)
        y = np.empty(n_out)
        e = np.empty(n_out)
        d_o = np.empty(n_out)
        d_h = np.empty(H)
        t_o = np.empty(n_out)
        t_h = np.empty(H)
        dW1 = np.zeros_like(W1)  # Delta w(t), the momentum terms
        dW2 = np.zeros_like(W2)
        g1 = np.empty_like(W1)
        g2 = np.empty_like(W2)
        p1 = np.empty((H, I1 - 1))
        p2 = np.empty((n_out, H))
        energies = np.empty(n)
        W2h = W2[:, :H]
        W1w, dW1w, dW2h = W1[:, :-1], dW1[:, :-1], dW2[:, :H]
        tanh, mul, add, sub, outer = np.tanh, np.multiply, np.add, np.subtract, np.outer
        dot = np.dot
        penalty_grad = self._penalty_grad
        start = time.perf_counter()
        self.n_updates_ = 0
        stop = f"max_epochs ({self.max_epochs}) reached"
        epoch = 0
        for epoch in range(1, int(self.max_epochs) + 1):
            updates = 0
            for p in rng.permutation(n):
                x = Xb[p]
                # Forward: y = phi(W x), phi(z) = (1 + tanh(z/2))/2.
                dot(W1, x, out=z1)
                mul(z1, 0.5, out=z1)
                tanh(z1, out=z1)
                mul(z1, 0.5, out=h)
                add(h, 0.5, out=h)
                dot(W2, a1, out=y)
                mul(y, 0.5, out=y)
                tanh(y, out=y)
                mul(y, 0.5, out=y)
                add(y, 0.5, out=y)
                # Step 1: e = d - y and E(n) = e.e / 2, eq. (12).
                sub(D[p], y, out=e)
                E = 0.5 * dot(e, e)
                energies[p] = E
                if E < e0:
                    continue
                updates += 1
                # Local gradients: delta_o = e y (1 - y),
                # delta_h = h (1 - h) W_o^T delta_o (with the weights before the step).
                sub(1.0, y, out=t_o)
                mul(t_o, y, out=t_o)
                mul(e, t_o, out=d_o)
                dot(d_o, W2h, out=d_h)
                sub(1.0, h, out=t_h)
                mul(t_h, h, out=t_h)
                mul(d_h, t_h, out=d_h)
                # Step 2, eq. (10): dW = eta delta y^T + lam dW.
                outer(d_o, a1, out=g2)
                mul(g2, eta_o, out=g2)
                mul(dW2, lam, out=dW2)
                add(dW2, g2, out=dW2)
                outer(d_h, x, out=g1)
                mul(g1, eta_h, out=g1)
                mul(dW1, lam, out=dW1)
                add(dW1, g1, out=dW1)
                if alpha:
                    # Weight elimination: dW -= eta alpha dC/dw (biases excluded).
                    penalty_grad(W2h, w0, p2)
                    mul(p2, eta_o * alpha, out=p2)
                    sub(dW2h, p2, out=dW2h)
                    penalty_grad(W1w, w0, p1)
                    mul(p1, eta_h * alpha, out=p1)
                    sub(dW1w, p1, out=dW1w)
                if m1 is not None:
                    mul(dW1, m1, out=dW1)
                    mul(dW2, m2, out=dW2)
                # Eq. (11): w = w + dW.
                add(W2, dW2, out=W2)
                add(W1, dW1, out=W1)
            self.n_updates_ += updates
            eg = eq.global_error(energies)
            self.loss_curve_.append(eg)
            if self.verbose and (epoch % int(self.verbose) == 0 or epoch == 1):
                print(
                    f"epoch {epoch:6d}  E_G {eg:.6f}  updates {updates:5d}/{n}  "
                    f"{time.perf_counter() - start:6.2f} s",
                    flush=True,
                )
            # Step 3.
            if eg < eg0:
                stop = "E_G < EG0"
                break
            if updates == 0:
                stop = "every E(n) < E0 (nothing left to learn)"
                break
        self.n_iter_ = epoch
        self._packed_cache = None
        self.stop_reason_ = stop
        if self.verbose:
            print(
                f"stopped after {epoch} epochs: {stop} "
                f"(E_G {self.loss_curve_[-1]:.6f}, EG0 {eg0})",
                flush=True,
            )

    @staticmethod
    def _penalty_grad(w, w0, out):
        # dC/dw = 2 (w/w0^2) / (1 + (w/w0)^2)^2, written into ``out``.
        np.multiply(w, 1.0 / w0, out=out)
        np.multiply(out, out, out=out)
        np.add(out, 1.0, out=out)
        np.multiply(out, out, out=out)
        np.divide(w, out, out=out)
        np.multiply(out, 2.0 / (w0 * w0), out=out)

    def update(self, x, d, dw_prev=None):
        """One step of the learning algorithm on one pattern, written plainly.

        Steps 1-2 of sec. 5-1 with :func:`kit.equations.error_energy`,
        :func:`kit.equations.momentum_step` (eq. (10)) and
        :func:`kit.equations.apply_step` (eq. (11)).  It is the step the fast
        loop of :meth:`fit` does; it is here to be read and tested.

        Parameters
        ----------
        x : array, shape (I,)
            One pattern.
        d : array, shape (outputs,)
            Its desired outputs.
        dw_prev : (array, array) or None
            Delta w(t) of the hidden and output layers (None: zeros).

        Returns
        -------
        E : float
            E(n) before the step (eq. (12)).
        dw : (array, array)
            Delta w(t+1) of the hidden and output layers (the previous one
            when the pattern is skipped because E(n) < E0).
        """
        self._check_fitted()
        x = self._check_X(np.reshape(x, (1, -1)), self.n_features_in_)[0]
        d = np.asarray(d, dtype=float)
        W1, W2 = self.W_hidden_, self.W_output_
        if dw_prev is None:
            dw_prev = (np.zeros_like(W1), np.zeros_like(W2))
        xb = np.append(x, 1.0)
        h = sigmoid(W1 @ xb)
        hb = np.append(h, 1.0)
        y = sigmoid(W2 @ hb)
        E = eq.error_energy(y, d)
        if E < self.e0:
            return E, dw_prev
        delta_o = (d - y) * y * (1.0 - y)
        delta_h = h * (1.0 - h) * (W2[:, :-1].T @ delta_o)
        dw1 = eq.momentum_step(dw_prev[0], self.eta_hidden_, delta_h, xb, self.lam)
        dw2 = eq.momentum_step(dw_prev[1], self.eta_output_, delta_o, hb, self.lam)
        if self.alpha:
            dw1[:, :-1] -= (
                self.eta_hidden_
                * self.alpha
                * weight_elimination(W1[:, :-1], self.w0)[1]
            )
            dw2[:, :-1] -= (
                self.eta_output_
                * self.alpha
                * weight_elimination(W2[:, :-1], self.w0)[1]
            )
        if self.mask_hidden_ is not None:
            dw1 = dw1 * self.mask_hidden_
            dw2 = dw2 * self.mask_output_
        self.W_hidden_ = eq.apply_step(W1, dw1)
        self.W_output_ = eq.apply_step(W2, dw2)
        return E, (dw1, dw2)

    # -- prediction ---------------------------------------------------------------

    def _packed(self):
        """The weights rearranged so that y = (1 + tanh(tanh(X A1 + c1) A2 + c2))/2.

        With phi(z) = (1 + tanh(z/2))/2 the halves fold into the weights, so a
        prediction is two products, two additions and two tanh (the simulator
        calls NN1 once per robot position).  Cached for the current weight
        arrays: :meth:`fit` (which changes them in place), :meth:`update` and
        :meth:`prune` renew it; assign new arrays rather than edit them.
        """
        W1, W2 = self.W_hidden_, self.W_output_
        packed = getattr(self, "_packed_cache", None)
        if packed is None or packed[0] is not W1 or packed[1] is not W2:
            A2 = 0.25 * W2[:, :-1].T
            c2 = 0.5 * W2[:, -1] + A2.sum(axis=0)
            A1 = np.ascontiguousarray(0.5 * W1[:, :-1].T)
            packed = (W1, W2, A1, 0.5 * W1[:, -1], np.ascontiguousarray(A2), c2)
            self._packed_cache = packed
        return packed[2:]

    def _tanh_outputs(self, X):
        """tanh(z/2) of the output neurones for a checked X (n, I): y = (1 + t)/2."""
        A1, c1, A2, c2 = self._packed()
        t = X @ A1
        t += c1
        np.tanh(t, out=t)
        t = t @ A2
        t += c2
        return np.tanh(t, out=t)

    def decision_function(self, X):
        """The output neurones' signals y in (0, 1), shape (n, outputs)."""
        self._check_fitted()
        y = self._tanh_outputs(self._check_X(X, self.n_features_in_))
        y *= 0.5
        y += 0.5
        return y

    def predict_proba(self, X):
        """Output signals as probabilities, shape (n, outputs).

        With class labels the outputs are scaled to sum to 1 over the classes
        (in the order of ``classes_``); with a 0/1 matrix ``y`` each output is
        the probability of its own label, as :meth:`decision_function`.
        """
        y = self.decision_function(X)
        if self.classes_ is not None:
            y /= y.sum(axis=1, keepdims=True)
        return y

    def predict(self, X):
        """Predicted labels: the class of the largest output, or outputs > 0.5.

        Returns
        -------
        array, shape (n,) of class labels, or (n, outputs) of bool
        """
        self._check_fitted()
        t = self._tanh_outputs(self._check_X(X, self.n_features_in_))
        if self.classes_ is None:
            return t > 0.0  # y > 0.5
        return self.classes_[np.argmax(t, axis=1)]

    def score(self, X, y):
        """Accuracy: the fraction of patterns whose every label is right."""
        pred = self.predict(X)
        y = np.asarray(y)
        if y.shape != pred.shape:
            raise ValueError(f"y must have shape {pred.shape}, got {y.shape}")
        right = pred == (y.astype(bool) if self.classes_ is None else y)
        if right.ndim == 2:
            right = right.all(axis=1)
        return float(np.mean(right))

    # -- pruning ------------------------------------------------------------------

    def prune(self, threshold=0.1):
        """Remove small weights and the hidden neurones left without weights.

        Weights (not biases) with |w| < threshold are set to 0 and kept at 0
        by later training (``mask_hidden_``, ``mask_output_``).  A hidden
        neurone with no input weight left puts out the constant
        phi(bias): it is removed and its contribution added to the output
        biases, so the outputs do not change.  A hidden neurone with no output
        weight left is removed.  The paper prunes NN1 from 12 hidden neurones
        this way after training with the complexity penalty of ref. [18]
        (Achour et al., sec. 5-1).  Retrain afterwards with ``warm_start=True``.

        Parameters
        ----------
        threshold : float
            Magnitude below which a weight is removed (>= 0).

        Returns
        -------
        self
        """
        self._check_fitted()
        if not threshold >= 0:
            raise ValueError(f"threshold must be >= 0, got {threshold!r}")
        W1, W2 = self.W_hidden_.copy(), self.W_output_.copy()
        m1 = np.abs(W1) >= threshold
        m2 = np.abs(W2) >= threshold
        if self.mask_hidden_ is not None:
            m1 &= self.mask_hidden_
            m2 &= self.mask_output_
        m1[:, -1] = m2[:, -1] = True
        W1 *= m1
        W2 *= m2
        no_input = ~m1[:, :-1].any(axis=1)
        no_output = ~m2[:, :-1].any(axis=0)
        # A neurone without inputs is a constant: fold it into the output biases.
        W2[:, -1] += W2[:, :-1][:, no_input] @ sigmoid(W1[no_input, -1])
        keep = ~(no_input | no_output)
        cols = np.append(keep, True)
        self.W_hidden_ = np.ascontiguousarray(W1[keep])
        self.W_output_ = np.ascontiguousarray(W2[:, cols])
        self.mask_hidden_ = np.ascontiguousarray(m1[keep])
        self.mask_output_ = np.ascontiguousarray(m2[:, cols])
        self.n_hidden_ = int(keep.sum())
        return self

    @property
    def architecture(self):
        """(inputs, hidden, outputs) of the fitted network."""
        self._check_fitted()
        return (self.n_features_in_, self.n_hidden_, self.n_outputs_)

    @property
    def n_weights(self):
        """Weights left (biases not counted)."""
        self._check_fitted()
        if self.mask_hidden_ is None:
            return int(self.W_hidden_[:, :-1].size + self.W_output_[:, :-1].size)
        return int(self.mask_hidden_[:, :-1].sum() + self.mask_output_[:, :-1].sum())

    # -- files --------------------------------------------------------------------

    def save(self, path):
        """Save hyper-parameters and learned state to an ``.npz`` file."""
        self._check_fitted()
        params = {
            k: v
            for k, v in self.get_params().items()
            if not isinstance(v, np.random.Generator)
        }
        arrays = {
            "W_hidden": self.W_hidden_,
            "W_output": self.W_output_,
            "loss_curve": np.asarray(self.loss_curve_, dtype=float),
        }
        if self.mask_hidden_ is not None:
            arrays["mask_hidden"] = self.mask_hidden_
            arrays["mask_output"] = self.mask_output_
        if self.classes_ is not None:
            arrays["classes"] = self.classes_
        meta = {
            "class": type(self).__name__,
            "params": params,
            "n_iter": int(getattr(self, "n_iter_", 0)),
            "stop_reason": getattr(self, "stop_reason_", ""),
            "n_updates": int(getattr(self, "n_updates_", 0)),
        }
        path = Path(path)
        try:
            with open(path, "wb") as f:
                np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
        except OSError as err:
            raise KitError(
                f"{path}: cannot write the network ({err.strerror})"
            ) from None
        return path

    @classmethod
    def load(cls, path):
        """A network saved by :meth:`save` (of this class or a subclass of it)."""
        return load(path, cls)


def load(path, expected=None):
    """Load a network saved by :meth:`Backprop.save`.

    Raises :class:`kit.errors.KitError` naming the file when it is missing or
    is not a saved network (of class ``expected`` if given).
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
    except FileNotFoundError:
        raise KitError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError) as err:
        raise KitError(f"{path}: not a saved kit network ({err})") from None
    classes = {c.__name__: c for c in (Backprop, NN1, NN2)}
    kind = classes.get(meta.get("class"))
    if kind is None or (expected is not None and not issubclass(kind, expected)):
        want = expected.__name__ if expected else "a kit network"
        raise KitError(f"{path}: holds a {meta.get('class')!r}, expected {want}")
    try:
        net = kind(**meta["params"])
    except TypeError as err:
        raise KitError(f"{path}: bad hyper-parameters ({err})") from None
    try:
        net.W_hidden_ = np.ascontiguousarray(arrays["W_hidden"], dtype=float)
        net.W_output_ = np.ascontiguousarray(arrays["W_output"], dtype=float)
    except KeyError as err:
        raise KitError(f"{path}: missing array {err}") from None
    net.mask_hidden_ = arrays.get("mask_hidden")
    net.mask_output_ = arrays.get("mask_output")
    net.classes_ = arrays.get("classes")
    net.loss_curve_ = arrays["loss_curve"].tolist()
    net.n_features_in_ = net.W_hidden_.shape[1] - 1
    net.n_hidden_ = net.W_hidden_.shape[0]
    net.n_outputs_ = net.W_output_.shape[0]
    net.n_iter_ = meta["n_iter"]
    net.stop_reason_ = meta["stop_reason"]
    net.n_updates_ = meta["n_updates"]
    net._set_rates()
    if net.W_output_.shape[1] != net.n_hidden_ + 1:
        raise KitError(f"{path}: the two layers' weights do not fit together")
    return net


# --- NN1: navigation ------------------------------------------------------------


def table1(n_draws=1, rng=0, p_low=0.0):
    """NN1's training set: Table 1, with its "P" drawn at random.

    The 8 combinations of (ahead, left, right) obstructed or not, in the order
    of Table 1 (pattern k is obstructed ahead if bit 2 of k is set, left if
    bit 1, right if bit 0).  Inputs are Vector 1 (A), Vector 2 (L), Vector 3
    (R) of four cone-arc cells each: 0 where the way is free, and where it is
    obstructed a positive certainty value P in (p_low, 1]: each obstructed
    vector draws a level s uniformly in (p_low, 1], and each of its four
    cells a P uniformly in (p_low, s] (so that arcs of low certainty, the
    hardest to tell from no echo, are as common as strong ones).  Targets
    are the obstructed flags (Achour et al., sec. 5-1, Table 1; the kit's
    reading of its targets: docs/PAPER.md, 4.6).  :func:`nn1_patterns`
    adds half-seen arcs.

    Parameters
    ----------
    n_draws : int
        Copies of the 8 combinations, each with its own P values.
    rng : int or numpy.random.Generator
    p_low : float
        Lower bound of P, in [0, 1).

    Returns
    -------
    X : array, shape (8 n_draws, 12)
    Y : array of int, shape (8 n_draws, 3)

    Examples
    --------
    >>> X, Y = table1(1, rng=0)
    >>> Y[5].tolist(), (X[5] > 0).astype(int).tolist()
    ([1, 0, 1], [1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1])
    """
    rng = _rng(rng)
    if not 0 <= p_low < 1:
        raise ValueError(f"p_low must be in [0, 1), got {p_low!r}")
    k = np.tile(np.arange(8), n_draws)
    Y = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1)
    # 1 - U[0, 1) is in (0, 1]: s in (p_low, 1] and P in (p_low, s].
    s = p_low + (1.0 - p_low) * (1.0 - rng.random((len(k), 3, 1)))
    P = (p_low + (s - p_low) * (1.0 - rng.random((len(k), 3, 4)))).reshape(-1, 12)
    X = P * np.repeat(Y, 4, axis=1)
    return X, Y


def nn1_patterns(n_draws=1, rng=0, p_low=0.0, partial=0.5):
    """Table 1 with half-seen arcs: NN1's graded training patterns beyond the eight.

    :func:`table1`'s draws, then each cell of an obstructed vector set to 0
    with probability ``partial`` (one cell of it, drawn at random, always
    keeps its P): arcs of which the map knows only some cells
    (:func:`kit.controller.nn1_inputs`, ``"map"``).  The targets are
    Table 1's: a vector with any positive cell is obstructed.

    Parameters
    ----------
    n_draws, rng, p_low
        As :func:`table1`.
    partial : float
        Probability that a cell of an obstructed arc is 0, in [0, 1).

    Returns
    -------
    X : array, shape (8 n_draws, 12)
    Y : array of int, shape (8 n_draws, 3)

    Examples
    --------
    >>> X, Y = nn1_patterns(50, rng=0)
    >>> e = X.reshape(-1, 3, 4)
    >>> bool(((e > 0).any(axis=2) == Y.astype(bool)).all()), bool((e == 0).any())
    (True, True)
    """
    if not 0 <= partial < 1:
        raise ValueError(f"partial must be in [0, 1), got {partial!r}")
    rng = _rng(rng)
    X, Y = table1(n_draws, rng, p_low)
    n = len(Y)
    keep = rng.random((n, 3, 4)) >= partial
    keep[np.arange(n)[:, None], np.arange(3), rng.integers(0, 4, (n, 3))] = True
    return (X.reshape(-1, 3, 4) * keep).reshape(-1, 12), Y


class NN1(Backprop):
    """NN1, the navigation network: 12 cone-arc cells in, 3 flags out.

    Inputs are 4 values in [0, 1] on the arc of each of the ahead, left and
    right cones, in that order, 0 when the cone's echo is absent or beyond
    the safety distance (:func:`kit.controller.nn1_inputs`: the map's arc
    cells, or the cone's P_O on its arc times its pings' agreement, the
    default); outputs are True where that way is obstructed (Achour et al.,
    sec. 5-1, Fig 5, Table 1).  It takes the
    parameters of :class:`Backprop` with the same defaults, the paper's: 12
    hidden neurones before pruning, eta = K/I with K = 2, lambda = 0.8.
    :func:`train_nn1` trains and prunes it, :func:`load_nn1` gives the shipped
    one, :func:`choose_direction` turns its outputs into a move.
    """

    def _check_X(self, X, n_features=12):
        try:
            X = np.asarray(X, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("X must be an array of numbers, shape (n, 12)") from None
        if X.ndim != 2 or X.shape[1] != 12 or X.shape[0] == 0:
            raise ValueError(f"X must have shape (n, 12) (A, L, R arcs), got {X.shape}")
        if not np.all((X >= 0.0) & (X <= 1.0)):
            if np.isnan(X).any():
                raise ValueError("X must not contain NaN values")
            raise ValueError(
                "NN1's inputs are cone-arc certainty values in [0, 1] "
                "(0: no echo), got values outside"
            )
        return X

    def fit(self, X, y):
        """Train on X (n, 12) and y (n, 3) of 0/1 obstructed flags; returns self."""
        y = np.asarray(y)
        if y.ndim != 2 or y.shape[1:] != (3,):
            raise ValueError(f"y must have shape (n, 3) (A, L, R flags), got {y.shape}")
        return super().fit(X, y)

    def predict(self, X):
        """Obstructed ahead, left, right: X (n, 12) -> (n, 3) of bool."""
        return super().predict(X)


def choose_direction(obstructed):
    """Which way to go, from NN1's obstructed flags (ahead, left, right).

    Favour ahead, then left, then right (Achour et al., sec. 5, Tables 2-3:
    the robot "moves straight forward" and "turns 90 deg to the left");
    "back" when all three ways are obstructed, the kit's extension of the
    paper's scenario 8, which it leaves open.

    Parameters
    ----------
    obstructed : array of bool, shape (3,) or (n, 3)

    Returns
    -------
    str or list of str
        "ahead", "left", "right" or "back" (a list for shape (n, 3)).

    Examples
    --------
    >>> choose_direction([False, False, True]), choose_direction([True, True, True])
    ('ahead', 'back')
    >>> choose_direction([[True, False, False], [True, True, False]])
    ['left', 'right']
    """
    o = np.asarray(obstructed)
    if o.shape[-1:] != (3,) or o.ndim not in (1, 2):
        raise ValueError(
            f"obstructed must have shape (3,) or (n, 3) (ahead, left, right), "
            f"got {o.shape}"
        )
    if o.dtype != bool:
        if o.dtype.kind not in "biuf" or not np.all((o == 0) | (o == 1)):
            raise ValueError("obstructed must hold booleans (or 0/1)")
        o = o.astype(bool)
    free = ~o
    # First free way in the order ahead, left, right; index 3 = back.
    choice = np.where(free.any(axis=-1), np.argmax(free, axis=-1), 3)
    names = (*DIRECTIONS, "back")
    if o.ndim == 1:
        return names[int(choice)]
    return [names[c] for c in choice.tolist()]


# --- NN2: map classes -----------------------------------------------------------


def nn2_training_set(n_per_class=50, rng=0):
    """NN2's training set: values drawn in each of the six classes of Table 3.

    ``n_per_class`` values drawn uniformly inside each class interval of
    :func:`kit.equations.classify` (the bounds themselves included only by
    chance), shuffled (Achour et al., sec. 5-2, Table 3).

    Returns
    -------
    v : array, shape (6 n_per_class,), in [-1, 1] without 0
    c : array of int, the classes of ``v``

    Examples
    --------
    >>> v, c = nn2_training_set(4, rng=0)
    >>> bool(np.all(c == np.asarray(classify(v)))), sorted(set(c.tolist()))
    (True, [-3, -2, -1, 1, 2, 3])
    """
    rng = _rng(rng)
    v = np.concatenate(
        [rng.uniform(lo, hi, n_per_class) for lo, hi in NN2_INTERVALS.values()]
    )
    v = v[v != 0.0]  # 0 is "unknown", not a class of NN2
    v = v[rng.permutation(len(v))]
    return v, eq.classify(v)


def boundary_patterns(rng=39):
    """The 39 patterns that check NN2's generalisation at the class bounds.

    The paper presents NN2 "a set of 39 patterns other than shown to [it] ...
    in a randomised manner", which "emanate particularly from the classes
    boundaries" (sec. 5-2) and gives no list.  The kit's: the four inner
    bounds that belong to a class, -0.6, -0.3, 0.3 and 0.6 (v = 0 is unknown),
    then for each of the five inner bounds -0.6, -0.3, 0, 0.3, 0.6 seven
    values drawn uniformly within 0.05 of it (not 0), 4 + 35 = 39, in random
    order.  The default seed makes them the same every time.

    Returns
    -------
    v : array, shape (39,)
    c : array of int, their classes by :func:`kit.equations.classify`

    Examples
    --------
    >>> v, c = boundary_patterns()
    >>> v.shape, float(np.max(np.min(np.abs(v[:, None] - NN2_BOUNDS), axis=1)))<=0.05
    ((39,), True)
    """
    rng = _rng(rng)
    near = [b + rng.uniform(-0.05, 0.05, 7) for b in NN2_BOUNDS]
    v = np.concatenate([[-0.6, -0.3, 0.3, 0.6], *near])
    v[v == 0.0] = 1e-3
    v = v[rng.permutation(len(v))]
    return v, eq.classify(v)


def nn2_agreement(net, margin=0.02, n=20001):
    """Fraction of values at least ``margin`` from a class bound that ``net``
    classifies as :func:`kit.equations.classify` does.

    The values are ``n`` evenly spaced in [-1, 1], minus those closer than
    ``margin`` to -0.6, -0.3, 0, 0.3 or 0.6.

    Examples
    --------
    >>> round(nn2_agreement(load_nn2()), 2) >= 0.99
    True
    """
    v = np.linspace(-1.0, 1.0, n)
    v = v[np.min(np.abs(v[:, None] - np.array(NN2_BOUNDS)), axis=1) >= margin]
    return float(np.mean(net.predict(v) == eq.classify(v)))


classify = eq.classify  # for the doctests above


class NN2(Backprop):
    """NN2, the map-class network: one certainty value in, one of six classes out.

    Input v in [-1, 1] (shape (n,) or (n, 1)); output the class of
    :func:`kit.equations.classify` (-3 highly empty ... +3 highly occupied),
    never 0: NN2 knows no "unknown" (v == 0 gets the class of its nearest
    neighbours).  The defaults are the paper's: 9 hidden neurones,
    eta_H = 0.22, eta_O = 0.33 (which do not follow eta = K/I; the kit keeps
    them), lambda = 0.8 (Achour et al., sec. 5-2, Fig 6, Table 3).
    """

    def __init__(
        self,
        n_hidden=9,
        *,
        eta_hidden=0.22,
        eta_output=0.33,
        k=2.0,
        lam=0.8,
        e0=1e-4,
        eg0=1e-3,
        max_epochs=2000,
        alpha=0.0,
        w0=1.0,
        init_range=0.5,
        warm_start=False,
        verbose=0,
        random_state=0,
    ):
        super().__init__(
            n_hidden,
            eta_hidden=eta_hidden,
            eta_output=eta_output,
            k=k,
            lam=lam,
            e0=e0,
            eg0=eg0,
            max_epochs=max_epochs,
            alpha=alpha,
            w0=w0,
            init_range=init_range,
            warm_start=warm_start,
            verbose=verbose,
            random_state=random_state,
        )

    def _check_X(self, X, n_features=1):
        try:
            v = np.asarray(X, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                "v must be an array of numbers, shape (n,) or (n, 1)"
            ) from None
        if v.ndim == 1:
            v = v[:, None]
        if v.ndim != 2 or v.shape[1] != 1 or v.shape[0] == 0:
            raise ValueError(
                f"v must have shape (n,) or (n, 1) (certainty values), got "
                f"{np.shape(X)}"
            )
        if not np.all((v >= -1.0) & (v <= 1.0)):
            raise ValueError("v must lie in [-1, 1] (and not be NaN)")
        return np.ascontiguousarray(v)

    def fit(self, X, y):
        """Train on certainty values v (n,) and their classes (n,); returns self."""
        y = np.asarray(y)
        if y.ndim != 1:
            raise ValueError(f"y must have shape (n,) (class labels), got {y.shape}")
        return super().fit(X, y)


# --- Training recipes and the shipped networks ------------------------------------


@dataclass
class TrainingReport:
    """What :func:`train_nn1` or :func:`train_nn2` did."""

    name: str
    seed: int
    architecture: tuple
    n_weights: int
    epochs: int
    stop_reason: str
    seconds: float
    accuracy: dict = field(default_factory=dict)
    stages: list = field(default_factory=list)

    def lines(self):
        """The report as printable lines."""
        i, h, o = self.architecture
        out = [f"{self.name}: architecture {i}-{h}-{o}, {self.n_weights} weights"]
        for s in self.stages:
            out.append(f"  {s}")
        out.append(f"  stop: {self.stop_reason} after {self.epochs} epochs")
        for k, v in self.accuracy.items():
            out.append(f"  accuracy {k}: {100 * v:.2f} %")
        out.append(f"  trained in {self.seconds:.1f} s (seed {self.seed})")
        return out


#: Settings of NN1's training (seed aside), used by ``kit train nn1``.
NN1_RECIPE = {
    "n_draws": 16,  # copies of Table 1 per epoch, each with its own P
    # P drawn in (0.05, 1]: an arc cell with an echo is never that uncertain,
    # and values nearer 0 cannot be told from "no echo"
    "p_low": 0.05,
    # and as many half-seen arcs (each cell of an obstructed arc 0 with
    # probability 1/2, one always kept): the map's arc cells give them
    "partial": 0.5,
    "n_hidden": 12,
    "alpha": 3e-3,  # weight-elimination strength while pruning
    "w0": 3.0,  # weight scale of the penalty
    "threshold": 0.1,  # prune |w| below this
    "eg0": 1e-4,  # EG0 of the penalised training
    "retrain_eg0": 1e-5,  # EG0 of the retraining after pruning
    "max_epochs": 2000,
}

#: Settings of NN2's training (seed aside), used by ``kit train nn2``.
NN2_RECIPE = {
    "n_per_class": 50,
    "eg0": 0.008,
    "max_epochs": 3000,
}


def nn1_check(net, n_draws=2000, rng=1):
    """NN1's accuracy on fresh Table 1 draws with every P in [0.1, 1].

    The patterns: ``n_draws`` copies of Table 1 with P in (0.1, 1]
    (:func:`table1` with ``p_low=0.1``), as many with half-seen arcs
    (``partial=0.5``), the 8 combinations with every P
    at exactly 0.1 (the hardest) and at 1, and the all-zero input; returns the
    fraction of them with all three flags right.
    """
    X, Y = table1(n_draws, rng, p_low=0.1)
    Xp, Yp = nn1_patterns(n_draws, rng + 1, p_low=0.1, partial=0.5)
    X, Y = np.vstack([X, Xp]), np.vstack([Y, Yp])
    k = np.arange(8)
    Y8 = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1)
    X8 = np.repeat(Y8, 4, axis=1).astype(float)
    X = np.vstack([X, 0.1 * X8, X8, np.zeros((1, 12))])
    Y = np.vstack([Y, Y8, Y8, np.zeros((1, 3), int)])
    return net.score(X, Y)


def train_nn1(seed=0, verbose=0, **recipe):
    """Train NN1 as the paper does: 12 hidden, weight elimination, prune, retrain.

    1. Train a 12-12-3 :class:`NN1` on :func:`table1` and as many
       half-seen arcs (:func:`nn1_patterns`) with the weight-elimination
       penalty (``alpha``, ``w0``).
    2. :meth:`Backprop.prune` the weights below ``threshold`` and the hidden
       neurones left without weights.
    3. Retrain without the penalty (``warm_start``), eta = K/I for the
       remaining sizes.

    What it reaches (seed 0, the shipped NN1): 12-3-3 with 31 weights, one
    hidden neurone per direction (eta_O = 2/3), 100 % on its training set
    and 97.2 % on :func:`nn1_check` (all its misses are half-seen arcs of
    one or two weak cells, P < 0.3: the penalty leaves some arc cells with
    small weights).  Every pattern the ``"cone"`` reading gives (four
    positive cells, each >= 7/32) it classifies as Table 1 does; below
    about 0.03 an arc is "free" to it, where the rule "any input > 0" says
    obstructed (:func:`kit.controller.threshold_rule`).  docs/PAPER.md (4.10) reads
    12-4-3 from the paper's eta_O = 0.50.

    Returns
    -------
    net : NN1
    report : TrainingReport
    """
    r = {**NN1_RECIPE, **recipe}
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    X, Y = table1(r["n_draws"], rng, p_low=r["p_low"])
    if r["partial"]:
        Xp, Yp = nn1_patterns(r["n_draws"], rng, r["p_low"], r["partial"])
        X, Y = np.vstack([X, Xp]), np.vstack([Y, Yp])
    net = NN1(
        r["n_hidden"],
        alpha=r["alpha"],
        w0=r["w0"],
        eg0=r["eg0"],
        max_epochs=r["max_epochs"],
        verbose=verbose,
        random_state=rng,
    )
    stages = []
    net.fit(X, Y)
    stages.append(
        f"penalised training 12-{net.n_hidden_}-3: {net.n_iter_} epochs, "
        f"{net.stop_reason_}, check {100 * nn1_check(net):.2f} %"
    )
    before = net.n_weights
    net.prune(r["threshold"])
    stages.append(
        f"pruned |w| < {r['threshold']}: {before} -> {net.n_weights} weights, "
        f"12-{net.n_hidden_}-3"
    )
    net.set_params(alpha=0.0, eg0=r["retrain_eg0"], warm_start=True).fit(X, Y)
    stages.append(
        f"retrained: {net.n_iter_} epochs, eta_H {net.eta_hidden_:.3f}, "
        f"eta_O {net.eta_output_:.3f}"
    )
    report = TrainingReport(
        name="NN1",
        seed=seed,
        architecture=net.architecture,
        n_weights=net.n_weights,
        epochs=len(net.loss_curve_),
        stop_reason=net.stop_reason_,
        seconds=time.perf_counter() - start,
        accuracy={
            "Table 1 (training set)": net.score(X, Y),
            "P in [0.1, 1], half-seen arcs and all-zero (32017 patterns)": nn1_check(
                net
            ),
        },
        stages=stages,
    )
    net.set_params(warm_start=False, verbose=0, random_state=seed)
    return net, report


def train_nn2(seed=0, verbose=0, **recipe):
    """Train NN2 (1-9-6, eta_H 0.22, eta_O 0.33, lambda 0.8) on its six classes.

    Returns
    -------
    net : NN2
    report : TrainingReport
    """
    r = {**NN2_RECIPE, **recipe}
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    v, c = nn2_training_set(r["n_per_class"], rng)
    net = NN2(
        eg0=r["eg0"], max_epochs=r["max_epochs"], verbose=verbose, random_state=rng
    )
    net.fit(v, c)
    vb, cb = boundary_patterns()
    report = TrainingReport(
        name="NN2",
        seed=seed,
        architecture=net.architecture,
        n_weights=net.n_weights,
        epochs=net.n_iter_,
        stop_reason=net.stop_reason_,
        seconds=time.perf_counter() - start,
        accuracy={
            "training set": net.score(v, c),
            "values >= 0.02 from a class bound": nn2_agreement(net),
            "the 39 boundary patterns": net.score(vb, cb),
        },
    )
    net.set_params(verbose=0, random_state=seed)
    return net, report


def _shipped(name):
    return resources.files("kit").joinpath("data", f"{name}.npz")


@cache
def _load_shipped(name, kind):
    with resources.as_file(_shipped(name)) as path:
        return load(path, kind)


def load_nn1():
    """The trained, pruned NN1 shipped with the kit (``kit/data/nn1.npz``).

    Made by ``kit train nn1 --out kit/data/nn1.npz`` (seed 0).  The same
    object is returned at each call: do not fit it (copy it with
    ``load(path)`` to experiment).

    Examples
    --------
    >>> load_nn1().predict(np.zeros((1, 12))).tolist()
    [[False, False, False]]
    """
    return _load_shipped("nn1", NN1)


def load_nn2():
    """The trained NN2 shipped with the kit (``kit/data/nn2.npz``).

    Made by ``kit train nn2 --out kit/data/nn2.npz`` (seed 0).  The same
    object is returned at each call.

    Examples
    --------
    >>> load_nn2().predict([-0.9, -0.45, -0.15, 0.15, 0.45, 0.9]).tolist()
    [-3, -2, -1, 1, 2, 3]
    """
    return _load_shipped("nn2", NN2)
