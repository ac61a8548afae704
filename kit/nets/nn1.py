"""NN1, the navigation network (Achour et al., sec. 5-1, Fig 5, Table 1).

12 cone-arc cells in (ahead, left, right), 3 obstructed flags out: its
training patterns (:func:`table1`, :func:`nn1_patterns`), the network
(:class:`NN1`), the move it leads to (:func:`choose_direction`), how it is
trained (:data:`NN1_RECIPE`, :func:`train_nn1`, :func:`nn1_check`) and the
shipped one (:func:`load_nn1`).
"""

from __future__ import annotations

import time
from typing import Any, Self, overload

import numpy as np
import numpy.typing as npt

from kit.nets.backprop import Backprop, register
from kit.nets.params import MAX_EPOCHS, N_HIDDEN, float_array, with_overrides
from kit.nets.training import Bools, Floats, Seed, generator
from kit.nets.weights import TrainingReport, shipped

#: NN1's outputs, in the order of Table 1.
DIRECTIONS = ("ahead", "left", "right")

#: Cells of each cone's arc (Vector 1, 2, 3 of Table 1 hold four each).
ARC_CELLS = 4

#: Probability that a cell of an obstructed arc is 0 in the half-seen arcs
#: of :func:`nn1_patterns` (training and check).
PARTIAL = 0.5

#: Lower bound of P, copies of Table 1 and seed of :func:`nn1_check`'s patterns.
CHECK_P_LOW, CHECK_DRAWS, CHECK_SEED = 0.1, 2000, 1

Ints = npt.NDArray[np.int_]


def _flags(n_draws: int) -> Ints:
    """Table 1's targets: the 8 combinations (ahead, left, right), ``n_draws`` times.

    Pattern k is obstructed ahead if bit 2 of k is set, left if bit 1, right
    if bit 0.
    """
    k = np.tile(np.arange(8), n_draws)
    return np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], axis=1)


def table1(
    n_draws: int = 1,
    rng: Seed = 0,
    p_low: float = 0.0,
) -> tuple[Floats, Ints]:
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
    g = generator(rng)
    if not 0 <= p_low < 1:
        raise ValueError(f"p_low must be in [0, 1), got {p_low!r}")
    Y = _flags(n_draws)
    n = len(Y)
    # 1 - U[0, 1) is in (0, 1]: s in (p_low, 1] and P in (p_low, s].
    s = p_low + (1.0 - p_low) * (1.0 - g.random((n, 3, 1)))
    P = p_low + (s - p_low) * (1.0 - g.random((n, 3, ARC_CELLS)))
    X = P.reshape(-1, 3 * ARC_CELLS) * np.repeat(Y, ARC_CELLS, axis=1)
    return X, Y


def nn1_patterns(
    n_draws: int = 1,
    rng: Seed = 0,
    p_low: float = 0.0,
    partial: float = PARTIAL,
) -> tuple[Floats, Ints]:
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
    X, Y
        As :func:`table1`.

    Examples
    --------
    >>> X, Y = nn1_patterns(50, rng=0)
    >>> e = X.reshape(-1, 3, 4)
    >>> bool(((e > 0).any(axis=2) == Y.astype(bool)).all()), bool((e == 0).any())
    (True, True)
    """
    if not 0 <= partial < 1:
        raise ValueError(f"partial must be in [0, 1), got {partial!r}")
    g = generator(rng)
    X, Y = table1(n_draws, g, p_low)
    n = len(Y)
    keep = g.random((n, 3, ARC_CELLS)) >= partial
    keep[np.arange(n)[:, None], np.arange(3), g.integers(0, ARC_CELLS, (n, 3))] = True
    return (X.reshape(-1, 3, ARC_CELLS) * keep).reshape(-1, 3 * ARC_CELLS), Y


@register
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

    def _check_X(self, X: npt.ArrayLike, n_features: int | None = None) -> Floats:
        # NN1 takes 12 certainty values, whatever n_features says.
        X = float_array(X, "(n, 12)")
        if X.ndim != 2 or X.shape[1] != 3 * ARC_CELLS or X.shape[0] == 0:
            raise ValueError(f"X must have shape (n, 12) (A, L, R arcs), got {X.shape}")
        if not np.all((X >= 0.0) & (X <= 1.0)):
            if np.isnan(X).any():
                raise ValueError("X must not contain NaN values")
            raise ValueError(
                "NN1's inputs are cone-arc certainty values in [0, 1] "
                "(0: no echo), got values outside"
            )
        return X

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> Self:
        """Train on X (n, 12) and y (n, 3) of 0/1 obstructed flags; returns self."""
        y = np.asarray(y)
        if y.ndim != 2 or y.shape[1:] != (3,):
            raise ValueError(f"y must have shape (n, 3) (A, L, R flags), got {y.shape}")
        return super().fit(X, y)

    def predict(self, X: npt.ArrayLike) -> Bools:
        """Obstructed ahead, left, right: X (n, 12) -> (n, 3) of bool."""
        flags: Bools = super().predict(X)
        return flags


@overload
def choose_direction(obstructed: tuple[bool, bool, bool]) -> str: ...
@overload
def choose_direction(obstructed: npt.ArrayLike) -> str | list[str]: ...
def choose_direction(obstructed: npt.ArrayLike) -> str | list[str]:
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


# --- Training and the shipped NN1 ---------------------------------------------------


#: Settings of NN1's training (seed aside), used by ``kit train nn1``.
NN1_RECIPE: dict[str, Any] = {
    "n_draws": 16,  # copies of Table 1 per epoch, each with its own P
    # P drawn in (0.05, 1]: an arc cell with an echo is never that uncertain,
    # and values nearer 0 cannot be told from "no echo"
    "p_low": 0.05,
    # and as many half-seen arcs (each cell of an obstructed arc 0 with
    # probability 1/2, one always kept): the map's arc cells give them
    "partial": PARTIAL,
    "n_hidden": N_HIDDEN,
    "alpha": 3e-3,  # weight-elimination strength while pruning
    "w0": 3.0,  # weight scale of the penalty
    "threshold": 0.1,  # prune |w| below this
    "eg0": 1e-4,  # EG0 of the penalised training
    "retrain_eg0": 1e-5,  # EG0 of the retraining after pruning
    "max_epochs": MAX_EPOCHS,
}


def _check_patterns(n_draws: int, rng: int) -> tuple[Floats, Ints]:
    """The patterns of :func:`nn1_check`."""
    X, Y = table1(n_draws, rng, p_low=CHECK_P_LOW)
    Xp, Yp = nn1_patterns(n_draws, rng + 1, p_low=CHECK_P_LOW)
    Y8 = _flags(1)
    X8 = np.repeat(Y8, ARC_CELLS, axis=1).astype(float)
    X = np.vstack([X, Xp, CHECK_P_LOW * X8, X8, np.zeros((1, 3 * ARC_CELLS))])
    Y = np.vstack([Y, Yp, Y8, Y8, np.zeros((1, 3), int)])
    return X, Y


def nn1_check(
    net: Backprop, n_draws: int = CHECK_DRAWS, rng: int = CHECK_SEED
) -> float:
    """NN1's accuracy on fresh Table 1 draws with every P in [0.1, 1].

    The patterns: ``n_draws`` copies of Table 1 with P in (0.1, 1]
    (:func:`table1` with ``p_low=0.1``), as many with half-seen arcs
    (:func:`nn1_patterns`, ``partial=0.5``), the 8 combinations with every P
    at exactly 0.1 (the hardest) and at 1, and the all-zero input; returns the
    fraction of them with all three flags right.
    """
    return net.score(*_check_patterns(n_draws, rng))


def train_nn1(
    seed: int = 0, verbose: int = 0, **recipe: Any
) -> tuple[NN1, TrainingReport]:
    """Train NN1 as the paper does: 12 hidden, weight elimination, prune, retrain.

    1. Train a 12-12-3 :class:`NN1` on :func:`table1` and as many
       half-seen arcs (:func:`nn1_patterns`) with the weight-elimination
       penalty (``alpha``, ``w0``).
    2. :meth:`Backprop.prune` the weights below ``threshold`` and the hidden
       neurones left without weights.
    3. Retrain without the penalty (``warm_start``), eta = K/I for the
       remaining sizes.

    ``recipe`` overrides entries of :data:`NN1_RECIPE` (ValueError for a name
    it lacks).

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
    r = with_overrides(NN1_RECIPE, recipe)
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
    check = _check_patterns(CHECK_DRAWS, CHECK_SEED)  # those of nn1_check
    stages = []
    net.fit(X, Y)
    stages.append(
        f"penalised training 12-{net.n_hidden_}-3: {net.n_iter_} epochs, "
        f"{net.stop_reason_}, check {100 * net.score(*check):.2f} %"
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
    report = TrainingReport.of(
        net,
        seed,
        start,
        accuracy={
            "Table 1 (training set)": net.score(X, Y),
            f"P in [{CHECK_P_LOW}, 1], half-seen arcs and all-zero "
            f"({len(check[1])} patterns)": net.score(*check),
        },
        stages=stages,
    )
    net.set_params(warm_start=False, verbose=0, random_state=seed)
    return net, report


_load_nn1 = shipped("nn1", NN1.load)


def load_nn1() -> NN1:
    """The trained, pruned NN1 shipped with the kit (``kit/data/nn1.npz``).

    Made by ``kit train nn1 --out kit/data/nn1.npz`` (seed 0).  The same
    object is returned at each call: do not fit it (copy it with
    ``load(path)`` to experiment).

    Examples
    --------
    >>> load_nn1().predict(np.zeros((1, 12))).tolist()
    [[False, False, False]]
    """
    return _load_nn1()
