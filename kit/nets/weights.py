"""The networks' files: saving, loading, the shipped weights, training reports.

A saved network is an ``.npz`` file: the arrays ``W_hidden``, ``W_output``,
``loss_curve`` (and ``mask_hidden``, ``mask_output`` once pruned,
``classes`` for class labels) and ``meta``, a JSON text naming the class,
its hyper-parameters and how its last training stopped.  The kit ships
``kit/data/nn1.npz`` and ``kit/data/nn2.npz`` (made by ``kit train nn1`` and
``kit train nn2``); :func:`kit.nets.load_nn1` and :func:`kit.nets.load_nn2`
load them through :func:`load_shipped`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from kit.errors import KitError

if TYPE_CHECKING:
    from kit.nets.backprop import Backprop

Net = TypeVar("Net", bound="Backprop")

#: The classes a file may hold, by name (filled by :func:`register`).
KINDS: dict[str, type[Backprop]] = {}


def register(kind: type[Net]) -> type[Net]:
    """Class decorator: files may hold networks of class ``kind``."""
    KINDS[kind.__name__] = kind
    return kind


def save(net: Backprop, path: str | PathLike[str]) -> Path:
    """Save ``net``'s hyper-parameters and learned state to an ``.npz`` file."""
    net._check_fitted()
    params = {
        k: v
        for k, v in net.get_params().items()
        if not isinstance(v, np.random.Generator)
    }
    arrays: dict[str, np.ndarray[Any, Any]] = {
        "W_hidden": net.W_hidden_,
        "W_output": net.W_output_,
        "loss_curve": np.asarray(net.loss_curve_, dtype=float),
    }
    if net.mask_hidden_ is not None and net.mask_output_ is not None:
        arrays["mask_hidden"] = net.mask_hidden_
        arrays["mask_output"] = net.mask_output_
    if net.classes_ is not None:
        arrays["classes"] = net.classes_
    meta = {
        "class": type(net).__name__,
        "params": params,
        "n_iter": int(getattr(net, "n_iter_", 0)),
        "stop_reason": getattr(net, "stop_reason_", ""),
        "n_updates": int(getattr(net, "n_updates_", 0)),
    }
    path = Path(path)
    try:
        with open(path, "wb") as f:
            # The keywords are array names, none of them savez's allow_pickle.
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)  # type: ignore[arg-type]
    except OSError as err:
        raise KitError(f"{path}: cannot write the network ({err.strerror})") from None
    return path


def load(path: str | PathLike[str], expected: type[Backprop] | None = None) -> Backprop:
    """Load a network saved by :meth:`kit.nets.Backprop.save`.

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
    if not isinstance(meta, dict):
        raise KitError(f"{path}: not a saved kit network (meta is not a mapping)")
    name = meta.get("class")
    kind = KINDS.get(name) if isinstance(name, str) else None
    if kind is None or (expected is not None and not issubclass(kind, expected)):
        want = expected.__name__ if expected else "a kit network"
        raise KitError(f"{path}: holds a {name!r}, expected {want}")
    try:
        net = kind(**meta["params"])
    except (KeyError, TypeError) as err:
        raise KitError(f"{path}: bad hyper-parameters ({err})") from None
    try:
        W1 = np.ascontiguousarray(arrays["W_hidden"], dtype=float)
        W2 = np.ascontiguousarray(arrays["W_output"], dtype=float)
        loss_curve = np.asarray(arrays["loss_curve"], dtype=float).tolist()
        n_iter, stop_reason = int(meta["n_iter"]), str(meta["stop_reason"])
        n_updates = int(meta["n_updates"])
    except KeyError as err:
        raise KitError(f"{path}: missing {err}") from None
    except (TypeError, ValueError) as err:
        raise KitError(f"{path}: not a saved kit network ({err})") from None
    masks = arrays.get("mask_hidden"), arrays.get("mask_output")
    classes = arrays.get("classes")
    if W1.ndim != 2 or W2.ndim != 2 or W2.shape[1] != W1.shape[0] + 1:
        raise KitError(f"{path}: the two layers' weights do not fit together")
    if (masks[0] is None) != (masks[1] is None):
        raise KitError(f"{path}: holds one pruning mask, not both layers'")
    if masks[0] is not None and masks[1] is not None:
        if (masks[0].shape, masks[1].shape) != (W1.shape, W2.shape):
            raise KitError(f"{path}: the pruning masks do not fit the weights")
        masks = masks[0].astype(bool), masks[1].astype(bool)
    if classes is not None and classes.shape != (W2.shape[0],):
        raise KitError(f"{path}: {classes.size} classes for {W2.shape[0]} outputs")
    net.W_hidden_, net.W_output_ = W1, W2
    net.mask_hidden_, net.mask_output_ = masks
    net.classes_ = classes
    net.loss_curve_ = loss_curve
    net.n_features_in_ = W1.shape[1] - 1
    net.n_hidden_ = W1.shape[0]
    net.n_outputs_ = W2.shape[0]
    net.n_iter_, net.stop_reason_, net.n_updates_ = n_iter, stop_reason, n_updates
    net._set_rates()
    return net


def shipped(name: str, kind: type[Net]) -> Callable[[], Net]:
    """A loader of the network ``kit/data/<name>.npz``, of class ``kind``.

    The loader reads the file once and returns the same object at each call.
    """

    @cache
    def loader() -> Net:
        with resources.as_file(
            resources.files("kit").joinpath("data", f"{name}.npz")
        ) as path:
            net = load(path, kind)
        assert isinstance(net, kind)  # load checked the class
        return net

    return loader


@dataclass
class TrainingReport:
    """What :func:`kit.nets.train_nn1` or :func:`kit.nets.train_nn2` did."""

    name: str
    seed: int
    architecture: tuple[int, int, int]
    n_weights: int
    epochs: int
    stop_reason: str
    seconds: float
    accuracy: dict[str, float] = field(default_factory=dict)
    stages: list[str] = field(default_factory=list)

    @classmethod
    def of(
        cls,
        net: Backprop,
        seed: int,
        started: float,
        accuracy: dict[str, float],
        stages: list[str] | None = None,
    ) -> TrainingReport:
        """The report on ``net``, trained from ``seed`` since ``started``.

        ``started`` is a :func:`time.perf_counter` reading; the epochs are
        those of ``net.loss_curve_`` (every stage's).
        """
        return cls(
            name=type(net).__name__,
            seed=seed,
            architecture=net.architecture,
            n_weights=net.n_weights,
            epochs=len(net.loss_curve_),
            stop_reason=net.stop_reason_,
            seconds=time.perf_counter() - started,
            accuracy=accuracy,
            stages=[] if stages is None else stages,
        )

    def lines(self) -> list[str]:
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
