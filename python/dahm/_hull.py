"""Convex hulls of a few points, for drawing a module's body (the convex hull
of its corners, docs/algorithm.md §13.3) in the pictures and the viewer."""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt


def _cross2(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def hull2(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The convex hull of 2D points, counter-clockwise (monotone chain).

    Args:
        points: (K, 2) points.

    Returns:
        The hull's corners in order (fewer than 3 when the points are fewer).
    """
    pts = np.unique(np.asarray(points, dtype=np.float64), axis=0)
    if len(pts) < 3:
        return pts
    # A point on an edge but for rounding is no corner: otherwise whether it
    # is one would depend on how the points were placed (1e-16 apart).
    flat = 1e-12 * float(np.ptp(pts, axis=0).max()) ** 2

    def half(seq: npt.NDArray[np.float64]) -> list[npt.NDArray[np.float64]]:
        out: list[npt.NDArray[np.float64]] = []
        for p in seq:
            while len(out) >= 2 and _cross2(out[-1] - out[-2], p - out[-2]) <= flat:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def hull3_triangles(points: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
    """The faces of the convex hull of a few 3D points: the triangles of
    points whose plane leaves every point on one side (for a flat set, every
    triangle of its points, which covers the flat polygon). Cost O(K⁴): meant
    for a module's corners.

    Args:
        points: (K, 3) points.

    Returns:
        (T, 3) indices into `points`.
    """
    pts = np.asarray(points, dtype=np.float64)
    k = len(pts)
    span = float(np.ptp(pts, axis=0).max()) if k else 0.0
    faces = []
    for i, j, l in itertools.combinations(range(k), 3):
        normal = np.cross(pts[j] - pts[i], pts[l] - pts[i])
        if np.linalg.norm(normal) <= 1e-12 * span * span:
            continue
        side = (pts - pts[i]) @ normal
        if np.all(side <= 1e-12 * span**3) or np.all(side >= -1e-12 * span**3):
            faces.append((i, j, l))
    return np.array(faces, dtype=np.int64).reshape(-1, 3)
