"""The networks' files: the ``.npz`` format, the shipped weights, training reports.

A saved network is an ``.npz`` file: the arrays ``W_hidden``, ``W_output``,
``loss_curve`` (and ``mask_hidden``, ``mask_output`` once pruned,
``classes`` for class labels) and ``meta``, a JSON text naming the class,
its hyper-parameters and how its last training stopped.  :class:`Saved` is
that content as plain data, checked when read; :meth:`kit.nets.Backprop.save`
and :func:`kit.nets.load` turn a network into it and back.  The kit ships
``kit/data/nn1.npz`` and ``kit/data/nn2.npz`` (made by ``kit train nn1`` and
``kit train nn2``), read through :func:`shipped`.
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
from typing import Any, Protocol, TypeVar

import numpy as np
import numpy.typing as npt

from kit.errors import KitError
from kit.nets.training import Bools, Floats

T = TypeVar("T")


@dataclass(frozen=True)
class Saved:
    """What a network's file holds.

    ``kind``: the class's name; ``params``: its hyper-parameters;
    ``W_hidden``, ``W_output``: the weights, the bias in the last column;
    ``masks``: the pruning masks of both layers or None; ``classes``: the
    class labels or None; ``loss_curve``, ``n_iter``, ``stop_reason``,
    ``n_updates``: how the training went.
    """

    kind: str
    params: dict[str, Any]
    W_hidden: Floats
    W_output: Floats
    loss_curve: list[float]
    masks: tuple[Bools, Bools] | None = None
    classes: npt.NDArray[Any] | None = None
    n_iter: int = 0
    stop_reason: str = ""
    n_updates: int = 0

    def write(self, path: str | PathLike[str]) -> Path:
        """Write the ``.npz`` file ``path``; KitError naming it if it cannot."""
        arrays: dict[str, npt.NDArray[Any]] = {
            "W_hidden": self.W_hidden,
            "W_output": self.W_output,
            "loss_curve": np.asarray(self.loss_curve, dtype=float),
        }
        if self.masks is not None:
            arrays["mask_hidden"], arrays["mask_output"] = self.masks
        if self.classes is not None:
            arrays["classes"] = self.classes
        meta = {
            "class": self.kind,
            "params": self.params,
            "n_iter": self.n_iter,
            "stop_reason": self.stop_reason,
            "n_updates": self.n_updates,
        }
        path = Path(path)
        try:
            with open(path, "wb") as f:
                # The keywords are array names, none of them savez's allow_pickle.
                np.savez(f, meta=np.array(json.dumps(meta)), **arrays)  # type: ignore[arg-type]
        except OSError as err:
            raise KitError(
                f"{path}: cannot write the network ({err.strerror})"
            ) from None
        return path

    @classmethod
    def read(cls, path: str | PathLike[str]) -> Saved:
        """Read a file written by :meth:`write`.

        Raises :class:`kit.errors.KitError` naming the file when it is missing,
        is not a saved network, or its parts do not fit together.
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
        try:
            saved = cls(
                kind=meta["class"],
                params=meta["params"],
                W_hidden=np.ascontiguousarray(arrays["W_hidden"], dtype=float),
                W_output=np.ascontiguousarray(arrays["W_output"], dtype=float),
                loss_curve=np.asarray(arrays["loss_curve"], dtype=float).tolist(),
                masks=_masks(
                    path, arrays.get("mask_hidden"), arrays.get("mask_output")
                ),
                classes=arrays.get("classes"),
                n_iter=int(meta["n_iter"]),
                stop_reason=str(meta["stop_reason"]),
                n_updates=int(meta["n_updates"]),
            )
        except KeyError as err:
            raise KitError(f"{path}: missing {err}") from None
        except (TypeError, ValueError) as err:
            raise KitError(f"{path}: not a saved kit network ({err})") from None
        saved._check(path)
        return saved

    def _check(self, path: Path) -> None:
        W1, W2 = self.W_hidden, self.W_output
        if not isinstance(self.kind, str) or not isinstance(self.params, dict):
            raise KitError(f"{path}: holds a {self.kind!r}, expected a kit network")
        if W1.ndim != 2 or W2.ndim != 2 or W2.shape[1] != W1.shape[0] + 1:
            raise KitError(f"{path}: the two layers' weights do not fit together")
        if self.masks is not None and (
            (self.masks[0].shape, self.masks[1].shape) != (W1.shape, W2.shape)
        ):
            raise KitError(f"{path}: the pruning masks do not fit the weights")
        if self.classes is not None and self.classes.shape != (W2.shape[0],):
            raise KitError(
                f"{path}: {self.classes.size} classes for {W2.shape[0]} outputs"
            )


def _masks(
    path: Path, m1: npt.NDArray[Any] | None, m2: npt.NDArray[Any] | None
) -> tuple[Bools, Bools] | None:
    if m1 is None and m2 is None:
        return None
    if m1 is None or m2 is None:
        raise KitError(f"{path}: holds one pruning mask, not both layers'")
    return m1.astype(bool), m2.astype(bool)


def shipped(name: str, load: Callable[[Path], T]) -> Callable[[], T]:
    """A loader of the network ``kit/data/<name>.npz``, read by ``load``.

    The loader reads the file once and returns the same object at each call.
    """

    @cache
    def loader() -> T:
        data = resources.files("kit").joinpath("data", f"{name}.npz")
        with resources.as_file(data) as path:
            return load(path)

    return loader


class Trained(Protocol):
    """What :meth:`TrainingReport.of` reads of a trained network."""

    loss_curve_: list[float]
    stop_reason_: str

    @property
    def architecture(self) -> tuple[int, int, int]: ...

    @property
    def n_weights(self) -> int: ...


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
        net: Trained,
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
