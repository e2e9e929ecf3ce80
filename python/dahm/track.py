"""Tracking a path of targets (docs/algorithm.md §17.7): a configuration for
each target frame in turn, each chosen from the one before with the plan in
mind (few switches, comparable error), consecutive ones joined by
collision-free switching plans. The work runs in the Rust core with the GIL
released and stops on Ctrl-C.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from .errors import InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator
from .obstacles import Obstacles, core_view
from .options import GOAL_METHOD, Options
from .plan import (
    DEFAULT_LIMIT,
    NO_PLAN,
    OK,
    PLAN_STATUSES,
    SEARCH_DEFAULTS,
    Plan,
    fingerprint,
    goal_options,
    search_options,
)
from .solution import Solution, from_start, goal_method, issue_warnings

#: The statuses of a track: "ok" (every target planned), "no-plan"; a plan's.
TRACK_STATUSES = PLAN_STATUSES


@dataclass(frozen=True, eq=False)
class Track:
    """A track of `dahm.track`.

    It holds the targets taken, in order: all of them with status "ok";
    with "no-plan" those up to and including the first that no plan
    reached (its plan without steps, its configuration not reached).

    Attributes:
        configs: (K, N) int64: the configuration chosen for each target taken.
        targets: (K, d+1, d+1) float64: the targets taken, in order.
        errors: (K,) float64: each one's distance D to its target.
        plans: K plans, plan k from configuration k - 1 (the start for k = 0)
            to configuration k.
        solutions: K answers, each configuration's measures against its target.
        status: "ok" when every target was planned, else "no-plan".
        n_targets: The number of targets asked for.

    Raises:
        InvalidInputError: when the parts contradict each other (a hand-built
            or edited track), naming the field: plan k does not start where
            plan k - 1 ends or, "ok", does not end at ``configs[k]``; a
            "no-plan" plan is not the last; the counts of plans,
            configurations, targets, errors and answers disagree; an answer
            is not of its configuration, error and target's dimension, or
            not its plan's (a plan's goal is its configuration); the targets
            are not finite; or the status is not the one they make.
    """

    configs: npt.NDArray[np.int64]
    targets: npt.NDArray[np.float64]
    errors: npt.NDArray[np.float64]
    plans: tuple[Plan, ...]
    solutions: tuple[Solution, ...]
    status: str
    n_targets: int

    def __post_init__(self) -> None:
        # Read-only arrays (a list converted): a changed row would leave plans and errors
        # describing another track.
        for name, kind, ndim in (("configs", "i", 2), ("targets", "f", 3), ("errors", "f", 1)):
            object.__setattr__(self, name, cv.held(getattr(self, name), name, kind, ndim))
        self._check()

    def _check(self) -> None:
        """Refuses a track whose parts contradict each other (a hand-built or
        edited one), as `dahm.view` would: its plans as `dahm.track` makes
        them, each from where the one before ends, a "no-plan" one only last,
        one plan, answer, configuration, target and error per target taken.
        Stores plans and solutions as tuples."""
        for name, kind in (("plans", Plan), ("solutions", Solution)):
            items = getattr(self, name)
            if isinstance(items, (str, bytes)) or not hasattr(items, "__len__"):
                raise InvalidInputError(f"{name} must be a sequence of dahm.{kind.__name__}s, got {cv.shown(items)}")
            items = tuple(items)
            wrong = next((k for k, item in enumerate(items) if not isinstance(item, kind)), None)
            if wrong is not None:
                raise InvalidInputError(
                    f"{name}[{wrong}] must be a dahm.{kind.__name__}, got {type(items[wrong]).__name__}"
                )
            object.__setattr__(self, name, items)
        if self.status not in TRACK_STATUSES:
            raise InvalidInputError(f"status must be one of {', '.join(TRACK_STATUSES)}, got {cv.shown(self.status)}")
        count = len(self.plans)
        if not count:  # dahm.track takes its first target at least, its plan the start alone when none reaches it
            raise InvalidInputError(
                "plans must hold one plan at least: a track takes its first target (with a no-plan plan, its "
                "start alone, when no plan reaches it)"
            )
        n_targets = cv.as_int(self.n_targets, "n_targets", count)
        configs = np.asarray(self.configs)
        if configs.ndim != 2 or configs.dtype.kind not in "iu":
            raise InvalidInputError(
                f"configs must be a (K, N) integer array, got shape {configs.shape} of {configs.dtype}"
            )
        for name in ("configs", "targets", "errors", "solutions"):
            if len(getattr(self, name)) != count:
                raise InvalidInputError(
                    f"{name} holds {len(getattr(self, name))} and plans {count}: one of each per target taken"
                )
        for k, p in enumerate(self.plans):
            if p.configs.shape[1] != configs.shape[1]:
                raise InvalidInputError(
                    f"plans[{k}] is a plan for {p.configs.shape[1]} modules, configs has {configs.shape[1]}"
                )
            if k and not np.array_equal(p.configs[0], configs[k - 1]):
                raise InvalidInputError(f"plans[{k}] must start at configs[{k - 1}], where plans[{k - 1}] ends")
            if p.status == OK and not np.array_equal(p.configs[-1], configs[k]):
                raise InvalidInputError(f"plans[{k}] must end at configs[{k}]")
            if p.status != OK and k != count - 1:
                raise InvalidInputError(
                    f"plans[{k}] has status no-plan but is not the last: a track stops at the first target no "
                    "plan reached"
                )
        self._check_answers(configs)
        ok = count == n_targets and all(p.status == OK for p in self.plans)
        if self.status != (OK if ok else NO_PLAN):
            raise InvalidInputError(
                f"status must be {OK if ok else NO_PLAN}: {count} of {n_targets} targets taken, "
                f"{'every' if ok else 'not every'} plan ok"
            )

    def _check_answers(self, configs: np.ndarray) -> None:
        """Refuses answers, targets, errors or plans' goals that disagree
        (one count each already checked), as `dahm.track` never gives them:
        ``solutions[k]`` answers ``targets[k]`` (a frame of its dimension)
        with ``configs[k]`` at distance ``errors[k]``, and plan k's goal is
        ``configs[k]``, its ``solution`` (when it has one) ``solutions[k]``."""
        targets = self.targets
        if not np.all(np.isfinite(targets)):
            raise InvalidInputError("targets has non-finite entries")
        for k, sol in enumerate(self.solutions):
            if targets.shape[1:] != sol.end_frame.shape:
                raise InvalidInputError(
                    f"targets must have shape (K, {sol.end_frame.shape[0]}, {sol.end_frame.shape[1]}), as "
                    f"solutions[{k}].end_frame, got {targets.shape}"
                )
            if not np.array_equal(sol.config, configs[k]):
                raise InvalidInputError(f"configs[{k}] differs from solutions[{k}].config, its answer")
            # The target as the core reads it (a near-rigid one projected), as the answer holds it.
            if sol.target is not None and not np.array_equal(
                _core.rigid_frame(sol.end_frame.shape[0] - 1, targets[k], f"targets[{k}]"), sol.target
            ):
                raise InvalidInputError(f"targets[{k}] is not solutions[{k}].target, the target it answers")
            if not np.array_equal(sol.error, self.errors[k], equal_nan=True):
                raise InvalidInputError(
                    f"errors[{k}] = {float(self.errors[k])!r} differs from solutions[{k}].error = {float(sol.error)!r}"
                )
        for k, p in enumerate(self.plans):
            if not np.array_equal(p.goal, configs[k]):
                raise InvalidInputError(f"plans[{k}].goal differs from configs[{k}], the configuration it plans to")
            if p.solution is not None and p.solution != self.solutions[k]:
                raise InvalidInputError(f"plans[{k}].solution differs from solutions[{k}]: one answer per target")

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickles as its fields, so that a copy is built (and read-only) as the original was."""
        return type(self), tuple(getattr(self, f.name) for f in fields(self))

    @property
    def switches_per_target(self) -> npt.NDArray[np.int64]:
        """(K,) int64: the module switches of each target's plan."""
        return np.array([p.n_switches for p in self.plans], dtype=np.int64)

    @property
    def reached(self) -> npt.NDArray[np.bool_] | None:
        """(K,) bool with a tolerance: each target reached (collision-free,
        within ``tol``) and planned; None without one."""
        if not self.solutions or self.solutions[0].reached is None:
            return None
        return np.array([bool(s.reached) and p.status == OK for s, p in zip(self.solutions, self.plans)])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Track):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name))
            if isinstance(getattr(self, f.name), np.ndarray)
            else getattr(self, f.name) == getattr(other, f.name)
            for f in fields(self)
        )

    def __repr__(self) -> str:
        return (
            # Targets planned (ok), not plans tried: a track whose one plan failed planned none.
            f"Track(status={self.status!r}, planned={sum(p.status == OK for p in self.plans)}/{self.n_targets}, "
            f"switches={int(self.switches_per_target.sum())})"
        )


def track(
    m: Manipulator,
    targets: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    start: Any,
    tol: tuple[float, float] | None = Options.tol,
    method: str = GOAL_METHOD,
    seed: int = Options.seed,
    budget: int | None = Options.budget,
    collision: str = Options.collision,
    parallel: int = SEARCH_DEFAULTS["parallel"],
    limit: int = DEFAULT_LIMIT,
    margin: float | None = SEARCH_DEFAULTS["margin"],
    self_collision: bool = True,
) -> Track:
    """Configurations for a path of target frames, joined by collision-free
    plans (docs/algorithm.md §17.7).

    Each target is answered by `method` and its goal chosen toward the
    configuration the previous target left (§17.6): among collision-free
    answers of comparable error (within ``tol`` when the method's answer
    meets it, else within `dahm.GOAL_SLACK` = 1.5 times its distance D), one with more modules
    left where they are, so fewer switches. The track stops at the first
    target that no plan reaches.

    Args:
        m: The manipulator.
        targets: (K, d+1, d+1) target frames, in order.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        start: The collision-free configuration the manipulator is in.
        tol: (position, angle) in length units and radians, or None.
        method: The method that answers each target (not "ga").
        seed: Its seed (the same for every target).
        budget: "refine" only: its budget of evaluations per target.
        collision: "grid" or "exact".
        parallel: Up to this many modules switch in one step.
        limit: The most tests each plan's search makes.
        margin: δ of the swept test (`dahm.plan`'s default when None).
        self_collision: Whether modules that meet collide (answers and plans).

    Returns:
        The track.

    Raises:
        InvalidInputError: for bad arguments (no target among them) or a
            start that collides.
        KeyboardInterrupt: on Ctrl-C.
    """
    m = as_manipulator(m)
    frames = cv.as_matrices(targets, "targets", m.dim)
    if not len(frames):
        raise InvalidInputError("targets must hold one target frame at least: a track is a path of targets, got none")
    s = cv.as_config(start, "start", m.n_modules)
    view = core_view(obstacles, collision, m)
    itself = cv.as_bool(self_collision, "self_collision")
    opts = goal_options(method, seed, tol, budget, itself, collision)
    legs = m._core.track(
        view,
        frames,
        s,
        opts.core(),
        *search_options(m, parallel, limit, margin),
    )
    answers = [Solution.from_core(core, goal_method(origin, opts.method)) for core, _, origin in legs]
    befores = [s, *(a.config for a in answers[:-1])]
    solutions = tuple(from_start(a, b) for a, b in zip(answers, befores))
    for k, sol in enumerate(solutions):
        issue_warnings(sol, f"targets[{k}]: ")  # as dahm.solve does
    made_for = fingerprint(m)
    plans = tuple(Plan._from_core(p, sol.config, made_for, sol) for sol, (_, p, _) in zip(solutions, legs))
    ok = len(plans) == len(frames) and all(p.status == OK for p in plans)
    n = m.n_modules
    return Track(
        configs=np.array([sol.config for sol in solutions], dtype=np.int64).reshape(-1, n),
        targets=frames[: len(solutions)].copy(),
        errors=np.array([sol.error for sol in solutions], dtype=np.float64),
        plans=plans,
        solutions=solutions,
        status=OK if ok else NO_PLAN,
        n_targets=len(frames),
    )
