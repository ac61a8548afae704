"""What :class:`kit.nets.Backprop` is given: its hyper-parameters and data.

The defaults shared by NN1 and NN2 (NN1's hidden layer before pruning, the
epochs; the paper's K and lambda are :mod:`kit.learning`'s), the keyword
parameters as a typed dict, the scikit-learn contract on them
(:class:`Estimator`), and the checks of the hyper-parameters, the patterns X
and the desired outputs y, each raising ValueError with what was expected.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any, Self, TypedDict

import numpy as np
import numpy.typing as npt

from kit.nets.training import Floats, Seed, generator

#: Hidden neurones of the paper's NN1 before pruning (sec. 5-1), the default.
N_HIDDEN = 12
#: Epochs after which training stops in any case, by default.
MAX_EPOCHS = 2000


class Hyperparameters(TypedDict, total=False):
    """:class:`kit.nets.Backprop`'s keyword parameters after ``eta_output``.

    For subclasses that change the defaults of the first three and pass the
    others on (``**params: Unpack[Hyperparameters]``).
    """

    k: float
    lam: float
    e0: float
    eg0: float
    max_epochs: int
    alpha: float
    w0: float
    init_range: float
    warm_start: bool
    verbose: int
    random_state: Seed


class Estimator:
    """The scikit-learn contract on the hyper-parameters of ``__init__``.

    ``get_params``, ``set_params`` and a ``repr`` that names the parameters
    set to other than their defaults.  A subclass's ``__init__`` may set
    other defaults for some parameters and pass the others on
    (``**params``): the parameters are those named by the ``__init__`` of
    every class of the MRO, each default the most derived one.
    """

    @classmethod
    def _signature(cls) -> dict[str, Any]:
        """Each parameter's default (``inspect.Parameter.empty`` if none)."""
        out: dict[str, Any] = {}
        for c in reversed(cls.__mro__):
            if issubclass(c, Estimator) and "__init__" in vars(c):
                for p in inspect.signature(c.__init__).parameters.values():
                    if p.name != "self" and p.kind != p.VAR_KEYWORD:
                        out[p.name] = p.default
        return out

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyper-parameters, as given to ``__init__`` (scikit-learn contract)."""
        return {name: getattr(self, name) for name in sorted(self._signature())}

    def set_params(self, **params: Any) -> Self:
        """Set hyper-parameters by name; returns self (scikit-learn contract)."""
        valid = sorted(self._signature())
        for name, value in params.items():
            if name not in valid:
                raise ValueError(
                    f"{type(self).__name__} has no parameter {name!r}; "
                    f"expected one of {', '.join(valid)}"
                )
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        default = self._signature()
        args = [
            f"{k}={v!r}"
            for k, v in self.get_params().items()
            if not (isinstance(v, int | float | bool | None) and v == default[k])
        ]
        return f"{type(self).__name__}({', '.join(args)})"


def check_hyperparameters(params: Mapping[str, Any]) -> None:
    """ValueError unless ``params`` (:meth:`kit.nets.Backprop.get_params`) are valid."""

    def number(
        name: str,
        low: float,
        high: float = np.inf,
        low_open: bool = False,
        high_open: bool = False,
    ) -> None:
        v = params[name]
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

    # verbose is an epoch count too: 0.5 would mean "every 0 epochs".
    for name, least in (("n_hidden", 1), ("max_epochs", 1), ("verbose", 0)):
        n = params[name]
        if not (
            isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= least
        ):
            raise ValueError(f"{name} must be an int >= {least}, got {n!r}")
    for name in ("eta_hidden", "eta_output"):
        if params[name] is not None:
            number(name, 0.0, low_open=True)
    number("k", 0.0, low_open=True)
    number("lam", 0.0, 1.0, high_open=True)
    number("e0", 0.0)
    number("eg0", 0.0)
    number("alpha", 0.0)
    number("w0", 0.0, low_open=True)
    number("init_range", 0.0, low_open=True)
    generator(params["random_state"])


def float_array(X: npt.ArrayLike, shape: str, name: str = "X") -> Floats:
    """``X`` as a float array, or ValueError naming the ``shape`` expected."""
    try:
        return np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, shape {shape}") from None


def desired_outputs(y: npt.ArrayLike, n: int) -> tuple[Floats, npt.NDArray[Any] | None]:
    """Desired outputs D (n, outputs) of ``y`` and its classes (None: a 0/1 matrix).

    ``y`` is either ``n`` class labels (one output per class, 1 for the
    pattern's class and 0 for the others) or an (n, outputs) array of 0/1.
    """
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


def with_overrides(
    recipe: Mapping[str, Any], overrides: Mapping[str, Any]
) -> dict[str, Any]:
    """``recipe`` with some entries replaced; ValueError for a name it lacks.

    A misspelt setting (``max_epoch=5``) would otherwise be ignored quietly.
    """
    unknown = sorted(set(overrides) - set(recipe))
    if unknown:
        raise ValueError(
            f"no recipe setting {', '.join(map(repr, unknown))}; "
            f"expected some of {', '.join(recipe)}"
        )
    return {**recipe, **overrides}
