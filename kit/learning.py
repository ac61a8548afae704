"""The back-propagation equations of sec. 5-1, one plain-NumPy function each.

Achour et al., "Building environment maps using neural networks", train NN1
and NN2 by back-propagation with momentum (eqs. 10-11) on the error energy of
eq. (12), with a learning rate K/I per neurone, until the global error of an
epoch falls below a threshold.  :mod:`kit.nets` trains with them; they are
also importable from :mod:`kit.equations`, beside the sensor and map equations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.params import Real
from kit.params import positive as _positive
from kit.params import result as _result

__all__ = [
    "K",
    "LAMBDA",
    "learning_rate",
    "error_energy",
    "global_error",
    "momentum_step",
    "apply_step",
]

#: K of the learning rate eta = K / I (sec. 5-1, after the paper's ref. [21]).
K = 2.0
#: The momentum constant lambda of eq. (10) (sec. 5-1).
LAMBDA = 0.8


def learning_rate(n_inputs: ArrayLike, k: ArrayLike = K) -> Real:
    """Learning rate of a neurone with ``n_inputs`` inputs.

    .. math:: \\eta = \\frac{K}{I}

    Achour et al., sec. 5-1 (after their ref. [21]).

    Parameters
    ----------
    n_inputs : int or array
        I, the number of inputs of the neurone (> 0).
    k : float
        K (the paper: 2).

    Returns
    -------
    eta : float or array

    Examples
    --------
    >>> round(learning_rate(12), 3), learning_rate(4)   # NN1's hidden, output
    (0.167, 0.5)
    """
    return _result(np.asarray(k, dtype=float) / _positive("n_inputs", n_inputs))


def error_energy(y: ArrayLike, d: ArrayLike) -> Real:
    """Instantaneous error energy of the output layer for one pattern.

    .. math:: E(n) = \\frac{1}{2} \\sum_j (y_j - d_j)^2

    Achour et al., eq. (12); summed over the last axis.

    Parameters
    ----------
    y, d : array
        Outputs and desired outputs, shape (..., n_outputs).

    Returns
    -------
    E : float or array

    Examples
    --------
    >>> round(error_energy([0.9, 0.1, 0.2], [1, 0, 0]), 6)
    0.03
    """
    e = np.asarray(y, dtype=float) - np.asarray(d, dtype=float)
    return _result(0.5 * np.sum(e * e, axis=-1))


def global_error(energies: ArrayLike) -> float:
    """Global error of an epoch: the mean of the patterns' error energies.

    .. math:: E_G = \\frac{1}{N} \\sum_{n=1}^{N} E(n)

    Achour et al., sec. 5-1, step 3 (N = 8 patterns for Table 1).

    Parameters
    ----------
    energies : array
        E(n) of each pattern of the epoch.

    Returns
    -------
    E_G : float

    Examples
    --------
    >>> global_error([0.1, 0.3])
    0.2
    """
    return float(np.mean(np.asarray(energies, dtype=float)))


def momentum_step(
    dw_prev: ArrayLike,
    eta: Real,
    delta: ArrayLike,
    y: ArrayLike,
    lam: float = LAMBDA,
) -> NDArray[np.float64]:
    """Weight change of a layer by back-propagation with momentum.

    .. math:: \\Delta w_{ji}(t+1) = \\eta\\, \\delta_j(t)\\, y_i(t)
              + \\lambda\\, \\Delta w_{ji}(t)

    Achour et al., eq. (10).

    Parameters
    ----------
    dw_prev : array, shape (J, I)
        The layer's previous weight change, Delta w(t).
    eta : float
        Learning rate of the layer.
    delta : array, shape (J,)
        Local gradients of the layer's J neurones.
    y : array, shape (I,)
        Input signals of the layer.
    lam : float
        Momentum constant lambda (the paper: 0.8).

    Returns
    -------
    dw : array, shape (J, I)

    Examples
    --------
    >>> momentum_step([[0.1, 0.0]], 0.5, [0.2], [1.0, 0.5]).round(6).tolist()
    [[0.18, 0.05]]
    """
    delta = np.asarray(delta, dtype=float)
    y = np.asarray(y, dtype=float)
    return eta * delta[..., :, None] * y[..., None, :] + lam * np.asarray(
        dw_prev, dtype=float
    )


def apply_step(w: ArrayLike, dw: ArrayLike) -> NDArray[np.float64]:
    """Apply a weight change.

    .. math:: w_{ji}(t+1) = w_{ji}(t) + \\Delta w_{ji}(t+1)

    Achour et al., eq. (11).

    Parameters
    ----------
    w, dw : array, shape (J, I)

    Returns
    -------
    w : array, shape (J, I)

    Examples
    --------
    >>> apply_step([[1.0, 2.0]], [[0.18, 0.05]]).tolist()
    [[1.18, 2.05]]
    """
    return np.asarray(w, dtype=float) + np.asarray(dw, dtype=float)
