"""Switching plans (docs/algorithm.md §17): how a discretely actuated
manipulator gets from the configuration it is in to a goal, one switch (or
a few modules switching together) at a time, every configuration and every
motion collision-free for every instant of every switch — a guarantee, not
a sample (the swept test of §17.3). The search runs in the Rust core with
the GIL released and stops on Ctrl-C.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from ._switches import Step, checked_switches
from .errors import DahmWarning, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator
from .obstacles import Obstacles, core_view
from .options import GOAL_METHOD, Options, ignored, shown_name
from .solution import Solution, from_start, goal_method, issue_warnings, measure

#: The plan search's options, by their names in `plan` and `track`, with
#: their defaults (the core's ``PlanOptions::default()``; margin None: a
#: quarter of a grid cell, with exact shapes a tenth of the smallest module).
SEARCH_DEFAULTS: dict[str, Any] = dict(_core.PLAN_DEFAULTS)
#: The tests (configurations and switches) a plan may make unless told otherwise.
DEFAULT_LIMIT: int = SEARCH_DEFAULTS["limit"]
#: How much larger than the method's distance D a goal chosen toward a start
#: may be when no tolerance decides (docs/algorithm.md §17.6; the core's).
GOAL_SLACK: float = _core.GOAL_SLACK
#: The most instants per step `check_plan` samples (about a second a step).
MAX_SAMPLES = 2**20
#: The statuses of a plan: "ok", or "no-plan" (see `Plan.proven`); the core's.
PLAN_STATUSES: tuple[str, ...] = tuple(_core.PLAN_STATUSES)
OK, NO_PLAN = PLAN_STATUSES
#: How a plan may be found (`Plan.strategy`); the core's.
PLAN_STRATEGIES: tuple[str, ...] = tuple(_core.PLAN_STRATEGIES)


@dataclass(frozen=True, eq=False)
class Plan:
    """A switching plan of `dahm.plan`.

    Attributes:
        configs: (S + 1, N) int64: the configurations, start first, goal last
            (the start alone when there is no plan).
        switches: S steps; each the modules that switch together, as
            ``(module, from_state, to_state)`` triples, modules ascending, all
            moving over the same s from 0 to 1 (docs/algorithm.md §17.1).
        status: "ok", or "no-plan" when the search ended without one.
        proven: With "no-plan": True when the search reached every
            configuration reachable from one end through switches that the
            swept test at ``margin`` calls free, and ``margin`` is at most the
            finest the default path tries (a sixteenth of the default): then
            no plan exists in the switch graph as that test decides it (what
            `components` at that margin show), though one may pass a switch
            the test refuses, free by less than the margin (docs/algorithm.md
            §17.3-17.4). False when the search stopped at its ``limit``, or
            reached every configuration at a larger margin given; None with
            a plan.
        collision_free: Whether every configuration and every switch was
            tested free (True exactly when there is a plan).
        clearances: (S,) float64: each step's least clearance (§17.3).
        strategy: How the plan was found: "empty" (start is goal),
            "tip-first" / "base-first" (the differing modules switched one at
            a time from the tip or from the base), "search" (the bidirectional
            search), "toward-target" (with a target frame as the goal: the
            search from the start toward it, docs/algorithm.md §17.6); None
            without one.
        checks: The tests made (configurations, switches, merged steps).
        online_seconds: The time of the planning, in seconds.
        margin: δ of the swept tests that decided the plan: the default one,
            or, when it proved no plan, the finer one (a quarter, then a
            sixteenth) that found one or proved none too (docs/algorithm.md
            §17.4); the margin given, when one was.
        goal: (N,) int64: the goal configuration.
        solution: With a target frame as the goal: the goal's answer to it
            (chosen with the plan in mind, docs/algorithm.md §17.6); else None.
        made_for: The `fingerprint` of the manipulator the plan was made for,
            which `check_plan` compares; None when unknown (a plan built by
            hand).

    Raises:
        InvalidInputError: when the parts contradict each other: step k's
            triples are not exactly the modules where ``configs[k]`` and
            ``configs[k + 1]`` differ with those states (named by its step),
            the counts of steps and configurations disagree, an "ok"
            plan's ``configs[-1]`` is not its goal, or the status and
            ``proven``, ``collision_free`` or the steps disagree as the
            planner never gives them (a "no-plan" plan with steps),
            ``clearances`` is not one finite distance >= 0 per step,
            ``checks`` is not a count, ``margin`` not a length >= 0, or
            ``solution`` is not a `Solution` whose ``config`` is the goal.
    """

    configs: npt.NDArray[np.int64]
    switches: tuple[Step, ...]
    status: str
    proven: bool | None
    collision_free: bool
    clearances: npt.NDArray[np.float64]
    strategy: str | None
    checks: int
    online_seconds: float
    margin: float
    goal: npt.NDArray[np.int64]
    solution: Solution | None = None
    made_for: str | None = None

    def __post_init__(self) -> None:
        # Read-only arrays (a list converted): a changed configuration would leave switches and
        # status describing another plan.
        for name, kind, ndim in (("configs", "i", 2), ("clearances", "f", 1), ("goal", "i", 1)):
            object.__setattr__(self, name, cv.held(getattr(self, name), name, kind, ndim))
        if self.made_for is not None and not isinstance(self.made_for, str):
            raise InvalidInputError(f"made_for must be a fingerprint (a str) or None, got {cv.shown(self.made_for)}")
        if self.solution is not None and not isinstance(self.solution, Solution):
            raise InvalidInputError(f"solution must be a dahm.Solution or None, got {type(self.solution).__name__}")
        # The checked triples are kept, as tuples: an edit of the caller's
        # list after the check would describe another plan.
        object.__setattr__(self, "switches", self._checked_switches())

    def _checked_switches(self) -> tuple[Step, ...]:
        """Refuses a plan whose parts contradict each other (a hand-built or
        edited one): `check_plan` samples the steps the switches describe
        from the configurations, so each must say the same. Returns the
        switches as tuples of integer triples."""
        configs, goal = np.asarray(self.configs), np.asarray(self.goal)
        given: Any = self.switches  # whatever the caller passed, not yet the annotated tuple
        if configs.ndim != 2 or min(configs.shape) < 1 or configs.dtype.kind not in "iu":  # a chain has a module
            raise InvalidInputError(
                f"configs must be an (S + 1, N) integer array, got shape {configs.shape} of {configs.dtype}"
            )
        if self.status not in PLAN_STATUSES:
            raise InvalidInputError(f"status must be one of {', '.join(PLAN_STATUSES)}, got {cv.shown(self.status)}")
        self._check_flags(configs.shape[0] - 1)
        if goal.shape != configs.shape[1:]:
            raise InvalidInputError(f"goal has shape {goal.shape}, the configurations {configs.shape[1:]}")
        if self.status == OK and not np.array_equal(goal, configs[-1]):
            raise InvalidInputError("an ok plan ends at its goal: configs[-1] differs from goal")
        if self.solution is not None and not np.array_equal(self.solution.config, goal):
            raise InvalidInputError(
                "solution is the goal's answer to the target frame: solution.config differs from goal"
            )
        return checked_switches(configs, given)

    def _check_flags(self, steps: int) -> None:
        """Refuses a status, flags or clearances the planner never gives
        with them: a no-plan plan is its start alone (no step), not
        collision-free, ``proven`` True or False, no strategy; an ok plan
        is collision-free, ``proven`` None, one of `PLAN_STRATEGIES`; one
        clearance per step."""
        ok = self.status == OK
        if not ok and steps:
            raise InvalidInputError(
                f"a no-plan plan is its start alone, no step: configs has {steps + 1} configurations "
                f"and switches {steps} steps"
            )
        if not isinstance(self.collision_free, (bool, np.bool_)) or bool(self.collision_free) != ok:
            raise InvalidInputError(
                f"collision_free must be {ok} with status {self.status!r} (True exactly when there is a plan), "
                f"got {cv.shown(self.collision_free)}"
            )
        if ok and self.proven is not None:
            raise InvalidInputError(f"proven must be None with status {OK!r}, got {cv.shown(self.proven)}")
        if not ok and not isinstance(self.proven, (bool, np.bool_)):
            raise InvalidInputError(
                f"proven must be True or False with status {NO_PLAN!r} (whether no plan exists), "
                f"got {cv.shown(self.proven)}"
            )
        if np.shape(self.clearances) != (steps,):
            raise InvalidInputError(
                f"clearances must hold one clearance per step, shape ({steps},), got shape {np.shape(self.clearances)}"
            )
        bad = np.flatnonzero(~(np.isfinite(self.clearances) & (self.clearances >= 0)))
        if len(bad):
            k = int(bad[0])
            raise InvalidInputError(
                f"clearances must be finite and >= 0 (distances), got clearances[{k}] = {float(self.clearances[k])}"
            )
        if ok and self.strategy not in PLAN_STRATEGIES:
            raise InvalidInputError(
                f"strategy must be one of {', '.join(PLAN_STRATEGIES)} with status {OK!r}, "
                f"got {cv.shown(self.strategy)}"
            )
        if not ok and self.strategy is not None:
            raise InvalidInputError(f"strategy must be None with status {NO_PLAN!r}, got {cv.shown(self.strategy)}")
        cv.as_int(self.checks, "checks")
        cv.as_float(self.margin, "margin", 0.0)  # 0 when nothing was tested
        measure(self.online_seconds, "online_seconds")

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickles as its fields, so that a copy is built (and read-only) as the original was."""
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    @property
    def n_steps(self) -> int:
        """S, the number of steps."""
        return len(self.switches)

    @property
    def n_switches(self) -> int:
        """The number of module switches (a step of k modules counts k)."""
        return sum(len(step) for step in self.switches)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented

        def same(a: Any, b: Any) -> bool:
            return a == b if isinstance(a, Solution) or a is None else bool(np.array_equal(a, b))

        return all(
            same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self) if f.name != "online_seconds"
        )

    def __repr__(self) -> str:
        return (
            f"Plan(status={self.status!r}, n_steps={self.n_steps}, n_switches={self.n_switches}, "
            f"strategy={self.strategy!r}, checks={self.checks})"
        )

    @classmethod
    def _from_core(
        cls, p: _core.Plan, goal: npt.NDArray[np.int64], made_for: str, solution: Solution | None = None
    ) -> Plan:
        steps = tuple(tuple((int(i), int(a), int(b)) for i, a, b in step) for step in p.steps)
        return cls(
            configs=p.configs,
            switches=steps,
            status=p.status,
            proven=p.proven,
            collision_free=p.status == OK,
            clearances=p.clearances,
            strategy=p.strategy,
            checks=int(p.checks),
            online_seconds=float(p.online_seconds),
            margin=float(p.margin),
            goal=np.array(goal, dtype=np.int64),
            solution=solution,
            made_for=made_for,
        )


def fingerprint(m: Manipulator) -> str:
    """A digest of the chain `m` is: each distinct module's build (or
    tables) and which module is at each position, as `Manipulator.save`
    writes them; not ``self_gap``, which decides what a plan is checked for,
    not what its configurations mean. Equal chains, however made (again, or
    loaded, or unpickled), have the same fingerprint; a plan records its
    manipulator's (`Plan.made_for`).

    Args:
        m: The manipulator.

    Returns:
        32 hexadecimal digits.
    """
    digest = hashlib.blake2b(digest_size=16)
    for name, a in sorted(as_manipulator(m)._state().items()):
        if name != "self_gap":
            digest.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
            digest.update(np.ascontiguousarray(a).tobytes())
    return digest.hexdigest()


def check_made_for(m: Manipulator, plans: Iterable[tuple[str, Plan]], use: str) -> None:
    """Refuses plans made for another manipulator than `m`: of another module
    count, or whose ``made_for`` is not ``fingerprint(m)`` (a plan built by
    hand, ``made_for=None``, goes with any of its count).

    Args:
        m: The manipulator.
        plans: Each plan with its name for the message.
        use: What is done with them ("check", "view", "draw"), for the message.

    Raises:
        InvalidInputError: naming the first such plan.
    """
    digest = None
    for name, p in plans:
        if p.configs.shape[1] != m.n_modules:
            raise InvalidInputError(f"{name} is a plan for {p.configs.shape[1]} modules, m has {m.n_modules}")
        if p.made_for is None:
            continue
        digest = digest or fingerprint(m)
        if p.made_for != digest:
            raise InvalidInputError(
                f"{name} is a plan for another manipulator of {m.n_modules} modules (other modules, or in another "
                f"order): {use} it with the manipulator it was made for"
            )


@dataclass(frozen=True)
class Hit:
    """Where a dense re-check of a plan found a collision (`check_plan`).

    Attributes:
        step: The step's index (0, at s = 0, for a start that collides, also
            in a plan of no steps).
        s: The instant of its switches, in [0, 1].
        module: The first module from the base that collides there.
        other: The earlier module it meets, or None for an obstacle.
    """

    step: int
    s: float
    module: int
    other: int | None


def components(
    m: Manipulator,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    collision: str = Options.collision,
    self_collision: bool = True,
    margin: float | None = None,
) -> npt.NDArray[np.int64]:
    """The connected components of the switch graph (docs/algorithm.md
    §17.5), for small manipulators (at most 2^20 configurations): a plan of
    single switches exists between two configurations exactly when they have
    the same label.

    Args:
        m: The manipulator.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        collision: "grid" or "exact".
        self_collision: Whether modules that meet collide.
        margin: δ of the swept test (default the finest `plan` tries: a
            sixteenth of its default, so that its proofs and these agree).

    Returns:
        Per configuration in mixed radix (module 0 most significant), the
        smallest configuration index of its component, or -1 when it collides.

    Raises:
        InvalidInputError: for more than 2^20 configurations or bad arguments.
    """
    m = as_manipulator(m)
    view = core_view(obstacles, collision, m)
    itself = cv.as_bool(self_collision, "self_collision")
    return m._core.components(view, itself, None if margin is None else cv.as_float(margin, "margin"))


def check_plan(
    m: Manipulator,
    p: Plan,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    collision: str = Options.collision,
    self_collision: bool = True,
    samples: int = 400,
) -> Hit | None:
    """Re-checks a plan independently of the swept test: every step at
    `samples` evenly spaced instants, each switching module placed in its pose
    at that instant, the chain tested by the ordinary zero-margin tests
    (docs/algorithm.md §17.5), after the start (``configs[0]``, the one
    configuration of a plan of no steps) by the same tests. A sample is not
    a guarantee; it confirms one. That the switches are those of the
    configurations is checked when a `Plan` is made.

    Args:
        m: The manipulator.
        p: The plan.
        obstacles: The obstacles it was planned among.
        collision: "grid" or "exact".
        self_collision: Whether modules that meet collide.
        samples: Instants per step (at least 2, at most `MAX_SAMPLES`).

    Returns:
        The first collision found, or None.

    Raises:
        InvalidInputError: for bad arguments (`p` not a Plan among them), or
            a plan made for another manipulator: another module count, or
            the same count of other modules (by `fingerprint`, which tells
            other dimensions too; a plan built by hand, ``made_for=None``, is
            checked against any of its count, and of its dimension when it
            has a ``solution``), or states the modules do not have.
    """
    m = as_manipulator(m)
    if not isinstance(p, Plan):
        raise InvalidInputError(f"p must be a dahm.Plan (from dahm.plan or a Track's plans), got {type(p).__name__}")
    check_made_for(m, [("p", p)], "check")
    m._core.check_configs(cv.as_config(p.configs, "p.configs", m.n_modules, batch=True), "p.configs")
    if p.solution is not None and p.solution.end_frame.shape[0] - 1 != m.dim:
        raise InvalidInputError(f"p is a plan for a {p.solution.end_frame.shape[0] - 1}D chain, m is {m.dim}D")
    view = core_view(obstacles, collision, m)
    itself = cv.as_bool(self_collision, "self_collision")
    n = cv.as_int(samples, "samples", 2, MAX_SAMPLES + 1)
    # The steps' samples test the modules from the first that moves on; the
    # start is tested whole, so a plan of no steps is tested too.
    contact = m._core.first_contact(view, p.configs[0], itself)
    if contact is not None:
        return Hit(0, 0.0, *contact)
    for k, step in enumerate(p.switches):
        hit = m._core.dense_collision(view, itself, p.configs[k], [(i, b) for i, _, b in step], n)
        if hit is not None:
            return Hit(k, *hit)
    return None


def plan(
    m: Manipulator,
    start: Any,
    goal: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    collision: str = Options.collision,
    parallel: int = SEARCH_DEFAULTS["parallel"],
    limit: int = DEFAULT_LIMIT,
    margin: float | None = SEARCH_DEFAULTS["margin"],
    self_collision: bool = True,
    method: str = GOAL_METHOD,
    seed: int = Options.seed,
    tol: tuple[float, float] | None = Options.tol,
    budget: int | None = Options.budget,
) -> Plan:
    """A collision-free switching plan from `start` to `goal`
    (docs/algorithm.md §17).

    `goal` is a configuration, or a target frame: then `method` answers it
    and the goal is chosen with the plan in mind (§17.6): among
    collision-free answers of comparable error (within ``tol`` when the
    method's answer meets it, else within `GOAL_SLACK` times its distance D), one
    with more modules left in their start states; when no plan reaches it,
    the method's own answer is tried. ``Plan.solution`` is the goal's answer.

    Direct orders are tried first (the modules that differ switched one at a
    time, from the tip, then from the base), then a bidirectional best-first
    search through intermediate configurations. Every switch is tested for
    every instant (the swept test of §17.3: the motion bounded, subdivided
    until the bound is below ``margin``, each sample tested with its area or
    body grown by the bound).

    Args:
        m: The manipulator.
        start: The configuration it is in (one index per module).
        goal: The configuration to reach, or a (d+1, d+1) target frame.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        collision: "grid" (module areas on the grid) or "exact" (bodies
            against the shapes; needs an Obstacles).
        parallel: Up to this many modules may switch in one step (their
            common motion is what is tested): consecutive switches of
            different modules are merged where their common motion is free.
        limit: The most tests (configurations and switches) the search makes.
        margin: δ of the swept test, in length units (default a quarter of a
            grid cell; with exact shapes a tenth of the smallest module; when
            it proves no plan, the search runs again with a quarter of it,
            then a sixteenth). A margin given is the only one tried.
        self_collision: Whether modules at least ``m.self_gap`` apart must not
            meet, at every instant (docs/algorithm.md §16).
        method: With a target frame: the method that answers it (one of
            `dahm.METHODS` but "ga").
        seed: With a target frame: the method's seed.
        tol: With a target frame: (position, angle), as `dahm.solve`'s.
        budget: With a target frame and "refine": its budget of evaluations.
            (With a configuration goal no method runs: `method`, `seed`,
            `tol` and `budget` set to other than their defaults each give a
            `DahmWarning` that they are ignored.)

    Returns:
        The plan (``status`` "ok"), or an empty one with ``status``
        "no-plan" and ``proven`` saying whether none exists in the switch
        graph as the swept test at the finest margin decides it (see
        `Plan.proven`: a margin given above that proves nothing).

    Raises:
        InvalidInputError: for bad arguments, or a start or goal that collides.
        GeometryError: when a switch cannot be assembled and certified.
        KeyboardInterrupt: on Ctrl-C.
    """
    m = as_manipulator(m)
    s = cv.as_config(start, "start", m.n_modules)
    view = core_view(obstacles, collision, m)
    itself = cv.as_bool(self_collision, "self_collision")
    search = search_options(m, parallel, limit, margin)
    to_frame = len(cv.shape_of(goal)) == 2  # a ragged goal is then refused as a configuration
    opts = goal_options(method, seed, tol, budget, itself, collision, to_frame)  # checked with any goal
    if to_frame:
        target = cv.as_matrix(goal, "goal", m.dim)
        _core.rigid_frame(m.dim, target, "goal")  # the core's check, naming the argument (it reads a "target")
        core_solution, p, origin = m._core.plan_to_target(view, target, s, opts.core(), *search)
        solution = from_start(Solution.from_core(core_solution, goal_method(origin, opts.method)), s)
        issue_warnings(solution)  # as dahm.solve does: a target beyond reach is said
        return Plan._from_core(p, solution.config, fingerprint(m), solution)
    g = cv.as_config(goal, "goal", m.n_modules)
    return Plan._from_core(m._core.plan(view, itself, s, g, *search), g, fingerprint(m))


def search_options(m: Manipulator, parallel: Any, limit: Any, margin: Any) -> tuple[int, int, float | None]:
    """The plan search's options (`SEARCH_DEFAULTS`) as the core takes
    them, checked for `m` before any test (`plan`, `track` and a scene's
    ``[plan]`` table read them here; a plan that tests nothing checks its
    margin too): the margin's least length is the core's check.

    Args:
        m: The manipulator.
        parallel: Up to this many modules switch in one step (>= 1).
        limit: The most tests of a search, in [1, 2**64).
        margin: δ of the swept test, a number, or None for the default.

    Returns:
        ``(parallel, limit, margin)``.

    Raises:
        InvalidInputError: naming the first bad option.
    """
    checked = (cv.as_int(parallel, "parallel", 1), cv.as_int(limit, "limit", 1, 2**64))
    if margin is None:
        return (*checked, None)
    delta = cv.as_float(margin, "margin")
    m._core.check_margin(delta)
    return (*checked, delta)


#: The options of `plan` read only with a target frame as the goal, and their defaults.
GOAL_OPTIONS: dict[str, Any] = {
    "method": GOAL_METHOD,
    "seed": Options.seed,
    "tol": Options.tol,
    "budget": Options.budget,
}


def goal_options(
    method: str,
    seed: int,
    tol: tuple[float, float] | None,
    budget: int | None,
    itself: bool,
    collision: str,
    to_frame: bool = True,
) -> Options:
    """The options of the method that answers a target frame of a plan or track.

    Args:
        method: The method (not "ga": goals are chosen in the core).
        seed: Its seed.
        tol: (position, angle) or None.
        budget: Refine's budget or None.
        itself: Whether modules that meet collide.
        collision: "grid" or "exact".
        to_frame: Whether the goal is a target frame; with a configuration
            no method runs, so each of `GOAL_OPTIONS` not at its default is
            ignored.

    Returns:
        The options, without a trace; a `DahmWarning` for an option the
        method ignores (as `dahm.solve` gives), or that a configuration goal
        ignores.

    Raises:
        InvalidInputError: for "ga" or a bad option.
    """
    if isinstance(method, str) and method == "ga":
        raise InvalidInputError("method: goals are chosen by the core's methods, not by 'ga'")
    opts = Options(
        method=method, seed=seed, tol=tol, budget=budget, self_collision=itself, collision=collision, trace=False
    )
    messages = (
        ignored(opts)  # a budget for another method than refine
        if to_frame
        else [
            f"{shown_name(name)} is ignored with a configuration as the goal (read with a target frame)"
            for name, default in GOAL_OPTIONS.items()
            if getattr(opts, name) != default
        ]
    )
    for message in messages:
        warnings.warn(message, DahmWarning, stacklevel=3)  # at the caller of plan or track
    return opts
