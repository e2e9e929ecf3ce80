"""A panel on 2D axes: the plane of a 2D chain (the paper's Figure 11), or the yz
projection of a 3D one (Figure 12)."""

from __future__ import annotations

import numpy as np

from .._hull import hull2
from ..model import Manipulator
from .chain import _draw_frame, _module_corners, _Roles
from .style import _TRUSS_COLOUR, BASE_COLOUR, SHAPE_COLOUR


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
