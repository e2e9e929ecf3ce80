"""`draw_steps`: a solution's configurations after inverse kinematics and after each
reconfiguration, side by side like the paper's Figure 4."""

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
from ..solution import Solution, TraceStep
from ..viewer.poses import check_solution
from .chain import _meeting, _Roles
from .inputs import _max_panels, _pyplot, _split, _target, picture_path
from .panels import _bounds, _finish_strip, _panel, _strip


def _step_roles(trace, k: int) -> tuple[int | None, int | None]:
    """(colliding, escaping) of the configuration after trace step k: the
    module the next first-collision found (None when collision-free) and
    the module the escaping before it re-chose."""
    colliding = escaping = None
    for s in trace[k + 1 :]:
        if s.step in ("inverse-kinematics", "reconfiguration"):
            break
        if s.step == "first-collision":
            colliding = s.m_col
            break
    for s in reversed(trace[:k]):
        if s.step in ("inverse-kinematics", "reconfiguration"):
            break
        if s.step == "escaping":
            escaping = s.m_pos
            break
    return colliding, escaping


def draw_steps(
    m: Manipulator,
    sol: Solution,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None,
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes] | None = None,
    max_panels: int = 6,
) -> Any:
    """The configurations after inverse kinematics and after each
    reconfiguration, side by side like the paper's Figure 4, on shared
    limits (3D: 3D panels over the yz projections). In each the module that
    the next first-collision finds is `COLLIDE_COLOUR` and the module the
    escaping before it re-chose `ESCAPE_COLOUR`; the titles say them (1-based,
    as `dahm solve` prints them).

    Args:
        m: The manipulator.
        sol: A solution with its trace (``trace=True``).
        obstacles: As for `draw`.
        target: The target frame, or None.
        path: Where to save the figure, or None.
        max_panels: The most panels (the last one the answer), 1 to
            `MAX_PANELS` (24).

    Returns:
        The matplotlib figure.

    Raises:
        InvalidInputError: for ``sol`` that is not a `dahm.Solution` or is
            one of another dimension or module count, ``max_panels`` < 1 or
            above `MAX_PANELS`, or a path that `picture_path` refuses.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    if not isinstance(sol, Solution):
        raise InvalidInputError(f"sol must be a dahm.Solution, got {type(sol).__name__}")
    check_solution(m, sol, "sol")
    max_panels = _max_panels(max_panels, 1)
    path = None if path is None else picture_path(path)
    target = _target(target, m.dim)
    grid, shapes, drawings = _split(obstacles)
    plt = _pyplot()
    trace = list(sol.trace)
    picks = [k for k, s in enumerate(trace) if s.step in ("inverse-kinematics", "reconfiguration")]
    if len(picks) > max_panels:
        picks = picks[: max_panels - 1] + picks[-1:]
    if not picks:
        picks, trace = [0], [TraceStep("answer", None, None, np.asarray(sol.config))]
    configs = [cv.as_config(trace[k].config, "config", m.n_modules) for k in picks]
    bounds, view = _bounds(m, configs, grid, shapes, drawings, [target])
    fig, columns = _strip(plt, m, len(picks))
    for n, (col, k, config) in enumerate(zip(columns, picks, configs)):
        colliding, escaping = _step_roles(trace, k) if len(trace) > 1 else (None, None)
        roles = _Roles(m.n_modules, _meeting(m, config), colliding, escaping)
        notes = []
        if escaping is not None:
            notes.append(f"escaped at {escaping + 1}")
        notes.append("collision-free" if colliding is None else f"collides at {colliding + 1}")
        for p, panel in enumerate(col):
            _panel(panel, m, config, grid, shapes, drawings, target, roles, bounds, view)
            if p == 0:
                panel.set_title(f"{n + 1}. {trace[k].step}\n{', '.join(notes)}", fontsize=9)
    _finish_strip(fig, columns, f"status {sol.status}, error {sol.error:.4f}, loops {sol.loops}", path)
    return fig
