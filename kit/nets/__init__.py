"""The paper's two neural networks, NN1 (navigation) and NN2 (map classes).

Sec. 5 of Achour, Toumi and M'sirdi builds two small feed-forward classifiers
of logistic units, trained by back-propagation with momentum (eqs 10-11) in
stochastic mode, with the learning rate eta = K/I of sec. 5-1 and the two stop
rules E(n) < E0 (skip the pattern) and E_G < EG0 (stop).  This package builds
them in plain NumPy on :mod:`kit.equations`:

* :class:`Backprop` (:mod:`kit.nets.backprop`), one hidden layer, with the
  scikit-learn estimator contract (``fit``, ``predict``, ``predict_proba``,
  ``decision_function``, ``score``, ``get_params``, ``set_params``) and
  weight-elimination pruning (:meth:`Backprop.prune`, the paper's ref. [18]);
  its arithmetic on plain arrays (:func:`sigmoid`, :func:`weight_elimination`,
  one step, the fast training loop) is :mod:`kit.nets.training`;
* :class:`NN1` (12 arc cells in, obstructed ahead / left / right out) and its
  training set :func:`table1`, with :func:`choose_direction`
  (:mod:`kit.nets.nn1`);
* :class:`NN2` (one certainty value in, one of six classes out), its training
  set :func:`nn2_training_set` and its 39 check patterns
  :func:`boundary_patterns` (:mod:`kit.nets.nn2`);
* :func:`load_nn1`, :func:`load_nn2`: the trained networks shipped in
  ``kit/data/`` (made by ``kit train nn1`` and ``kit train nn2``), and
  :func:`load` for any saved one (the format: :mod:`kit.nets.weights`).
"""

from __future__ import annotations

from kit.equations import classify  # kit.nets.classify: an old alias, kept
from kit.nets.backprop import Backprop, load
from kit.nets.nn1 import (
    DIRECTIONS,
    NN1,
    NN1_RECIPE,
    choose_direction,
    load_nn1,
    nn1_check,
    nn1_patterns,
    table1,
    train_nn1,
)
from kit.nets.nn2 import (
    NN2,
    NN2_BOUNDS,
    NN2_CLASSES,
    NN2_INTERVALS,
    NN2_RECIPE,
    boundary_patterns,
    load_nn2,
    nn2_agreement,
    nn2_training_set,
    train_nn2,
)
from kit.nets.training import sigmoid, weight_elimination
from kit.nets.weights import TrainingReport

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
    "nn1_check",
    "choose_direction",
    "classify",
    "DIRECTIONS",
    "NN1_RECIPE",
    "NN2_RECIPE",
    "NN2_BOUNDS",
    "NN2_CLASSES",
    "NN2_INTERVALS",
    "train_nn1",
    "train_nn2",
    "TrainingReport",
    "load_nn1",
    "load_nn2",
    "load",
]
