"""Grader of lesson 03: polygon rooms and ray casting."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from kit import world as ref
from kit.grading import agree, expect, same_signature

coord = st.floats(-5.0, 5.0)


def part(fn, k, name):
    """Item ``k`` of what ``fn`` returns, named for the hints."""

    def wrapped(*args, **kwargs):
        return fn(*args, **kwargs)[k]

    wrapped.__name__ = name
    return wrapped


def agree_cast(ex, *args, hint):
    got = ex.cast_rays(*args)
    expect(isinstance(got, tuple) and len(got) == 2, "cast_rays returns a pair (t, j)")
    agree(
        part(ex.cast_rays, 0, "cast_rays(...)[0]"),
        part(ref.cast_rays, 0, "t"),
        *args,
        hint=f"t: {hint}",
    )
    agree(
        part(ex.cast_rays, 1, "cast_rays(...)[1]"),
        part(ref.cast_rays, 1, "j"),
        *args,
        hint=f"j: {hint}",
    )


@pytest.mark.points(1)
def test_rect_worked(ex):
    """A rectangle without and with rotation."""
    same_signature(ex.rect, ref.rect)
    agree(
        ex.rect,
        ref.rect,
        1.0,
        2.0,
        3.0,
        1.0,
        hint="corners (x, y), (x + w, y), (x + w, y + h), (x, y + h), in that order",
    )
    agree(
        ex.rect,
        ref.rect,
        0.0,
        0.0,
        2.0,
        1.0,
        np.pi / 2,
        hint="rotate each corner about (x, y) by angle, counter-clockwise",
    )


@pytest.mark.points(1)
@given(
    x=coord,
    y=coord,
    w=st.floats(0.1, 3.0),
    h=st.floats(0.1, 3.0),
    angle=st.floats(-np.pi, np.pi),
)
def test_rect_any(ex, x, y, w, h, angle):
    """Any rectangle, any rotation."""
    agree(
        ex.rect,
        ref.rect,
        x,
        y,
        w,
        h,
        angle,
        hint="rotate the local corners [[0, 0], [w, 0], [w, h], [0, h]] by "
        "angle, then add (x, y)",
    )


@pytest.mark.points(2)
def test_cast_worked(ex):
    """One wall ahead, one ray that misses it."""
    same_signature(ex.cast_rays, ref.cast_rays)
    agree_cast(
        ex,
        0.0,
        0.0,
        np.array([0.0, 3.0]),
        np.array([[2.0, -1.0]]),
        np.array([[2.0, 1.0]]),
        hint="the ray along +x meets the wall x = 2 at t = 2; the other "
        "misses it (inf, -1)",
    )


@pytest.mark.points(2)
def test_cast_square_room(ex):
    """From inside a 4 m x 3 m room, the nearest wall in each direction."""
    corners = np.array([[0, 0], [4, 0], [4, 3], [0, 3]], dtype=float)
    a, b = corners, np.roll(corners, -1, axis=0)
    angles = np.radians([0, 45, 90, 135, 180, 225, 270, 315, 30])
    agree_cast(
        ex,
        1.0,
        1.0,
        angles,
        a,
        b,
        hint="keep, for each ray, the smallest t of the segments it meets",
    )


@pytest.mark.points(1)
def test_cast_parallel_and_behind(ex):
    """A segment along the ray, and one behind the sensor, are never met."""
    a = np.array([[1.0, 0.0], [-2.0, -1.0]])
    b = np.array([[3.0, 0.0], [-2.0, 1.0]])
    agree_cast(
        ex,
        0.0,
        0.0,
        np.array([0.0]),
        a,
        b,
        hint="d x e = 0 (parallel) is never met, nor is t <= 0 (behind)",
    )


@pytest.mark.points(1)
def test_cast_through_a_corner(ex):
    """A ray through the shared end of two segments hits it."""
    a = np.array([[1.0, -1.0], [1.0, 1.0]])
    b = np.array([[1.0, 1.0], [3.0, 1.0]])
    agree_cast(
        ex,
        0.0,
        0.0,
        np.array([np.pi / 4]),
        a,
        b,
        hint="allow s in [-1e-9, 1 + 1e-9] so that a shared corner is met",
    )


@st.composite
def scenes(draw):
    m = draw(st.integers(1, 6))
    a = np.array(draw(st.lists(st.tuples(coord, coord), min_size=m, max_size=m)))
    b = np.array(draw(st.lists(st.tuples(coord, coord), min_size=m, max_size=m)))
    assume(np.all(np.hypot(*(b - a).T) > 1e-3))
    n = draw(st.integers(1, 12))
    angles = np.array(draw(st.lists(st.floats(-np.pi, np.pi), min_size=n, max_size=n)))
    return a, b, angles


@pytest.mark.points(2)
@given(scene=scenes(), x=st.floats(-1.0, 1.0), y=st.floats(-1.0, 1.0))
def test_cast_any(ex, scene, x, y):
    """Random segments, random rays."""
    a, b, angles = scene
    agree_cast(
        ex,
        x,
        y,
        angles,
        a,
        b,
        hint="t = (w x e)/(d x e), s = (w x d)/(d x e), w = a - (x, y), "
        "e = b - a; keep 0 <= s <= 1 and t > 0",
    )
