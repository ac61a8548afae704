"""Back-propagation on plain NumPy arrays: the units, one step, the fast loop.

What :class:`kit.nets.Backprop` computes, written as functions of its weight
arrays so that they can be read (and tested) apart from the estimator:
the logistic unit (:func:`sigmoid`), the weight-elimination penalty
(:func:`weight_elimination`, the paper's ref. [18]), one learning step
written plainly with :mod:`kit.equations` (:func:`plain_step`), the same
steps for whole epochs with no allocation per pattern (:func:`run_epochs`),
the packed forward pass of the predictions (:func:`pack`,
:func:`tanh_outputs`) and pruning (:func:`prune_weights`).

Conventions.  A layer's weights are one array ``W`` of shape (J, I + 1): row j
holds the weights w_ji of neurone j from its I inputs, and the last column is
its bias (a weight from a constant input 1; it is not counted in I, neither
penalised nor pruned).  The local gradient of an output neurone is
delta_j = (d_j - y_j) y_j (1 - y_j), so eq. (10) descends E(n).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from kit import equations as eq

#: A float array (weights, patterns, outputs).
Floats: TypeAlias = npt.NDArray[np.float64]
#: A boolean array (pruning masks, predicted flags).
Bools: TypeAlias = npt.NDArray[np.bool_]
#: A seed or a generator, as :func:`generator` takes.
Seed: TypeAlias = int | np.integer[Any] | np.random.Generator
#: What :func:`pack` returns: A1, c1, A2, c2.
Packed: TypeAlias = tuple[Floats, Floats, Floats, Floats]


# --- Units and the complexity penalty -------------------------------------------


def sigmoid(z: npt.ArrayLike) -> float | Floats:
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
    result: float | Floats = eq._result(0.5 + 0.5 * np.tanh(0.5 * z))
    return result


def weight_elimination(w: npt.ArrayLike, w0: float = 1.0) -> tuple[float, Floats]:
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


def generator(random_state: Seed) -> np.random.Generator:
    """``random_state`` as a NumPy generator: a seed makes a new one."""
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


# --- One step of sec. 5-1 ---------------------------------------------------------


@dataclass(frozen=True)
class StepRule:
    """The settings of one learning step (eqs. (10)-(12) and the penalty).

    ``eta_hidden``, ``eta_output``: learning rates of the two layers; ``lam``:
    momentum constant lambda; ``e0``: E0, a pattern with E(n) < E0 is
    skipped; ``alpha``, ``w0``: strength and weight scale of the
    weight-elimination penalty (``alpha`` 0: none); ``masks``: the pruning
    masks of the two layers (weights kept at 0 where False), or None.
    """

    eta_hidden: float
    eta_output: float
    lam: float
    e0: float
    alpha: float
    w0: float
    masks: tuple[Bools, Bools] | None = None


def plain_step(
    W1: Floats,
    W2: Floats,
    x: Floats,
    d: Floats,
    dw_prev: tuple[Floats, Floats],
    rule: StepRule,
) -> tuple[float, tuple[Floats, Floats], tuple[Floats, Floats]]:
    """Steps 1-2 of sec. 5-1 on one pattern, written plainly.

    With :func:`kit.equations.error_energy` (eq. (12)),
    :func:`kit.equations.momentum_step` (eq. (10)) and
    :func:`kit.equations.apply_step` (eq. (11)).  :func:`run_epochs` does the
    same arithmetic in place; the two are kept side by side on purpose (this
    one to be read, that one to be fast) and the tests check that they agree.

    Returns
    -------
    E : float
        E(n) before the step.
    W : (array, array)
        The new weights of the hidden and output layers (``W1``, ``W2``
        themselves when the pattern is skipped because E(n) < E0).
    dw : (array, array)
        Delta w(t+1) of the two layers (``dw_prev`` when skipped).
    """
    xb = np.append(x, 1.0)
    h = sigmoid(W1 @ xb)
    hb = np.append(h, 1.0)
    y = sigmoid(W2 @ hb)
    E = float(eq.error_energy(y, d))
    if E < rule.e0:
        return E, (W1, W2), dw_prev
    delta_o = (d - y) * y * (1.0 - y)
    delta_h = h * (1.0 - h) * (W2[:, :-1].T @ delta_o)
    dw1 = eq.momentum_step(dw_prev[0], rule.eta_hidden, delta_h, xb, rule.lam)
    dw2 = eq.momentum_step(dw_prev[1], rule.eta_output, delta_o, hb, rule.lam)
    if rule.alpha:
        dw1[:, :-1] -= (
            rule.eta_hidden * rule.alpha * weight_elimination(W1[:, :-1], rule.w0)[1]
        )
        dw2[:, :-1] -= (
            rule.eta_output * rule.alpha * weight_elimination(W2[:, :-1], rule.w0)[1]
        )
    if rule.masks is not None:
        dw1 = dw1 * rule.masks[0]
        dw2 = dw2 * rule.masks[1]
    return E, (eq.apply_step(W1, dw1), eq.apply_step(W2, dw2)), (dw1, dw2)


# --- Whole epochs, fast -------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What :func:`run_epochs` did: epochs run, why it stopped, weight updates."""

    epochs: int
    stop_reason: str
    n_updates: int


def run_epochs(
    W1: Floats,
    W2: Floats,
    X: Floats,
    D: Floats,
    rng: np.random.Generator,
    rule: StepRule,
    eg0: float,
    max_epochs: int,
    loss_curve: list[float],
    verbose: int = 0,
) -> Outcome:
    """The epochs of sec. 5-1, in place on ``W1`` and ``W2``.

    Each epoch presents the patterns ``X`` (n, I) with desired outputs ``D``
    (n, outputs) in a new random order and does :func:`plain_step`'s
    arithmetic (eqs. (10)-(12)) with preallocated arrays, no allocation per
    pattern; then appends E_G (:func:`kit.equations.global_error`) to
    ``loss_curve`` and stops if E_G < ``eg0`` (step 3), if no pattern was
    updated, or after ``max_epochs``.  With ``verbose`` > 0 it prints a
    progress line every ``verbose`` epochs.
    """
    H, I1 = W1.shape
    n_out = W2.shape[0]
    eta_h, eta_o, lam = rule.eta_hidden, rule.eta_output, rule.lam
    e0, alpha, w0 = rule.e0, rule.alpha, rule.w0
    m1, m2 = rule.masks if rule.masks is not None else (None, None)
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
    start = time.perf_counter()
    n_updates = 0
    stop = f"max_epochs ({max_epochs}) reached"
    epoch = 0
    for epoch in range(1, max_epochs + 1):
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
                _penalty_grad(W2h, w0, p2)
                mul(p2, eta_o * alpha, out=p2)
                sub(dW2h, p2, out=dW2h)
                _penalty_grad(W1w, w0, p1)
                mul(p1, eta_h * alpha, out=p1)
                sub(dW1w, p1, out=dW1w)
            if m1 is not None and m2 is not None:
                mul(dW1, m1, out=dW1)
                mul(dW2, m2, out=dW2)
            # Eq. (11): w = w + dW.
            add(W2, dW2, out=W2)
            add(W1, dW1, out=W1)
        n_updates += updates
        eg = eq.global_error(energies)
        loss_curve.append(eg)
        if verbose and (epoch % verbose == 0 or epoch == 1):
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
    if verbose:
        print(
            f"stopped after {epoch} epochs: {stop} "
            f"(E_G {loss_curve[-1]:.6f}, EG0 {eg0})",
            flush=True,
        )
    return Outcome(epoch, stop, n_updates)


def _penalty_grad(w: Floats, w0: float, out: Floats) -> None:
    # weight_elimination's gradient 2 (w/w0^2) / (1 + (w/w0)^2)^2, written
    # into ``out`` without allocating (the loop above calls it per pattern).
    np.multiply(w, 1.0 / w0, out=out)
    np.multiply(out, out, out=out)
    np.add(out, 1.0, out=out)
    np.multiply(out, out, out=out)
    np.divide(w, out, out=out)
    np.multiply(out, 2.0 / (w0 * w0), out=out)


# --- Predictions and pruning --------------------------------------------------------


def pack(W1: Floats, W2: Floats) -> Packed:
    """The weights rearranged so that y = (1 + tanh(tanh(X A1 + c1) A2 + c2))/2.

    With phi(z) = (1 + tanh(z/2))/2 the halves fold into the weights, so a
    prediction is two products, two additions and two tanh (the simulator
    calls NN1 once per robot position).
    """
    A2 = 0.25 * W2[:, :-1].T
    c2 = 0.5 * W2[:, -1] + A2.sum(axis=0)
    A1 = np.ascontiguousarray(0.5 * W1[:, :-1].T)
    return A1, 0.5 * W1[:, -1], np.ascontiguousarray(A2), c2


def tanh_outputs(packed: Packed, X: Floats) -> Floats:
    """tanh(z/2) of the output neurones for patterns X (n, I): y = (1 + t)/2."""
    A1, c1, A2, c2 = packed
    t = X @ A1
    t += c1
    np.tanh(t, out=t)
    t = t @ A2
    t += c2
    return np.tanh(t, out=t)


def prune_weights(
    W1: Floats,
    W2: Floats,
    masks: tuple[Bools, Bools] | None,
    threshold: float,
) -> tuple[tuple[Floats, Floats], tuple[Bools, Bools]]:
    """The weights and masks left once the weights below ``threshold`` are removed.

    Weights (not biases) with |w| < ``threshold``, or already masked out, are
    set to 0.  A hidden neurone with no input weight left puts out the
    constant phi(bias): it is removed and its contribution added to the
    output biases, so the outputs do not change.  A hidden neurone with no
    output weight left is removed.  Returns new arrays, C-contiguous:
    ``(W1, W2), (mask1, mask2)``.
    """
    W1, W2 = W1.copy(), W2.copy()
    m1 = np.abs(W1) >= threshold
    m2 = np.abs(W2) >= threshold
    if masks is not None:
        m1 &= masks[0]
        m2 &= masks[1]
    m1[:, -1] = m2[:, -1] = True
    W1 *= m1
    W2 *= m2
    no_input = ~m1[:, :-1].any(axis=1)
    no_output = ~m2[:, :-1].any(axis=0)
    # A neurone without inputs is a constant: fold it into the output biases.
    W2[:, -1] += W2[:, :-1][:, no_input] @ sigmoid(W1[no_input, -1])
    keep = ~(no_input | no_output)
    cols = np.append(keep, True)
    c = np.ascontiguousarray
    return (c(W1[keep]), c(W2[:, cols])), (c(m1[keep]), c(m2[:, cols]))
