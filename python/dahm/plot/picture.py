"""`draw`: one configuration, in a new figure or on given axes; `save`."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _convert as cv
from ..errors import InvalidInputError
from ..grid import ObstacleGrid
from ..model import Manipulator, as_manipulator
from ..obstacles import Obstacles
from .chain import _first_collision, _meeting, _Roles
from .inputs import _axes, _check_pixels, _config, _module_index, _pyplot, _split, _target, _title, picture_path
from .legend import _legend_off_the_picture, _merge_entries
from .panels import _bounds, _panel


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
