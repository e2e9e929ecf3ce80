"""A panel on 3D axes: every face (cells, shapes, modules) shaded and sorted back to
front together, seen from the view in which the obstacles hide the least of the
chain, faces that would still hide a module cut away to their outline."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..grid import ObstacleGrid
from ..model import Manipulator
from .chain import _draw_frame, _module_corners, _Roles
from .geometry import _fitted, _hull_faces, _normals, _shape_polygons
from .style import _CELL_EDGE, _CUT_EDGE, _TRUSS_COLOUR, BASE_COLOUR, CELL_COLOUR, SHAPE_COLOUR, VIEW


def _view_direction(view) -> np.ndarray:
    """The unit vector towards the camera of an orthographic view (elev, azim)."""
    e, a = np.radians(view[0]), np.radians(view[1])
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _voxel_faces(grid: ObstacleGrid, lo, hi, d, samples, cap: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The visible faces of the occupied cells inside the box (lo, hi), as
    (solid, cut) quads (K, 4, 3): the core's faces turned towards the camera,
    coplanar neighbours merged into rectangles of at most `cap` cells a
    side; `cut` those that would hide a sample point of the chain."""
    samples = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    box = [np.asarray(x, dtype=np.float64).tolist() for x in (lo, hi, d)]
    solid, cut = grid._core.seen_faces(box[0], box[1], cap, box[2], samples)
    return list(solid), list(cut)


def _shade(colour, normals: np.ndarray, d: np.ndarray, tone: float = 1.0) -> np.ndarray:
    """Flat shading (two-sided, a light above the camera) of a colour, (K, 4),
    scaled by `tone` (at most 1)."""
    from matplotlib.colors import to_rgba

    rgba = np.array(to_rgba(colour))
    light = d + np.array([0.0, 0.0, 1.2])
    light = light / np.linalg.norm(light)
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    n = normals / np.where(norms > 0, norms, 1.0)
    n = n * np.where((n @ d) < 0, -1.0, 1.0)[:, None]
    f = tone * (0.55 + 0.45 * np.clip(n @ light, 0.0, 1.0))  # at most 1: the colour only darkened
    out = np.repeat(rgba[None], len(n), axis=0)
    out[:, :3] = rgba[:3] * f[:, None]
    return out


def _hiding(polys: Sequence[np.ndarray], samples: np.ndarray, d: np.ndarray, u: np.ndarray, v: np.ndarray):
    """Which flat convex polygons lie between the camera (direction `d`,
    screen axes `u`, `v`) and a sample point: their fan triangles tested
    against all points at once, in chunks."""
    out = np.zeros(len(polys), dtype=bool)
    if not len(samples) or not len(polys):
        return out
    owner = np.concatenate([np.full(max(len(p) - 2, 0), k) for k, p in enumerate(polys)]).astype(int)
    tris = np.concatenate(
        [np.stack([np.repeat(p[:1], len(p) - 2, 0), p[1:-1], p[2:]], axis=1) for p in polys if len(p) >= 3]
    )
    screen = np.stack([u, v], axis=1)
    pts = samples @ screen  # (S, 2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    corners = tris @ screen  # (T, 3, 2)
    near = np.all(corners.max(axis=1) >= lo, axis=1) & np.all(corners.min(axis=1) <= hi, axis=1)
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    facing = normals @ d
    near &= np.abs(facing) > 1e-12 * np.maximum(np.linalg.norm(normals, axis=1), 1e-300)
    idx = np.flatnonzero(near)
    step = max(1, 2_000_000 // len(pts))
    for k in range(0, len(idx), step):
        i = idx[k : k + step]
        a, b, c = corners[i, 0], corners[i, 1], corners[i, 2]  # (K, 2)
        e0, e1 = b - a, c - a
        det = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
        det = np.where(det == 0, np.nan, det)  # seen edge on: hides nothing (NaN compares false)
        rel = pts[None, :, :] - a[:, None, :]  # (K, S, 2)
        s1 = (rel[..., 0] * e1[:, None, 1] - rel[..., 1] * e1[:, None, 0]) / det[:, None]
        s2 = (e0[:, None, 0] * rel[..., 1] - e0[:, None, 1] * rel[..., 0]) / det[:, None]
        inside = (s1 >= -1e-9) & (s2 >= -1e-9) & (s1 + s2 <= 1 + 1e-9)
        t = (np.einsum("ij,ij->i", tris[i, 0], normals[i])[:, None] - normals[i] @ samples.T) / facing[i, None]
        hit = np.any(inside & (t > 1e-9), axis=1)
        np.logical_or.at(out, owner[i[hit]], True)
    return out


def _chain_samples(polygons: Sequence[np.ndarray]) -> np.ndarray:
    """Points spread over the modules' faces: corners, centres and between."""
    out = []
    for p in polygons:
        c = p.mean(axis=0)
        out.extend([p, c[None], 0.5 * (p + c), 0.5 * (p + np.roll(p, -1, axis=0))])
    return np.concatenate(out) if out else np.zeros((0, 3))


#: The views `_choose_view` tries, the first preferred on a tie.
_VIEWS = tuple((24.0, a) for a in (-58.0, -30.0, -122.0, -150.0, 30.0, 58.0, 122.0, 150.0))


def _hidden(grid: ObstacleGrid | None, lo, hi, d: np.ndarray, samples: np.ndarray) -> int:
    """How many sample points an occupied cell inside the box (lo, hi) hides
    when seen from direction `d` (rays marched at a third of a cell, or in
    600 steps)."""
    if grid is None or not len(samples):
        return 0
    h, cs, n = grid.half_size, grid.cell_size, grid.n
    occ = np.asarray(grid.occupancy)
    reach = float(np.linalg.norm(hi - lo))
    step = max(cs / 3, reach / 600)  # (a fine grid: at most 600 steps a ray)
    hidden = np.zeros(len(samples), dtype=bool)
    for t in np.arange(step, reach + step, step):
        p = samples + t * d
        inside = np.all((p >= lo) & (p <= hi), axis=1) & ~hidden
        if not inside.any():
            if t > cs:
                break
            continue
        idx = np.clip(np.floor((p[inside] + h) / cs).astype(int), 0, n - 1)
        hidden[np.flatnonzero(inside)[occ[idx[:, 0], idx[:, 1], idx[:, 2]]]] = True
    return int(hidden.sum())


def _choose_view(m: Manipulator, configs, grid, bounds) -> tuple[float, float]:
    """The view (of `_VIEWS`) in which the obstacles hide the least of the
    chains, and stand the least behind them."""
    if grid is None or grid.dim != 3 or not grid.occupancy.any():
        return VIEW
    samples = [
        _chain_samples([p for c in _module_corners(m, config) for p in (c[i] for i in _hull_faces(c))])
        for config in configs
    ]
    pts = np.concatenate(samples)
    # Points off the grid's cells: the modules' own cells would hide a module that collides.
    h, cs = grid.half_size, grid.cell_size
    idx = np.clip(np.floor((pts + h) / cs).astype(int), 0, grid.n - 1)
    pts = pts[~np.asarray(grid.occupancy)[idx[:, 0], idx[:, 1], idx[:, 2]]]
    # Hidden points count most; points seen against an obstacle behind them
    # (a near miss that would look like a contact) half as much.
    counts = [
        2 * _hidden(grid, bounds[0], bounds[1], _view_direction(v), pts)
        + _hidden(grid, bounds[0], bounds[1], -_view_direction(v), pts)
        for v in _VIEWS
    ]
    return _VIEWS[int(np.argmin(counts))]


def _padded(polys: Sequence[np.ndarray]) -> np.ma.MaskedArray:
    """Polygons of different sizes as one (K, V, 3) masked array, each padded
    with its last corner and the padding masked. Given a ragged list,
    matplotlib pads it itself into `np.empty` and projects the padding too:
    whatever memory held there made its projection's `np.dot` warn of an
    overflow now and then (about one draw in twenty), though the padding is
    never drawn."""
    size = max(len(p) for p in polys)
    out = np.array([np.concatenate([p, np.repeat(p[-1:], size - len(p), axis=0)]) for p in polys])
    mask = np.arange(size)[None, :, None] >= np.array([len(p) for p in polys])[:, None, None]
    return np.ma.MaskedArray(out, mask=np.broadcast_to(mask, out.shape))


def _draw_space(ax, m: Manipulator, config, grid, shapes, drawings, target, roles: _Roles, bounds, view=VIEW):
    """The picture on 3D axes: every face (cells, shapes, modules) in one
    collection, sorted back to front; lines (frames, base) on top."""
    from matplotlib.colors import to_rgba
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    lo, hi = bounds
    d = _view_direction(view)
    u = np.cross([0.0, 0.0, 1.0], d)
    u = u / np.linalg.norm(u)
    v = np.cross(d, u)
    polys: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    edges: list[np.ndarray] = []
    widths: list[float] = []

    def add(group: Sequence[np.ndarray], colour, edge, width, tone: float = 1.0) -> None:
        group = [p for p in group if len(p) >= 3]
        if not group:
            return
        polys.extend(group)
        faces.append(_shade(colour, _normals(group), d, tone))
        edges.append(np.repeat(np.array([edge]), len(group), axis=0) if edge is not None else faces[-1])
        widths.extend([width] * len(group))

    def add_cut(group: Sequence[np.ndarray]) -> None:
        group = [p for p in group if len(p) >= 3]
        polys.extend(group)
        faces.append(np.zeros((len(group), 4)))
        edges.append(np.repeat(np.array([_CUT_EDGE]), len(group), axis=0))
        widths.extend([0.5] * len(group))

    module_polys = []
    plates = []  # per module: whether each face is a plate (a 3-RPS module's base or top, drawn edged)
    for c in _module_corners(m, config):
        faces_of = _hull_faces(c)
        module_polys.append([c[i] for i in faces_of])
        half = len(c) // 2
        plates.append([len(c) != 6 or bool(np.all(i < half) or np.all(i >= half)) for i in faces_of])
    samples = _chain_samples([p for g in module_polys for p in g])
    sizes = [float(np.ptp(np.concatenate(g), axis=0).max()) for g in module_polys if g]
    tile = 2.0 * float(np.median(sizes)) if sizes else float(np.max(hi - lo)) / 8
    if grid is not None and not shapes and grid.occupancy.any():
        solid, cut = _voxel_faces(grid, lo, hi, d, samples, max(1, int(round(tile / grid.cell_size))))
        add(solid, CELL_COLOUR, to_rgba(_CELL_EDGE), 0.3)
        add_cut(cut)
    for shape, drawing in zip(shapes, drawings):
        # Faces tiled to the modules' size and drawn without edges (a face's
        # tiles, like a mesh's triangles, are told apart from the next face
        # by their shading, not by lines that would cross the face).
        group = _fitted(_shape_polygons(shape, drawing), lo, hi, tile)
        hidden = _hiding(group, samples, d, u, v)
        add([p for p, x in zip(group, hidden) if not x], SHAPE_COLOUR, None, 0.4)
        add_cut([p for p, x in zip(group, hidden) if x])
    for i, group in enumerate(module_polys):
        # Edges on the plates only: a 3-RPS module's sides are triangles of its hull, not parts.
        # Every other module a shade darker, so that modules can be told apart and counted.
        tone = 1.0 if i % 2 == 0 else 0.82
        add([p for p, plate in zip(group, plates[i]) if plate], roles.colours[i], to_rgba(_TRUSS_COLOUR), 0.5, tone)
        add([p for p, plate in zip(group, plates[i]) if not plate], roles.colours[i], None, 0.3, tone)
    if polys:
        ax.add_collection3d(
            Poly3DCollection(
                _padded(polys),
                facecolors=np.concatenate(faces),
                edgecolors=np.concatenate(edges),
                linewidths=widths,
                zorder=1,
            ),
            autolim=False,  # the limits are the scene's, set below
        )
    ax.computed_zorder = False
    frames = m.module_frames(config)
    _draw_frame(ax, frames[-1], [0, 1, 2], "-", m.l_min)
    if target is not None:
        _draw_frame(ax, target, [0, 1, 2], "--", m.l_min)
    ax.plot([0], [0], [0], marker="^", color=BASE_COLOUR, markersize=7, linestyle="none", zorder=5)
    ax.set_proj_type("ortho")
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo), zoom=0.9)  # room inside the axes for the labels
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(nbins=3, steps=[1, 2, 2.5, 5, 10]))
        axis.set_pane_color((0.96, 0.96, 0.96, 1.0))
    ax.tick_params(labelsize=7, pad=0)
    ax.set_xlabel("x", labelpad=-2)
    ax.set_ylabel("y", labelpad=-2)
    ax.set_zlabel("z", labelpad=-2)
