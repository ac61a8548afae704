"""NN2, the map-class network (Achour et al., sec. 5-2, Fig 6, Table 3).

One certainty value in, one of six classes out: its training set
(:func:`nn2_training_set`), its 39 check patterns (:func:`boundary_patterns`),
how well it follows Table 3 (:func:`nn2_agreement`), the network
(:class:`NN2`), how it is trained (:data:`NN2_RECIPE`, :func:`train_nn2`)
and the shipped one (:func:`load_nn2`).
"""

from __future__ import annotations

import time
from typing import Any, Protocol, Self, Unpack

import numpy as np
import numpy.typing as npt

from kit import equations as eq
from kit.nets.backprop import Backprop, register
from kit.nets.params import Hyperparameters, float_array, with_overrides
from kit.nets.training import Floats, Seed, generator
from kit.nets.weights import TrainingReport, shipped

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

#: NN2's hidden neurones and learning rates eta_H, eta_O (sec. 5-2).
NN2_HIDDEN, NN2_ETA_HIDDEN, NN2_ETA_OUTPUT = 9, 0.22, 0.33

#: Values drawn in each class for NN2's training set.
N_PER_CLASS = 50

#: :func:`nn2_agreement` leaves out values closer than this to a class bound.
MARGIN = 0.02

Ints = npt.NDArray[np.int_]


class Classifier(Protocol):
    """Anything with a ``predict`` of certainty values (n, 1) -> classes (n,)."""

    def predict(self, X: Any, /) -> Any: ...


def nn2_training_set(
    n_per_class: int = N_PER_CLASS, rng: Seed = 0
) -> tuple[Floats, Ints]:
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
    >>> bool(np.all(c == np.asarray(eq.classify(v)))), sorted(set(c.tolist()))
    (True, [-3, -2, -1, 1, 2, 3])
    """
    g = generator(rng)
    v = np.concatenate(
        [g.uniform(lo, hi, n_per_class) for lo, hi in NN2_INTERVALS.values()]
    )
    v = v[v != 0.0]  # 0 is "unknown", not a class of NN2
    v = v[g.permutation(len(v))]
    return np.asarray(v, dtype=float), np.asarray(eq.classify(v))


def boundary_patterns(rng: Seed = 39) -> tuple[Floats, Ints]:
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
    g = generator(rng)
    near = [b + g.uniform(-0.05, 0.05, 7) for b in NN2_BOUNDS]
    v = np.concatenate([[b for b in NN2_BOUNDS if b != 0.0], *near])
    v[v == 0.0] = 1e-3
    v = v[g.permutation(len(v))]
    return np.asarray(v, dtype=float), np.asarray(eq.classify(v))


def nn2_agreement(net: Classifier, margin: float = MARGIN, n: int = 20001) -> float:
    """Fraction of values at least ``margin`` from a class bound that ``net``
    classifies as :func:`kit.equations.classify` does.

    The values are ``n`` evenly spaced in [-1, 1], minus those closer than
    ``margin`` to -0.6, -0.3, 0, 0.3 or 0.6, given to ``net.predict`` as an
    (n, 1) array (so any classifier of one feature will do, scikit-learn's
    too).

    Examples
    --------
    >>> round(nn2_agreement(load_nn2()), 2) >= 0.99
    True
    """
    v = np.linspace(-1.0, 1.0, n)
    v = v[np.min(np.abs(v[:, None] - np.array(NN2_BOUNDS)), axis=1) >= margin]
    return float(np.mean(net.predict(v[:, None]) == eq.classify(v)))


@register
class NN2(Backprop):
    """NN2, the map-class network: one certainty value in, one of six classes out.

    Input v in [-1, 1] (shape (n,) or (n, 1)); output the class of
    :func:`kit.equations.classify` (-3 highly empty ... +3 highly occupied),
    never 0: NN2 knows no "unknown" (v == 0 gets the class of its nearest
    neighbours).  The defaults are the paper's: 9 hidden neurones,
    eta_H = 0.22, eta_O = 0.33 (which do not follow eta = K/I; the kit keeps
    them), lambda = 0.8 (Achour et al., sec. 5-2, Fig 6, Table 3); the other
    parameters are :class:`Backprop`'s, with its defaults.
    """

    def __init__(
        self,
        n_hidden: int = NN2_HIDDEN,
        *,
        eta_hidden: float | None = NN2_ETA_HIDDEN,
        eta_output: float | None = NN2_ETA_OUTPUT,
        **params: Unpack[Hyperparameters],
    ) -> None:
        super().__init__(
            n_hidden, eta_hidden=eta_hidden, eta_output=eta_output, **params
        )

    def _check_X(self, X: npt.ArrayLike, n_features: int | None = None) -> Floats:
        # NN2 takes one certainty value per pattern, whatever n_features says.
        v = float_array(X, "(n,) or (n, 1)", "v")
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

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> Self:
        """Train on certainty values v (n,) and their classes (n,); returns self."""
        y = np.asarray(y)
        if y.ndim != 1:
            raise ValueError(f"y must have shape (n,) (class labels), got {y.shape}")
        return super().fit(X, y)


# --- Training and the shipped NN2 ---------------------------------------------------


#: Settings of NN2's training (seed aside), used by ``kit train nn2``.
NN2_RECIPE: dict[str, Any] = {
    "n_per_class": N_PER_CLASS,
    "eg0": 0.008,
    "max_epochs": 3000,
}


def train_nn2(
    seed: int = 0, verbose: int = 0, **recipe: Any
) -> tuple[NN2, TrainingReport]:
    """Train NN2 (1-9-6, eta_H 0.22, eta_O 0.33, lambda 0.8) on its six classes.

    ``recipe`` overrides entries of :data:`NN2_RECIPE` (ValueError for a name
    it lacks).

    Returns
    -------
    net : NN2
    report : TrainingReport
    """
    r = with_overrides(NN2_RECIPE, recipe)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    v, c = nn2_training_set(r["n_per_class"], rng)
    net = NN2(
        eg0=r["eg0"], max_epochs=r["max_epochs"], verbose=verbose, random_state=rng
    )
    net.fit(v, c)
    vb, cb = boundary_patterns()
    report = TrainingReport.of(
        net,
        seed,
        start,
        accuracy={
            "training set": net.score(v, c),
            f"values >= {MARGIN} from a class bound": nn2_agreement(net),
            "the 39 boundary patterns": net.score(vb, cb),
        },
    )
    net.set_params(verbose=0, random_state=seed)
    return net, report


_load_nn2 = shipped("nn2", NN2.load)


def load_nn2() -> NN2:
    """The trained NN2 shipped with the kit (``kit/data/nn2.npz``).

    Made by ``kit train nn2 --out kit/data/nn2.npz`` (seed 0).  The same
    object is returned at each call.

    Examples
    --------
    >>> load_nn2().predict([-0.9, -0.45, -0.15, 0.15, 0.45, 0.9]).tolist()
    [-3, -2, -1, 1, 2, 3]
    """
    return _load_nn2()
