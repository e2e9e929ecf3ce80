"""The legend: an entry for every colour and line style drawn, kept off the picture."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from . import style


def _legend_entries(dim: int, has_cells: bool, has_shapes: bool, roles: Sequence[str], target: bool):
    """(handles, labels) saying what every colour and line style means."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    items: list[tuple[Any, str]] = [(Patch(facecolor=style.MODULE_COLOUR, edgecolor=style._TRUSS_COLOUR), "module")]
    colours = {
        style.SELF_LABEL: style.SELF_COLOUR,
        style.ESCAPE_LABEL: style.ESCAPE_COLOUR,
        style.COLLIDE_LABEL: style.COLLIDE_COLOUR,
    }
    for label in (style.COLLIDE_LABEL, style.ESCAPE_LABEL, style.SELF_LABEL):
        if label in roles:
            items.append((Patch(facecolor=colours[label], edgecolor=style._TRUSS_COLOUR), label))
    if has_cells:
        items.append((Patch(facecolor=style.CELL_COLOUR, edgecolor=style._CELL_EDGE), "occupied cells"))
    if has_shapes:
        items.append((Patch(facecolor=style.SHAPE_COLOUR, edgecolor="darkred"), "obstacle shapes"))
    items.append((Line2D([], [], marker="^", color=style.BASE_COLOUR, linestyle="none", markersize=7), "base"))
    items.append((Line2D([], [], color="0.2", linewidth=1.6), "end frame (solid)"))
    if target:
        items.append((Line2D([], [], color="0.2", linewidth=1.6, linestyle="--"), "target frame (dashed)"))
    for k in range(dim):
        items.append((Line2D([], [], color=style.AXIS_COLOURS[k], linewidth=2.2), f"{'xyz'[k]} axis"))
    return [h for h, _ in items], [label for _, label in items]


def _merge_entries(panels: Iterable[Any]):
    """The legend entries of drawn panels, each label once, in order."""
    seen: dict[str, Any] = {}
    for ax in panels:
        for h, label in zip(*getattr(ax, "_dahm_legend", ((), ()))):
            seen.setdefault(label, h)
    order = [label for label in seen]
    fixed = [
        "module",
        style.COLLIDE_LABEL,
        style.ESCAPE_LABEL,
        style.SELF_LABEL,
        "occupied cells",
        "obstacle shapes",
        "base",
    ]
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
