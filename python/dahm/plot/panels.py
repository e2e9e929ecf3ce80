"""Panels of one figure: their shared limits (the whole scene) and view, one panel
(3D or plane) with its legend entries, and a strip of panels side by side."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..model import Manipulator
from .chain import _module_corners
from .legend import _legend_entries, _merge_entries
from .panels2d import _draw_plane
from .panels3d import _choose_view, _draw_space
from .style import VIEW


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


def _strip(plt, m: Manipulator, n: int):
    """A figure of `n` panels side by side (3D: 3D panels over yz
    projections); at most `MAX_PANELS`, whose strip is saved at 130 dpi
    within `MAX_SIDE` and `MAX_PIXELS` (tests/test_plot.py)."""
    fig = plt.figure(figsize=(3.3 * n, 4.3) if m.dim == 2 else (4.0 * n, 8.6), layout="constrained")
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
        fig.savefig(path, dpi=130)  # within MAX_SIDE: at most MAX_PANELS panels
