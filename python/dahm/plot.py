"""Pictures in the manner of the paper's Figures 4, 11 and 12: obstacle cells
and shapes, the manipulator's modules and the end and target frames.

2D answers are drawn in the plane (Figure 11), each module as the hull of
its corners, a VGT also as its truss. 3D answers are drawn on real 3D axes
and projected on the yz-plane (Figure 12): `draw` with no `ax` makes both
panels; with an `ax` it draws in 3D on a 3D axes (projection="3d") and the
yz projection on a 2D one. Obstacles given as a `dahm.Obstacles` are drawn
as their shapes (over their grid's cells in 2D). Needs matplotlib
(`pip install 'dahm[plot]'`).

A 3D panel is meant to judge a collision: an orthographic view with equal
scales, obstacle cells as solid shaded voxels (coplanar faces merged, cut
at the axes' box), shapes and modules as opaque shaded faces (a hull's
coplanar triangles merged; curved surfaces and meshes without edge lines,
so no triangle diagonals), every other module a shade darker, all faces
sorted back to front together (tiled to the modules' size, so that a large
face cannot be drawn over a module in front of it). The view is the one of
a few in which the obstacles hide the least of the chain; obstacle faces
that still would hide a module are cut away, drawn as their outline only,
so that the chain is seen through them.

Every picture shows the whole scene: the chain, the target, the base and
the obstacles (as far as the grid reaches; a 3D panel the cells up to a
quarter of the chain's size beyond it, far ones would shrink the chain to
a speck); panels of one figure (`draw_steps`, `draw_plan`) share their
limits.

Colours (fixed, so that pictures can be checked): occupied cells grey
(`CELL_COLOUR`), shapes red (`SHAPE_COLOUR`), modules blue
(`MODULE_COLOUR`); the first colliding module orange (`COLLIDE_COLOUR`), the
module that escaping re-chose gold (`ESCAPE_COLOUR`), modules that meet
another module of the chain (docs/algorithm.md §16) pink (`SELF_COLOUR`);
the base a black triangle; a frame's x, y and z axes red, green and purple
(`AXIS_COLOURS`), the end frame's solid, the target's dashed. The legend
says all of it and stays off the obstacles: outside the axes in the
figures made here, beside axes given by the caller when their figure has
room there, else in their emptiest corner.

`workspace` draws a workspace map (`dahm.workspace`): a heat map in 2D,
three projections in 3D.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from ._hull import hull2, hull3_triangles
from ._maps import log_share, summary
from ._saved import check_out_path
from .errors import DahmError, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator
from .obstacles import Obstacles
from .plan import Plan, check_made_for
from .solution import Solution, TraceStep
from .track import Track
from .viewer.poses import check_solution
from .workspace import Workspace

MODULE_COLOUR = "tab:blue"
SHAPE_COLOUR = "tab:red"
CELL_COLOUR = "0.55"
#: Modules that meet another module of the chain.
SELF_COLOUR = "tab:pink"
SELF_LABEL = "meets another module"
#: The first module that collides with an obstacle.
COLLIDE_COLOUR = "tab:orange"
COLLIDE_LABEL = "colliding module"
#: The module that escaping re-chose (the trace's m_pos).
ESCAPE_COLOUR = "gold"
ESCAPE_LABEL = "escaping module"
#: A frame's x, y and z axes.
AXIS_COLOURS = ("tab:red", "tab:green", "tab:purple")
BASE_COLOUR = "black"
#: Cells of a workspace map that some configuration reaches but none collision-free.
UNFREE_COLOUR = "0.8"
#: The 3D panels' view: elevation and azimuth in degrees (matplotlib's).
VIEW = (24.0, -58.0)

#: The most pixels a saved picture may have (8192 x 8192), and the most on
#: one side: a larger one is refused before it is rasterised (``dpi=10**6``
#: ran out of memory inside matplotlib).
MAX_PIXELS = 8192 * 8192
MAX_SIDE = 16384

_TRUSS_COLOUR = "navy"
_CELL_EDGE = "0.25"
_CUT_EDGE = (0.25, 0.25, 0.25, 0.8)


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        raise DahmError("plotting needs matplotlib: pip install 'dahm[plot]'") from None
    return plt


def picture_path(
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes], name: str = "path", example: str = "steps.png"
) -> str:
    """A picture file to write, checked before anything is drawn: a name in
    a folder that exists, not a folder, of a format matplotlib writes (by
    the file's extension; `dahm solve --plot` checks its file with this).
    Arguments and return as for `dahm._saved.check_out_path`.

    Raises:
        InvalidInputError: naming ``name`` and what is wrong.
        DahmError: without matplotlib.
    """
    p = check_out_path(path, name, example)
    _pyplot()
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    if os.path.splitext(p)[1].lstrip(".").lower() not in formats:
        raise InvalidInputError(
            f"{name}: {p!r} has no picture format matplotlib writes ({', '.join(sorted(formats))}); "
            f"give a file name such as {example}"
        )
    return p


def _target(value: Any, dim: int) -> np.ndarray | None:
    """The target frame to draw, or None: read as a solve reads it (finite,
    rigid; a near-rigid one projected, docs/algorithm.md §1.1)."""
    if value is None:
        return None
    return _core.rigid_frame(dim, cv.as_matrix(value, "target", dim), "target")


def _title(value: Any) -> str | None:
    if value is not None and not isinstance(value, str):
        raise InvalidInputError(f"title must be a string or None, got {type(value).__name__}")
    return value


def _config(value: Any, m: Manipulator) -> np.ndarray:
    """One configuration of `m`; a result object is named, with what to pass instead."""
    hints = {Solution: "sol.config, or use draw_steps", Plan: "draw_plan", Track: "draw_plan"}
    for kind, hint in hints.items():
        if isinstance(value, kind):
            raise InvalidInputError(
                f"config must be a configuration, one index per module, got a dahm.{kind.__name__} (pass {hint})"
            )
    return cv.as_config(value, "config", m.n_modules)


def _check_pixels(fig: Any, dpi: Any, lower: str = "dpi") -> int:
    """``dpi``, checked: an integer >= 1 at which ``fig`` stays within
    `MAX_PIXELS` and `MAX_SIDE` (``lower`` names what to lower otherwise)."""
    dpi = cv.as_int(dpi, "dpi", 1)
    width, height = (float(v) * dpi for v in fig.get_size_inches())
    if width * height > MAX_PIXELS or max(width, height) > MAX_SIDE:
        raise InvalidInputError(
            f"the picture would be {width:.0f}x{height:.0f} pixels (at {dpi} dpi); at most {MAX_PIXELS} "
            f"(8192x8192), and {MAX_SIDE} a side, are written: lower {lower}"
        )
    return dpi


def _axes(ax: Any, name: str = "ax") -> Any:
    """``ax`` if it is matplotlib axes (an error naming ``name`` otherwise)."""
    from matplotlib.axes import Axes

    if not isinstance(ax, Axes):
        raise InvalidInputError(f"{name} must be matplotlib axes, got {type(ax).__name__}")
    return ax


def _split(obstacles):
    """(grid, shapes, drawings) of the obstacles argument: each shape's
    drawing by the core, in the base frame (`Obstacles`' ``_core.drawings``,
    as the viewer draws them)."""
    if obstacles is None:
        return None, (), []
    if isinstance(obstacles, Obstacles):
        return obstacles.grid, obstacles.shapes, obstacles._core.drawings()
    if isinstance(obstacles, ObstacleGrid):
        return obstacles, (), []
    raise InvalidInputError(
        f"obstacles must be a dahm.ObstacleGrid, a dahm.Obstacles or None, got {type(obstacles).__name__}"
    )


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


def _draw_shape_plane(ax, shape, drawing, axes):
    """A shape on 2D axes: its outline in 2D, its projection on `axes` in 3D."""
    import matplotlib.patches as mpatches
    from matplotlib.collections import PolyCollection

    vertices, triangles = drawing
    style = dict(facecolor=SHAPE_COLOUR, edgecolor="darkred", alpha=0.55, linewidth=0.8, zorder=2)
    if vertices.shape[1] == 2:
        ax.add_patch(mpatches.Polygon(vertices, closed=True, **style))
    elif shape.kind == "mesh":
        tris = vertices[triangles][:, :, axes]
        ax.add_collection(PolyCollection(tris, facecolor=SHAPE_COLOUR, edgecolor="none", alpha=0.55, zorder=2))
    else:
        ax.add_patch(mpatches.Polygon(hull2(vertices[:, axes]), closed=True, **style))


def _module_corners(m: Manipulator, config) -> list[np.ndarray]:
    """Each module's corners in the base frame."""
    frames = m.module_frames(config)
    return [
        mod.corners[j] @ frames[i][:-1, :-1].T + frames[i][:-1, -1] for i, (mod, j) in enumerate(zip(m.modules, config))
    ]


def _meeting(m: Manipulator, config) -> set[int]:
    """The modules that meet another module of the chain (docs/algorithm.md §16)."""
    return {i for pair in m.self_collisions(config) for i in pair}


# ----------------------------------------------------------------- roles, limits and the legend
class _Roles:
    """Each module's colour and the roles present (for the legend)."""

    def __init__(self, n: int, meeting: Iterable[int], colliding: int | None, escaping: int | None) -> None:
        self.colours = [MODULE_COLOUR] * n
        self.present: list[str] = []
        meeting = set(meeting)
        for label, colour, which in (
            (SELF_LABEL, SELF_COLOUR, meeting),
            (ESCAPE_LABEL, ESCAPE_COLOUR, set() if escaping is None else {escaping}),
            (COLLIDE_LABEL, COLLIDE_COLOUR, set() if colliding is None else {colliding}),
        ):
            for i in which:
                if 0 <= i < n:
                    self.colours[i] = colour
            if which:
                self.present.append(label)

    def raised(self, i: int) -> bool:
        return self.colours[i] != MODULE_COLOUR


def _first_collision(m: Manipulator, config, grid, shapes, obstacles) -> int | None:
    """The first module that collides: with the shapes when there are any
    (exactly: the grid is conservative), else with the grid's cells."""
    if obstacles is None:
        return None
    if isinstance(obstacles, Obstacles) and shapes:
        return obstacles.first_collision(m, config, "exact")
    return grid.first_collision(m, config) if grid is not None else None


def _scene_bounds(
    m: Manipulator, configs, grid, shapes, drawings, targets, near: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The box (lo, hi) that holds the scene: the chains of `configs`, the
    base, the targets and the obstacles (shapes and occupied cells, as far
    as the grid reaches), with a margin. With `near` (3D panels, where far
    obstacles would shrink the chain to a speck) the cells only as far as
    a quarter of the chain's size beyond its box (shapes, placed on purpose, whole)."""
    pts = [np.zeros((1, m.dim))]
    for config in configs:
        pts.extend(_module_corners(m, config))
        pts.append(m.module_frames(config)[:, :-1, -1])
    for t in targets:
        if t is not None:
            pts.append(t[:-1, -1][None])
    chain = np.concatenate(pts)
    lo, hi = chain.min(axis=0), chain.max(axis=0)
    scale = max(float((hi - lo).max()), m.l_min * 0.1, 1e-9)
    reach_lo, reach_hi = lo - 0.25 * scale, hi + 0.25 * scale
    lo, hi = lo - 0.1 * scale, hi + 0.1 * scale  # the frames' axes and the modules' edges
    h = grid.half_size if grid is not None else np.inf
    olo, ohi = np.full(m.dim, np.inf), np.full(m.dim, -np.inf)

    def take(plo, phi, whole: bool) -> None:
        nonlocal olo, ohi
        plo, phi = np.clip(plo, -h, h), np.clip(phi, -h, h)
        if near and not whole:
            plo, phi = np.maximum(plo, reach_lo), np.minimum(phi, reach_hi)
            if np.any(plo > phi):
                return
        olo, ohi = np.minimum(olo, plo), np.maximum(ohi, phi)

    for vertices, _ in drawings:
        if len(vertices):
            take(vertices.min(axis=0), vertices.max(axis=0), True)
    if grid is not None and (m.dim == 2 or not shapes or not near) and grid.occupancy.any():
        idx = np.argwhere(grid.occupancy)
        take(idx.min(axis=0) * grid.cell_size - h, (idx.max(axis=0) + 1) * grid.cell_size - h, False)
    seen = olo <= ohi
    lo = np.where(seen, np.minimum(lo, olo - 0.02 * scale), lo)
    hi = np.where(seen, np.maximum(hi, ohi + 0.02 * scale), hi)
    return lo, hi


def _legend_entries(dim: int, has_cells: bool, has_shapes: bool, roles: Sequence[str], target: bool):
    """(handles, labels) saying what every colour and line style means."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    items: list[tuple[Any, str]] = [(Patch(facecolor=MODULE_COLOUR, edgecolor=_TRUSS_COLOUR), "module")]
    colours = {SELF_LABEL: SELF_COLOUR, ESCAPE_LABEL: ESCAPE_COLOUR, COLLIDE_LABEL: COLLIDE_COLOUR}
    for label in (COLLIDE_LABEL, ESCAPE_LABEL, SELF_LABEL):
        if label in roles:
            items.append((Patch(facecolor=colours[label], edgecolor=_TRUSS_COLOUR), label))
    if has_cells:
        items.append((Patch(facecolor=CELL_COLOUR, edgecolor=_CELL_EDGE), "occupied cells"))
    if has_shapes:
        items.append((Patch(facecolor=SHAPE_COLOUR, edgecolor="darkred"), "obstacle shapes"))
    items.append((Line2D([], [], marker="^", color=BASE_COLOUR, linestyle="none", markersize=7), "base"))
    items.append((Line2D([], [], color="0.2", linewidth=1.6), "end frame (solid)"))
    if target:
        items.append((Line2D([], [], color="0.2", linewidth=1.6, linestyle="--"), "target frame (dashed)"))
    for k in range(dim):
        items.append((Line2D([], [], color=AXIS_COLOURS[k], linewidth=2.2), f"{'xyz'[k]} axis"))
    return [h for h, _ in items], [label for _, label in items]


def _merge_entries(panels: Iterable[Any]):
    """The legend entries of drawn panels, each label once, in order."""
    seen: dict[str, Any] = {}
    for ax in panels:
        for h, label in zip(*getattr(ax, "_dahm_legend", ((), ()))):
            seen.setdefault(label, h)
    order = [label for label in seen]
    fixed = ["module", COLLIDE_LABEL, ESCAPE_LABEL, SELF_LABEL, "occupied cells", "obstacle shapes", "base"]
    fixed += ["end frame (solid)", "target frame (dashed)", "x axis", "y axis", "z axis"]
    order.sort(key=lambda s: fixed.index(s) if s in fixed else len(fixed))
    return [seen[label] for label in order], order


def _ink(buf: np.ndarray, box, height: int) -> int:
    """Pixels of a rendered buffer that are not white inside a display box."""
    x0, x1 = max(int(box.x0), 0), min(int(np.ceil(box.x1)), buf.shape[1])
    y0, y1 = max(int(height - box.y1), 0), min(int(np.ceil(height - box.y0)), buf.shape[0])
    if x1 <= x0 or y1 <= y0:
        return 0
    return int((buf[y0:y1, x0:x1, :3].min(axis=-1) < 235).sum())


def _legend_off_the_picture(ax, handles, labels) -> Any:
    """An axes legend beside the axes when the figure has room for it there,
    else in the corner of the axes where it covers the least of the picture."""
    fig = ax.figure
    style = dict(fontsize=7, framealpha=0.9)
    try:
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba())
    except (AttributeError, TypeError, ValueError):  # a canvas that cannot render to pixels
        return ax.legend(handles, labels, loc="best", **style)
    renderer = fig.canvas.get_renderer()
    legend = ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **style)
    e = legend.get_window_extent(renderer)
    if (
        e.x1 <= fig.bbox.x1 - 2
        and e.y0 >= fig.bbox.y0
        and not any(other is not ax and e.overlaps(other.get_window_extent(renderer)) for other in fig.axes)
    ):
        return legend
    best = None
    for loc in ("upper right", "upper left", "lower left", "lower right"):
        legend = ax.legend(handles, labels, loc=loc, **style)
        ink = _ink(buf, legend.get_window_extent(renderer), buf.shape[0])
        if best is None or ink < best[0]:
            best = (ink, loc)
    assert best is not None
    return ax.legend(handles, labels, loc=best[1], **style)


# ----------------------------------------------------------------- 2D panels (the plane, the yz projection)
def _draw_frame(ax, g, axes, style, scale):
    """The frame's axes (x, y, z in `AXIS_COLOURS`) in the drawn coordinates:
    solid for the end, dashed for the target."""
    origin = g[:-1, -1][axes]
    for k in range(len(g) - 1):
        tip = origin + 0.08 * scale * g[:-1, k][axes]
        ax.plot(*np.stack([origin, tip]).T, style, color=AXIS_COLOURS[k], linewidth=1.6, zorder=6)


def _draw_plane(ax, m: Manipulator, config, grid, shapes, drawings, target, axes, roles: _Roles, bounds):
    """The picture on 2D axes: the plane (2D) or the yz projection (3D)."""
    if grid is not None:
        occ = grid.occupancy
        if grid.dim == 3:
            occ = np.asarray(occ.any(axis=0))  # seen along x, as the paper's projection
        h = grid.half_size
        ax.imshow(
            occ.T,
            origin="lower",
            extent=(-h, h, -h, h),
            cmap="Greys",
            vmin=0,
            vmax=1.6,
            interpolation="nearest",
            zorder=1,
        )
    for shape, drawing in zip(shapes, drawings):
        _draw_shape_plane(ax, shape, drawing, axes)
    corners = _module_corners(m, config)
    for i, c in enumerate(corners):
        ring = hull2(c[:, axes])
        raised = roles.raised(i)  # a colliding, escaping or meeting module: nearly opaque, above the others
        ax.fill(
            *ring.T,
            facecolor=roles.colours[i],
            edgecolor="none",
            alpha=0.9 if raised else 0.6,
            zorder=3.5 if raised else 3,
        )
        if m.dim == 2 and len(c) == 4:
            # A VGT's truss (corners A, B, C, D): AB, BC, CD, DA and the diagonal AC.
            links = c[[0, 1, 2, 3, 0, 2]]
            ax.plot(*links.T, color=_TRUSS_COLOUR, linewidth=0.6, zorder=3)
    frames = m.module_frames(config)
    spine = frames[:, :-1, -1]
    ax.plot(*spine[:, axes].T, color=_TRUSS_COLOUR, linewidth=0.8, marker=".", markersize=2, zorder=4)
    ax.plot(
        [0], [0], marker="^", color=BASE_COLOUR, markersize=7, linestyle="none", zorder=5, clip_on=False
    )  # the base
    _draw_frame(ax, frames[-1], axes, "-", m.l_min)
    if target is not None:
        _draw_frame(ax, target, axes, "--", m.l_min)
    lo, hi = bounds
    ax.set_xlim(lo[axes[0]], hi[axes[0]])
    ax.set_ylim(lo[axes[1]], hi[axes[1]])
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[axes[0]])
    ax.set_ylabel("xyz"[axes[1]])
    ax.tick_params(labelsize=8)


# ----------------------------------------------------------------- 3D panels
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


# ----------------------------------------------------------------- the public pictures
def _bounds(m: Manipulator, configs, grid, shapes, drawings, targets):
    """The boxes of the 3D panels (obstacles near the chain) and of the plane
    or projection panels (the whole scene), and the 3D panels' view."""
    whole = _scene_bounds(m, configs, grid, shapes, drawings, targets)
    if m.dim == 2:
        return (whole, whole), VIEW
    near = _scene_bounds(m, configs, grid, shapes, drawings, targets, near=True)
    return (near, whole), _choose_view(m, configs, grid, near)


def _panel(ax, m, config, grid, shapes, drawings, target, roles, bounds, view=VIEW):
    """Draws one panel (3D or plane) on its box of `bounds` (3D, plane) and
    remembers its legend entries on it."""
    if getattr(ax, "name", "") == "3d":
        if m.dim != 3:
            raise InvalidInputError("a 2D manipulator is drawn on 2D axes, not on a 3D one")
        _draw_space(ax, m, config, grid, shapes, drawings, target, roles, bounds[0], view)
    else:
        _draw_plane(ax, m, config, grid, shapes, drawings, target, [0, 1] if m.dim == 2 else [1, 2], roles, bounds[1])
    ax._dahm_legend = _legend_entries(m.dim, grid is not None, bool(shapes), roles.present, target is not None)


def _module_index(value, name: str, n: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < n:
        raise InvalidInputError(f"{name} must be a module index in [0, {n}) or None, got {cv.shown(value)}")
    return int(value)


def draw(
    m: Manipulator,
    config: npt.ArrayLike,
    obstacles: ObstacleGrid | Obstacles | None = None,
    target: npt.ArrayLike | None = None,
    ax: Any = None,
    title: str | None = None,
    legend: bool = True,
    *,
    colliding: int | str | None = "first",
    escaping: int | None = None,
) -> Any:
    """Draws one configuration: the first module that collides with an
    obstacle in `COLLIDE_COLOUR`, modules that meet another module of the
    chain (docs/algorithm.md §16) in `SELF_COLOUR`, each with a legend entry.

    Args:
        m: The manipulator.
        config: Its configuration (one index per module).
        obstacles: A `dahm.ObstacleGrid` (cells), a `dahm.Obstacles` (its
            shapes; in 2D and in projection over its grid's cells) or None.
        target: The target frame (drawn dashed), or None.
        ax: Matplotlib axes; default a new figure, for a 3D manipulator with a
            3D panel and the yz projection (the 3D axes is returned). A 3D
            manipulator is drawn in 3D on a 3D axes, projected on yz on a 2D one.
        title: The panel's title.
        legend: Whether to draw the legend: outside the axes in a new
            figure; beside given axes if their figure has room there, else
            in their emptiest corner.
        colliding: The module to draw as colliding (0-based), None for none,
            or "first" (the default): the first module that collides (with
            the shapes exactly when there are any, else with the cells).
        escaping: The module to draw as the one escaping re-chose (0-based), or None.

    Returns:
        The axes drawn on.

    Raises:
        InvalidInputError: for obstacles of another type, a bad module
            index, a config that is not one (a `dahm.Solution` named), a
            target that is not a rigid frame, a title not a string, a legend
            not a bool, ``ax`` that is not matplotlib axes, or a 2D
            manipulator on 3D axes.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    config = _config(config, m)
    target = _target(target, m.dim)
    title = _title(title)
    legend = cv.as_bool(legend, "legend")
    grid, shapes, drawings = _split(obstacles)
    if isinstance(colliding, str):
        if colliding != "first":
            raise InvalidInputError(f"colliding must be a module index, None or 'first', got {cv.shown(colliding)}")
        hit = _first_collision(m, config, grid, shapes, obstacles)
    else:
        hit = _module_index(colliding, "colliding", m.n_modules)
    roles = _Roles(m.n_modules, _meeting(m, config), hit, _module_index(escaping, "escaping", m.n_modules))
    bounds, view = _bounds(m, [config], grid, shapes, drawings, [target])
    plt = _pyplot()
    made = ax is None
    if not made:
        _axes(ax)
    if made:
        if m.dim == 2:
            span = bounds[1][1] - bounds[1][0]
            aspect = float(np.clip(span[0] / span[1], 0.5, 2.0))
            fig, ax = plt.subplots(figsize=(1.0 + 4.3 * aspect + (1.9 if legend else 0.0), 5.2), layout="constrained")
            panels = [ax]
        else:
            span = bounds[1][1] - bounds[1][0]
            wide = 4.4 * float(np.clip(span[1] / span[2], 0.45, 2.0))  # the yz panel's width
            fig = plt.figure(figsize=(6.0 + 0.9 + wide + (1.9 if legend else 0.0), 5.4), layout="constrained")
            fig.get_layout_engine().set(w_pad=0.12, h_pad=0.08)  # a 3D axes' labels can lie outside what it sees
            grid_spec = fig.add_gridspec(1, 2, width_ratios=(6.0, 0.9 + wide))
            panels = [fig.add_subplot(grid_spec[0], projection="3d"), fig.add_subplot(grid_spec[1])]
    else:
        panels = [ax]
    for panel in panels:
        _panel(panel, m, config, grid, shapes, drawings, target, roles, bounds, view)
        if title:
            panel.set_title(title if len(panels) == 1 or panel is panels[0] else "yz projection", fontsize=9)
    if legend:
        handles, labels = _merge_entries(panels)
        if made:  # beside the last panel (constrained layout makes room for it)
            panels[-1].legend(
                handles, labels, loc="upper left", bbox_to_anchor=(1.03, 1.0), borderaxespad=0.0, fontsize=8
            )
        else:
            _legend_off_the_picture(ax, handles, labels)
    if made:
        panels[0].figure.draw_without_rendering()  # lays out with the labels' final sizes (one pass falls short)
    return panels[0]


def save(ax: Any, path: str | bytes | os.PathLike[str] | os.PathLike[bytes], dpi: int = 130) -> None:
    """Saves the figure of `ax`.

    Args:
        ax: Axes `draw` drew on.
        path: The file (PNG by its extension).
        dpi: Dots per inch, an integer >= 1; the picture at most
            `MAX_PIXELS` pixels and `MAX_SIDE` a side.

    Raises:
        InvalidInputError: for ``ax`` that is not matplotlib axes, a bad
            dpi, or a path that `picture_path` refuses.
    """
    fig = _axes(ax).figure
    dpi = _check_pixels(fig, dpi)
    path = picture_path(path, "path", "answer.png")
    fig.savefig(path, dpi=dpi)


def _strip(plt, m: Manipulator, n: int, path: str | None):
    """A figure of `n` panels side by side (3D: 3D panels over yz
    projections); one to be saved to ``path`` checked for its pixels before
    anything is drawn."""
    fig = plt.figure(figsize=(3.3 * n, 4.3) if m.dim == 2 else (4.0 * n, 8.6), layout="constrained")
    if path is not None:
        try:
            _check_pixels(fig, 130, "max_panels")
        except InvalidInputError:
            plt.close(fig)
            raise
    if m.dim == 2:
        return fig, [[fig.add_subplot(1, n, k + 1)] for k in range(n)]
    fig.get_layout_engine().set(w_pad=0.12, h_pad=0.08)  # a 3D axes' labels can lie outside what the layout sees
    grid_spec = fig.add_gridspec(2, n, height_ratios=(1.3, 1.0))
    return fig, [
        [fig.add_subplot(grid_spec[0, k], projection="3d"), fig.add_subplot(grid_spec[1, k])] for k in range(n)
    ]


def _finish_strip(fig, columns, title: str, path) -> None:
    handles, labels = _merge_entries(p for col in columns for p in col)
    columns_fit = max(1, int(fig.get_figwidth() / 1.75))  # entries of about 1.6 inches
    rows = -(-len(labels) // min(len(labels), columns_fit))
    fig.legend(handles, labels, loc="outside lower center", ncols=-(-len(labels) // rows), fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.draw_without_rendering()  # lays out with the labels' final sizes (one pass falls short)
    if path is not None:
        fig.savefig(path, dpi=130)  # its pixels checked by _strip


def _step_roles(trace, k: int) -> tuple[int | None, int | None]:
    """(colliding, escaping) of the configuration after trace step k: the
    module the next first-collision found (None when collision-free) and
    the module the escaping before it re-chose."""
    colliding = escaping = None
    for s in trace[k + 1 :]:
        if s.step in ("inverse-kinematics", "reconfiguration"):
            break
        if s.step == "first-collision":
            colliding = s.m_col
            break
    for s in reversed(trace[:k]):
        if s.step in ("inverse-kinematics", "reconfiguration"):
            break
        if s.step == "escaping":
            escaping = s.m_pos
            break
    return colliding, escaping


def draw_steps(
    m: Manipulator,
    sol: Solution,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None,
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes] | None = None,
    max_panels: int = 6,
) -> Any:
    """The configurations after inverse kinematics and after each
    reconfiguration, side by side like the paper's Figure 4, on shared
    limits (3D: 3D panels over the yz projections). In each the module that
    the next first-collision finds is `COLLIDE_COLOUR` and the module the
    escaping before it re-chose `ESCAPE_COLOUR`; the titles say them (1-based,
    as `dahm solve` prints them).

    Args:
        m: The manipulator.
        sol: A solution with its trace (``trace=True``).
        obstacles: As for `draw`.
        target: The target frame, or None.
        path: Where to save the figure, or None.
        max_panels: The most panels (the last one the answer).

    Returns:
        The matplotlib figure.

    Raises:
        InvalidInputError: for ``sol`` that is not a `dahm.Solution` or is
            one of another dimension or module count, ``max_panels`` < 1, or a path that `picture_path` refuses.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    if not isinstance(sol, Solution):
        raise InvalidInputError(f"sol must be a dahm.Solution, got {type(sol).__name__}")
    check_solution(m, sol, "sol")
    max_panels = cv.as_int(max_panels, "max_panels", 1)
    path = None if path is None else picture_path(path)
    target = _target(target, m.dim)
    grid, shapes, drawings = _split(obstacles)
    plt = _pyplot()
    trace = list(sol.trace)
    picks = [k for k, s in enumerate(trace) if s.step in ("inverse-kinematics", "reconfiguration")]
    if len(picks) > max_panels:
        picks = picks[: max_panels - 1] + picks[-1:]
    if not picks:
        picks, trace = [0], [TraceStep("answer", None, None, np.asarray(sol.config))]
    configs = [cv.as_config(trace[k].config, "config", m.n_modules) for k in picks]
    bounds, view = _bounds(m, configs, grid, shapes, drawings, [target])
    fig, columns = _strip(plt, m, len(picks), path)
    for n, (col, k, config) in enumerate(zip(columns, picks, configs)):
        colliding, escaping = _step_roles(trace, k) if len(trace) > 1 else (None, None)
        roles = _Roles(m.n_modules, _meeting(m, config), colliding, escaping)
        notes = []
        if escaping is not None:
            notes.append(f"escaped at {escaping + 1}")
        notes.append("collision-free" if colliding is None else f"collides at {colliding + 1}")
        for p, panel in enumerate(col):
            _panel(panel, m, config, grid, shapes, drawings, target, roles, bounds, view)
            if p == 0:
                panel.set_title(f"{n + 1}. {trace[k].step}\n{', '.join(notes)}", fontsize=9)
    _finish_strip(fig, columns, f"status {sol.status}, error {sol.error:.4f}, loops {sol.loops}", path)
    return fig


def draw_plan(
    m: Manipulator,
    plan: Any,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None = None,
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes] | None = None,
    max_panels: int = 6,
) -> Any:
    """A plan's configurations side by side on shared limits: its start,
    steps evenly spaced and its goal; for a track, its start and the
    configuration of each target taken (3D: 3D panels over the yz
    projections; `dahm.view` animates the switches).

    Args:
        m: The manipulator.
        plan: A `dahm.Plan` or a `dahm.Track`.
        obstacles: As for `draw`.
        target: The target frame of a plan, or None (a track's panels show
            their own targets).
        path: Where to save the figure, or None.
        max_panels: The most panels, at least 2 (the first the start, the
            last the goal).

    Returns:
        The matplotlib figure.

    Raises:
        InvalidInputError: for ``plan`` that is not a `dahm.Plan` or
            `dahm.Track`, or made for another manipulator (as `dahm.check_plan`
            refuses it), ``max_panels`` < 2, or a path that `picture_path`
            refuses.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    if not isinstance(plan, (Plan, Track)):
        raise InvalidInputError(f"plan must be a dahm.Plan or a dahm.Track, got {type(plan).__name__}")
    named = [(f"plan.plans[{k}]", p) for k, p in enumerate(plan.plans)] if isinstance(plan, Track) else [("plan", plan)]
    check_made_for(m, named, "draw")
    max_panels = cv.as_int(max_panels, "max_panels", 2)
    path = None if path is None else picture_path(path, example="plan.png")
    grid, shapes, drawings = _split(obstacles)
    plt = _pyplot()
    tracked = isinstance(plan, Track)
    if isinstance(plan, Track):  # (not `tracked`: mypy narrows only on isinstance itself)
        configs = [plan.plans[0].configs[0], *plan.configs] if plan.plans else []
        targets = [None, *(s.target for s in plan.solutions)]
        title = f"track: status {plan.status}, {len(plan.plans)} of {plan.n_targets} targets"
    else:
        target = _target(target, m.dim)
        configs, targets = list(plan.configs), [target] * len(plan.configs)
        title = f"plan: status {plan.status}, {plan.n_steps} steps, {plan.n_switches} switches"
    count = min(len(configs), max_panels)
    picks = sorted({int(round(k)) for k in np.linspace(0, len(configs) - 1, count)})
    if not picks:
        fig = plt.figure(figsize=(4.0, 2.0), layout="constrained")
        fig.suptitle(title, fontsize=10)
        if path is not None:
            fig.savefig(path, dpi=130)
        return fig
    shown = [cv.as_config(configs[k], "config", m.n_modules) for k in picks]
    bounds, view = _bounds(m, shown, grid, shapes, drawings, [targets[k] for k in picks])
    fig, columns = _strip(plt, m, len(picks), path)
    for col, k, config in zip(columns, picks, shown):
        if k == 0:
            label = "start"
        elif tracked:
            label = f"target {k}"
        else:
            label = "goal" if k == len(configs) - 1 else f"after step {k}"
        hit = _first_collision(m, config, grid, shapes, obstacles)
        roles = _Roles(m.n_modules, _meeting(m, config), hit, None)
        for p, panel in enumerate(col):
            _panel(panel, m, config, grid, shapes, drawings, targets[k], roles, bounds, view)
            if p == 0:
                panel.set_title(label, fontsize=9)
    _finish_strip(fig, columns, title, path)
    return fig


def _map_image(ax, free, counts, total, extent, which, norm, cmap):
    """One heat map of a map (or a projection of one): log share of
    configurations per cell, cells reached but never collision-free grey."""
    shown = free if which == "free" else counts
    image = ax.imshow(
        log_share(shown, total).T, origin="lower", extent=extent, cmap=cmap, norm=norm, interpolation="nearest"
    )
    if which == "free":
        unfree = (counts > 0) & (free == 0)
        if unfree.any():
            ax.imshow(
                np.where(unfree, 1.0, np.nan).T,
                origin="lower",
                extent=extent,
                cmap=_flat_cmap(UNFREE_COLOUR),
                vmin=0,
                vmax=1,
                interpolation="nearest",
            )
    return image


def _flat_cmap(colour):
    from matplotlib.colors import ListedColormap

    return ListedColormap([colour])


def workspace(
    ws: Workspace,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    which: str = "free",
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes] | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
) -> Any:
    """Pictures of a workspace map (`dahm.workspace`, docs/algorithm.md §18),
    to compare manipulators at a glance.

    2D: a heat map over the mapped square. 3D: three projections, the map
    summed along z (the xy plane), along y (xz) and along x (yz). Colour: the
    log10 share of all configurations whose end origin lies in the cell (or
    column), one colour bar for all panels; with ``which="free"`` the
    collision-free configurations, and cells that some configuration reaches
    but none collision-free in light grey (`UNFREE_COLOUR`); white: never
    reached. The title gives the numbers: exact or sampled, the
    collision-free share (± its uncertainty when sampled), the reachable
    area (volume) and the part reached collision-free.

    Args:
        ws: The map.
        obstacles: A grid or shapes to draw over it (2D: their occupied cells
            in translucent black; 3D: outlines of their projected cells), or None.
        which: "free" (collision-free configurations, the default) or "all".
        axes: Matplotlib axes to draw on: one in 2D, three in 3D (default a
            new figure).
        title: A title before the numbers.
        path: Where to save the figure (PNG by its extension), or None.
        vmin: The log10 share at the bottom of the colour scale (default the
            map's least); give two maps the same `vmin` and `vmax` to compare
            them.
        vmax: The log10 share at its top (default the map's largest).

    Returns:
        The matplotlib figure.

    Raises:
        InvalidInputError: for something that is not a `dahm.Workspace`, a bad
            `which`, the wrong number of axes, obstacles of another
            dimension, a `vmin` or `vmax` not finite or `vmin` > `vmax`, or a
            path that `picture_path` refuses.
        DahmError: without matplotlib.
    """
    if not isinstance(ws, Workspace):
        raise InvalidInputError(f"ws must be a dahm.Workspace, got {type(ws).__name__}")
    if which not in ("free", "all"):
        raise InvalidInputError(f"which must be 'free' or 'all', got {cv.shown(which)}")
    vmin = None if vmin is None else cv.as_float(vmin, "vmin")
    vmax = None if vmax is None else cv.as_float(vmax, "vmax")
    path = None if path is None else picture_path(path, example="workspace.png")
    title = _title(title)
    grid, _, _ = _split(obstacles)
    if grid is not None and grid.dim != ws.dim:
        raise InvalidInputError(f"obstacles are {grid.dim}D, the map is {ws.dim}D")
    # (the two axes shown, the axis summed along) per panel
    views = [((0, 1), None)] if ws.dim == 2 else [((0, 1), 2), ((0, 2), 1), ((1, 2), 0)]
    layers = []
    for _, along in views:
        if along is None:
            layers.append((ws.free, ws.counts))
        else:
            layers.append((ws.free.sum(axis=along), ws.counts.sum(axis=along)))
    values = [log_share(f if which == "free" else c, ws.total) for f, c in layers]
    finite = np.concatenate([v[np.isfinite(v)] for v in values])
    lo = float(finite.min()) if finite.size else -1.0
    hi = float(finite.max()) if finite.size else 0.0
    lo, hi = lo if vmin is None else vmin, hi if vmax is None else vmax
    if lo > hi:
        raise InvalidInputError(f"vmin must not exceed vmax: the colour scale would run from {lo:g} down to {hi:g}")
    plt = _pyplot()
    from matplotlib.colors import Normalize

    panels = 1 if ws.dim == 2 else 3
    if axes is None:
        fig, made = plt.subplots(1, panels, figsize=(5.6 * panels, 5.0), squeeze=False)
        axes = list(made[0])
    else:
        axes = [_axes(ax, f"axes[{k}]") for k, ax in enumerate(cv.as_sequence(axes, "axes"))]
        if len(axes) != panels:
            raise InvalidInputError(f"axes must hold {panels} axes for a {ws.dim}D map, got {len(axes)}")
        fig = axes[0].figure
    h = ws.half_size
    extent = (-h, h, -h, h)
    norm = Normalize(lo, hi)
    image = None
    for ax, (shown, along), (free, counts) in zip(axes, views, layers):
        image = _map_image(ax, free, counts, ws.total, extent, which, norm, "viridis")
        if grid is not None:
            occ = grid.occupancy if along is None else grid.occupancy.any(axis=along)
            g = grid.half_size
            if along is None:
                ax.imshow(
                    np.where(occ, 1.0, np.nan).T,
                    origin="lower",
                    extent=(-g, g, -g, g),
                    cmap=_flat_cmap("black"),
                    alpha=0.45,
                    interpolation="nearest",
                )
            else:
                c = (np.arange(grid.n) + 0.5) * grid.cell_size - g
                ax.contour(c, c, occ.T.astype(float), levels=[0.5], colors="black", linewidths=0.8)
        ax.plot([0], [0], marker="^", color="black", markersize=6, linestyle="none")
        ax.set_xlim(-h, h)
        ax.set_ylim(-h, h)
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[shown[0]])
        ax.set_ylabel("xyz"[shown[1]])
        if along is not None:
            ax.set_title(f"{'xyz'[shown[0]]}{'xyz'[shown[1]]}: summed along {'xyz'[along]}", fontsize=9)
    what = "collision-free configurations" if which == "free" else "configurations"
    fig.colorbar(image, ax=axes, shrink=0.85, label=f"log₁₀ share of {what}")
    heading = summary(ws)
    fig.suptitle(f"{title}\n{heading}" if title else heading, fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig
