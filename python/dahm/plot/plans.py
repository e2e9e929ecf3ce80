"""`draw_plan`: a plan's or a track's configurations side by side."""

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
from ..plan import Plan, check_made_for
from ..track import Track
from .chain import _first_collision, _meeting, _Roles
from .inputs import _max_panels, _pyplot, _split, _target, picture_path
from .panels import _bounds, _finish_strip, _panel, _strip


def draw_plan(
    m: Manipulator,
    plan: Any,
    obstacles: ObstacleGrid | Obstacles | None,
    target: npt.ArrayLike | None = None,
    path: str | bytes | os.PathLike[str] | os.PathLike[bytes] | None = None,
    max_panels: int = 6,
) -> Any:
    """A plan's configurations side by side on shared limits: its start,
    steps evenly spaced and its goal; for a track, its start and the
    configuration of each target taken (3D: 3D panels over the yz
    projections; `dahm.view` animates the switches).

    Args:
        m: The manipulator.
        plan: A `dahm.Plan` or a `dahm.Track`.
        obstacles: As for `draw`.
        target: The target frame of a plan, or None (a track's panels show
            their own targets).
        path: Where to save the figure, or None.
        max_panels: The most panels, 2 to `MAX_PANELS` (24; the first the
            start, the last the goal).

    Returns:
        The matplotlib figure.

    Raises:
        InvalidInputError: for ``plan`` that is not a `dahm.Plan` or
            `dahm.Track`, or made for another manipulator (as `dahm.check_plan`
            refuses it), ``max_panels`` < 2 or above `MAX_PANELS`, or a path
            that `picture_path` refuses.
        DahmError: without matplotlib.
    """
    m = as_manipulator(m)
    if not isinstance(plan, (Plan, Track)):
        raise InvalidInputError(f"plan must be a dahm.Plan or a dahm.Track, got {type(plan).__name__}")
    named = [(f"plan.plans[{k}]", p) for k, p in enumerate(plan.plans)] if isinstance(plan, Track) else [("plan", plan)]
    check_made_for(m, named, "draw")
    max_panels = _max_panels(max_panels, 2)
    path = None if path is None else picture_path(path, example="plan.png")
    grid, shapes, drawings = _split(obstacles)
    plt = _pyplot()
    tracked = isinstance(plan, Track)
    if isinstance(plan, Track):  # (not `tracked`: mypy narrows only on isinstance itself)
        configs = [plan.plans[0].configs[0], *plan.configs] if plan.plans else []
        targets = [None, *(s.target for s in plan.solutions)]
        title = f"track: status {plan.status}, {len(plan.plans)} of {plan.n_targets} targets"
    else:
        target = _target(target, m.dim)
        configs, targets = list(plan.configs), [target] * len(plan.configs)
        title = f"plan: status {plan.status}, {plan.n_steps} steps, {plan.n_switches} switches"
    count = min(len(configs), max_panels)
    picks = sorted({int(round(k)) for k in np.linspace(0, len(configs) - 1, count)})
    if not picks:
        fig = plt.figure(figsize=(4.0, 2.0), layout="constrained")
        fig.suptitle(title, fontsize=10)
        if path is not None:
            fig.savefig(path, dpi=130)
        return fig
    shown = [cv.as_config(configs[k], "config", m.n_modules) for k in picks]
    bounds, view = _bounds(m, shown, grid, shapes, drawings, [targets[k] for k in picks])
    fig, columns = _strip(plt, m, len(picks))
    for col, k, config in zip(columns, picks, shown):
        if k == 0:
            label = "start"
        elif tracked:
            label = f"target {k}"
        else:
            label = "goal" if k == len(configs) - 1 else f"after step {k}"
        hit = _first_collision(m, config, grid, shapes, obstacles)
        roles = _Roles(m.n_modules, _meeting(m, config), hit, None)
        for p, panel in enumerate(col):
            _panel(panel, m, config, grid, shapes, drawings, targets[k], roles, bounds, view)
            if p == 0:
                panel.set_title(label, fontsize=9)
    _finish_strip(fig, columns, title, path)
    return fig
