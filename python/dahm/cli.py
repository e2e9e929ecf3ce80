"""The `dahm` command: `dahm solve` (the main job), `dahm plan` (switches
from a start to a goal, or along targets), `dahm view` (a scene as an
interactive page), `dahm info`, `dahm bench`.

Exit status: 0 on success; 1 when `dahm solve` found no collision-free
answer or `dahm plan` no plan (or the output pipe was closed early); 2 for a user error, reported as
one line on stderr; 130 when interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import numpy as np
import numpy.typing as npt

from . import __version__, _core
from . import _convert as cv
from ._core import MAX_MODULES
from ._core import METHODS as CORE_METHODS
from ._saved import check_out_path
from .api import distance, real_targets, solve
from .errors import DahmError, DahmWarning, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, count_text
from .options import GOAL_METHOD, MEANS, METHODS, Options, named_as
from .plan import DEFAULT_LIMIT, OK, Plan, plan
from .scene import Scene, load_scene
from .solution import STATUSES, Solution
from .track import Track
from .viewer import view

# The P- and S-fields are defined for an even number of cells n >= 32 per axis (docs/algorithm.md §4);
# the P-field repeats every 10 cells, so n/2 a multiple of 10 puts the base where the paper has it.
MIN_FIELD_DIVISIONS = 32
FIELD_PERIOD = 20
# The obstacle fields of --field, as the output names them.
FIELD_NAMES = {"p": "P-field", "s": "S-field", "none": "no obstacles"}

STATUS_HELP = "\n".join(
    textwrap.fill(text, 78, initial_indent=f"  {name:<11} ", subsequent_indent=" " * 14)
    for name, text in STATUSES.items()
)

SOLVE_EPILOG = f"""\
units:
  Lengths (the target's x y z, L_min, L_max, the grid's half size h) are in the
  manipulator's units: the paper's modules have links of 1/20, so 20 modules
  reach from L_min = 1 to L_max = 1.5. Angles (theta; the rotation vector
  rx ry rz, whose norm is the angle) are in radians. The printed error is the
  distance D of docs/algorithm.md §1 with lengths divided by L_min.

grid:
  --field p|s builds the paper's field with the paper's cell size (4N cells
  across [-L_max, L_max] for N modules), n rounded up to a multiple of 20
  (at least 40) so that the base lies between the P-field's pluses: n cells
  per axis over [-h, h]^d, h = n·L_max/(4N) (the paper's 20 modules: n = 80,
  h = L_max = 1.5). --divisions n (even, >= 32) sets n instead, with h = L_max.

status values:
{STATUS_HELP}

exit status:
  0 the answer is collision-free; 1 it is not (no collision-free answer was
  found); 2 a user error.
"""


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error reported as one line on stderr."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _integer(flag: str, lo: int, hi: int = cv.INT_LIMIT) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi)`` (the library's bound by
    default), checked by `_convert.as_int` as the library checks it, its
    message naming ``flag``."""

    def parse(text: str) -> int:
        try:
            value: int | str = int(text)
        except ValueError:
            value = text  # as_int refuses text: "--modules must be an integer, got 'five'"
        return _checked(lambda: cv.as_int(value, flag, lo, hi))

    return parse


def _number(flag: str, lo: float) -> Callable[[str], float]:
    """An argparse type: a finite number >= lo, checked by `_convert.as_float`."""

    def parse(text: str) -> float:
        try:
            value: float | str = float(text)
        except ValueError:
            value = text  # as_float refuses text: "--weight must be a number, got 'heavy'"
        return _checked(lambda: cv.as_float(value, flag, lo))

    return parse


_V = TypeVar("_V")


def _checked(check: Callable[[], _V]) -> _V:
    """A library check of a flag's value, its `InvalidInputError` a usage
    error. An `argparse.ArgumentError` without an argument, not an
    `argparse.ArgumentTypeError`: argparse would put "argument --modules:"
    before a message that names the flag already."""
    try:
        return check()
    except InvalidInputError as e:
        raise argparse.ArgumentError(None, str(e)) from None


def _manipulator(kind: str, n: int) -> Manipulator:
    return Manipulator.vgt(n) if kind == "vgt" else Manipulator.rps(n)


def field_size(m: Manipulator) -> tuple[int, float]:
    """The default grid of `dahm solve`'s field for any number of modules N.

    It keeps the paper's cell size (n = 4N cells over [-L_max, L_max], the
    paper's n = 80 for N = 20) and rounds n up to a multiple of 20, at least
    40: the fields need an even n >= 32, and with n/2 a multiple of 10 the
    base lies between the P-field's pluses as in the paper (otherwise a plus
    can cover module 1 and no configuration is collision-free). The case
    space grows with n: h = n·L_max / (4N), which is L_max when 4N is already
    a multiple of 20 and at least 40.

    Args:
        m: The manipulator.

    Returns:
        (n, h), the cells per axis and the half size of the case space.
    """
    n_paper = 4 * m.n_modules
    n = max(2 * FIELD_PERIOD, -(-n_paper // FIELD_PERIOD) * FIELD_PERIOD)
    return n, m.l_max * n / n_paper


def _grid(field: str, m: Manipulator, divisions: int | None) -> ObstacleGrid | None:
    if field == "none":
        return None
    if divisions is None:
        n, half_size = field_size(m)
    elif divisions < MIN_FIELD_DIVISIONS or divisions % 2:
        raise InvalidInputError(
            f"--divisions must be an even number >= {MIN_FIELD_DIVISIONS} for the P- and S-fields, got {divisions}"
        )
    else:
        n, half_size = divisions, m.l_max
    make = ObstacleGrid.p_field if field == "p" else ObstacleGrid.s_field
    try:
        return make(dim=m.dim, n=n, half_size=half_size)
    except InvalidInputError as e:  # the grid's own words, with the flag that asked for it
        if divisions is None:
            raise
        raise InvalidInputError(f"--divisions {divisions}: {e}") from None


def _pose(values: list[float], dim: int) -> npt.NDArray[np.float64]:
    """2D: x y θ; 3D: x y z and a rotation vector rx ry rz (radians)."""
    want = 3 if dim == 2 else 6
    if len(values) != want:
        raise InvalidInputError(f"--target takes {want} numbers for a {dim}D manipulator, got {len(values)}")
    g = np.eye(dim + 1)
    if dim == 2:
        x, y, t = values
        g[:2, :2] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
        g[:2, 2] = x, y
    else:
        w = np.array(values[3:])
        t = float(np.linalg.norm(w))
        k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / (t if t else 1.0)
        g[:3, :3] = np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k
        g[:3, 3] = values[:3]
    _core.rigid_frame(dim, g, "--target")  # the core's check of a target, naming the flag
    return g


def _row(label: str, config: npt.NDArray[np.int64]) -> str:
    return f"{label:<34}" + " ".join(f"{j + 1:>2}" for j in config)


def print_steps(sol: Solution, limit: int) -> None:
    """Prints the step table of the paper's Table 1 (configurations printed j + 1).

    A longer trace than `limit` prints its first and last steps (up to four
    of the last) and one line counting the steps left out.

    Args:
        sol: The solution whose trace is printed.
        limit: The most steps to print (>= 0).
    """
    n = len(sol.config)
    print(f"{'step (module:)':<34}" + " ".join(f"{i + 1:>2}" for i in range(n)))
    rows = []
    for k, s in enumerate(sol.trace, 1):
        detail = ""
        if s.step == "first-collision":
            detail = f" (m_col {s.m_col + 1})" if s.m_col is not None else " (none)"
        elif s.step == "escaping" and s.m_pos is not None:
            detail = f" (m_pos {s.m_pos + 1})"
        rows.append(_row(f"{k}- {s.step}{detail}", s.config))
    if len(rows) > limit:
        tail = min(4, limit // 2)
        head = limit - tail
        hidden = len(rows) - limit
        rows = [*rows[:head], f"... {hidden} steps not shown (--steps to see more)", *rows[len(rows) - tail :]]
    print("\n".join(rows))


def _check_out_path(path: str, option: str = "--plot", example: str = "steps.png") -> Path:
    """An output file (--plot, --html), checked before solving so that a typo costs no solve."""
    return Path(check_out_path(path, option, example))


def _check_plot_path(path: str, example: str = "steps.png") -> Path:
    """The --plot file, checked before solving: its folder, and a format
    matplotlib writes (by the file's extension)."""
    from .plot import picture_path

    return Path(picture_path(path, "--plot", example))


def write_html(fig: object, path: Path, cdn: bool = False) -> None:
    """Writes a `dahm.view` figure as one HTML page and says so (the
    subcommands' ``--html``).

    Args:
        fig: The figure.
        path: The page (checked beforehand with `_check_out_path`).
        cdn: Load plotly.js from its CDN (a small page that needs a network)
            instead of embedding it (a self-contained page of about 5 MB).

    Raises:
        InvalidInputError: when the page cannot be written.
    """
    try:
        fig.write_html(path, include_plotlyjs="cdn" if cdn else True)  # type: ignore[attr-defined]
    except OSError as e:
        raise InvalidInputError(f"--html: cannot write {str(path)!r}: {e.strerror or e}") from None
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


def cmd_solve(args: argparse.Namespace) -> int:
    """`dahm solve`: solves one problem (or a scene file) and prints the steps.

    Args:
        args: The parsed arguments of `dahm solve`.

    Returns:
        0 when the answer is collision-free, else 1.

    Raises:
        InvalidInputError: for a user error (reported as one line by `main`).
    """
    # `is not None`: an empty name is a bad name, not no picture.
    plot = _check_plot_path(args.plot) if args.plot is not None else None
    html = _page_path(args, "answer.html")
    if args.scene is not None:
        _refuse_problem_options(args)
        return _solve_scene(args.scene, plot, args.steps, html, args.cdn)
    m = _manipulator(args.manipulator, args.modules)
    grid = _grid(args.field, m, args.divisions)
    if args.target is not None:
        target = _pose(args.target, m.dim)
        origin = "given"
    else:
        frames, configs = real_targets(m, grid, 1, args.seed)
        target = frames[0]
        origin = f"real target, seed {args.seed}: configuration {' '.join(str(j + 1) for j in configs[0])}"
    with named_as(args.flags):
        sol = solve(
            m,
            target,
            grid,
            method=args.method,
            iterations=args.iterations,
            weight=args.weight,
            seed=args.seed,
            mean=args.mean,
            max_loops=args.max_loops,
            k=args.k,
        )
    field = FIELD_NAMES[args.field]
    print(f"dahm solve: {m.n_modules}-module {args.manipulator.upper()} manipulator, {field}, method {args.method}")
    _print_answer(f"target ({origin}):", target, sol, args.steps)
    if plot is not None:
        from .plot import draw_steps

        try:
            draw_steps(m, sol, grid, target, path=plot)
        except OSError as e:
            raise InvalidInputError(f"--plot: cannot write {str(plot)!r}: {e.strerror or e}") from None
        print(f"wrote {plot}")
    if html is not None:
        title = f"{m.n_modules}-module {args.manipulator.upper()}, {field}"
        write_html(view(m, sol, grid, target=target, title=title), html, args.cdn)
    return 0 if sol.collision_free else 1


class _ProblemOption(argparse.Action):
    """Stores an option of the default problem and notes that it was given:
    a scene file holds its own problem and options, so these cannot be
    combined with one (silently dropped, a user who asked for another
    method read the scene's answer)."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: object,
        option_string: str | None = None,
    ) -> None:
        setattr(namespace, self.dest, values)
        given = getattr(namespace, "problem_options", ())
        if option_string not in given:
            namespace.problem_options = (*given, option_string)


def _flags(p: argparse.ArgumentParser) -> dict[str, str]:
    """The flag of each of ``p``'s problem options, by its ``dest`` (the
    option's name in `dahm.solve` and `dahm.plan`): the names the library's
    warnings use for them in a run of the command (`options.named_as`)."""
    return {a.dest: a.option_strings[0] for a in p._actions if isinstance(a, _ProblemOption)}


def _problem_option(p: argparse.ArgumentParser, name: str, **kwargs: Any) -> None:
    """Adds an option of the default problem (refused with a scene file)."""
    p.add_argument(name, action=_ProblemOption, **kwargs)


def _refuse_problem_options(args: argparse.Namespace) -> None:
    """Refuses the default problem's options given with a scene file."""
    given = getattr(args, "problem_options", ())
    if given:
        raise InvalidInputError(
            f"{', '.join(map(str, given))} cannot be combined with a scene file, which holds the problem and "
            "its options (edit the scene, or leave the scene out)"
        )


def _load_scene(scene_path: str) -> Scene:
    """The scene file, a missing one a user error."""
    if not scene_path:  # not the current folder, as the loader reads ''
        raise InvalidInputError("scene: an empty file name; give a TOML scene file such as scene.toml")
    try:
        return load_scene(scene_path)
    except FileNotFoundError:
        raise InvalidInputError(f"scene file {scene_path} does not exist") from None


def _solve_scene(scene_path: str, plot: Path | None, steps: int, html: Path | None = None, cdn: bool = False) -> int:
    """`dahm solve scene.toml [--plot out.png] [--html out.html]`: solves the
    scene, prints the steps and the verdict, and draws the answer when asked;
    0 when the answer is collision-free, else 1."""
    scene = _load_scene(scene_path)
    m = scene.manipulator
    assert scene.path is not None  # load_scene sets it
    if scene.target is None:
        raise InvalidInputError(f"scene {scene.path} has no [target] table: nothing to solve (dahm view draws it)")
    sol = scene.solve()
    collision = Options(**scene.options).collision
    print(f"dahm solve: {scene.path} ({m.n_modules} modules, {m.dim}D, method {sol.method}, collision {collision})")
    _print_answer("target:", scene.target, sol, steps)
    if plot is not None:
        from .plot import draw, save

        ax = draw(m, sol.config, scene.obstacles, scene.target, title=f"{scene.path.name}: error {sol.error:.4f}")
        save(ax, plot)
        print(f"wrote {plot}")
    if html is not None:
        write_html(
            view(m, sol, scene.obstacles, target=scene.target, collision=collision, title=scene.path.name), html, cdn
        )
    return 0 if sol.collision_free else 1


def cmd_plan(args: argparse.Namespace) -> int:
    """`dahm plan`: a collision-free switching plan (docs/algorithm.md §17),
    of a scene's ``[plan]`` table or of the default problem, printed step by
    step; a track's targets one line each.

    Args:
        args: The parsed arguments of `dahm plan`.

    Returns:
        0 when every plan was found, else 1.

    Raises:
        InvalidInputError: for a user error (reported as one line by `main`).
    """
    plot = _check_plot_path(args.plot, "plan.png") if args.plot is not None else None
    html = _page_path(args, "plan.html")
    if args.scene is not None:
        _refuse_problem_options(args)
        scene = _load_scene(args.scene)
        if scene.plan is None:
            raise InvalidInputError(f"scene {scene.path} has no [plan] table: nothing to plan (see dahm plan --help)")
        m, obstacles, target = scene.manipulator, scene.obstacles, scene.target
        collision = Options(**scene.options).collision
        done: Plan | Track = scene.run_plan()
        search = (scene.plan.limit, "plan.limit", "plan.margin")
        print(f"dahm plan: {scene.path} ({m.n_modules} modules, {m.dim}D, collision {collision})")
        title = str(scene.path.name if scene.path else "plan")
    else:
        m = _manipulator(args.manipulator, args.modules)
        obstacles = _grid(args.field, m, args.divisions)
        collision = "grid"
        # A start a built manipulator can be in: it misses itself, as the plan's motion must.
        frames, configs = real_targets(m, obstacles, 2, args.seed, self_collision=True)
        target = frames[1]
        with named_as(args.flags):
            done = plan(m, configs[0], target, obstacles, method=args.method, parallel=args.parallel, limit=args.limit)
        search = (args.limit, "--limit", "margin")
        field = FIELD_NAMES[args.field]
        print(
            f"dahm plan: {m.n_modules}-module {args.manipulator.upper()} manipulator, {field}; from the real "
            f"configuration of seed {args.seed} to the second real target of that seed, method {args.method}"
        )
        title = f"{m.n_modules}-module {args.manipulator.upper()}, {field}"
    if isinstance(done, Track):
        _print_track(done)
    else:
        _print_plan(done, args.steps, search)
    if plot is not None:
        from .plot import draw_plan

        try:
            draw_plan(m, done, obstacles, target if isinstance(done, Plan) else None, path=plot)
        except OSError as e:
            raise InvalidInputError(f"--plot: cannot write {str(plot)!r}: {e.strerror or e}") from None
        print(f"wrote {plot}")
    if html is not None:
        shown = None if isinstance(done, Track) else target  # a track shows its own targets
        write_html(_plan_page(m, done, obstacles, shown, collision, title, args.steps), html, args.cdn)
    return 0 if done.status == OK else 1


def _plan_page(
    m: Manipulator, done: Plan | Track, obstacles: Any, shown: Any, collision: str, title: str, steps: int
) -> Any:
    """The page of `dahm plan --html`: the plan's motion, or, when even one
    frame a switch is more module drawings than a page holds, its
    configurations as a list (as many as the step table prints, ``--steps``,
    its first three quarters and last quarter), with a warning saying so:
    the plan was found, and the page is what it can show of it."""
    from .viewer.build import MAX_DRAWN

    plans = done.plans if isinstance(done, Track) else (done,)
    frames = 1 + sum(p.n_switches for p in plans) + len(plans)  # the viewer's least: one a switch, a still a plan
    if frames * m.n_modules <= MAX_DRAWN:
        return view(m, done, obstacles, target=shown, collision=collision, title=title)
    configs = np.concatenate([plans[0].configs[:1], *(p.configs[1:] for p in plans)])
    most = min(MAX_DRAWN // m.n_modules, max(steps, 2))
    warnings.warn(
        f"--html: the plan's {len(configs)} configurations of {m.n_modules} modules, one frame a switch, are more "
        f"than the {MAX_DRAWN} module drawings a page holds: the page shows {min(most, len(configs))} of them as "
        "a list, without the motion between (--steps sets how many; --plot draws a part of the steps)",
        DahmWarning,
        stacklevel=2,
    )
    return view(m, configs, obstacles, target=shown, collision=collision, title=title, max_frames=most)


def _undecided(p: Plan, limit: int, limit_key: str, margin_key: str) -> str:
    """Why a plan's "no-plan" proves nothing (`Plan.proven` False): the
    search's limit ran out, or it reached every configuration at a margin
    above the finest."""
    if p.checks >= limit:
        return f"undecided: the search stopped at its limit of {limit} tests ({limit_key})"
    return f"undecided: no plan at the margin {p.margin:.3g} given ({margin_key}), and only the finest proves none"


def _print_plan(p: Plan, limit: int, search: tuple[int, str, str]) -> None:
    """A plan's goal, its steps (states printed j + 1) and its verdict."""
    if p.solution is not None:
        sol = p.solution
        verdict = "collision-free" if sol.collision_free else "collides"
        print(
            f"goal: status {sol.status}, {verdict}, error {sol.error:.4f} (normalised D); "
            f"{sol.switches_from_start} modules differ from the start"
        )
    print(_row("configuration (module:)", np.arange(len(p.goal))))
    print(_row("start", p.configs[0]))
    print(_row("goal", p.goal))
    if p.switches:
        print()
        print(f"{'step':>5}  {'clearance':>10}  switches (module: state from->to, printed j + 1)")
        print(f"{'':>5}  {'beyond δ':>10}")
        rows = [
            f"{k:>5}  {c:>10.4f}  " + ", ".join(f"{i + 1}: {a + 1}->{b + 1}" for i, a, b in step)
            for k, (step, c) in enumerate(zip(p.switches, p.clearances), 1)
        ]
        if len(rows) > limit:
            hidden = len(rows) - limit
            rows = [*rows[:limit], f"... {hidden} steps not shown (--steps to see more)"]
        print("\n".join(rows))
    print()
    how = f"strategy {p.strategy}" if p.strategy else ("proven: none exists" if p.proven else _undecided(p, *search))
    print(
        f"status {p.status}; {p.n_steps} steps, {p.n_switches} switches; {how}; "
        f"{p.checks} tests; online time {p.online_seconds * 1e3:.3f} ms"
    )


def _print_track(t: Track) -> None:
    """One line per target of a track, and its verdict."""
    print(f"{'target':>6}  {'status':<9} {'error':>8}  {'differ':>6}  {'switches':>8}  {'steps':>5}")
    for k, (sol, p) in enumerate(zip(t.solutions, t.plans), 1):
        print(
            f"{k:>6}  {p.status:<9} {sol.error:>8.4f}  {sol.switches_from_start:>6}  {p.n_switches:>8}  {p.n_steps:>5}"
        )
    print()
    print(
        f"status {t.status}; {sum(p.status == 'ok' for p in t.plans)} of {t.n_targets} targets planned; "
        f"{int(t.switches_per_target.sum())} switches in all"
    )


def cmd_view(args: argparse.Namespace) -> int:
    """`dahm view scene.toml --html out.html`: the scene as an interactive
    page; with a [plan] table, its plan or track played; else with a target,
    its answer solved (the loop animated when the method keeps a trace),
    without one the manipulator in configuration 0.

    Args:
        args: The parsed arguments of `dahm view`.

    Returns:
        0 (the page was written; whether the answer collides is on the page).

    Raises:
        InvalidInputError: for a user error (reported as one line by `main`).
    """
    html = _check_out_path(args.html, "--html", "scene.html")
    scene = _load_scene(args.scene)
    m = scene.manipulator
    assert scene.path is not None  # load_scene sets it
    collision = Options(**scene.options).collision
    what: object
    if scene.plan is not None:
        what = scene.run_plan()
        print(f"dahm view: {scene.path} ({m.n_modules} modules, {m.dim}D, collision {collision}): plan {what.status}")
    elif scene.target is None:
        what = np.zeros(m.n_modules, dtype=np.int64)
        print(f"dahm view: {scene.path} ({m.n_modules} modules, {m.dim}D): no target, configuration 0 shown")
    else:
        what = sol = scene.solve()
        verdict = "collision-free" if sol.collision_free else "collides"
        print(
            f"dahm view: {scene.path} ({m.n_modules} modules, {m.dim}D, method {sol.method}, collision {collision}): "
            f"status {sol.status}, {verdict}, error {sol.error:.4f}"
        )
    fig = view(m, what, scene.obstacles, target=scene.target, collision=collision, title=scene.path.name)
    write_html(fig, html, args.cdn)
    return 0


def _print_answer(heading: str, target: npt.NDArray[np.float64], sol: Solution, steps: int) -> None:
    """The target, the step table and the verdict line."""
    print(heading)
    print(np.array2string(target, precision=4, suppress_small=True))
    print()
    print_steps(sol, steps)
    print()
    verdict = "collision-free" if sol.collision_free else "UNACCEPTABLE (collides)"
    print(
        f"status {sol.status}; {verdict}; error {sol.error:.4f} (normalised D); "
        f"loops {sol.loops}; online time {sol.online_seconds * 1e3:.3f} ms"
    )


def cmd_info(args: argparse.Namespace) -> int:
    """`dahm info`: the paper's two manipulators and their module tables.

    Args:
        args: The parsed arguments of `dahm info`.

    Returns:
        0.
    """
    for kind in ("vgt", "rps"):
        m = _manipulator(kind, args.modules)
        mod = m.modules[0]
        print(
            f"{m.n_modules}-module {'VGT (2D)' if kind == 'vgt' else '3-RPS (3D)'} manipulator: "
            f"L_min = {m.l_min:.6g}, L_max = {m.l_max:.6g}, {count_text(m.n_configs)} configurations"
        )
        axes = "x y" if m.dim == 2 else "x y z"
        print(f"  module configurations (j + 1; end origin {axes}; rotation angle; radius):")
        for j in range(mod.n_configs):
            g = mod.frames[j]
            rotation = g.copy()
            rotation[:-1, -1] = 0.0
            angle = np.degrees(distance(np.eye(m.dim + 1), rotation, L=1.0))
            origin = " ".join(f"{v:+.5f}" for v in g[:-1, -1])
            print(f"    {j + 1}: {origin}   {angle:7.3f} deg   R = {mod.radii[j]:.5f}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """`dahm bench`: the benchmark runner shipped in the package (dahm.bench).

    Args:
        args: The parsed arguments of `dahm bench`.

    Returns:
        The runner's exit status.
    """
    from . import bench

    args.parts = bench.check_parts(args.parts, tuple(bench.parts()), args.error)
    return int(bench.run(args, "dahm bench " + " ".join(args.argv)))


def parser() -> argparse.ArgumentParser:
    """The parser of the `dahm` command and its subcommands.

    Returns:
        The parser; each subcommand sets ``run``, the function that runs it.
    """
    p = _Parser(prog="dahm", description="Obstacle avoidance for discretely actuated hyper-redundant manipulators.")
    p.add_argument("--version", action="version", version=f"dahm {__version__}")
    sub = p.add_subparsers(dest="command")
    s = sub.add_parser(
        "solve",
        help="solve one problem (default: the paper's VGT in the S-field, a seeded real target)",
        description="Solve one problem and print its steps like the paper's Table 1 (configurations printed j + 1).",
        epilog=SOLVE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _problem_arguments(
        s,
        "a TOML scene file (docs/howto/obstacles.md), which holds the problem and its options (only --steps, "
        "--plot, --html and --cdn go with it)",
        (7, "seed of the target and of the solver (default 7, a problem that needs six escapes)"),
    )
    _problem_option(
        s,
        "--target",
        type=float,
        nargs="+",
        metavar="V",
        help="explicit target: x y theta (2D) or x y z rx ry rz (3D): lengths in the manipulator's units, radians",
    )
    _problem_option(
        s,
        "--method",
        choices=METHODS,
        default=Options.method,
        help="suthakorn, two-by-two and iteration are inverse kinematics only (obstacles reported, not avoided)",
    )
    _problem_option(
        s,
        "--mean",
        choices=MEANS,
        default=Options.mean,
        help="the frame estimate of undecided modules",
    )
    _problem_option(
        s,
        "--iterations",
        type=_integer("--iterations", 0),
        default=Options.iterations,
        help=f"reconfiguration iterations N_itr (default {Options.iterations})",
    )
    _problem_option(
        s,
        "--weight",
        type=_number("--weight", 0.0),
        default=Options.weight,
        help=f"W >= 0 in escaping's E = D + W·COL and the GA's F = D + W·C* (default {Options.weight})",
    )
    _problem_option(
        s,
        "--max-loops",
        type=_integer("--max-loops", 1),
        default=Options.max_loops,
        help=f"most passes of the loop (then loop-limit; default {Options.max_loops})",
    )
    _problem_option(
        s,
        "--k",
        type=_integer("--k", 2),
        default=Options.k,
        help=f"pending modules per search of multi-module, 2 to the number of modules (default {Options.k})",
    )
    _output_arguments(
        s,
        "draw the steps like the paper's Figure 4 (needs matplotlib)",
        "the answer as an interactive page, its trace animated (needs plotly)",
    )
    s.set_defaults(run=cmd_solve, flags=_flags(s))
    pl = sub.add_parser(
        "plan",
        help="a collision-free switching plan: a scene's [plan] table, or the default problem",
        description=(
            "Plan the switches from a start configuration to a goal (a configuration or a target frame), or "
            "along a scene's targets (a track), every switch certified collision-free over its whole motion "
            "(docs/algorithm.md §17). Without a scene: the paper's manipulator from a real collision-free "
            "configuration to a real target frame, its goal chosen with the plan in mind."
        ),
    )
    _problem_arguments(
        pl,
        "a TOML scene file with a [plan] table (docs/howto/plan.md)",
        (8, "seed of the start and of the target (default 8, a pair joined)"),
    )
    _problem_option(
        pl,
        "--method",
        choices=CORE_METHODS,
        default=GOAL_METHOD,
        help="answers the target",
    )
    _problem_option(
        pl,
        "--parallel",
        type=_integer("--parallel", 1),
        default=1,
        help="up to this many modules switch in one step",
    )
    _problem_option(
        pl, "--limit", type=_integer("--limit", 1, 2**64), default=DEFAULT_LIMIT, help="the most tests of the search"
    )
    _output_arguments(
        pl,
        "draw the plan's configurations side by side (needs matplotlib)",
        "the plan as an interactive page, its switches animated (needs plotly)",
    )
    pl.set_defaults(run=cmd_plan, flags=_flags(pl))
    v = sub.add_parser(
        "view",
        help="a scene file as an interactive page: the scene and its plan, or with a target its answer",
        description=(
            "Draw a TOML scene as one interactive HTML page (plotly; pip install 'dahm[view]'): the manipulator, "
            "its obstacles and, when the scene has a [plan], its plan or track, planned first and then played; "
            "else, when it has a [target], its answer solved with the scene's options (the paper's loop animated "
            "step by step). The page opens with no network unless --cdn."
        ),
    )
    v.add_argument("scene", help="a TOML scene file (docs/howto/obstacles.md)")
    _html_arguments(v, "the page to write", required=True)
    v.set_defaults(run=cmd_view)
    i = sub.add_parser("info", help="print the paper's two manipulators")
    i.add_argument(
        "--modules", type=_integer("--modules", 1, MAX_MODULES + 1), default=20, help="number of modules (default 20)"
    )
    i.set_defaults(run=cmd_info)
    b = sub.add_parser("bench", help="the paper's Table 2 and Figures 9-10, speed, and the methods beyond the paper")
    from . import bench

    bench.add_arguments(b, tuple(bench.parts()))
    b.set_defaults(error=b.error)
    b.set_defaults(run=cmd_bench)
    return p


def _problem_arguments(p: argparse.ArgumentParser, scene: str, seed: tuple[int, str]) -> None:
    """The scene file and the default problem's options, which `dahm solve`
    and `dahm plan` share: --manipulator, --modules, --field, --divisions
    and --seed (its default and help per command)."""
    p.add_argument("scene", nargs="?", help=scene)
    _problem_option(
        p,
        "--manipulator",
        choices=("vgt", "rps"),
        default="vgt",
        help="the paper's 2D VGT or 3D 3-RPS modules",
    )
    _problem_option(
        p,
        "--modules",
        type=_integer("--modules", 1, MAX_MODULES + 1),
        default=20,
        help="number of modules (default 20)",
    )
    _problem_option(
        p,
        "--field",
        choices=tuple(FIELD_NAMES),
        default="s",
        help="P-field, S-field or no obstacles (default s)",
    )
    _problem_option(
        p,
        "--divisions",
        type=int,
        default=None,
        help=f"grid cells per axis over [-L_max, L_max], even, >= {MIN_FIELD_DIVISIONS} (default: the paper's cell "
        "size, see dahm solve --help)",
    )
    _problem_option(p, "--seed", type=_integer("--seed", 0, 2**64), default=seed[0], help=seed[1])


def _output_arguments(p: argparse.ArgumentParser, plot: str, html: str) -> None:
    """--steps, --plot and the page options of `dahm solve` and `dahm plan`."""
    p.add_argument(
        "--steps", type=_integer("--steps", 0), default=40, help="most steps of the table to print (default 40)"
    )
    p.add_argument("--plot", metavar="PNG", help=plot)
    _html_arguments(p, html)


def _html_arguments(p: argparse.ArgumentParser, what: str, required: bool = False) -> None:
    """--html and --cdn."""
    p.add_argument("--html", metavar="HTML", required=required, help=f"{what} (one self-contained file)")
    p.add_argument(
        "--cdn",
        action="store_true",
        help="load plotly.js from its CDN, a page that needs a network: this leaves plotly.js's 4.8 MB out, "
        "not the frames (examples/plan_2d.toml still takes 5.5 MB)",
    )


def _page_path(args: argparse.Namespace, example: str) -> Path | None:
    """The checked --html page of `dahm solve` or `dahm plan`, or None
    without one; --cdn alone is refused (it only decides how a page loads)."""
    if args.html is None:
        if args.cdn:
            raise InvalidInputError(
                "--cdn goes with --html (it decides how the page loads plotly.js): add --html PAGE or drop --cdn"
            )
        return None
    return _check_out_path(args.html, "--html", example)


def _stdout_gone() -> None:
    """Points stdout at /dev/null after the reader closed the pipe, so that
    the interpreter's final flush does not raise BrokenPipeError again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout has no file descriptor (e.g. captured by a test)
        pass


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: object = None,
    line: str | None = None,
) -> None:
    """`warnings.showwarning` for a run of the command: one line,
    ``dahm: warning: …``, without the source line that raised it; written
    above any progress bar (through tqdm), so that no bar is left broken
    off before 100 %."""
    text = "dahm: warning: " + " ".join(str(message).split())
    tqdm = sys.modules.get("tqdm")
    try:
        if tqdm is not None:
            tqdm.tqdm.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr)
    except (OSError, ValueError):  # stderr closed: a warning is not worth failing for
        pass


def main(argv: list[str] | None = None) -> int:
    """Runs the `dahm` command.

    Args:
        argv: The arguments (default ``sys.argv[1:]``); `dahm` alone, or
            followed by options of `solve`, runs `dahm solve`.

    Returns:
        The exit status (see the module docstring).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    p = parser()
    commands = _commands(p)
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help", "--version")):
        argv = ["solve", *argv]
    with warnings.catch_warnings():  # the one-line warnings for this run only
        warnings.showwarning = _warning_line
        return _run(p, argv)


def _commands(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommands' parsers, by name."""
    return next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices


def _run(p: argparse.ArgumentParser, argv: list[str]) -> int:
    """Parses and runs a command; every user error one line and status 2,
    named by its subcommand (``dahm plan: error: …``) as argparse names its
    usage errors."""
    prog = p.prog
    try:
        args, unknown = p.parse_known_args(argv)
        prog = f"{p.prog} {args.command}"
        if unknown:  # argparse would report them from the top parser, under `dahm --help`
            _commands(p)[args.command].error(f"unrecognized arguments: {' '.join(unknown)}")
        args.argv = argv[1:]
        code = int(args.run(args))
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except SystemExit as e:  # --help, --version, or a usage error already printed as one line
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except DahmError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        _stdout_gone()
        return 1
    except Warning as w:  # a warning made an error (python -W error)
        print(f"{prog}: error: {' '.join(str(w).split())}", file=sys.stderr)
        return 2
    except OSError as e:  # a file the user named that cannot be read or written
        where = f" {e.filename}" if e.filename else ""
        print(f"{prog}: error:{where} {e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dahm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
