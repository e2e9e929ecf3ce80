"""What `dahm.view` shows, as *shots* (a pose, the modules the step marks,
a title), and the figure made of them: one shot is a picture, several an
animation. Imports plotly: imported only when a picture is drawn.

- a configuration: one shot;
- a list of configurations: a shot each;
- a `Solution` with a trace: a shot per step of the loop (the first
  collision module and the escaping module marked, the step's error in the
  title), shown on the answer; without a trace, the answer;
- a plan (``configs``, ``switches``): its start, then `samples` instants of
  each switch, the switching modules moving through `Module.transition`;
- a track (``configs``, ``targets``, ``errors``, ``plans``): its plans one
  after another, each with its target;
- a `Workspace`: the map (`workspace_map`).
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _convert as cv
from .._maps import summary
from .._switches import checked_switches
from ..api import evaluate
from ..errors import InvalidInputError
from ..grid import ObstacleGrid
from ..model import Manipulator, as_manipulator, count_text
from ..obstacles import Obstacles, core_view
from ..options import as_collision
from ..plan import Plan, check_made_for
from ..solution import Solution
from ..workspace import Workspace
from . import draw, poses, workspace_map
from .figure import Bounds, Figure, Step, animate, base_layout

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]

#: The order of the roles in the legend.
LEGEND_ORDER = ("free", "obstacle", "self", "first-collision", "escaping", "switching")
#: How long play shows each frame (ms): a step of the loop, an instant of a switch, a configuration of a list.
STEP_MS, SWITCH_MS, LIST_MS = 700, 70, 600
#: The axes of the end and target frames, as a share of L_min.
AXIS_LENGTH = 0.12
#: The most frames of an animation, and of module drawings in all its frames: a module drawn in
#: one frame takes about 0.7 kB of the page and 10 kB of memory while it is built (vgt(20), 2000
#: frames: a 29 MB page, 440 MB), so 5000 frames of 20 modules are a page of about 70 MB.
MAX_FRAMES, MAX_DRAWN = 5000, 100_000


@dataclass
class Shot:
    """One picture of an animation.

    Attributes:
        pose: The chain.
        title: What the step is (the second line of the title).
        label: Its slider label.
        target: The target frame shown with it, or None.
        marks: Roles the step gives modules (``first-collision``,
            ``escaping``, ``switching``).
    """

    pose: poses.Pose
    title: str
    label: str
    target: _F64 | None
    marks: dict[int, str] = field(default_factory=dict)


def figure(
    m: Manipulator,
    what: Any,
    obstacles: ObstacleGrid | Obstacles | None,
    *,
    target: Any,
    collision: str,
    self_collision: bool,
    samples: int,
    max_frames: int,
    title: str | None,
) -> Figure:
    """The figure of `dahm.view` (its arguments, checked here)."""
    m = as_manipulator(m)
    if obstacles is not None and not isinstance(obstacles, (ObstacleGrid, Obstacles)):
        raise InvalidInputError(
            f"obstacles must be a dahm.ObstacleGrid, a dahm.Obstacles or None, got {type(obstacles).__name__}"
        )
    if obstacles is not None and obstacles.dim != m.dim:
        raise InvalidInputError(f"obstacles are {obstacles.dim}D, the manipulator is {m.dim}D")
    test = as_collision(collision)
    view = core_view(obstacles, test, m)
    itself = cv.as_bool(self_collision, "self_collision")
    samples = cv.as_int(samples, "samples", 1, 10_001)
    max_frames = cv.as_int(max_frames, "max_frames", 2, MAX_FRAMES + 1)
    goal = None if target is None else cv.as_matrix(target, "target", m.dim)
    if title is not None and not isinstance(title, str):
        raise InvalidInputError(f"title must be a string or None, got {type(title).__name__}")
    # Plain text: plotly reads <, > and & in titles as markup (a file name's <b> bolded the page).
    title = None if title is None else html.escape(title, quote=False)
    if isinstance(what, Workspace):
        return _workspace_figure(m, what, obstacles, goal, title)
    tables = poses.Tables(m)
    if isinstance(what, Solution):
        header, shots, active, ms = _solution(m, what, goal, tables, max_frames)
    elif _has(what, "plans"):
        if goal is not None:
            raise InvalidInputError("a track shows its own targets: give no target")
        header, shots, active, ms = _track(m, what, tables, samples, max_frames)
    elif _has(what, "switches"):
        header, shots, active, ms = _plan(m, what, goal, tables, samples, max_frames)
    else:
        header, shots, active, ms = _configs(m, what, goal, tables, max_frames)
    if title:
        header = f"{title} — {header}" if header else title
    return _compose(m, shots, obstacles, view, test, itself, header, active, ms)


def _has(what: Any, name: str) -> bool:
    return not isinstance(what, (np.ndarray, list, tuple)) and hasattr(what, name)


def _room(m: Manipulator, frames: int, what: str, hint: str) -> None:
    """Refuses, before it is built, an animation of more module drawings than a page holds."""
    if frames * m.n_modules > MAX_DRAWN:
        raise InvalidInputError(
            f"{what} would take {frames} frames of {m.n_modules} modules, more than the {MAX_DRAWN} module "
            f"drawings a page holds (about 0.7 kB of page each): {hint}"
        )


def _kept(count: int, most: int) -> list[int]:
    """The steps kept of `count` when at most `most` are shown: the first
    three quarters and the last quarter of `most` (like the CLI's step table)."""
    if count <= most:
        return list(range(count))
    tail = max(1, most // 4)
    return list(range(most - tail)) + list(range(count - tail, count))


def _errors(m: Manipulator, goal: _F64 | None, configs: _I64) -> list[float] | None:
    if goal is None or not len(configs):
        return None
    return [float(e) for e in evaluate(m, goal, configs).distance]


def _skipped(kept: list[int], k: int) -> str:
    """A note when steps were left out just before step k."""
    at = kept.index(k)
    if at and kept[at - 1] != k - 1:
        return f" (steps {kept[at - 1] + 2}–{k} not shown)"
    return ""


def _solution(
    m: Manipulator, sol: Solution, goal: _F64 | None, tables: poses.Tables, max_frames: int
) -> tuple[str, list[Shot], int, int]:
    poses.check_solution(m, sol, "what")
    goal = goal if goal is not None else (None if sol.target is None else cv.as_matrix(sol.target, "target", m.dim))
    config = cv.as_config(sol.config, "solution.config", m.n_modules)
    verdict = "collision-free" if sol.collision_free else "collides"
    if not sol.self_collision_free:
        verdict += ", meets itself"
    header = f"{sol.method}: status {sol.status}, {verdict}, error {sol.error:.4f}, loops {sol.loops}"
    steps = sol.trace
    if not steps:
        return header, [Shot(poses.at_config(m, config, tables), "the answer", "answer", goal)], 0, STEP_MS
    configs = cv.as_config(
        np.array([s.config for s in steps]), "solution.trace configurations", m.n_modules, batch=True
    )
    kept = _kept(len(steps), max_frames)
    _room(m, len(kept), "the trace", "give a smaller max_frames")
    errors = _errors(m, goal, configs[kept])
    shots = []
    for n, k in enumerate(kept):
        s = steps[k]
        marks: dict[int, str] = {}
        text = f"step {k + 1}/{len(steps)}: {s.step}"
        if s.step != "inverse-kinematics" and s.m_col is not None:
            marks[s.m_col] = "first-collision"
            text += f", m_col {s.m_col}"
        if s.step == "first-collision" and s.m_col is None:
            text += ", no collision"
        if s.step == "escaping" and s.m_pos is not None:
            marks[s.m_pos] = "escaping"
            text += f", m_pos {s.m_pos}"
        if errors is not None:
            text += f" · error {errors[n]:.4f}"
        text += _skipped(kept, k)
        shots.append(Shot(poses.at_config(m, configs[k], tables), text, str(k + 1), goal, marks))
    return header, shots, len(shots) - 1, STEP_MS


def _configs(
    m: Manipulator, what: Any, goal: _F64 | None, tables: poses.Tables, max_frames: int
) -> tuple[str, list[Shot], int, int]:
    a = cv.as_array(what, "what")
    if a.dtype == object or a.ndim not in (1, 2):
        shape = f" of shape {a.shape}" if isinstance(what, np.ndarray) else ""  # not "str of shape ()"
        raise InvalidInputError(
            "what must be a configuration, a list of configurations, a dahm.Solution, a plan, a track or a "
            f"dahm.Workspace, got {type(what).__name__}{shape}"
        )
    if a.ndim == 1:
        config = cv.as_config(a, "what", m.n_modules)
        errors = _errors(m, goal, config[None])
        text = "configuration" + ("" if errors is None else f" · error {errors[0]:.4f}")
        return "", [Shot(poses.at_config(m, config, tables), text, "1", goal)], 0, LIST_MS
    configs = cv.as_config(a, "what", m.n_modules, batch=True)
    if not len(configs):
        raise InvalidInputError("what holds no configuration")
    m._core.check_configs(configs, "what")  # each row, named (a pose's check says "config")
    kept = _kept(len(configs), max_frames)
    _room(m, len(kept), "the list", "give a smaller max_frames")
    errors = _errors(m, goal, configs[kept])
    shots = []
    for n, k in enumerate(kept):
        text = f"configuration {k + 1}/{len(configs)}" + ("" if errors is None else f" · error {errors[n]:.4f}")
        shots.append(Shot(poses.at_config(m, configs[k], tables), text + _skipped(kept, k), str(k + 1), goal))
    return f"{len(configs)} configurations", shots, 0, LIST_MS


def _switches(plan: Any, configs: _I64, where: str) -> list[dict[int, tuple[int, int]]]:
    """A plan's switches as ``{module: (from, to)}``, checked against its
    configurations as `dahm.Plan` checks them."""
    return [
        {i: (a, b) for i, a, b in step} for step in checked_switches(configs, getattr(plan, "switches", None), where)
    ]


def _plan_configs(m: Manipulator, plan: Any, where: str) -> _I64:
    if not _has(plan, "configs"):
        raise InvalidInputError(f"{where} must have configs and switches (a plan), got {type(plan).__name__}")
    configs = cv.as_config(plan.configs, f"{where}.configs", m.n_modules, batch=True)
    if not len(configs):
        raise InvalidInputError(f"{where}.configs holds no configuration")
    m._core.check_configs(configs, f"{where}.configs")  # every row's range, before a switch between them
    return configs


def _switch_shots(
    m: Manipulator,
    configs: _I64,
    switches: list[dict[int, tuple[int, int]]],
    goal: _F64 | None,
    tables: poses.Tables,
    k: int,
    prefix: str,
    label: str,
) -> list[Shot]:
    """`k` instants of each switch of a plan (not its start)."""
    errors = _errors(m, goal, configs)
    shots = []
    for s, moves in enumerate(switches):
        which = ", ".join(f"module {i} {a}→{b}" for i, (a, b) in sorted(moves.items()))
        for q in range(1, k + 1):
            t = q / k
            text = f"{prefix}switch {s + 1}/{len(switches)}: {which} · s = {t:.2f}"
            if errors is not None:
                text += f" · error after it {errors[s + 1]:.4f}"
            shots.append(
                Shot(
                    poses.in_switch(m, configs[s], moves, t, tables),
                    text,
                    f"{label}{s + 1}" + ("" if q == k else f"·{q}"),
                    goal,
                    {i: "switching" for i in moves},
                )
            )
    return shots


def _fewer(k: int, switches: int) -> str:
    """How to draw fewer frames of `switches` switches drawn in `k` instants each."""
    if k > 1:
        return "give a smaller max_frames or samples"
    return f"it has {switches} switches, one frame each at least: view a part of its configurations as a list"


def _plan_header(plan: Any, steps: int) -> str:
    """The plan's status, whether it is collision-free (when it says), its steps."""
    status = getattr(plan, "status", None)
    free = getattr(plan, "collision_free", None)
    head = "plan" if status is None else f"plan: status {status}"
    if not steps:
        return f"{head}, no switch (its start alone)"
    if free is not None:
        head += ", collision-free" if free else ", not collision-free"
    return f"{head}, {steps} switch steps"


def _plan(
    m: Manipulator, plan: Any, goal: _F64 | None, tables: poses.Tables, samples: int, max_frames: int
) -> tuple[str, list[Shot], int, int]:
    configs = _plan_configs(m, plan, "plan")
    switches = _switches(plan, configs, "plan")
    check_made_for(m, [("plan", plan)] if isinstance(plan, Plan) else [], "view")
    k = max(1, min(samples, (max_frames - 1) // max(len(switches), 1)))
    _room(m, 1 + k * len(switches), "the plan", _fewer(k, len(switches)))
    start = Shot(poses.at_config(m, configs[0], tables), "start", "start", goal)
    shots = [start, *_switch_shots(m, configs, switches, goal, tables, k, "", "")]
    return _plan_header(plan, len(switches)), shots, 0, SWITCH_MS


def _track(
    m: Manipulator, track: Any, tables: poses.Tables, samples: int, max_frames: int
) -> tuple[str, list[Shot], int, int]:
    for name in ("configs", "targets", "plans"):
        if not _has(track, name):
            raise InvalidInputError(f"a track must have configs, targets and plans: no {name}")
    configs = cv.as_config(track.configs, "track.configs", m.n_modules, batch=True)
    targets = cv.as_real(track.targets, "track.targets")
    plans = list(track.plans)
    count = len(configs)
    if not count:  # no start either: a track's start is its first plan's
        raise InvalidInputError(
            "track.configs is empty: a track takes one target at least, its start is its first plan's"
        )
    d = targets.shape[-1] - 1 if targets.ndim == 3 and targets.shape[1] == targets.shape[2] else m.dim
    if d != m.dim:
        raise InvalidInputError(
            f"track is a track for a {d}D manipulator (its targets are {d + 1}x{d + 1}), m is {m.dim}D"
        )
    if targets.shape != (count, m.dim + 1, m.dim + 1):
        raise InvalidInputError(
            f"track.targets must have shape ({count}, {m.dim + 1}, {m.dim + 1}), one per configuration, "
            f"got {targets.shape}"
        )
    if len(plans) != count:
        raise InvalidInputError(f"the track has {count} configurations and {len(plans)} plans: expected one plan each")
    errors = getattr(track, "errors", None)
    errors = None if errors is None else cv.as_real(errors, "track.errors").reshape(-1)
    if errors is not None and len(errors) != count:
        raise InvalidInputError(f"track.errors must hold {count} errors, got {len(errors)}")
    parts = []
    missed = None  # the target no plan reached: a "no-plan" track's last
    for p, plan in enumerate(plans):
        where = f"track.plans[{p}]"
        pc = _plan_configs(m, plan, where)
        if getattr(plan, "status", "ok") == "no-plan":
            if p != count - 1:
                raise InvalidInputError(
                    f"{where} has status no-plan but is not the track's last: a track stops at the first "
                    "target no plan reached"
                )
            missed = p
        elif not np.array_equal(pc[-1], configs[p]):
            raise InvalidInputError(f"{where} must end at track.configs[{p}]")
        if p and not np.array_equal(pc[0], configs[p - 1]):
            raise InvalidInputError(f"{where} must start at track.configs[{p - 1}], where the plan before it ends")
        parts.append((pc, _switches(plan, pc, where)))
    check_made_for(m, [(f"track.plans[{p}]", plan) for p, plan in enumerate(plans) if isinstance(plan, Plan)], "view")
    total = sum(len(sw) for _, sw in parts)
    k = max(1, min(samples, (max_frames - 1) // max(total, 1)))
    stills = sum(1 for p, (_, sw) in enumerate(parts) if p == missed or not sw)
    _room(m, 1 + k * total + stills, "the track", _fewer(k, total))
    goals = [cv.as_matrix(t, f"track.targets[{p}]", m.dim) for p, t in enumerate(targets)]
    first = parts[0][0][0]
    shots = [Shot(poses.at_config(m, first, tables), "start", "start", goals[0])]
    for p, (pc, sw) in enumerate(parts):
        prefix = f"target {p + 1}/{count}"
        if p == missed:
            prefix += " NOT REACHED (no plan to its configuration)"
        elif errors is not None:
            prefix += f" (error {errors[p]:.4f})"
        prefix += " · "
        shots.extend(_switch_shots(m, pc, sw, goals[p], tables, k, prefix, f"{p + 1}:"))
        if p == missed:  # where the manipulator stays, with the target it did not reach
            shots.append(Shot(poses.at_config(m, pc[-1], tables), prefix + "stays here", f"{p + 1}:", goals[p]))
        elif not sw:  # a target reached without a switch: one still shot of it
            shots.append(Shot(poses.at_config(m, pc[-1], tables), prefix + "no switch", f"{p + 1}:", goals[p]))
    header = f"track of {count} targets, {total} switches"
    if missed is not None:
        header = f"track: status no-plan, target {missed + 1} of {count} not reached, {total} switches"
    return header, shots, 0, SWITCH_MS


def _compose(
    m: Manipulator,
    shots: Sequence[Shot],
    obstacles: ObstacleGrid | Obstacles | None,
    view: Any,
    test: str,
    itself: bool,
    header: str,
    active: int,
    frame_ms: int,
) -> Figure:
    """The figure of the shots: the obstacles and the base drawn once; the
    modules, the end frame and (when it changes) the target per shot."""
    d, n = m.dim, m.n_modules
    kinds = [mod.kind for mod in m.modules]
    static, spans = draw.obstacle_traces(obstacles, d)
    found_by_config: dict[bytes, poses.Contacts] = {}
    looks = []
    for shot in shots:
        key = None if shot.pose.config is None else shot.pose.config.tobytes()
        found = found_by_config.get(key) if key is not None else None
        if found is None:
            found = poses.contacts(m, shot.pose, view, itself)
            if key is not None:
                found_by_config[key] = found
        looks.append(
            (poses.roles(n, found, shot.marks), [poses.hover(i, shot.pose, found, shot.marks, test) for i in range(n)])
        )
    shown = [r for r in LEGEND_ORDER if any(r in roles for roles, _ in looks)]
    static.append(draw.base_trace(d))
    length = AXIS_LENGTH * m.l_min
    goals = {None if s.target is None else s.target.tobytes() for s in shots}
    moving_goal = len(goals) > 1
    if not moving_goal and shots[0].target is not None:
        static.extend(draw.frame_traces(shots[0].target, "target", length, d))

    def animated(k: int) -> list[Any]:
        shot = shots[k]
        roles, texts = looks[k]
        out = draw.chain_traces(shot.pose, kinds, roles, texts, shown)
        out += draw.frame_traces(shot.pose.frames[-1], "end", length, d)
        if moving_goal:
            out += draw.frame_traces(shot.target, "target", length, d)
        return out

    points = list(spans) + [np.zeros((1, d))]
    for shot in shots:
        points.extend(shot.pose.corners)
        for g in (shot.pose.frames[-1], shot.target):
            if g is not None:
                points.append(g[:d, d] + length * g[:d, :d].T)
    bounds = Bounds.of(points, d)

    def title(k: int) -> str:
        line = shots[k].title
        return f"{header}<br><span style='font-size:12px'>{line}</span>" if header else line

    shown_now = animated(active)
    data = static + shown_now
    layout = base_layout(d, bounds, title(active))
    if len(shots) == 1:
        return Figure(data=data, layout=layout)
    steps = [Step(shown_now if k == active else animated(k), title(k), s.label) for k, s in enumerate(shots)]
    frames, controls = animate(steps, list(range(len(static), len(data))), frame_ms, active)
    return Figure(data=data, layout={**layout, **controls}, frames=frames)


def _workspace_figure(
    m: Manipulator, ws: Workspace, obstacles: ObstacleGrid | Obstacles | None, goal: _F64 | None, title: str | None
) -> Figure:
    if ws.dim != m.dim:
        raise InvalidInputError(f"the workspace map is {ws.dim}D, the manipulator is {m.dim}D")
    if ws.exact and ws.total != m.n_configs:  # a sampled map cannot tell
        raise InvalidInputError(
            f"the workspace map enumerates {ws.total} configurations, m has {count_text(m.n_configs)}: a map of "
            "another manipulator (the title would describe m)"
        )
    d = m.dim
    maps, buttons = workspace_map.traces(ws)
    static, spans = draw.obstacle_traces(obstacles, d)
    data = maps + static + [draw.base_trace(d)]
    length = AXIS_LENGTH * m.l_min
    points = list(spans) + [np.array([[-ws.half_size] * d, [ws.half_size] * d])]
    if goal is not None:
        data.extend(draw.frame_traces(goal, "target", length, d))
        points.append(goal[:d, d][None])
    header = f"workspace of {m.n_modules} modules ({count_text(m.n_configs)} configurations)"
    text = f"{title} — {header}" if title else header
    numbers = "<br>".join(filter(None, [summary(ws), workspace_map.note(ws)]))
    layout = base_layout(
        d, Bounds.of(points, d, margin=0.02), f"{text}<br><span style='font-size:12px'>{numbers}</span>"
    )
    fig = Figure(data=data, layout=layout)
    if d == 2:
        fig.update_layout(legend=dict(x=0.0, y=-0.12, orientation="h", xanchor="left", yanchor="top"))
    if buttons:
        # Above the plot's right corner, clear of the title on the left.
        fig.update_layout(
            updatemenus=[
                dict(
                    type="buttons",
                    direction="left",
                    x=1.0,
                    y=1.0,
                    xanchor="right",
                    yanchor="bottom",
                    pad=dict(b=6),
                    buttons=buttons,
                )
            ],
            margin=dict(t=100),
        )
    return fig
