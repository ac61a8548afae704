"""The world: rooms the simulated sonar echoes from.

A world answers one question for the rig: *given the sensor's pose and the beam's
bearing and tilt, what range does the sensor read, if any?*  The paper's rooms
are smooth-walled ("specular") and its maps show what that costs: a surface
tilted to the beam returns no echo, or an obstacle looks smaller than it is
(Achour et al., sec. 3-3 and sec. 8).  :class:`PolygonWorld` models exactly
that; a user can plug in any class that follows the :class:`World` protocol,
by name from :data:`WORLDS` or by a dotted path ``package.module:Class``
(:func:`make_world`).

The package: :mod:`kit.world.shapes` (the protocol, materials, obstacles,
:func:`rect`, :func:`circle`), :mod:`kit.world.cast` (the one ray caster),
:mod:`kit.world.echo` (dropout, corner reflectors, the counter),
:mod:`kit.world.piston` (the piston pattern), :mod:`kit.world.polygon`
(:class:`PolygonWorld`), :mod:`kit.world.build` (a room's surfaces) and
:mod:`kit.world.registry` (:data:`WORLDS`, :func:`make_world`).

Conventions: metres and radians; the room's lower-left corner is the origin;
bearings are counter-clockwise from +x; the tilt is the beam's elevation above
the horizontal (motor M1).

The echo model of :meth:`PolygonWorld.echo`
--------------------------------------------
1. **A fan of rays.**  ``sensor.rays`` rays are cast across ``sensor.fov``
   (default 25 deg total, the paper's "approximate total range of view of 20 deg
   to 25 deg", sec. 3-3), evenly spaced, centred on the bearing.  Each ray
   leaves the sensor at ``sensor.height`` (one metre, sec. 3-3) with the
   beam's tilt.
2. **Nearest surface.**  Each ray stops at the first surface it meets.  A
   surface is met only where the ray's height ``z = sensor.height + t tan(tilt)``
   lies between the floor and the surface's top: an object lower than the beam
   at its distance is passed over (walls are as tall as the room).  Only a
   surface's front (its free side) is met.  A tilted ray can also end on the
   floor, the ceiling or the top of an obstacle lower than the sensor
   (horizontal surfaces: incidence ``90 deg - |tilt|``; floor and ceiling of
   the walls' material).  A ray that meets nothing is lost.
3. **Specular dropout.**  The ray returns only if its incidence angle to the
   surface normal (in 3-D, so tilting the beam adds to it) is below the
   surface material's critical angle (``smooth`` 22.5 deg, the value Webots
   uses for its sonar; ``rough`` 90 deg, echoes at any incidence).
4. **Corner reflectors.**  A concave corner (two surfaces meeting at less than
   180 deg seen from the free space: room corners, a box against a wall, the
   inner corner of an L) sends the sound back at any horizontal incidence.  A
   ray whose surface ends at a concave corner returns from that corner when
   the corner lies within half a ray spacing of the ray's direction (the
   corner is in that ray's share of the beam) or the ray lands within one
   wavelength of it (``c / frequency``, 8.6 mm at 40 kHz, the transducers'
   resonance, sec. 3-1); it returns at the corner's distance.  A corner is as
   tall as the lower of its two surfaces and, like them, is met only where
   the beam's height is on it.  A tilted beam is sent back tilted the other
   way, so the corner returns only while ``|tilt|`` is below its material's
   critical angle.
5. **The echo** is the nearest returning ray; its range is along the beam
   (the horizontal distance over ``cos(tilt)``).
6. **Noise, counter, limits.**  Gaussian range noise of standard deviation
   ``sensor.noise`` (1 cm: two readings of one target differ by less than 5 cm,
   sec. 3-3); then the counter of eqs. (1)-(3) quantises the range
   (:meth:`Sensor.quantise`, ``range_of(counts(r))``, the speed of sound from
   ``sensor.temperature``); readings below ``sensor.range_min`` (9.45 mm) or
   above ``sensor.range_max`` (8 m) are rejected (sec. 3-2).
7. **Misreadings.**  With probability ``sensor.misread`` (default 0) a reading
   is replaced by a uniform random range in ``[range_min, range_max]``.
8. **Piston pattern** (``sensor.pattern == "piston"``, the advanced lesson):
   each ray is kept with the far-field directivity of a circular piston,
   ``D(theta) = (2 J1(x) / x)^2``, ``x = ka sin(theta)``, where ``ka`` puts the
   first null of the main lobe at the fan's edge, ``fov / 2``.

``rng=None`` draws nothing: no noise, no misreading, and the piston keeps the
rays of its half-power beam (``D >= 1/2``); the echo is then deterministic.
With a :class:`numpy.random.Generator`, noise and misreadings are drawn from it
and the piston keeps each ray with probability ``D``.
"""

from __future__ import annotations

from kit.world.cast import cast_rays
from kit.world.piston import piston_directivity
from kit.world.polygon import PolygonWorld
from kit.world.registry import WORLDS, make_world
from kit.world.shapes import MATERIALS, Material, Obstacle, World, circle, rect

__all__ = [
    "World",
    "Material",
    "Obstacle",
    "MATERIALS",
    "rect",
    "circle",
    "cast_rays",
    "piston_directivity",
    "PolygonWorld",
    "WORLDS",
    "make_world",
]
