"""The registry of worlds a scenario can name, and :func:`make_world`."""

from __future__ import annotations

import importlib
from typing import Any

from kit.errors import KitError
from kit.world.polygon import PolygonWorld
from kit.world.shapes import World

__all__ = ["WORLDS", "make_world"]

#: The methods of the :class:`World` protocol.
_WORLD_METHODS = ("echo", "segments", "solids", "bounds")


#: Worlds a scenario can name (``world: polygon``).
WORLDS: dict[str, type] = {"polygon": PolygonWorld}


def make_world(name: str, **kwargs: Any) -> World:
    """Build a world by registry name or by dotted path ``package.module:Class``.

    Parameters
    ----------
    name : str
        A key of :data:`WORLDS` (``"polygon"``) or ``"package.module:Class"``.
    **kwargs
        Passed to the class: the keyword arguments of :class:`PolygonWorld`.

    Raises
    ------
    KitError
        When the name is unknown, the module cannot be imported, the class is
        missing, is not a :class:`World`, or cannot be built with ``kwargs``.

    Examples
    --------
    >>> w = make_world("polygon", boundary=[[0, 0], [4, 0], [4, 3], [0, 3]])
    >>> w.echo(1.0, 1.5, 0.0)
    3.0
    """
    cls = _world_class(name)
    try:
        world = cls(**kwargs)
    except KitError:
        raise
    except TypeError as err:
        raise KitError(f"world {name!r}: cannot be built: {err}") from None
    if not isinstance(world, World):
        raise KitError(
            f"world {name!r}: {cls.__name__} is not a World "
            f"(it needs {', '.join(_WORLD_METHODS[:-1])} and {_WORLD_METHODS[-1]})"
        )
    return world


def _world_class(name: object) -> type:
    if not isinstance(name, str):
        raise KitError(f"world: expected a name or package.module:Class, got {name!r}")
    if name in WORLDS:
        return WORLDS[name]
    if ":" not in name:
        known = ", ".join(sorted(WORLDS))
        raise KitError(
            f"world {name!r}: unknown world (known: {known}; or a dotted path "
            "package.module:Class)"
        )
    module_name, _, attr = name.partition(":")
    if not module_name or not attr:
        raise KitError(f"world {name!r}: expected package.module:Class")
    try:
        module = importlib.import_module(module_name)
    except Exception as err:  # noqa: BLE001 - any import failure is the user's
        raise KitError(
            f"world {name!r}: cannot import {module_name!r}: "
            f"{type(err).__name__}: {err}"
        ) from None
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise KitError(f"world {name!r}: {module_name!r} has no {attr!r}")
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise KitError(f"world {name!r}: {attr!r} is not a class")
    missing = [m for m in _WORLD_METHODS if not callable(getattr(obj, m, None))]
    if missing:
        raise KitError(
            f"world {name!r}: {attr!r} is not a World (missing {', '.join(missing)})"
        )
    return obj
