"""The World protocol and the shapes a world is made of.

:class:`World` is what the rig, the ground truth and the figures need of a
world; :class:`Material`, :class:`Obstacle`, :func:`rect` and :func:`circle`
describe a room.  Metres and radians throughout.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.errors import KitError
from kit.scenario.fields import si_default

__all__ = ["World", "Material", "Obstacle", "MATERIALS", "rect", "circle"]


@runtime_checkable
class World(Protocol):
    """What the rig, the ground truth and the figures need of a world.

    All lengths in metres, angles in radians.
    """

    def echo(
        self,
        x: float,
        y: float,
        bearing: float,
        tilt: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> float | None:
        """Range read by a sensor at ``(x, y)`` aiming at ``bearing``; ``None``
        when no echo comes back."""

    def segments(self) -> np.ndarray:
        """Every surface as an ``(m, 2, 2)`` array of ``(a, b)`` segments,
        oriented with the free space on their left."""

    def solids(self) -> list[np.ndarray]:
        """``(n, 2)`` polygons whose inside no sensor sees."""

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the world."""


def _real(value: object) -> bool:
    """A real number (an int, float or NumPy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class Material:
    """A surface material.

    Attributes
    ----------
    name : str
    critical_angle : float, rad
        A ray returns from the surface only when its incidence angle to the
        normal is below this, in ``(0, pi/2]`` (``pi/2``: at any incidence).
    """

    name: str
    critical_angle: float

    def __post_init__(self) -> None:
        angle = self.critical_angle
        if not (_real(angle) and 0.0 < float(angle) <= math.pi / 2 + 1e-12):
            raise KitError(
                f"material {self.name!r}: critical_angle must be in (0, 90] deg, "
                f"got {angle!r} rad"
            )


#: Built-in materials: ``smooth`` (22.5 deg, the value Webots uses for its
#: sonar) and ``rough`` (90 deg: echoes at any incidence).
MATERIALS: dict[str, Material] = {
    "smooth": Material("smooth", math.radians(22.5)),
    "rough": Material("rough", math.pi / 2),
}


def as_polygon(points: ArrayLike, what: str) -> NDArray[np.float64]:
    """``points`` as a checked ``(n, 2)`` float polygon (``what`` names it)."""
    try:
        poly = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise KitError(f"{what}: a polygon must be a list of [x, y] points") from None
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise KitError(f"{what}: a polygon must be a list of [x, y] points")
    if len(poly) > 1 and np.all(poly[0] == poly[-1]):
        poly = poly[:-1]  # a closed ring: drop the repeated point
    if len(poly) < 3:
        raise KitError(f"{what}: a polygon needs at least 3 points, got {len(poly)}")
    if not np.all(np.isfinite(poly)):
        raise KitError(f"{what}: polygon coordinates must be finite numbers")
    if abs(signed_area(poly)) <= 0.0:
        raise KitError(f"{what}: the polygon has no area")
    return poly


def signed_area(poly: NDArray[np.float64]) -> float:
    """Area of ``poly``, positive when its corners run counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A solid obstacle standing on the floor.

    Attributes
    ----------
    polygon : (n, 2) array, m
        Its outline (either orientation; a repeated closing point is dropped).
        Build one with :func:`rect` or :func:`circle`, or give the corners.
    material : str or Material
        Name of a material of the world (default ``"smooth"``).
    height : float or None, m
        Height of its top; ``None`` (default) makes it as tall as the room.
    name : str
        Shown in error messages and figures.
    """

    polygon: NDArray[np.float64]
    material: str | Material = si_default("room.material")
    height: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        what = f"obstacle {self.name!r}" if self.name else "obstacle"
        object.__setattr__(self, "polygon", as_polygon(self.polygon, what))
        if self.height is not None and not (_real(self.height) and self.height > 0):
            raise KitError(f"{what}: height must be > 0 m, got {self.height!r}")


def rect(
    x: float, y: float, w: float, h: float, angle: float = 0.0
) -> NDArray[np.float64]:
    """Corners of a rectangle of ``w`` by ``h`` with its corner at ``(x, y)``.

    ``(x, y)`` is the rectangle's *first corner* (its lower-left corner before
    rotation) and the rectangle turns by ``angle`` about that corner, as
    :class:`matplotlib.patches.Rectangle` does.

    Parameters
    ----------
    x, y : float, m
        The corner the rectangle is anchored and rotated at.
    w, h : float, m
        Sides along the rotated x and y axes (> 0).
    angle : float, rad
        Rotation, counter-clockwise.

    Returns
    -------
    polygon : (4, 2) array, m
        Counter-clockwise corners, starting at ``(x, y)``.

    Examples
    --------
    >>> rect(1.0, 2.0, 3.0, 1.0).tolist()
    [[1.0, 2.0], [4.0, 2.0], [4.0, 3.0], [1.0, 3.0]]
    >>> import numpy as np
    >>> rect(0.0, 0.0, 2.0, 1.0, np.pi / 2).round(12).tolist()
    [[0.0, 0.0], [0.0, 2.0], [-1.0, 2.0], [-1.0, 0.0]]
    """
    if not (w > 0 and h > 0):
        raise KitError(f"rect: w and h must be > 0, got w={w!r}, h={h!r}")
    local = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]], dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y], dtype=float)


#: Sides of a circle's polygon (the table of fields' default).
_SIDES: int = si_default("room.obstacles[].circle.sides")


def circle(
    center: ArrayLike, radius: float, sides: int = _SIDES
) -> NDArray[np.float64]:
    """A regular polygon with ``sides`` corners on a circle.

    Parameters
    ----------
    center : (2,) float, m
    radius : float, m (> 0)
    sides : int (>= 3)
        24 (default) makes facets 15 deg apart, so that a 25 deg fan always
        meets a facet almost face on, as a round pillar would return.

    Returns
    -------
    polygon : (sides, 2) array, m
        Counter-clockwise, the first corner at angle 0.

    Examples
    --------
    >>> circle((1.0, 1.0), 2.0, sides=4).round(12).tolist()
    [[3.0, 1.0], [1.0, 3.0], [-1.0, 1.0], [1.0, -1.0]]
    """
    if not radius > 0:
        raise KitError(f"circle: radius must be > 0, got {radius!r}")
    if int(sides) != sides or sides < 3:
        raise KitError(f"circle: sides must be an integer >= 3, got {sides!r}")
    phi = np.linspace(0.0, 2.0 * np.pi, int(sides), endpoint=False)
    cx, cy = (float(v) for v in np.asarray(center, dtype=float).reshape(2))
    return np.column_stack([cx + radius * np.cos(phi), cy + radius * np.sin(phi)])
