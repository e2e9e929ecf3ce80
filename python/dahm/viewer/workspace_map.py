"""A workspace map in the viewer: a heat map in 2D, isosurfaces in 3D, of the
share of configurations whose end origin lies in each cell (log scale),
collision-free ones first, with a toggle to all of them; cells some
configuration reaches but none collision-free in grey. Imports plotly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import plotly.graph_objects as go

from .._maps import log_share
from ..workspace import Workspace, _coarse

#: Most cells per axis a 3D map is drawn with: finer maps are summed in blocks of f³ cells, f the
#: least integer that brings them to this (a 48³ map is drawn as 24³; each volume trace holds four
#: arrays of one value per cell, so a page grows with its cube).
MAX_VOLUME_CELLS = 32
#: Most cells per axis a 2D map is drawn with, likewise in blocks of f² cells: a 512² heat map is
#: about 4 MB of page and more cells than its plot has pixels (a 4096² map made a 235 MB page).
MAX_HEAT_CELLS = 512
#: Cells reached, but never collision-free.
UNFREE_COLOUR = "#c8c8c8"


def note(ws: Workspace) -> str:
    """What the picture of `ws` says of its cells: how they are merged in
    blocks (empty when drawn cell by cell)."""
    return _coarse(ws, MAX_HEAT_CELLS if ws.dim == 2 else MAX_VOLUME_CELLS)[3]


def traces(ws: Workspace) -> tuple[list[Any], list[dict[str, Any]] | None]:
    """The map's traces and, when obstacles were avoided, the buttons that
    switch between the collision-free map and the map of all configurations.

    Args:
        ws: The map.

    Returns:
        (traces, buttons or None); the traces come first in the figure.
    """
    avoided = bool(np.any(ws.free != ws.counts))
    if ws.dim == 2:
        out = _heat_maps(ws, avoided)
    else:
        out = _volumes(ws, avoided)
    if not avoided:
        return out, None
    # 2D: the grey "reached, never collision-free" cells go with the collision-free map; 3D: the reachable
    # envelope stays with both.
    every = [False, ws.dim == 3, True]
    buttons = [
        dict(label="collision-free", method="restyle", args=[{"visible": [True, True, False]}, [0, 1, 2]]),
        dict(label="all configurations", method="restyle", args=[{"visible": every}, [0, 1, 2]]),
    ]
    return out, buttons


def _colourbar(title: str) -> dict[str, Any]:
    return dict(title=dict(text=title, side="right"), x=1.02, len=0.75)


def _centres(ws: Workspace, f: int, m: int) -> npt.NDArray[np.float64]:
    """The centres of m blocks of f cells a side along an axis (`_coarse`)."""
    centres: npt.NDArray[np.float64] = -ws.half_size + ws.cell_size * f * (np.arange(m) + 0.5)
    return centres


def _heat_maps(ws: Workspace, avoided: bool) -> list[Any]:
    f, free_counts, counts, _ = _coarse(ws, MAX_HEAT_CELLS)
    c = _centres(ws, f, counts.shape[0]).astype(np.float32)
    free = log_share(free_counts, ws.total)
    unfree = np.where((counts > 0) & (free_counts == 0), 1.0, np.nan)
    finite = free[np.isfinite(free)]
    lo = float(finite.min()) if finite.size else -1.0
    hi = float(finite.max()) if finite.size else 0.0
    heat = dict(x=c, y=c, colorscale="Viridis", zmin=lo, zmax=hi, hoverongaps=False)
    out = [
        go.Heatmap(
            z=free.T.astype(np.float32),
            name="collision-free configurations" if avoided else "configurations",
            colorbar=_colourbar("log₁₀ share of configurations"),
            hovertemplate="x %{x:.3f}, y %{y:.3f}<br>log₁₀ share %{z:.2f}<extra></extra>",
            **heat,
        ),
        go.Heatmap(
            z=unfree.T.astype(np.float32),
            colorscale=[[0, UNFREE_COLOUR], [1, UNFREE_COLOUR]],
            showscale=False,
            showlegend=True,
            name="reachable, never collision-free",
            hovertemplate="x %{x:.3f}, y %{y:.3f}<br>reachable, never collision-free<extra></extra>",
            x=c,
            y=c,
            hoverongaps=False,
        ),
    ]
    if avoided:
        every = log_share(counts, ws.total)
        finite = every[np.isfinite(every)]
        out.append(
            go.Heatmap(
                z=every.T.astype(np.float32),
                name="all configurations",
                visible=False,
                colorbar=_colourbar("log₁₀ share of configurations"),
                hovertemplate="x %{x:.3f}, y %{y:.3f}<br>log₁₀ share %{z:.2f} (all)<extra></extra>",
                **{**heat, "zmin": float(finite.min()), "zmax": float(finite.max())},
            )
        )
    return out


def _volumes(ws: Workspace, avoided: bool) -> list[Any]:
    f, free, counts, _ = _coarse(ws, MAX_VOLUME_CELLS)
    centre = _centres(ws, f, counts.shape[0])
    x, y, z = (a.ravel().astype(np.float32) for a in np.meshgrid(centre, centre, centre, indexing="ij"))
    grid = dict(x=x, y=y, z=z)

    def density(a: npt.NDArray[Any], name: str, visible: bool) -> Any:
        v = log_share(a, ws.total)
        finite = v[np.isfinite(v)]
        lo = float(np.quantile(finite, 0.2)) if finite.size else -1.0
        hi = float(np.quantile(finite, 0.95)) if finite.size else 0.0
        floor = (float(finite.min()) if finite.size else -1.0) - 1.0
        return go.Isosurface(
            value=np.where(np.isfinite(v), v, floor).ravel().astype(np.float32),
            isomin=lo,
            isomax=max(hi, lo + 1e-6),
            surface_count=3,
            opacity=0.3,
            colorscale="Viridis",
            caps=dict(x_show=False, y_show=False, z_show=False),
            colorbar=_colourbar("log₁₀ share of configurations"),
            name=name,
            showlegend=True,
            visible=visible,
            hovertemplate="log₁₀ share %{value:.2f}<extra>" + name + "</extra>",
            **grid,
        )

    reach = go.Isosurface(
        value=(counts > 0).ravel().astype(np.float32),
        isomin=0.5,
        isomax=0.5,
        surface_count=1,
        opacity=0.12,
        colorscale=[[0, UNFREE_COLOUR], [1, UNFREE_COLOUR]],
        showscale=False,
        caps=dict(x_show=False, y_show=False, z_show=False),
        name="reachable region",
        showlegend=True,
        hoverinfo="name",
        **grid,
    )
    out = [density(free, "collision-free configurations" if avoided else "configurations", True), reach]
    if avoided:
        out.append(density(counts, "all configurations", False))
    return out
