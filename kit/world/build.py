"""A room's surfaces: its polygons' edges, split where they touch or cross."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from kit.world.shapes import Obstacle, signed_area

__all__ = ["loops", "split"]


def loops(
    boundary: NDArray[np.float64], obstacles: Sequence[Obstacle]
) -> list[NDArray[np.float64]]:
    """Directed edges of every polygon, free space on their left."""
    rings = []
    b = boundary if signed_area(boundary) > 0 else boundary[::-1]
    rings.append(b)  # counter-clockwise: the room is on the left
    for ob in obstacles:
        p = ob.polygon
        rings.append(p[::-1] if signed_area(p) > 0 else p)  # clockwise
    return rings


def split(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    owner: NDArray[np.intp],
    tol: float,
    block: int = 512,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Split segments where another polygon's vertex lies on them or edges cross.

    Returns new ``(a, b, owner)`` in which shared points are exact endpoints.
    """
    m = len(a)
    e = b - a
    length2 = np.einsum("ij,ij->i", e, e)
    cuts: list[list[NDArray[np.float64]]] = [[] for _ in range(m)]
    # 1. Vertices of other polygons lying inside a segment.
    for lo in range(0, m, block):
        hi = min(m, lo + block)
        w = a[None, :, :] - a[lo:hi, None, :]  # vertex q = a[k] relative to a[j]
        s = np.einsum("jkd,jd->jk", w, e[lo:hi]) / length2[lo:hi, None]
        cross = e[lo:hi, None, 0] * w[..., 1] - e[lo:hi, None, 1] * w[..., 0]
        dist = np.abs(cross) / np.sqrt(length2[lo:hi, None])
        slack = tol / np.sqrt(length2[lo:hi, None])
        on = (dist <= tol) & (s > slack) & (s < 1 - slack)
        on &= owner[lo:hi, None] != owner[None, :]
        for jj, k in zip(*np.nonzero(on), strict=True):
            cuts[lo + jj].append(a[k])
    # 2. Proper crossings between edges of different polygons.
    for lo in range(0, m, block):
        hi = min(m, lo + block)
        ej = e[lo:hi, None, :]
        w = a[None, :, :] - a[lo:hi, None, :]
        denom = ej[..., 0] * e[None, :, 1] - ej[..., 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            sj = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / denom
            sk = (w[..., 0] * ej[..., 1] - w[..., 1] * ej[..., 0]) / denom
        slack_j = tol / np.sqrt(length2[lo:hi, None])
        slack_k = tol / np.sqrt(length2[None, :])
        idx = np.arange(lo, hi)[:, None] < np.arange(m)[None, :]
        x = (sj > slack_j) & (sj < 1 - slack_j) & (sk > slack_k) & (sk < 1 - slack_k)
        x &= idx & (owner[lo:hi, None] != owner[None, :])
        for jj, k in zip(*np.nonzero(x), strict=True):
            p = a[lo + jj] + sj[jj, k] * e[lo + jj]
            cuts[lo + jj].append(p)
            cuts[k].append(p)
    na, nb, no = [], [], []
    for j in range(m):
        if not cuts[j]:
            na.append(a[j])
            nb.append(b[j])
            no.append(owner[j])
            continue
        pts = np.array(cuts[j])
        order = np.argsort((pts - a[j]) @ e[j])
        chain = [a[j], *pts[order], b[j]]
        for p, q in zip(chain[:-1], chain[1:], strict=True):
            if np.hypot(*(q - p)) > tol:
                na.append(p)
                nb.append(q)
                no.append(owner[j])
    return np.array(na), np.array(nb), np.array(no)
