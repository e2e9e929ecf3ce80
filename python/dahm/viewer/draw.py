"""Plotly traces of what a picture holds: the modules of a pose (one pair of
traces per role), the obstacles (grid cells from the core's merged surface,
shapes from the core's triangulation), the end and target frames as axes and
the base. Traces are plain dicts (``type`` the trace type), validated once, when
the figure is made of them.

Coordinates go to plotly as float32 arrays (its compact typed-array JSON),
NaN between the pieces of one trace (a gap in a line, a separate polygon of
a fill).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._hull import hull2, hull3_triangles
from ..grid import ObstacleGrid
from ..obstacles import Obstacles
from . import style
from .poses import Pose

_F64 = npt.NDArray[np.float64]

#: The links of a VGT module drawn as one path through its corners A, B, C, D:
#: AB and CD (fixed), BC, DA and AC (actuated) — the paper's truss.
VGT_PATH = (0, 1, 2, 3, 0, 2)
#: The lines of a 3-RPS module (corners A1 A2 A3 B1 B2 B3): the two plates'
#: outlines, then legs A_i–B_i; -1 is a gap.
RPS_PATH = (0, 1, 2, 0, -1, 3, 4, 5, 3, -1, 0, 3, -1, 1, 4, -1, 2, 5)
#: The plates of a 3-RPS module as triangles.
RPS_PLATES = ((0, 1, 2), (3, 4, 5))


def _f32(parts: Sequence[_F64], d: int) -> npt.NDArray[np.float32]:
    """Pieces of points (K_i, d) joined with one NaN row between them; no
    pieces are one NaN point (plotly keeps a trace with a point in the
    legend, so that an animation's legend, and with it its plot area, stays
    the same from frame to frame)."""
    if not parts:
        return np.full((1, d), np.nan, dtype=np.float32)
    gap = np.full((1, d), np.nan)
    joined: list[_F64] = []
    for p in parts:
        joined.extend((p, gap))
    return np.concatenate(joined[:-1]).astype(np.float32)


def _path(c: _F64, order: Sequence[int]) -> _F64:
    """The points of `c` in `order`, -1 a NaN gap."""
    d = c.shape[1]
    out = np.full((len(order), d), np.nan)
    for k, i in enumerate(order):
        if i >= 0:
            out[k] = c[i]
    return out


class _Hulls:
    """3D hull triangles of table modules' corners, by their bytes."""

    def __init__(self) -> None:
        self._cache: dict[bytes, npt.NDArray[np.int64]] = {}

    def __call__(self, local: _F64) -> npt.NDArray[np.int64]:
        key = local.tobytes()
        tri = self._cache.get(key)
        if tri is None:
            if len(self._cache) >= 4096:  # transitions make new corners at every instant: bound the cache
                self._cache.clear()
            tri = self._cache[key] = hull3_triangles(local)
        return tri


HULLS = _Hulls()


def chain_traces(
    pose: Pose, kinds: Sequence[str], roles: Sequence[str], texts: Sequence[str], shown: Sequence[str]
) -> list[dict[str, Any]]:
    """The traces of a pose's modules: for each role of `shown`, in order,
    its modules (2D: one Scatter, each module's links as a line over its
    filled body; 3D: a Mesh3d of plates or hulls and a Scatter3d of links
    and legs). A role no module has gives empty traces, so that animation
    frames keep one layout.

    Args:
        pose: The pose.
        kinds: Each module's kind (`Module.kind`).
        roles: Each module's role (`poses.roles`).
        texts: Each module's hover text.
        shown: The roles to draw.

    Returns:
        len(shown) traces in 2D, 2 × len(shown) in 3D.
    """
    d = pose.frames.shape[1] - 1
    out: list[dict[str, Any]] = []
    for role in shown:
        members = [i for i, r in enumerate(roles) if r == role]
        colour, name = style.COLOURS[role], style.LABELS[role]
        if d == 2:
            out.extend(_traces_2d(pose, kinds, members, texts, role, colour, name))
        else:
            out.extend(_traces_3d(pose, kinds, members, texts, role, colour, name))
    return out


def _traces_2d(
    pose: Pose, kinds: Sequence[str], members: list[int], texts: Sequence[str], role: str, colour: str, name: str
) -> list[dict[str, Any]]:
    # One trace: each module's path filled (a VGT's path A B C D A C fills its quadrilateral ABCD; the
    # diagonal AC adds no area), its links the path's line.
    paths, text = [], []
    for i in members:
        c = pose.corners[i]
        if kinds[i] == "vgt" and len(c) == 4:
            path = c[list(VGT_PATH)]
        else:
            ring = hull2(c)
            path = np.concatenate([ring, ring[:1]]) if len(ring) >= 3 else c
        paths.append(path)
        text.extend([texts[i]] * len(path) + [""])
    xy = _f32(paths, 2)
    return [
        dict(
            type="scatter",
            x=xy[:, 0],
            y=xy[:, 1],
            mode="lines",
            fill="toself",
            fillcolor=style.rgba(colour, style.BODY_OPACITY),
            line=dict(width=2, color=colour),
            hovertext=np.array(text[:-1] or [""], dtype=str),
            hoverinfo="text",
            hoveron="points",
            legendgroup=role,
            name=name,
        )
    ]


def _traces_3d(
    pose: Pose, kinds: Sequence[str], members: list[int], texts: Sequence[str], role: str, colour: str, name: str
) -> list[dict[str, Any]]:
    vertices, triangles, vertex_text, lines = [], [], [], []
    count = 0
    for i in members:
        c = pose.corners[i]
        if kinds[i] == "rps" and len(c) == 6:
            tri = np.array(RPS_PLATES)
            lines.append(_path(c, RPS_PATH))
        else:
            # The hull of the corners, found in the module's own frame (the same for every pose of a state).
            tri = HULLS(pose.local[i])
            if not len(tri):
                lines.append(c)  # flat or collinear corners: their polyline
        vertices.append(c)
        triangles.append(tri + count)
        vertex_text.extend([texts[i]] * len(c))
        count += len(c)
    v = np.concatenate(vertices).astype(np.float32) if vertices else np.zeros((0, 3), np.float32)
    t = np.concatenate(triangles) if triangles else np.zeros((0, 3), np.int64)
    t32 = t.astype(np.int32)
    line = _f32(lines, 3)
    return [
        dict(
            type="mesh3d",
            x=v[:, 0],
            y=v[:, 1],
            z=v[:, 2],
            i=t32[:, 0],
            j=t32[:, 1],
            k=t32[:, 2],
            color=colour,
            opacity=1.0,
            flatshading=True,
            hovertext=np.array(vertex_text, dtype=str),
            hoverinfo="text",
            showlegend=False,
            legendgroup=role,
            name=name,
        ),
        dict(
            type="scatter3d",
            x=line[:, 0],
            y=line[:, 1],
            z=line[:, 2],
            mode="lines",
            line=dict(width=5, color=colour),
            hoverinfo="skip",
            legendgroup=role,
            name=name,
        ),
    ]


def obstacle_traces(obstacles: ObstacleGrid | Obstacles | None, dim: int) -> tuple[list[Any], list[_F64]]:
    """The obstacles' traces: the grid's occupied cells (its merged surface)
    and, for an `Obstacles`, its shapes. With shapes, the cells (their
    conservative grid) are drawn light in 2D and hidden behind a legend entry
    in 3D.

    Args:
        obstacles: A grid, a set of shapes, or None.
        dim: 2 or 3.

    Returns:
        The traces, and the points they span (for the axis ranges).
    """
    if obstacles is None:
        return [], []
    grid = obstacles.grid if isinstance(obstacles, Obstacles) else obstacles
    shapes = obstacles.shapes if isinstance(obstacles, Obstacles) else ()
    traces: list[Any] = []
    spans: list[_F64] = []
    quads = grid._core.surface()
    if len(quads):
        spans.append(quads.reshape(-1, dim))
        traces.append(_cells(quads, dim, light=bool(shapes)))
    if shapes:
        drawings = obstacles._core.drawings() if isinstance(obstacles, Obstacles) else []
        names = [f"shape {k}: {s.kind}" for k, s in enumerate(shapes)]
        for vertices, _ in drawings:
            spans.append(vertices)
        traces.append(_shapes(drawings, names, dim))
    return traces, spans


def _filled(rings: npt.NDArray[np.float32], colour: str, alpha: float, width: float, name: str) -> Any:
    """Closed 2D outlines (NaN-separated rings) filled in one scatter trace."""
    return dict(
        type="scatter",
        x=rings[:, 0],
        y=rings[:, 1],
        mode="lines",
        fill="toself",
        fillcolor=style.rgba(colour, alpha),
        line=dict(width=width, color=colour),
        hoveron="fills",
        hoverinfo="name",
        name=name,
    )


def _mesh(vertices: _F64, triangles: npt.NDArray[np.int64], colour: str, opacity: float, **extra: Any) -> Any:
    """A 3D triangle mesh trace in float32 vertices and int32 indices (half
    the bytes the page carries)."""
    v = vertices.astype(np.float32)
    t = triangles.astype(np.int32)
    mesh = dict(type="mesh3d", x=v[:, 0], y=v[:, 1], z=v[:, 2], i=t[:, 0], j=t[:, 1], k=t[:, 2])
    return mesh | dict(color=colour, opacity=opacity, showlegend=True, **extra)


def _cells(quads: _F64, dim: int, light: bool) -> Any:
    name = "obstacle cells (grid)"
    if dim == 2:
        rings = _f32([q[[0, 1, 2, 3, 0]] for q in quads], 2)
        return _filled(rings, style.CELL_COLOUR, 0.35 if light else 0.85, 0.5, name)
    # Shared corners once: a 256³ field's few thousand quads stay one small mesh.
    corners, index = np.unique(quads.reshape(-1, 3), axis=0, return_inverse=True)
    q = index.reshape(-1, 4)
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    visible = "legendonly" if light else True
    return _mesh(corners, tri, style.CELL_COLOUR, 0.3, flatshading=True, hoverinfo="name", name=name, visible=visible)


def _shapes(drawings: list[tuple[_F64, npt.NDArray[np.uint32]]], names: list[str], dim: int) -> Any:
    name = "obstacle shapes"
    if dim == 2:
        rings = _f32([np.concatenate([v, v[:1]]) for v, _ in drawings], 2)
        return _filled(rings, style.SHAPE_COLOUR, 0.6, 1, name)
    vertices, triangles, text = [], [], []
    count = 0
    for (v, t), label in zip(drawings, names):
        vertices.append(v)
        triangles.append(t.astype(np.int64) + count)
        text.extend([label] * len(v))
        count += len(v)
    hover = np.array(text, dtype=str)
    return _mesh(
        np.concatenate(vertices),
        np.concatenate(triangles),
        style.SHAPE_COLOUR,
        0.6,
        hovertext=hover,
        hoverinfo="text",
        name=name,
    )


def frame_traces(g: _F64 | None, which: str, length: float, dim: int) -> list[dict[str, Any]]:
    """A frame's axes, one trace each, drawn from its origin: x red, y
    green, z purple; the end frame solid, the target dashed. The legend
    groups them under the frame's name, an entry per axis.

    Args:
        g: The (d+1, d+1) frame, or None (empty traces, for an animation
            frame without one).
        which: "end" or "target".
        length: The axes' length.
        dim: 2 or 3.

    Returns:
        `dim` traces.
    """
    title = "end frame" if which == "end" else "target frame (dashed)"
    out = []
    for k in range(dim):
        if g is None:
            pts = np.zeros((0, dim))
        else:
            origin = g[:dim, dim]
            pts = np.stack([origin, origin + length * g[:dim, k]])
        common = dict(
            mode="lines",
            line=dict(
                color=style.AXIS_COLOURS[k], width=4 if dim == 2 else 6, dash="solid" if which == "end" else "dash"
            ),
            name=f"{'xyz'[k]} axis",
            legendgroup=which,
            legendgrouptitle_text=title,
            hovertext=f"{title}: {'xyz'[k]} axis",
            hoverinfo="text",
        )
        if dim == 2:
            out.append(dict(type="scatter", x=pts[:, 0], y=pts[:, 1], **common))
        else:
            out.append(dict(type="scatter3d", x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], **common))
    return out


def base_trace(dim: int) -> Any:
    """The base of the manipulator: a black marker at the origin.

    Args:
        dim: 2 or 3.

    Returns:
        The trace.
    """
    marker = dict(color=style.BASE_COLOUR, size=12 if dim == 2 else 5, symbol="triangle-up" if dim == 2 else "diamond")
    if dim == 2:
        return dict(type="scatter", x=[0.0], y=[0.0], mode="markers", marker=marker, name="base", hoverinfo="name")
    return dict(
        type="scatter3d", x=[0.0], y=[0.0], z=[0.0], mode="markers", marker=marker, name="base", hoverinfo="name"
    )
