"""What every picture takes, checked before anything is drawn (configurations, targets,
obstacles, axes, titles, the file and its size in pixels), and matplotlib itself."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from .. import _convert as cv
from .. import _core
from .._saved import check_out_path
from ..errors import DahmError, InvalidInputError
from ..grid import ObstacleGrid
from ..model import Manipulator
from ..obstacles import Obstacles
from ..plan import Plan
from ..solution import Solution
from ..track import Track

#: The most pixels a saved picture may have (8192 x 8192), and the most on
#: one side: a larger one is refused before it is rasterised (``dpi=10**6``
#: ran out of memory inside matplotlib).
MAX_PIXELS = 8192 * 8192
MAX_SIDE = 16384
#: The most panels of a strip (`draw_steps`, `draw_plan`): 24 side by side
#: are a figure 79 inches wide in 2D (96 in 3D), 10 296 (12 480) pixels at
#: the 130 dpi it is saved at, within `MAX_SIDE`; more are too many to read
#: side by side, and each costs about 0.4 s and 2 MB to draw (200 took 88 s
#: and 469 MB).
MAX_PANELS = 24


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


def _max_panels(value: Any, least: int) -> int:
    """``max_panels``, checked: an integer from ``least`` to `MAX_PANELS`."""
    n = cv.as_int(value, "max_panels", least)
    if n > MAX_PANELS:
        raise InvalidInputError(
            f"max_panels must be at most {MAX_PANELS} (MAX_PANELS: panels side by side in one figure), got {n}; "
            f"draw a part of the steps, or view them with dahm.view"
        )
    return n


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


def _module_index(value, name: str, n: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < n:
        raise InvalidInputError(f"{name} must be a module index in [0, {n}) or None, got {cv.shown(value)}")
    return int(value)
