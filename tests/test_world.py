"""The world: geometry, the echo model and the ray caster."""

from __future__ import annotations

import math
import sys
import warnings
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from kit.errors import KitError
from kit.sensor import Sensor
from kit.world import (
    MATERIALS,
    WORLDS,
    Material,
    Obstacle,
    PolygonWorld,
    World,
    cast_rays,
    circle,
    make_world,
    piston_directivity,
    rect,
)

ROOM = [[0.0, 0.0], [20.0, 0.0], [20.0, 6.0], [0.0, 6.0]]
SENSOR = Sensor()
HALF = 0.5 * SENSOR.fov


def counter(r, sensor=SENSOR):
    """What the counter of eqs. (1)-(3) reads for a true range r."""
    return sensor.range_of(sensor.counts(r))


# --- analytic echo cases ------------------------------------------------------


def test_smooth_wall_at_normal_incidence_reads_its_range():
    world = PolygonWorld(ROOM)
    r = world.echo(16.544, 3.0, 0.0)  # the wall x = 20 is 3.456 m ahead
    assert r == pytest.approx(3.45, abs=1e-9)  # the counter counts whole cm
    assert r == counter(3.456)


def test_smooth_wall_at_45_degrees_without_corner_gives_no_echo():
    world = PolygonWorld(ROOM)
    # Aiming down at the wall y = 0: the rays meet it between 32.5 and 57.5 deg
    # of incidence, all above smooth's 22.5 deg, and no corner is in the beam.
    assert world.echo(10.0, 3.0, math.radians(-45)) is None


def test_the_same_wall_rough_returns_the_nearest_ray():
    world = PolygonWorld(ROOM, material="rough")
    # The nearest ray is the fan's edge, 45 + 12.5 deg below the horizontal.
    expected = 3.0 / math.sin(math.radians(45) + HALF)
    assert world.echo(10.0, 3.0, math.radians(-45)) == counter(expected)


def test_a_smooth_wall_returns_while_incidence_is_below_the_critical_angle():
    world = PolygonWorld(ROOM)
    # Bearing 30 deg off the normal of x = 20: the rays span 17.5-42.5 deg, the
    # 17.5-22.5 deg ones return; the nearest of them is the least inclined.
    r = world.echo(17.0, 1.0, math.radians(30))
    assert r == counter(3.0 / math.cos(math.radians(30) - HALF))
    # Turned 5.5 deg further, every ray is beyond 22.5 deg (and the corner
    # (20, 6) is still out of the beam).
    assert world.echo(17.0, 1.0, math.radians(35.5)) is None


def test_a_concave_room_corner_returns_at_any_incidence():
    world = PolygonWorld(ROOM)
    # Straight into the corner (20, 6) at 45 deg to both walls.
    r = world.echo(17.0, 3.0, math.radians(45))
    assert r == counter(math.hypot(3.0, 3.0))
    # Off the beam's axis, but inside the fan: still the corner's range.
    r = world.echo(17.0, 3.0, math.radians(45 - 8))
    assert r == counter(math.hypot(3.0, 3.0))


def test_a_corner_returns_only_within_the_rays_share_of_the_beam():
    # Glossy walls (10 deg) so that only the corner can return.
    world = PolygonWorld(ROOM, materials={"smooth": Material("smooth", 0.17)})
    spacing = SENSOR.fov / (SENSOR.rays - 1)
    corner = math.radians(45)  # the corner (20, 6) seen from (17, 3)
    # Each ray stands for the beam within half a spacing of it, so the fan
    # reaches half a spacing beyond its edge rays, and no further.
    inside = corner - HALF - 0.4 * spacing
    outside = corner - HALF - 0.7 * spacing
    assert world.echo(17.0, 3.0, inside) == counter(math.hypot(3.0, 3.0))
    assert world.echo(17.0, 3.0, outside) is None


def test_a_sensor_inside_a_solid_does_not_see_its_inside():
    box = Obstacle(rect(14.0, 2.0, 2.0, 2.0), material="rough")
    world = PolygonWorld(ROOM, [box])
    # Only the front faces of surfaces are met: out of the box, to the wall.
    assert world.echo(15.0, 3.0, 0.0) == counter(5.0)


def test_a_convex_corner_is_not_a_reflector():
    # A smooth square turned 45 deg points a corner at the sensor, filling the
    # whole beam; both faces are at 45 deg of incidence.
    box = Obstacle(circle((10.0, 3.0), 2.0, sides=4), name="diamond")
    world = PolygonWorld(ROOM, [box])
    assert world.echo(6.0, 3.0, 0.0) is None
    rough = PolygonWorld(ROOM, [replace(box, material="rough")])
    assert rough.echo(6.0, 3.0, 0.0) is not None


def test_a_box_against_the_wall_makes_concave_corners():
    box = Obstacle(rect(8.0, 0.0, 2.0, 1.0), name="box")
    world = PolygonWorld(ROOM, [box])
    corners = {tuple(c) for c in world.corners().tolist()}
    assert {(8.0, 0.0), (10.0, 0.0)} <= corners
    assert (8.0, 1.0) not in corners and (10.0, 1.0) not in corners  # convex
    assert len(corners) == 6  # with the room's four
    # Aim at the foot (8, 0) of the box's left face at 45 deg: it returns.
    assert world.echo(5.0, 3.0, math.radians(-45)) == counter(math.hypot(3, 3))


def test_the_inner_corner_of_an_l_returns():
    ell = [[8, 1], [12, 1], [12, 2], [9, 2], [9, 4], [8, 4]]
    world = PolygonWorld(ROOM, [Obstacle(ell, name="L")])
    corners = {tuple(c) for c in world.corners().tolist()}
    assert (9.0, 2.0) in corners  # the reflex vertex of the L
    assert (12.0, 1.0) not in corners
    assert world.echo(11.0, 4.0, math.radians(-135)) == counter(math.hypot(2, 2))


def test_a_box_lower_than_the_beam_is_not_seen():
    low = Obstacle(rect(16.0, 2.0, 1.0, 2.0), height=0.8, name="low box")
    world = PolygonWorld(ROOM, [low])
    assert SENSOR.height == 1.0
    assert world.echo(14.0, 3.0, 0.0) == counter(6.0)  # over it, to the wall
    tall = PolygonWorld(ROOM, [replace(low, height=1.2)])
    assert tall.echo(14.0, 3.0, 0.0) == counter(2.0)


def test_the_wall_behind_a_low_box_shows_above_it():
    low = Obstacle(rect(8.0, 0.0, 2.0, 1.0), height=0.5, name="low box")
    world = PolygonWorld(ROOM, [low])
    assert world.echo(9.0, 3.0, -math.pi / 2) == counter(3.0)  # over the box
    # Its feet are corners only 0.5 m tall: the beam at 1 m passes over them.
    assert world.echo(5.0, 3.0, math.radians(-45)) is None
    tall = PolygonWorld(ROOM, [replace(low, height=None)])
    assert tall.echo(9.0, 3.0, -math.pi / 2) == counter(2.0)
    assert tall.echo(5.0, 3.0, math.radians(-45)) == counter(math.hypot(3, 3))


def test_tilting_down_finds_the_low_box_at_the_slant_range():
    low = Obstacle(rect(16.0, 2.0, 1.0, 2.0), height=0.8, name="low box")
    world = PolygonWorld(ROOM, [low])
    tilt = math.radians(-20)  # at 2 m the beam is 0.27 m high: on the face
    assert 1.0 + 2.0 * math.tan(tilt) < 0.8
    assert world.echo(14.0, 3.0, 0.0, tilt=tilt) == counter(2.0 / math.cos(tilt))


def test_a_beam_tilted_onto_a_rough_top_returns_from_the_top():
    low = Obstacle(rect(16.0, 2.0, 3.0, 2.0), height=0.8, material="rough")
    world = PolygonWorld(ROOM, [low])
    tilt = math.radians(-5)  # over the front face, down onto the top
    assert 1.0 + 2.0 * math.tan(tilt) > 0.8
    t_top = 0.2 / math.tan(-tilt)
    assert 2.0 < t_top < 5.0
    assert world.echo(14.0, 3.0, 0.0, tilt=tilt) == counter(t_top / math.cos(tilt))
    smooth = PolygonWorld(ROOM, [replace(low, material="smooth")])
    assert smooth.echo(14.0, 3.0, 0.0, tilt=tilt) is None  # 85 deg of incidence


def test_the_floor_echoes_only_at_steep_tilts():
    world = PolygonWorld(ROOM)
    steep = math.radians(-80)  # 10 deg of incidence on the floor
    assert world.echo(10.0, 3.0, 0.0, tilt=steep) == counter(1.0 / math.sin(-steep))
    # At -30 deg the floor is met 1.73 m ahead at 60 deg: lost.
    assert world.echo(10.0, 3.0, 0.0, tilt=math.radians(-30)) is None


def test_walls_beyond_range_max_or_below_range_min_give_no_echo():
    world = PolygonWorld(ROOM, sensor=replace(SENSOR, range_max=5.0))
    assert world.echo(10.0, 3.0, 0.0) is None
    assert world.echo(16.0, 3.0, 0.0) == counter(4.0)
    near = PolygonWorld(ROOM, sensor=replace(SENSOR, range_min=0.05))
    assert near.echo(19.96, 3.0, 0.0) is None
    assert near.echo(19.9, 3.0, 0.0) == counter(0.1)


def test_noise_is_seeded_and_has_the_sensors_sigma():
    world = PolygonWorld(ROOM)
    a = [world.echo(16.0, 3.0, 0.0, rng=np.random.default_rng(7)) for _ in range(3)]
    b = [world.echo(16.0, 3.0, 0.0, rng=np.random.default_rng(7)) for _ in range(3)]
    assert a == b
    rng = np.random.default_rng(1)
    r = np.array([world.echo(16.0, 3.0, 0.0, rng=rng) for _ in range(4000)])
    # Gaussian sigma 1 cm, then whole centimetres: the counter takes 0.5 cm off
    # on average and adds a uniform 1 cm / sqrt(12) to the spread.
    sigma = math.hypot(SENSOR.noise, SENSOR.resolution / math.sqrt(12))
    se = sigma / math.sqrt(len(r))
    assert abs(r.mean() - (4.0 - 0.5 * SENSOR.resolution)) < 5 * se
    assert abs(r.std() - sigma) < 5 * sigma / math.sqrt(2 * len(r))
    np.testing.assert_allclose(r / SENSOR.resolution, np.round(r / 0.01), atol=1e-6)


def test_no_rng_means_no_draws():
    world = PolygonWorld(ROOM, sensor=replace(SENSOR, misread=0.5))
    assert {world.echo(16.0, 3.0, 0.0) for _ in range(20)} == {counter(4.0)}


def test_misreadings_are_seeded_uniform_ranges():
    sensor = replace(SENSOR, misread=0.25, noise=0.0)
    world = PolygonWorld(ROOM, sensor=sensor)
    rng = np.random.default_rng(3)
    r = [world.echo(16.0, 3.0, 0.0, rng=rng) for _ in range(4000)]
    # (a misreading quantised below range_min is rejected like any reading)
    r = np.array([np.nan if v is None else v for v in r])
    wrong = r != counter(4.0)
    n = len(r)
    # A misreading lands on 4.00 m by chance with probability ~ 1 / 800.
    assert abs(wrong.mean() - 0.25) < 5 * math.sqrt(0.25 * 0.75 / n)
    assert np.nanmin(r) >= sensor.range_min and np.nanmax(r) <= sensor.range_max
    r = r[np.isfinite(r)]
    wrong = r != counter(4.0)
    # Uniform over [range_min, range_max]: the mean is the midpoint.
    mid = 0.5 * (sensor.range_min + sensor.range_max)
    assert abs(r[wrong].mean() - mid) < 5 * (
        sensor.range_max / math.sqrt(12)
    ) / math.sqrt(wrong.sum())


def test_one_ray_sensor():
    world = PolygonWorld(ROOM, sensor=replace(SENSOR, rays=1))
    assert world.echo(16.0, 3.0, 0.0) == counter(4.0)
    assert world.echo(10.0, 3.0, math.radians(-30)) is None  # 30 deg incidence
    assert world.echo(17.0, 3.0, math.radians(45)) == counter(math.hypot(3, 3))


# --- the piston pattern ---------------------------------------------------------


def test_piston_directivity_matches_bessel_j1():
    special = pytest.importorskip("scipy.special")
    half = math.radians(12.5)
    theta = np.linspace(-half, half, 101)
    x = 3.8317059702075125 / math.sin(half) * np.sin(theta)
    with np.errstate(invalid="ignore", divide="ignore"):
        ref = np.where(x == 0, 1.0, (2 * special.j1(x) / x) ** 2)
    np.testing.assert_allclose(piston_directivity(theta, half), ref, atol=1e-12)
    assert special.j1(3.8317059702075125) == pytest.approx(0.0, abs=1e-12)


def test_piston_keeps_the_half_power_beam_without_rng():
    sensor = replace(SENSOR, pattern="piston")
    world = PolygonWorld(ROOM, material="rough", sensor=sensor)
    offsets = np.linspace(-HALF, HALF, sensor.rays)
    kept = offsets[piston_directivity(offsets, HALF) >= 0.5]
    assert 0 < len(kept) < sensor.rays
    expected = 3.0 / math.sin(math.radians(45) + kept.max())
    assert world.echo(10.0, 3.0, math.radians(-45)) == counter(expected)
    # The plain fan reaches further out, nearer.
    assert PolygonWorld(ROOM, material="rough").echo(
        10.0, 3.0, math.radians(-45)
    ) < world.echo(10.0, 3.0, math.radians(-45))


def test_piston_with_rng_keeps_rays_by_their_directivity():
    sensor = replace(SENSOR, pattern="piston", noise=0.0, rays=3)
    world = PolygonWorld(ROOM, material="rough", sensor=sensor)
    rng = np.random.default_rng(5)
    r = [world.echo(10.0, 3.0, math.radians(-45), rng=rng) for _ in range(200)]
    # Three rays: the edges have D = 0 and are never kept, the axis always.
    assert set(r) == {counter(3.0 * math.sqrt(2))}


# --- geometry -------------------------------------------------------------------


def test_rect_is_anchored_and_turned_at_its_corner():
    poly = rect(2.0, 1.0, 4.0, 2.0, math.radians(30))
    assert poly[0].tolist() == [2.0, 1.0]
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(poly[1], [2.0 + 4 * c, 1.0 + 4 * s])
    np.testing.assert_allclose(poly[3], [2.0 - 2 * s, 1.0 + 2 * c])
    sides = np.hypot(*np.diff(np.vstack([poly, poly[:1]]), axis=0).T)
    np.testing.assert_allclose(sides, [4, 2, 4, 2])


def test_circle_vertices_lie_on_the_circle():
    poly = circle((3.0, 4.0), 1.5)
    assert poly.shape == (24, 2)
    np.testing.assert_allclose(np.hypot(poly[:, 0] - 3, poly[:, 1] - 4), 1.5)


def test_segments_have_free_space_on_their_left_and_none_hidden():
    divider = Obstacle([[8, 0], [8.2, 0], [8.2, 4], [8, 4]], name="divider")
    box = Obstacle(rect(14, 2, 2, 2, math.radians(30)), material="rough")
    world = PolygonWorld(ROOM, [divider, box])
    seg = world.segments()
    assert seg.shape[1:] == (2, 2)
    a, b = seg[:, 0], seg[:, 1]
    e = b - a
    n = np.column_stack([-e[:, 1], e[:, 0]]) / np.hypot(*e.T)[:, None]
    mid = 0.5 * (a + b)
    left, right = mid + 1e-6 * n, mid - 1e-6 * n
    room = Path(np.array(ROOM))
    solids = [Path(p) for p in world.solids()]

    def free(p):
        return room.contains_points(p) & ~np.any(
            [s.contains_points(p) for s in solids], axis=0
        )

    assert free(left).all()
    assert not free(right).any()
    # The wall under the divider's foot is gone, and so is the foot itself.
    assert not np.any((mid[:, 1] == 0) & (mid[:, 0] > 8) & (mid[:, 0] < 8.2))
    # Every surface is a closed chain: each end starts another segment.
    starts = {tuple(p) for p in a.tolist()}
    assert all(tuple(p) in starts for p in b.tolist())


def test_crossing_obstacles_are_cut_at_their_crossings():
    one = Obstacle(rect(5, 2, 2, 2))
    two = Obstacle(rect(6, 3, 2, 2))  # overlaps one's upper-right quarter
    world = PolygonWorld(ROOM, [one, two])
    corners = {tuple(np.round(c, 9)) for c in world.corners().tolist()}
    assert {(7.0, 3.0), (6.0, 4.0)} <= corners  # the outline's notches
    # The outline of the union has 8 sides, on top of the room's 4.
    assert len(world.segments()) == 4 + 8
    assert world.echo(4.0, 2.5, 0.0) == counter(1.0)
    assert world.echo(6.5, 1.0, math.pi / 2) == counter(1.0)


def test_bounds_and_solids():
    box = Obstacle(rect(5, 2, 2, 2))
    world = PolygonWorld(ROOM, [box])
    assert world.bounds() == (0.0, 0.0, 20.0, 6.0)
    assert len(world.solids()) == 1
    np.testing.assert_allclose(world.solids()[0], box.polygon)
    assert isinstance(world, World)


def test_draw_colours_obstacles_by_material():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    world = PolygonWorld(
        ROOM,
        [
            Obstacle(rect(5, 2, 2, 2), material="rough"),
            Obstacle(circle((12, 3), 1), material="cardboard"),
        ],
        materials={"cardboard": Material("cardboard", math.radians(40))},
    )
    fig, ax = plt.subplots()
    world.draw(ax)
    faces = [tuple(p.get_facecolor()) for p in ax.patches if p.get_fill()]
    assert len(faces) == 2 and faces[0] != faces[1]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["smooth", "rough", "cardboard"]
    plt.close(fig)


# --- materials and errors ---------------------------------------------------------


def test_builtin_materials():
    assert MATERIALS["smooth"].critical_angle == pytest.approx(math.radians(22.5))
    assert MATERIALS["rough"].critical_angle == pytest.approx(math.pi / 2)


def test_a_scenario_material_overrides_and_adds():
    glossy = {"smooth": Material("smooth", math.radians(10))}
    world = PolygonWorld(ROOM, materials=glossy)
    # 17.5 deg of incidence at best: returns for 22.5, not for 10.
    assert PolygonWorld(ROOM).echo(17.0, 3.0, math.radians(30)) is not None
    assert world.echo(17.0, 3.0, math.radians(30)) is None


@pytest.mark.parametrize(
    "angle", [0.0, -0.1, math.radians(91), float("nan"), "x", True, None]
)
def test_bad_critical_angles_are_refused(angle):
    with pytest.raises(KitError, match="critical_angle"):
        Material("foam", angle)


def test_numpy_numbers_are_accepted():
    assert Material("foam", np.float32(0.5)).critical_angle == np.float32(0.5)
    world = PolygonWorld(ROOM, [Obstacle(rect(1, 1, 1, 1), height=np.float64(0.5))])
    assert world.echo(16.0, 3.0, 0.0) == counter(4.0)


def test_unknown_material_names_the_obstacle():
    with pytest.raises(KitError, match=r"obstacle 'pillar'.*unknown material 'glass'"):
        PolygonWorld(ROOM, [Obstacle(circle((5, 3), 1), "glass", name="pillar")])
    with pytest.raises(KitError, match=r"room: unknown material 'wood'"):
        PolygonWorld(ROOM, material="wood")


@pytest.mark.parametrize(
    "poly, message",
    [
        ([[0, 0], [1, 0]], "at least 3 points"),
        ([[0, 0], [1, 0], [2, 0]], "no area"),
        ([[0, 0], [1, "a"], [2, 0]], r"\[x, y\]"),
        ([[0, 0], [1, float("inf")], [2, 0]], "finite"),
    ],
)
def test_bad_polygons_are_refused(poly, message):
    with pytest.raises(KitError, match=message):
        Obstacle(poly, name="bad")


def test_bad_heights_are_refused():
    with pytest.raises(KitError, match="height"):
        Obstacle(rect(1, 1, 1, 1), height=0.0)
    with pytest.raises(KitError, match="room height"):
        PolygonWorld(ROOM, height=-1)


# --- make_world -------------------------------------------------------------------


class ConeWorld:
    """A user's world: an echo at a fixed range in every direction."""

    def __init__(self, boundary, obstacles=(), *, r=2.0, **kwargs):
        self.r = r

    def echo(self, x, y, bearing, tilt=0.0, rng=None):
        return self.r

    def segments(self):
        return np.zeros((0, 2, 2))

    def solids(self):
        return []

    def bounds(self):
        return (0.0, 0.0, 1.0, 1.0)


class NotAWorld:
    def __init__(self, **kwargs):
        pass


def test_make_world_by_name_and_by_dotted_path(monkeypatch):
    assert WORLDS["polygon"] is PolygonWorld
    world = make_world("polygon", boundary=ROOM, material="rough")
    assert isinstance(world, PolygonWorld)
    monkeypatch.setitem(sys.modules, "userworlds", sys.modules[__name__])
    mine = make_world("userworlds:ConeWorld", boundary=ROOM, r=3.0)
    assert mine.echo(0, 0, 0) == 3.0


@pytest.mark.parametrize(
    "name, message",
    [
        ("hexagonal", r"world 'hexagonal': unknown world \(known: polygon"),
        ("no_such_pkg.rooms:Room", r"no_such_pkg.rooms:Room.*cannot import"),
        ("kit.world:Nope", r"kit.world:Nope.*has no 'Nope'"),
        ("kit.world:MATERIALS", r"is not a class"),
        ("kit.world:Material", r"not a World \(missing echo, segments, solids"),
        ("kit.world:", r"expected package.module:Class"),
    ],
)
def test_make_world_errors_name_the_path(name, message):
    with pytest.raises(KitError, match=message):
        make_world(name, boundary=ROOM)


def test_make_world_reports_bad_keywords(monkeypatch):
    monkeypatch.setitem(sys.modules, "userworlds", sys.modules[__name__])
    with pytest.raises(KitError, match="world 'polygon': cannot be built"):
        make_world("polygon", boundary=ROOM, colour="red")
    with pytest.raises(KitError, match="NotAWorld"):
        make_world("userworlds:NotAWorld", boundary=ROOM)


# --- the ray caster against a brute-force reference --------------------------------

DELTA = 1e-7  # margin of the reference's "maybe" hits


def reference(x, y, angles, a, b):
    """Exact rational ray casting: for each ray, the nearest certain hit and the
    nearest possible hit (within DELTA of a segment's end, or grazing)."""
    sure, maybe = [], []
    for alpha in angles:
        dx, dy = Fraction(float(np.cos(alpha))), Fraction(float(np.sin(alpha)))
        best_sure, best_maybe = math.inf, math.inf
        for (ax, ay), (bx, by) in zip(a, b, strict=True):
            ex, ey = Fraction(bx - ax), Fraction(by - ay)
            wx, wy = Fraction(ax) - Fraction(x), Fraction(ay) - Fraction(y)
            den = dx * ey - dy * ex
            if den == 0:
                continue
            t = (wx * ey - wy * ex) / den
            s = (wx * dy - wy * dx) / den
            graze = abs(den) < 1e-6 * math.hypot(ex, ey)
            if -DELTA <= s <= 1 + DELTA and t > -DELTA:
                best_maybe = min(best_maybe, float(t))
                if DELTA <= s <= 1 - DELTA and t > DELTA and not graze:
                    best_sure = min(best_sure, float(t))
        sure.append(best_sure)
        maybe.append(best_maybe)
    return np.array(sure), np.array(maybe)


coord = st.integers(-10, 10)
segment = st.tuples(coord, coord, coord, coord).filter(lambda s: s[:2] != s[2:])


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(-12, 12),
    y=st.floats(-12, 12),
    angles=st.lists(st.floats(-4, 4), min_size=1, max_size=6),
    segs=st.lists(segment, min_size=1, max_size=8),
)
def test_cast_rays_matches_a_brute_force_reference(x, y, angles, segs):
    a = np.array([s[:2] for s in segs], dtype=float)
    b = np.array([s[2:] for s in segs], dtype=float)
    t, j = cast_rays(x, y, angles, a, b)
    sure, maybe = reference(x, y, angles, a, b)
    tol = 1e-9 * (1 + np.where(np.isfinite(sure), sure, 0))
    assert np.all((t <= sure + tol) | ~np.isfinite(sure))
    assert np.all(
        t >= maybe - 1e-9 * (1 + np.abs(np.where(np.isfinite(maybe), maybe, 0)))
    )
    assert np.all(np.isfinite(t) == (j >= 0))
    # The segment reported is met at the distance reported.
    for k in np.nonzero(j >= 0)[0]:
        tk, _ = cast_rays(x, y, [angles[k]], a[j[k]], b[j[k]])
        assert tk[0] == pytest.approx(t[k], rel=1e-9, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    x=st.floats(0.5, 19.5),
    y=st.floats(0.5, 5.5),
    bearing=st.floats(-math.pi, math.pi),
    boxes=st.lists(
        st.tuples(st.integers(1, 17), st.integers(1, 4), st.integers(1, 3)),
        max_size=4,
    ),
)
def test_world_cast_meets_the_nearest_front_face(x, y, bearing, boxes):
    obstacles = [Obstacle(rect(bx, by, w, 1.0)) for bx, by, w in boxes]
    world = PolygonWorld(ROOM, obstacles)
    inside = any(  # inside a box, or on its outline
        bx - 1e-6 <= x <= bx + w + 1e-6 and by - 1e-6 <= y <= by + 1 + 1e-6
        for bx, by, w in boxes
    )
    angles = bearing + np.linspace(-HALF, HALF, 25)
    t, j = world.cast(x, y, angles)
    seg = world.segments()
    sure, maybe = reference(x, y, angles, seg[:, 0].tolist(), seg[:, 1].tolist())
    if not inside:
        # From free space the first surface met is always met on its front.
        assert np.all(t <= sure * (1 + 1e-9) + 1e-9)
        assert np.all(t >= maybe * (1 - 1e-9) - 1e-9)
        assert np.all(j >= 0)  # the room is closed
    # The fan's wedge cull (used in large worlds) changes nothing.
    world.cull_above = 0
    t_cull, j_cull = world.cast(x, y, angles)
    np.testing.assert_array_equal(t_cull, t)
    np.testing.assert_array_equal(j_cull, j)
    met = j >= 0
    e = seg[j[met], 1] - seg[j[met], 0]
    d = np.column_stack([np.cos(angles[met]), np.sin(angles[met])])
    assert np.all(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0] > 0)  # a front face


def test_cast_takes_any_angles_in_a_large_world():
    world = PolygonWorld(ROOM, [Obstacle(circle((10, 3), 1, sides=64))])
    world.cull_above = 10  # a "large" world, for this test
    angles = np.array([0.0, math.pi, 0.5, -2.0])  # not a fan: no cull
    t, _ = world.cast(5.0, 3.0, angles)
    # The pillar's vertex (9, 3), the wall x = 0, the walls y = 6 and y = 0.
    expected = [4.0, 5.0, 3.0 / math.sin(0.5), 3.0 / math.sin(2.0)]
    np.testing.assert_allclose(t, expected, rtol=1e-12)
    fan = np.linspace(-0.2, 0.2, 25)
    t_fan, _ = world.cast(5.0, 3.0, fan)
    world.cull_above = 10**9
    np.testing.assert_array_equal(world.cast(5.0, 3.0, fan)[0], t_fan)
    np.testing.assert_array_equal(world.cast(5.0, 3.0, angles)[0], t)


@settings(max_examples=300, deadline=None)
@given(r=st.floats(0.0, 9.0), temperature=st.floats(-20.0, 45.0))
def test_the_inlined_counter_is_the_sensors(r, temperature):
    sensor = replace(SENSOR, temperature=temperature)
    world = PolygonWorld(ROOM, sensor=sensor)
    expected = sensor.range_of(sensor.counts(r)) if r > 0 else None
    if expected is not None and not (sensor.range_min <= expected <= sensor.range_max):
        expected = None
    assert world._reading(r) == expected


def test_a_big_world_casts_no_rays_and_rays_from_nowhere():
    """A world above cull_above surfaces cast no rays (the wedge cull once
    asked for the first ray of none: IndexError) and rays from a non-finite
    position (none met, no warning)."""
    world = PolygonWorld(ROOM, [Obstacle(circle((10.0, 3.0), 1.0, sides=300))])
    assert len(world.segments()) > world.cull_above
    t, j = world.cast(5.0, 3.0, [])
    assert t.shape == j.shape == (0,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for x in (math.nan, math.inf):
            t, j = world.cast(x, 3.0, np.linspace(0.0, 0.4, 25))
            assert np.all(t == np.inf) and np.all(j == -1)
            assert world.echo(x, 3.0, 0.0) is None
            assert world.echo(x, 3.0, 0.0, -0.2) is None


def test_kept_ray_ranges_stay_bounded_and_hostile_poses_echo_nothing(monkeypatch):
    """The echo keeps each pose's ray ranges; NaN poses (never equal to
    themselves, so never found again) must not grow that store without end."""
    import pathlib

    from kit import scenario as ks
    from kit.world import polygon

    monkeypatch.setattr(polygon, "_RANGES_KEPT", 16)
    root = pathlib.Path(__file__).resolve().parents[1]
    w = ks.load(root / "scenarios" / "tiny_room.yaml").world
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # cos(inf) is NaN, said once
        for bad in ((math.nan, 1.0, 0.0), (1.0, 1.0, math.inf), (1e300, 1.0, 0.0)):
            assert w.echo(*bad) is None
        for _ in range(100):
            w.echo(math.nan, 1.0, 0.0)
    assert len(w._ranges_of) <= 16
    assert w.echo(1.0, 1.0, 0.0) is not None  # a real pose still echoes
