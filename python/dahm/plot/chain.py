"""The chain as every panel shows it: each module's corners in the base frame, its role
(colliding, escaping, meeting another module) and colour, and a frame's axes."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..model import Manipulator
from ..obstacles import Obstacles
from .style import (
    AXIS_COLOURS,
    COLLIDE_COLOUR,
    COLLIDE_LABEL,
    ESCAPE_COLOUR,
    ESCAPE_LABEL,
    MODULE_COLOUR,
    SELF_COLOUR,
    SELF_LABEL,
)


def _module_corners(m: Manipulator, config) -> list[np.ndarray]:
    """Each module's corners in the base frame."""
    frames = m.module_frames(config)
    return [
        mod.corners[j] @ frames[i][:-1, :-1].T + frames[i][:-1, -1] for i, (mod, j) in enumerate(zip(m.modules, config))
    ]


def _meeting(m: Manipulator, config) -> set[int]:
    """The modules that meet another module of the chain (docs/algorithm.md §16)."""
    return {i for pair in m.self_collisions(config) for i in pair}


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


def _draw_frame(ax, g, axes, style, scale):
    """The frame's axes (x, y, z in `AXIS_COLOURS`) in the drawn coordinates:
    solid for the end, dashed for the target."""
    origin = g[:-1, -1][axes]
    for k in range(len(g) - 1):
        tip = origin + 0.08 * scale * g[:-1, k][axes]
        ax.plot(*np.stack([origin, tip]).T, style, color=AXIS_COLOURS[k], linewidth=1.6, zorder=6)
