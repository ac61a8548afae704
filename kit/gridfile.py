"""The occupancy grid's file: what :meth:`kit.grid.OccupancyGrid.save` writes.

One ``.npz`` (NumPy's zip of arrays, read without pickle) holds the layout's
version (``format``), the grid's size (``cols``, ``rows``, ``cell``), every
model parameter of :data:`MODEL` (``k_e``'s None saved as NaN) and the layers
``p``, ``state``, ``flips`` and, under the log-odds rule, ``l``.  Grids saved
before a parameter of :data:`OPTIONAL` or the ``flips`` layer existed lack
them; they are read with their defaults.  Every error names the file.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "g.npz")
>>> layers = {"p": np.full((2, 3), 0.5), "state": np.zeros((2, 3), np.int8)}
>>> model = dict.fromkeys(MODEL, 0.5) | {"k_e": None}
>>> write(path, (3, 2, 0.2), model, layers)
>>> size, back, arrays = read(path)
>>> size, back["k_e"], sorted(arrays)
((3, 2, 0.2), None, ['p', 'state'])
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kit.errors import KitError

__all__ = ["FORMAT", "MODEL", "OPTIONAL", "LAYERS", "write", "read"]

FORMAT = 1  # version of the .npz layout
#: The model parameters saved with a grid, in the order of the constructor.
MODEL = (
    "omega", "eps", "rmin", "rmax", "k", "update", "no_echo", "t_o", "t_e",
    "p_min", "p_max", "hysteresis", "free_footprint", "k_e",
)  # fmt: skip
#: Those read when present (grids saved before they existed lack them).
OPTIONAL = ("hysteresis", "free_footprint", "k_e")
#: The layers and their dtypes; ``flips`` and ``l`` may be absent.
LAYERS = {"p": np.float64, "state": np.int8, "l": np.float64, "flips": np.int32}

Path = str | os.PathLike[str]


def write(
    path: Path,
    size: tuple[int, int, float],
    model: dict[str, Any],
    layers: dict[str, NDArray[Any]],
) -> None:
    """Write a grid of ``size`` (cols, rows, cell) with ``model`` and ``layers``."""
    # None (k_e's default) is saved as NaN, which read gives back as None.
    # Any: np.savez's stub would take an array for its allow_pickle flag.
    fields: dict[str, Any] = {
        name: np.asarray(np.nan if value is None else value)
        for name, value in model.items()
    }
    fields.update(
        format=np.asarray(FORMAT),
        cols=np.asarray(size[0]),
        rows=np.asarray(size[1]),
        cell=np.asarray(size[2]),
        **layers,
    )
    try:
        with open(path, "wb") as f:
            np.savez(f, **fields)
    except OSError as err:
        raise KitError(f"{os.fspath(path)}: cannot write the grid ({err})") from err


def read(
    path: Path,
) -> tuple[tuple[int, int, float], dict[str, Any], dict[str, NDArray[Any]]]:
    """The size (cols, rows, cell), model and layers of a file :func:`write` wrote.

    Raises
    ------
    kit.errors.KitError
        If the file cannot be read or is not a grid; the message names it.
    """
    name = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError) as err:
        raise KitError(f"{name}: not a grid file ({err})") from err
    for key in ("format", "cols", "rows", "cell", "p", "state") + MODEL:
        if key not in fields and key not in OPTIONAL:
            raise KitError(f"{name}: not a grid file (no field '{key}')")
    if int(fields["format"]) != FORMAT:
        raise KitError(f"{name}: grid format {int(fields['format'])} unknown")
    model = {}
    for key in MODEL:
        if key in fields:
            value = fields[key].item()
            model[key] = None if key in OPTIONAL and value != value else value  # NaN
    size = (int(fields["cols"]), int(fields["rows"]), float(fields["cell"]))
    layers = {
        key: fields[key].astype(dtype) for key, dtype in LAYERS.items() if key in fields
    }
    return size, model, layers
