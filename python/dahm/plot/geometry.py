"""Polygons for the 3D panels: a convex surface's faces (coplanar triangles merged),
normals, clipping to a box and tiling."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._hull import hull3_triangles

#: A generic direction: coplanar triangles of a flat set (no inside to face
#: away from) are turned to the side of it.
_SIDE = np.array([0.8017, 0.5345, 0.2673])


def _faces(points: np.ndarray, triangles: np.ndarray) -> list[np.ndarray]:
    """The faces of a convex surface (`triangles` into `points`) with
    coplanar triangles merged (shaded and sorted as one, no diagonal across
    them): one index array per face, its corners in order around it."""
    pts = np.asarray(points, dtype=np.float64)
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    normals = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
    length = np.linalg.norm(normals, axis=1)
    keep = length > 0
    tris, normals = tris[keep], normals[keep] / length[keep, None]
    if not len(tris):
        return []
    span = float(np.ptp(pts, axis=0).max()) or 1.0
    offsets = np.einsum("ij,ij->i", normals, pts[tris[:, 0]])
    depth = offsets - normals @ pts.mean(axis=0)  # > 0 when the normal points outwards
    flip = np.where(np.abs(depth) > 1e-9 * span, depth < 0, normals @ _SIDE < 0)
    normals[flip], offsets[flip] = -normals[flip], -offsets[flip]
    key = np.round(np.column_stack([normals, offsets / span]) * 1e6).astype(np.int64)
    _, plane = np.unique(key, axis=0, return_inverse=True)
    plane = plane.reshape(-1)
    # Each face's corners once, ordered by their angle about the face's centre.
    pairs = np.unique(np.repeat(plane, 3) * len(pts) + tris.reshape(-1))
    face, corner = pairs // len(pts), pairs % len(pts)
    count = np.bincount(face)
    centre = np.stack([np.bincount(face, pts[corner, k]) for k in range(3)], axis=1) / count[:, None]
    n = np.zeros((len(count), 3))
    n[plane] = normals
    rel = pts[corner] - centre[face]
    first = np.concatenate([[0], np.cumsum(count)[:-1]])
    u = rel[first] / np.maximum(np.linalg.norm(rel[first], axis=1, keepdims=True), 1e-300)
    w = np.cross(n, u)
    angle = np.arctan2(np.einsum("ij,ij->i", rel, w[face]), np.einsum("ij,ij->i", rel, u[face]))
    order = np.lexsort((angle, face))
    return np.split(corner[order], np.cumsum(count)[:-1])


def _hull_faces(points: np.ndarray) -> list[np.ndarray]:
    """`_faces` of the convex hull of a module's few corners."""
    return _faces(points, hull3_triangles(np.asarray(points, dtype=np.float64)))


def _clip_polygon(poly: np.ndarray, lo, hi) -> np.ndarray:
    """A convex polygon clipped to the box (lo, hi) (Sutherland-Hodgman), in 2D or 3D."""
    dim = poly.shape[1]
    for axis in range(dim):
        for bound, sign in ((lo[axis], 1.0), (hi[axis], -1.0)):
            if not len(poly):
                return poly
            out = []
            for k in range(len(poly)):
                p, q = poly[k], poly[(k + 1) % len(poly)]
                fp, fq = sign * (p[axis] - bound), sign * (q[axis] - bound)
                if fp >= 0:
                    out.append(p)
                if (fp >= 0) != (fq >= 0):
                    out.append(p + (q - p) * (fp / (fp - fq)))
            poly = np.array(out).reshape(-1, dim)
    return poly


def _tiles(poly: np.ndarray, size: float) -> list[np.ndarray]:
    """A flat convex polygon cut into tiles of at most `size` a side: back to
    front sorting goes by each polygon's centre, so a face much larger than a
    module would be drawn over a module in front of it."""
    if len(poly) < 3:
        return []
    n = _normal(poly)
    e1 = poly[1] - poly[0]
    if np.linalg.norm(n) == 0 or np.linalg.norm(e1) == 0:
        return [poly]
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(n / np.linalg.norm(n), e1)
    axes = np.stack([e1, e2])
    uv = (poly - poly[0]) @ axes.T
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    counts = np.maximum(1, np.ceil((hi - lo) / size - 1e-9).astype(int))
    if counts.max() == 1:
        return [poly]
    step = (hi - lo) / counts
    out = []
    for i in range(counts[0]):
        for j in range(counts[1]):
            a = lo + step * (i, j)
            piece = _clip_polygon(uv, a, a + step)
            if len(piece) >= 3:
                out.append(poly[0] + piece @ axes)
    return out


def _fitted(polys: list[np.ndarray], lo, hi, tile: float) -> list[np.ndarray]:
    """Polygons clipped to the box (lo, hi) and tiled to `tile`; those inside
    it and small enough already (most of a fine mesh) pass as they are."""
    out: list[np.ndarray] = []
    for k in range(0, len(polys), 4096):
        chunk = polys[k : k + 4096]
        if len({len(p) for p in chunk}) == 1:
            block = np.array(chunk)
            ready = np.all((block >= lo) & (block <= hi), axis=(1, 2)) & (np.ptp(block, axis=1).max(axis=1) <= tile)
        else:
            ready = np.zeros(len(chunk), dtype=bool)
        for p, ok in zip(chunk, ready):
            out.extend([p] if ok else _tiles(_clip_polygon(p, lo, hi), tile))
    return out


def _shape_polygons(shape, drawing) -> list[np.ndarray]:
    """A 3D shape's faces: a mesh's triangles, a convex shape's with
    coplanar triangles merged."""
    vertices, triangles = drawing
    if shape.kind == "mesh":
        return list(vertices[triangles])
    return [vertices[i] for i in _faces(vertices, triangles)]


def _normal(poly: np.ndarray) -> np.ndarray:
    """A polygon's (unnormalised) normal (Newell's method)."""
    nxt = np.roll(poly, -1, axis=0)
    return np.array(
        [
            np.sum((poly[:, 1] - nxt[:, 1]) * (poly[:, 2] + nxt[:, 2])),
            np.sum((poly[:, 2] - nxt[:, 2]) * (poly[:, 0] + nxt[:, 0])),
            np.sum((poly[:, 0] - nxt[:, 0]) * (poly[:, 1] + nxt[:, 1])),
        ]
    )


def _normals(polys: Sequence[np.ndarray]) -> np.ndarray:
    """`_normal` of each polygon, (K, 3), polygons of one size at once."""
    out = np.zeros((len(polys), 3))
    sizes = np.array([len(p) for p in polys])
    for size in np.unique(sizes):
        idx = np.flatnonzero(sizes == size)
        block = np.array([polys[int(i)] for i in idx])  # (K, size, 3)
        nxt = np.roll(block, -1, axis=1)
        out[idx] = np.stack(
            [
                np.sum((block[..., 1] - nxt[..., 1]) * (block[..., 2] + nxt[..., 2]), axis=1),
                np.sum((block[..., 2] - nxt[..., 2]) * (block[..., 0] + nxt[..., 0]), axis=1),
                np.sum((block[..., 0] - nxt[..., 0]) * (block[..., 1] + nxt[..., 1]), axis=1),
            ],
            axis=1,
        )
    return out
