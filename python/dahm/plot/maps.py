"""`workspace`: a workspace map (`dahm.workspace`) as a heat map in 2D, three
projections in 3D."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import _convert as cv
from .._maps import log_share, summary
from ..errors import InvalidInputError
from ..grid import ObstacleGrid
from ..obstacles import Obstacles
from ..workspace import Workspace, _coarse
from .inputs import _axes, _pyplot, _split, _title, picture_path
from .style import UNFREE_COLOUR

#: Most cells a side a map's picture draws: finer maps are summed in blocks of f cells a side, f the
#: least integer that brings them to this, and the title says so (a panel is 728 pixels wide at the
#: 130 dpi it is saved at; a 4096² map took 18 s and 2.2 GB cell by cell).
MAX_IMAGE_CELLS = 512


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
    area (volume) and the part reached collision-free. A map of more than
    `MAX_IMAGE_CELLS` (512) cells a side is drawn in blocks of f × f cells
    (their shares summed), and the title says so.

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
    if not isinstance(which, str) or which not in ("free", "all"):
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
    f, free_counts, counts, note = _coarse(ws, MAX_IMAGE_CELLS)
    layers = []
    for _, along in views:
        if along is None:
            layers.append((free_counts, counts))
        else:
            layers.append((free_counts.sum(axis=along), counts.sum(axis=along)))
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
    far = -h + ws.cell_size * f * counts.shape[0]  # h, or beyond it where the last blocks are padded
    extent = (-h, far, -h, far)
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
    heading = "\n".join(filter(None, [summary(ws), note]))
    fig.suptitle(f"{title}\n{heading}" if title else heading, fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig
