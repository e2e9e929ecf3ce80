"""Pictures in the manner of the paper's Figures 4, 11 and 12: obstacle cells
and shapes, the manipulator's modules and the end and target frames.

2D answers are drawn in the plane (Figure 11), each module as the hull of
its corners, a VGT also as its truss. 3D answers are drawn on real
3D axes and projected on the yz-plane (Figure 12): `draw` with no `ax` makes
both panels; with an `ax` it draws in 3D on a 3D axes (projection="3d") and
the yz projection on a 2D one. Obstacles given as a `dahm.Obstacles` are
drawn as their shapes over their grid's cells. Needs matplotlib
(`pip install 'dahm[plot]'`).

Colours (fixed, so that pictures can be checked): occupied cells grey,
shapes red (`SHAPE_COLOUR`), modules blue (`MODULE_COLOUR`), modules that
meet another module of the chain (docs/algorithm.md §16) pink
(`SELF_COLOUR`, with a legend entry); the end frame's axes solid, the
target's dashed.

`workspace` draws a workspace map (`dahm.workspace`): a heat map in 2D,
three projections in 3D.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from ._hull import hull2, hull3_triangles
from ._maps import log_share, summary
from .errors import DahmError, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator
from .obstacles import Obstacles
from .solution import Solution
from .workspace import Workspace

MODULE_COLOUR = "tab:blue"
SHAPE_COLOUR = "tab:red"
CELL_COLOUR = "0.55"
#: Modules that meet another module of the chain.
SELF_COLOUR = "tab:pink"
SELF_LABEL = "meets another module"
#: Cells of a workspace map that some configuration reaches but none collision-free.
UNFREE_COLOUR = "0.8"


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        raise DahmError("plotting needs matplotlib: pip install 'dahm[plot]'") from None
    return plt


def _split(obstacles):
    """(grid, shapes, base) of the obstacles argument."""
    if obstacles is None:
        return None, (), None
    if isinstance(obstacles, Obstacles):
        return obstacles.grid, obstacles.shapes, obstacles.base
    if isinstance(obstacles, ObstacleGrid):
        return obstacles, (), None
    raise InvalidInputError(
        f"obstacles must be a dahm.ObstacleGrid, a dahm.Obstacles or None, got {type(obstacles).__name__}"
    )


# The hull of 2D points (kept under this name: tests and callers use it).
_hull2 = hull2


def _hull3_faces(points: np.ndarray) -> list[np.ndarray]:
    """The faces of the convex hull of a few 3D points, as point triples
    (empty when the points are collinear)."""
    return [points[t] for t in hull3_triangles(points)]


def _sphere(center, radius, k: int = 24) -> np.ndarray:
    """Points on a circle (2D) or sphere (3D)."""
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    if len(center) == 2:
        return center + radius * np.stack([np.cos(t), np.sin(t)], axis=1)
    u, v = np.meshgrid(t, np.linspace(0, np.pi, k // 2))
    return center + radius * np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1).reshape(-1, 3)


def _to_base(points: np.ndarray, pose: np.ndarray, base: np.ndarray | None) -> np.ndarray:
    """Shape coordinates → world (by the shape's pose) → the base frame."""
    g = pose if base is None else np.linalg.inv(base) @ pose
    return points @ g[:-1, :-1].T + g[:-1, -1]


def _outline(shape, base) -> np.ndarray:
    """Points whose convex hull is the shape (hull-like shapes), in the base frame."""
    kind = shape.kind
    if kind == "box":
        h = shape.half_extents
        local = np.array(list(itertools.product(*[(-x, x) for x in h])))
    elif kind == "ball":
        local = _sphere(shape.center, shape.radius)
    elif kind == "capsule":
        local = np.concatenate([_sphere(p, shape.radius) for p in shape._points])
    else:
        local = shape._points
    return _to_base(local, shape.pose, base)


def _draw_shape_plane(ax, shape, base, axes):
    """A shape on 2D axes: itself in 2D, its projection on `axes` in 3D."""
    import matplotlib.patches as mpatches
    from matplotlib.collections import PolyCollection

    style = dict(facecolor=SHAPE_COLOUR, edgecolor="darkred", alpha=0.55, linewidth=0.8, zorder=2)
    if shape.kind == "polygon":
        ax.add_patch(mpatches.Polygon(_to_base(shape._points, shape.pose, base), closed=True, **style))
    elif shape.kind == "mesh":
        tris = _to_base(shape.vertices, shape.pose, base)[shape.triangles][:, :, axes]
        ax.add_collection(PolyCollection(tris, facecolor=SHAPE_COLOUR, edgecolor="none", alpha=0.55, zorder=2))
    else:
        ax.add_patch(mpatches.Polygon(_hull2(_outline(shape, base)[:, axes]), closed=True, **style))


def _draw_shape_3d(ax, shape, base):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if shape.kind == "mesh":
        faces = _to_base(shape.vertices, shape.pose, base)[shape.triangles]
    elif shape.kind in ("ball", "capsule"):
        pts = _outline(shape, base)
        ax.scatter(*pts.T, s=1, color=SHAPE_COLOUR, alpha=0.5)
        return
    else:
        faces = _hull3_faces(_outline(shape, base))
    ax.add_collection3d(Poly3DCollection(faces, facecolor=SHAPE_COLOUR, edgecolor="darkred", alpha=0.35, linewidth=0.3))


def _module_corners(m: Manipulator, config) -> list[np.ndarray]:
    """Each module's corners in the base frame."""
    frames = m.module_frames(config)
    return [
        mod.corners[j] @ frames[i][:-1, :-1].T + frames[i][:-1, -1] for i, (mod, j) in enumerate(zip(m.modules, config))
    ]


def _draw_frame(ax, g, axes, style, scale, label=None):
    """The frame's axes in the drawn coordinates: solid for the end, dashed for the target."""
    origin = g[:-1, -1][axes]
    for n, (k, colour) in enumerate(zip(axes if len(axes) == 2 else range(3), ("tab:red", "tab:green", "tab:purple"))):
        tip = origin + 0.08 * scale * g[:-1, k][axes]
        ax.plot(*np.stack([origin, tip]).T, style, color=colour, linewidth=1.6, label=label if n == 0 else None)


def _limits(points: np.ndarray, grid, m: Manipulator) -> float:
    lim = np.abs(points).max() + 0.15 * m.l_min
    return min(lim, grid.half_size) if grid is not None else lim


def _meeting(m: Manipulator, config) -> set[int]:
    """The modules that meet another module of the chain (docs/algorithm.md §16)."""
    return {i for pair in m.self_collisions(config) for i in pair}


def _draw_plane(ax, m: Manipulator, config, grid, shapes, base, target, axes, meeting=frozenset()):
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
    for shape in shapes:
        _draw_shape_plane(ax, shape, base, axes)
    corners = _module_corners(m, config)
    labelled = False
    for i, c in enumerate(corners):
        ring = _hull2(c[:, axes])
        meets = i in meeting
        label = SELF_LABEL if meets and not labelled else None
        labelled |= meets
        colour = SELF_COLOUR if meets else MODULE_COLOUR
        ax.fill(*ring.T, facecolor=colour, edgecolor="none", alpha=0.6, zorder=3.5 if meets else 3, label=label)
        if m.dim == 2 and len(c) == 4:
            # A VGT's truss (corners A, B, C, D): AB, BC, CD, DA and the diagonal AC.
            links = c[[0, 1, 2, 3, 0, 2]]
            ax.plot(*links.T, color="navy", linewidth=0.6, zorder=3)
    frames = m.module_frames(config)
    spine = frames[:, :-1, -1]
    ax.plot(*spine[:, axes].T, color="navy", linewidth=0.8, marker=".", markersize=2, zorder=4)
    _draw_frame(ax, frames[-1], axes, "-", m.l_min, "end frame")
    shown = [spine[:, axes]]
    if target is not None:
        _draw_frame(ax, target, axes, "--", m.l_min, "target frame")
        shown.append(target[:-1, -1][axes][None])
    lim = _limits(np.concatenate(shown), grid, m)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[axes[0]])
    ax.set_ylabel("xyz"[axes[1]])


def _draw_space(ax, m: Manipulator, config, grid, shapes, base, target, meeting=frozenset()):
    """The picture on 3D axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if grid is not None and not shapes and grid.occupancy.any():
        # Cells without shapes: the centres of occupied cells (a sample of
        # at most 4000, evenly spread, to keep the picture light).
        idx = np.argwhere(grid.occupancy)
        idx = idx[:: max(1, len(idx) // 4000)]
        ax.scatter(*grid.cell_center(idx).T, s=2, marker="s", color=CELL_COLOUR, alpha=0.3)
    for shape in shapes:
        _draw_shape_3d(ax, shape, base)
    for i, c in enumerate(_module_corners(m, config)):
        faces = _hull3_faces(c)
        colour = SELF_COLOUR if i in meeting else MODULE_COLOUR
        if faces:
            ax.add_collection3d(Poly3DCollection(faces, facecolor=colour, edgecolor="navy", alpha=0.5, linewidth=0.3))
        else:
            ax.plot(*c.T, color=colour)
    if meeting:
        ax.plot([], [], [], color=SELF_COLOUR, linewidth=6, label=SELF_LABEL)  # the legend's entry
    frames = m.module_frames(config)
    spine = frames[:, :-1, -1]
    ax.plot(*spine.T, color="navy", linewidth=0.8)
    _draw_frame(ax, frames[-1], [0, 1, 2], "-", m.l_min, "end frame")
    shown = [spine]
    if target is not None:
        _draw_frame(ax, target, [0, 1, 2], "--", m.l_min, "target frame")
        shown.append(target[:-1, -1][None])
    lim = _limits(np.concatenate(shown), grid, m)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def draw(
    m: Manipulator,
    config: npt.ArrayLike,
    obstacles: ObstacleGrid | Obstacles | None = None,
    target: npt.ArrayLike | None = None,
    ax: Any = None,
    title: str | None = None,
    legend: bool = True,
) -> Any:
    """Draws one configuration. Modules that meet another module of the
    chain (docs/algorithm.md §16) are drawn in `SELF_COLOUR`, with a legend
    entry.

    Args:
        m: The manipulator.
        config: Its configuration (one index per module).
        obstacles: A `dahm.ObstacleGrid` (cells), a `dahm.Obstacles` (its
            shapes over its grid's cells) or None.
        target: The target frame (drawn dashed), or None.
        ax: Matplotlib axes; default a new figure, for a 3D manipulator with a
            3D panel and the yz projection (the 3D axes is returned). A 3D
            manipulator is drawn in 3D on a 3D axes, projected on yz on a 2D one.
        title: The panel's title.
        legend: Whether to label the end and target frames.

    Returns:
        The axes drawn on.

    Raises:
        InvalidInputError: for obstacles of another type, or a 2D manipulator
            on 3D axes.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    config = cv.as_config(config, "config", m.n_modules)
    target = None if target is None else cv.as_matrix(target, "target", m.dim)
    grid, shapes, base = _split(obstacles)
    meeting = _meeting(m, config)
    plt = _pyplot()
    panels = [ax]
    if ax is None:
        if m.dim == 2:
            _, ax = plt.subplots(figsize=(5, 5))
            panels = [ax]
        else:
            fig = plt.figure(figsize=(10, 5))
            panels = [fig.add_subplot(1, 2, 1, projection="3d"), fig.add_subplot(1, 2, 2)]
    for panel in panels:
        if getattr(panel, "name", "") == "3d":
            if m.dim != 3:
                raise InvalidInputError("a 2D manipulator is drawn on 2D axes, not on a 3D one")
            _draw_space(panel, m, config, grid, shapes, base, target, meeting)
        else:
            _draw_plane(panel, m, config, grid, shapes, base, target, [0, 1] if m.dim == 2 else [1, 2], meeting)
        if legend:
            panel.legend(loc="upper right", fontsize=7)
        if title:
            panel.set_title(title if len(panels) == 1 or panel is panels[0] else "yz projection", fontsize=9)
    return panels[0]


def save(ax: Any, path: str | os.PathLike[str], dpi: int = 130) -> None:
    """Saves the figure of `ax`.

    Args:
        ax: Axes `draw` drew on.
        path: The file (PNG by its extension).
        dpi: Dots per inch.
    """
    ax.figure.savefig(path, dpi=dpi)


def draw_steps(
    m: Manipulator,
    sol: Solution,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None,
    path: str | os.PathLike[str] | None = None,
    max_panels: int = 6,
) -> Any:
    """The configurations after inverse kinematics and after each
    reconfiguration, side by side like the paper's Figure 4 (3D: yz projections).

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
        DahmError: without matplotlib.
    """
    plt = _pyplot()
    steps = [s for s in sol.trace if s.step in ("inverse-kinematics", "reconfiguration")]
    if len(steps) > max_panels:
        steps = steps[: max_panels - 1] + steps[-1:]
    fig, axs = plt.subplots(1, len(steps), figsize=(3.2 * len(steps), 3.6), squeeze=False)
    for k, (ax, s) in enumerate(zip(axs[0], steps)):
        label = s.step if s.m_col is None else f"{s.step} (m_col {s.m_col + 1})"
        draw(m, s.config, obstacles, target, ax=ax, title=f"{k + 1}. {label}", legend=k == 0)
    fig.suptitle(f"status {sol.status}, error {sol.error:.4f}, loops {sol.loops}", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


def draw_plan(
    m: Manipulator,
    plan: Any,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None = None,
    path: str | os.PathLike[str] | None = None,
    max_panels: int = 6,
) -> Any:
    """A plan's configurations side by side: its start, steps evenly spaced
    and its goal; for a track, its start and the configuration of each
    target taken (3D: yz projections; `dahm.view` animates the switches).

    Args:
        m: The manipulator.
        plan: A `dahm.Plan` or a `dahm.Track`.
        obstacles: As for `draw`.
        target: The target frame of a plan, or None (a track's panels show
            their own targets).
        path: Where to save the figure, or None.
        max_panels: The most panels (the first the start, the last the goal).

    Returns:
        The matplotlib figure.

    Raises:
        DahmError: without matplotlib.
    """
    plt = _pyplot()
    tracked = hasattr(plan, "plans")
    if tracked:
        configs = [plan.plans[0].configs[0], *plan.configs] if plan.plans else []
        targets = [None, *(s.target for s in plan.solutions)]
        title = f"track: status {plan.status}, {len(plan.plans)} of {plan.n_targets} targets"
    else:
        configs, targets = list(plan.configs), [target] * len(plan.configs)
        title = f"plan: status {plan.status}, {plan.n_steps} steps, {plan.n_switches} switches"
    count = min(len(configs), max(2, max_panels))
    picks = sorted({int(round(k)) for k in np.linspace(0, len(configs) - 1, count)})
    fig, axs = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.6), squeeze=False)
    for n, (ax, k) in enumerate(zip(axs[0], picks)):
        if k == 0:
            label = "start"
        elif tracked:
            label = f"target {k}"
        else:
            label = "goal" if k == len(configs) - 1 else f"after step {k}"
        draw(m, configs[k], obstacles, targets[k], ax=ax, title=label, legend=n == 0)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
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
    path: str | os.PathLike[str] | None = None,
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
    collision-free share (± its standard error when sampled), the reachable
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
            `which`, the wrong number of axes, or obstacles of another dimension.
        DahmError: without matplotlib.
    """
    if not isinstance(ws, Workspace):
        raise InvalidInputError(f"ws must be a dahm.Workspace, got {type(ws).__name__}")
    if which not in ("free", "all"):
        raise InvalidInputError(f"which must be 'free' or 'all', got {which!r}")
    grid, _, _ = _split(obstacles)
    if grid is not None and grid.dim != ws.dim:
        raise InvalidInputError(f"obstacles are {grid.dim}D, the map is {ws.dim}D")
    plt = _pyplot()
    from matplotlib.colors import Normalize

    panels = 1 if ws.dim == 2 else 3
    if axes is None:
        fig, made = plt.subplots(1, panels, figsize=(5.6 * panels, 5.0), squeeze=False)
        axes = list(made[0])
    else:
        axes = list(axes)
        if len(axes) != panels:
            raise InvalidInputError(f"axes must hold {panels} axes for a {ws.dim}D map, got {len(axes)}")
        fig = axes[0].figure
    h = ws.half_size
    extent = (-h, h, -h, h)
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
    norm = Normalize(lo if vmin is None else float(vmin), hi if vmax is None else float(vmax))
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
