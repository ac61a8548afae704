"""The back-propagation estimator: :class:`Backprop`, scikit-learn-like.

The object holds the hyper-parameters and the learned state and checks what
it is given; the arithmetic (the logistic units, one learning step, the fast
training loop, the packed predictions, pruning) is in
:mod:`kit.nets.training`, the file format in :mod:`kit.nets.weights`.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any, Self, TypeVar

import numpy as np
import numpy.typing as npt

from kit import equations as eq
from kit.errors import KitError
from kit.learning import LAMBDA, K
from kit.nets.params import (
    MAX_EPOCHS,
    N_HIDDEN,
    Estimator,
    check_hyperparameters,
    desired_outputs,
    float_array,
)
from kit.nets.training import (
    Bools,
    Floats,
    Packed,
    Seed,
    StepRule,
    generator,
    pack,
    plain_step,
    prune_weights,
    run_epochs,
    tanh_outputs,
)
from kit.nets.weights import Saved


class Backprop(Estimator):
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
    weight-elimination penalty (:func:`kit.nets.weight_elimination`, ref. [18]).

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

    # The learned state, set by fit (or load): absent before.
    W_hidden_: Floats
    W_output_: Floats
    mask_hidden_: Bools | None
    mask_output_: Bools | None
    classes_: npt.NDArray[Any] | None
    n_features_in_: int
    n_hidden_: int
    n_outputs_: int
    eta_hidden_: float
    eta_output_: float
    loss_curve_: list[float]
    n_iter_: int
    stop_reason_: str
    n_updates_: int
    _packed_cache: tuple[Floats, Floats, Packed] | None

    def __init__(
        self,
        n_hidden: int = N_HIDDEN,
        *,
        eta_hidden: float | None = None,
        eta_output: float | None = None,
        k: float = K,
        lam: float = LAMBDA,
        e0: float = 1e-4,
        eg0: float = 1e-3,
        max_epochs: int = MAX_EPOCHS,
        alpha: float = 0.0,
        w0: float = 1.0,
        init_range: float = 0.5,
        warm_start: bool = False,
        verbose: int = 0,
        random_state: Seed = 0,
    ) -> None:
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

    # -- validation ---------------------------------------------------------------

    def _check_params(self) -> None:
        check_hyperparameters(self.get_params())

    def _check_X(self, X: npt.ArrayLike, n_features: int | None = None) -> Floats:
        """X as a C-contiguous float (n, I) array; ValueError if it is not one.

        NN1 and NN2 check their own inputs (their widths are fixed).
        """
        expected = "(n, I)" if n_features is None else f"(n, {n_features})"
        X = float_array(X, expected)
        if X.ndim != 2 or X.shape[0] == 0:
            raise ValueError(f"X must have shape {expected}, got {X.shape}")
        if n_features is not None and X.shape[1] != n_features:
            raise ValueError(f"X must have shape {expected}, got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X must not contain NaN or infinite values")
        return np.ascontiguousarray(X)

    def _check_fitted(self) -> None:
        if getattr(self, "W_hidden_", None) is None:
            raise ValueError(
                f"this {type(self).__name__} is not fitted yet: call fit(X, y) first"
            )

    def _masks(self) -> tuple[Bools, Bools] | None:
        """The pruning masks of both layers, or None before pruning."""
        m1, m2 = self.mask_hidden_, self.mask_output_
        if m1 is None and m2 is None:
            return None
        if m1 is None or m2 is None:
            raise ValueError("mask_hidden_ and mask_output_ are set together")
        return m1, m2

    # -- training -------------------------------------------------------------------

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> Self:
        """Train on patterns X (n, I) with desired outputs y; returns self.

        Parameters
        ----------
        X : array, shape (n, I)
        y : array, shape (n,) of class labels, or (n, outputs) of 0/1
        """
        self._check_params()
        X = self._check_X(X)
        D, classes = desired_outputs(y, X.shape[0])
        n_in, n_out = X.shape[1], D.shape[1]
        rng = generator(self.random_state)
        warm = self.warm_start and getattr(self, "W_hidden_", None) is not None
        if warm:
            if (n_in, n_out) != (self.n_features_in_, self.n_outputs_):
                raise ValueError(
                    f"warm_start: X, y must have {self.n_features_in_} features "
                    f"and {self.n_outputs_} outputs, as the fitted network"
                )
            if self.classes_ is None and classes is not None:
                raise ValueError("warm_start: y must hold 0/1 desired outputs")
            if self.classes_ is not None and (
                classes is None or not np.array_equal(classes, self.classes_)
            ):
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
        self._packed_cache = None  # the weights change in place below
        done = run_epochs(
            self.W_hidden_,
            self.W_output_,
            X,
            D,
            rng,
            self._rule(),
            eg0=float(self.eg0),
            max_epochs=int(self.max_epochs),
            loss_curve=self.loss_curve_,
            verbose=int(self.verbose),
        )
        self._packed_cache = None
        self.n_iter_, self.stop_reason_ = done.epochs, done.stop_reason
        self.n_updates_ = done.n_updates
        return self

    def _set_rates(self) -> None:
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

    def _rule(self) -> StepRule:
        return StepRule(
            eta_hidden=self.eta_hidden_,
            eta_output=self.eta_output_,
            lam=float(self.lam),
            e0=float(self.e0),
            alpha=float(self.alpha),
            w0=float(self.w0),
            masks=self._masks(),
        )

    def update(
        self,
        x: npt.ArrayLike,
        d: npt.ArrayLike,
        dw_prev: tuple[Floats, Floats] | None = None,
    ) -> tuple[float, tuple[Floats, Floats]]:
        """One step of the learning algorithm on one pattern, written plainly.

        Steps 1-2 of sec. 5-1 with :func:`kit.equations.error_energy`,
        :func:`kit.equations.momentum_step` (eq. (10)) and
        :func:`kit.equations.apply_step` (eq. (11))
        (:func:`kit.nets.training.plain_step`).  It is the step the fast loop
        of :meth:`fit` does; it is here to be read and tested.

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
        xs = self._check_X(np.reshape(x, (1, -1)), self.n_features_in_)[0]
        W1, W2 = self.W_hidden_, self.W_output_
        if dw_prev is None:
            dw_prev = (np.zeros_like(W1), np.zeros_like(W2))
        E, (self.W_hidden_, self.W_output_), dw = plain_step(
            W1, W2, xs, np.asarray(d, dtype=float), dw_prev, self._rule()
        )
        return E, dw

    # -- prediction ---------------------------------------------------------------

    def _packed(self) -> Packed:
        """:func:`kit.nets.training.pack` of the weights, cached.

        Cached for the current weight arrays: :meth:`fit` (which changes them
        in place), :meth:`update` and :meth:`prune` renew it; assign new
        arrays rather than edit them.
        """
        W1, W2 = self.W_hidden_, self.W_output_
        cached = getattr(self, "_packed_cache", None)
        if cached is None or cached[0] is not W1 or cached[1] is not W2:
            cached = (W1, W2, pack(W1, W2))
            self._packed_cache = cached
        return cached[2]

    def decision_function(self, X: npt.ArrayLike) -> Floats:
        """The output neurones' signals y in (0, 1), shape (n, outputs)."""
        self._check_fitted()
        y = tanh_outputs(self._packed(), self._check_X(X, self.n_features_in_))
        y *= 0.5
        y += 0.5
        return y

    def predict_proba(self, X: npt.ArrayLike) -> Floats:
        """Output signals as probabilities, shape (n, outputs).

        With class labels the outputs are scaled to sum to 1 over the classes
        (in the order of ``classes_``); with a 0/1 matrix ``y`` each output is
        the probability of its own label, as :meth:`decision_function`.
        """
        y = self.decision_function(X)
        if self.classes_ is not None:
            y /= y.sum(axis=1, keepdims=True)
        return y

    def predict(self, X: npt.ArrayLike) -> npt.NDArray[Any]:
        """Predicted labels: the class of the largest output, or outputs > 0.5.

        Returns
        -------
        array, shape (n,) of class labels, or (n, outputs) of bool
        """
        self._check_fitted()
        t = tanh_outputs(self._packed(), self._check_X(X, self.n_features_in_))
        if self.classes_ is None:
            return t > 0.0  # y > 0.5
        labels: npt.NDArray[Any] = self.classes_[np.argmax(t, axis=1)]
        return labels

    def score(self, X: npt.ArrayLike, y: npt.ArrayLike) -> float:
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

    def prune(self, threshold: float = 0.1) -> Self:
        """Remove small weights and the hidden neurones left without weights.

        Weights (not biases) with |w| < threshold are set to 0 and kept at 0
        by later training (``mask_hidden_``, ``mask_output_``).  A hidden
        neurone with no input weight left puts out the constant
        phi(bias): it is removed and its contribution added to the output
        biases, so the outputs do not change.  A hidden neurone with no output
        weight left is removed (:func:`kit.nets.training.prune_weights`).  The
        paper prunes NN1 from 12 hidden neurones this way after training with
        the complexity penalty of ref. [18] (Achour et al., sec. 5-1).
        Retrain afterwards with ``warm_start=True``.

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
        (W1, W2), (m1, m2) = prune_weights(
            self.W_hidden_, self.W_output_, self._masks(), threshold
        )
        self.W_hidden_, self.W_output_ = W1, W2
        self.mask_hidden_, self.mask_output_ = m1, m2
        self.n_hidden_ = W1.shape[0]
        return self

    @property
    def architecture(self) -> tuple[int, int, int]:
        """(inputs, hidden, outputs) of the fitted network."""
        self._check_fitted()
        return (self.n_features_in_, self.n_hidden_, self.n_outputs_)

    @property
    def n_weights(self) -> int:
        """Weights left (biases not counted)."""
        self._check_fitted()
        masks = self._masks()
        if masks is None:
            return int(self.W_hidden_[:, :-1].size + self.W_output_[:, :-1].size)
        return int(masks[0][:, :-1].sum() + masks[1][:, :-1].sum())

    # -- files --------------------------------------------------------------------

    def save(self, path: str | PathLike[str]) -> Path:
        """Save hyper-parameters and learned state to an ``.npz`` file."""
        self._check_fitted()
        params = {
            k: v
            for k, v in self.get_params().items()
            if not isinstance(v, np.random.Generator)
        }
        return Saved(
            kind=type(self).__name__,
            params=params,
            W_hidden=self.W_hidden_,
            W_output=self.W_output_,
            loss_curve=self.loss_curve_,
            masks=self._masks(),
            classes=self.classes_,
            n_iter=int(getattr(self, "n_iter_", 0)),
            stop_reason=getattr(self, "stop_reason_", ""),
            n_updates=int(getattr(self, "n_updates_", 0)),
        ).write(path)

    @classmethod
    def load(cls, path: str | PathLike[str]) -> Self:
        """A network saved by :meth:`save` (of this class or a subclass of it)."""
        net = load(path, cls)
        assert isinstance(net, cls)  # load checked the class
        return net


#: The classes a file may hold, by name (:func:`register` adds them).
KINDS: dict[str, type[Backprop]] = {}

N = TypeVar("N", bound=Backprop)


def register(kind: type[N]) -> type[N]:
    """Class decorator: files may hold networks of class ``kind``."""
    KINDS[kind.__name__] = kind
    return kind


register(Backprop)


def load(path: str | PathLike[str], expected: type[Backprop] | None = None) -> Backprop:
    """Load a network saved by :meth:`Backprop.save`.

    Raises :class:`kit.errors.KitError` naming the file when it is missing or
    is not a saved network (of class ``expected`` if given).
    """
    saved = Saved.read(path)
    kind = KINDS.get(saved.kind)
    if kind is None or (expected is not None and not issubclass(kind, expected)):
        want = expected.__name__ if expected else "a kit network"
        raise KitError(f"{path}: holds a {saved.kind!r}, expected {want}")
    try:
        net = kind(**saved.params)
    except TypeError as err:
        raise KitError(f"{path}: bad hyper-parameters ({err})") from None
    net.W_hidden_, net.W_output_ = saved.W_hidden, saved.W_output
    net.mask_hidden_, net.mask_output_ = saved.masks or (None, None)
    net.classes_ = saved.classes
    net.loss_curve_ = saved.loss_curve
    net.n_features_in_ = saved.W_hidden.shape[1] - 1
    net.n_hidden_ = saved.W_hidden.shape[0]
    net.n_outputs_ = saved.W_output.shape[0]
    net.n_iter_, net.stop_reason_ = saved.n_iter, saved.stop_reason
    net.n_updates_ = saved.n_updates
    net._set_rates()
    return net
