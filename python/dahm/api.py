"""The functions of the public API: `solve`, `real_targets`, `evaluate`,
`first_collision` and `distance`. Arguments are checked here (types and
shapes) and by the Rust core (values); every answer is measured by the core,
the GA baseline's (python/dahm/ga.py) too."""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, ga
from .errors import DahmWarning, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator, first_contact
from .obstacles import Obstacles, core_view
from .options import Options, ignored
from .solution import Solution, TraceStep, _same, from_start, goal_method, issue_warnings


def solve(
    m: Manipulator,
    target: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    method: str = Options.method,
    iterations: int = Options.iterations,
    weight: float = Options.weight,
    seed: int = Options.seed,
    mean: str = Options.mean,
    max_loops: int = Options.max_loops,
    L: float = Options.L,
    *,
    k: int = Options.k,
    tol: tuple[float, float] | None = Options.tol,
    trace: bool = Options.trace,
    collision: str = Options.collision,
    budget: int | None = Options.budget,
    restarts: int | None = Options.restarts,
    self_collision: bool | None = Options.self_collision,
    start: Any = None,
    threads: int | None = 1,
) -> Solution:
    """A configuration of `m` whose end frame is near `target`; with an
    obstacle-avoiding method, one whose modules also avoid the obstacles.

    Units: lengths (the target's translation, ``tol[0]``) are in the
    manipulator's units, angles (``tol[1]``) in radians. The distance
    compared and reported (`Solution.error`) is D of docs/algorithm.md §1
    with lengths divided by the manipulator's L_min. The defaults are those
    of `dahm.Options` (the Rust core's); a warning (`dahm.DahmWarning`) is
    issued for each sentence of `Solution.warnings`, and for each option
    given a value other than its default that the method ignores
    (`dahm.options.METHOD_OPTIONS` lists what each method reads).

    The methods (`dahm.METHODS`):

    - "suthakorn", "two-by-two", "iteration": inverse kinematics only
      (docs/algorithm.md §6.3–§6.5); the obstacles are ignored but reported
      (status "collides" when the answer collides).
    - "paper": the paper's method (§6): two-by-two, then the loop of first
      collision, escaping and reconfiguration.
    - "multi-module": the paper's loop with `k` pending modules per search
      (§10; k = 2 is "paper").
    - "refine": the paper's answers improved by collision-aware local moves
      within a budget of evaluations (§11).
    - "exhaustive": the exact optimum by branch and bound, for small
      manipulators (§12).
    - "ga": the genetic-algorithm baseline (§7); iterations, mean and
      max_loops do not apply.

    Args:
        m: The manipulator.
        target: One (d+1, d+1) rigid frame (a NumPy array, nested lists, or an
            object holding the matrix in ``.A``); a stack of several poses is
            an error, not its first. A near-rigid one is projected onto the
            nearest rigid transform (docs/algorithm.md §1.1).
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` (shapes) or None.
        method: The method, one of `dahm.METHODS` (above).
        iterations: N_itr, the iterations of the reconfiguration step.
        weight: W >= 0, the price of a collision. Escaping chooses the
            posterior module's configuration of least E = D + W·COL, COL being
            1 while the colliding module still collides; the GA minimises
            F = D + W·C*, C* the number of occupied cells the modules cover.
            A larger weight trades accuracy for clearance; 0 ignores the
            obstacles in that choice.
        seed: The seed of the method's random draws (same seed, same answer).
        mean: The frame estimate of undecided modules, "module-means" or
            "workspace-mean" (§3.5).
        max_loops: The most passes of the loop before status "loop-limit".
        L: The length weighting the angle in D (not normalised).
        k: Pending modules per search of "multi-module" (2 <= k <= N; a
            2-module chain needs k=2, as the default asks for 3).
        tol: (position, angle) in length units and radians; the solution's
            ``reached`` is then whether it is collision-free and within both.
        trace: Keep the steps in `Solution.trace` (False keeps none;
            "refine" and "exhaustive" keep none).
        collision: "grid" (the paper's module-area test, on the grid of an
            Obstacles) or "exact" (a module collides when its body, the convex
            hull of its corners, meets a shape; needs an Obstacles; §13). It
            decides first collision, escaping's COL, the GA's penalty and
            ``collision_free``.
        budget: "refine" only: the most evaluations it may spend (an int >= 1;
            None: the core's ``DEFAULT_BUDGET``, 200 000), extended to at most
            four times it while the answer is far (§11.4). One evaluation is
            one distance, or lower bound of a distance, to the target computed
            for a candidate (§11); the answer depends only on the inputs, the
            seed and the budget, never on the machine.
        restarts: "refine" only: paper starts, seeds seed + 1000·r (an int at
            least 1; None: the core's ``DEFAULT_RESTARTS``, 8).
        self_collision: Whether a module that meets another module of the
            chain collides (docs/algorithm.md §16), in the first collision,
            escaping, refine's and exhaustive's tests and the GA's penalty:
            True, False, or None for the method's default (on for the methods
            beyond the paper, off for "paper" and inverse kinematics). With it
            on, "ok" also means the answer does not meet itself; with it off,
            an answer that does gets a warning naming the modules.
        start: The configuration the manipulator is in (collision-free), or
            None. Given, the goal is chosen with the plan from it in mind
            (docs/algorithm.md §17.6): among collision-free answers of
            comparable error (within ``tol`` when the method's answer meets
            it, else within `dahm.GOAL_SLACK` = 1.5 times its distance), one
            with more modules left in their start states; the solution
            reports ``switches_from_start``. Not with "ga".
        threads: Worker threads for this one solve (None: one per core, at
            most 1024): "refine" runs its independent starts and searches on
            them (docs/algorithm.md §11.5), with the same answer for any
            count; the other methods run on the calling thread.

    Returns:
        The answer. Its status (`dahm.solution.STATUSES`, docs/algorithm.md
        §6.9) is "ok" only for a collision-free answer; "collides" for an
        answer that collides (inverse kinematics only, the GA, refine without
        a collision-free find); the paper's loop ends in "no-escape" (the same
        module kept colliding and escaping stepped back past the base) or
        "loop-limit" (max_loops passes); exhaustive proves "infeasible" when
        no configuration is collision-free.

    Raises:
        InvalidInputError: naming the argument, for bad input (a
            `dahm.DahmError`, a `ValueError`).
        TypeError: for a keyword that is not an option.
        KeyboardInterrupt: on Ctrl-C, within milliseconds.
    """
    m = as_manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    opts = Options(
        method=method,
        iterations=iterations,
        weight=weight,
        seed=seed,
        mean=mean,
        max_loops=max_loops,
        L=L,
        k=k,
        tol=tol,
        trace=trace,
        collision=collision,
        budget=budget,
        restarts=restarts,
        self_collision=self_collision,
    )
    workers = cv.as_threads(threads)
    for message in ignored(opts, workers):
        warnings.warn(message, DahmWarning, stacklevel=2)
    if start is None:
        sol = solve_checked(m, target, obstacles, opts, workers)
    else:
        sol = _solve_from(m, target, obstacles, opts, cv.as_config(start, "start", m.n_modules), workers)
    issue_warnings(sol)
    return sol


def solve_checked(
    m: Manipulator, target: npt.NDArray[np.float64], obstacles: Any, opts: Options, threads: int = 1
) -> Solution:
    """`solve` after its arguments are checked (no warnings issued).

    Args:
        m: The manipulator.
        target: A (d+1, d+1) float64 matrix (rigidity is checked by the core).
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None (checked here).
        opts: The options.
        threads: The core's worker threads for this solve (0: one per core).

    Returns:
        The answer.
    """
    view = core_view(obstacles, opts.collision, m)
    if opts.method == "ga":
        return _solve_ga(m, target, view, opts)
    return Solution.from_core(m._core.solve(target, view, opts.core().with_threads(threads)), opts.method)


def _solve_from(
    m: Manipulator,
    target: npt.NDArray[np.float64],
    obstacles: Any,
    opts: Options,
    start: npt.NDArray[np.int64],
    threads: int,
) -> Solution:
    """`solve` with the goal chosen toward `start` (by the core)."""
    if opts.method == "ga":
        raise InvalidInputError("start: the goal is chosen toward a start by the core's methods, not by 'ga'")
    view = core_view(obstacles, opts.collision, m)
    core, origin = m._core.choose_goal(target, view, start, opts.core().with_threads(threads))
    return from_start(Solution.from_core(core, goal_method(origin, opts.method)), start)


def _solve_ga(m: Manipulator, target: npt.NDArray[np.float64], view: Any, opts: Options) -> Solution:
    """The GA baseline (docs/algorithm.md §7): each generation evaluated in
    one core call, the best genes measured by the core as every method's."""
    itself = opts.avoids_itself

    def cost(configs: npt.NDArray[np.int64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        d, c, _ = m._core.evaluate(target, view, configs, opts.L, itself)
        return d, c

    start = time.perf_counter()
    config = ga.run(cost, m.module_configs, opts.weight, np.random.default_rng(opts.seed))
    # The core measures the answer: the GA's own options (self-collision as the GA avoided it).
    measured = opts.replace(method="paper", self_collision=itself, trace=False).core()
    core = m._core.measure(target, view, config, measured, ga.EVALUATIONS, time.perf_counter() - start)
    sol = Solution.from_core(core, "ga")
    trace = (TraceStep("inverse-kinematics", None, None, config.copy()),) if opts.trace else ()
    return dataclasses.replace(sol, trace=trace)


def real_targets(
    m: Manipulator,
    obstacles: ObstacleGrid | Obstacles | None = None,
    count: int = 1,
    seed: int = 0,
    *,
    collision: str = Options.collision,
    self_collision: bool = False,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Real targets (docs/algorithm.md §8): end frames of random
    collision-free configurations, drawn from one generator.

    Args:
        m: The manipulator.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        count: The number of targets.
        seed: The seed of the draws.
        collision: "grid" or "exact" (free bodies; needs an Obstacles).
        self_collision: Whether every configuration must also miss itself
            (no two modules ``self_gap`` or more apart meet, §16), as a
            start a built manipulator is in must. Off by default: the
            paper's real targets, whose chain may pass through itself.

    Returns:
        ``(frames, configs)``: a (count, d+1, d+1) float64 array of end
        frames and the (count, N) int64 configurations that reach them.

    Raises:
        InvalidInputError: for bad arguments.
        InfeasibleError: when the obstacles leave no collision-free configuration.
    """
    m = as_manipulator(m)
    itself = cv.as_bool(self_collision, "self_collision")
    return m._core.real_targets(core_view(obstacles, collision, m), itself, cv.as_int(count, "count"), cv.as_seed(seed))


class Evaluation(NamedTuple):
    """What `evaluate` measures of a batch of configurations (read-only
    arrays, as every result's are). Two evaluations are equal when their
    three arrays are, element by element (NaN equal to NaN); an evaluation
    is not equal to a plain tuple."""

    #: (P,) float64: the normalised distance D of each end frame to the target.
    distance: npt.NDArray[np.float64]
    #: (P,) float64: what each configuration's collisions cost (C* on a grid,
    #: plus one per pair of modules that meet when ``self_collision``).
    penalty: npt.NDArray[np.float64]
    #: (P,) bool: whether no two modules of each configuration meet.
    self_collision_free: npt.NDArray[np.bool_]

    def __eq__(self, other: object) -> bool:
        # A tuple's == would compare the arrays, whose truth NumPy refuses
        # (so a plain tuple, which would answer for us, is unequal here).
        if not isinstance(other, Evaluation):
            return False if isinstance(other, tuple) else NotImplemented
        return all(map(_same, self, other))

    def __ne__(self, other: object) -> bool:
        same = self.__eq__(other)
        return same if same is NotImplemented else not same


def evaluate(
    m: Manipulator,
    target: Any,
    configs: Any,
    obstacles: Any = None,
    L: float = Options.L,
    *,
    collision: str = Options.collision,
    self_collision: bool = False,
) -> Evaluation:
    """The normalised distance D, the collision penalty and the
    self-collision verdict of a batch of configurations, in one core call.

    The penalty is C* on a grid (occupied cells covered by the union of the
    module areas), 0 without obstacles; with ``collision="exact"`` the
    occupied grid cells met by colliding bodies, 0 exactly when every body is
    free; with ``self_collision`` one more for each pair of modules that meet
    (docs/algorithm.md §16). The obstacles may also come third, in `solve`'s
    order (``evaluate(m, target, obstacles, configs)``): a grid, an Obstacles
    or None there, and an array fourth, cannot be mistaken for the other
    order.

    Args:
        m: The manipulator.
        target: One (d+1, d+1) rigid frame.
        configs: A (P, N) integer array of configurations, P·N at most 2^28
            (larger batches in parts; docs/algorithm.md §15.2).
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        L: The length weighting the angle in D.
        collision: "grid" or "exact" (needs an Obstacles).
        self_collision: Whether the penalty counts the pairs of modules that
            meet (the verdict is reported either way).

    Returns:
        ``(distance, penalty, self_collision_free)``, an `Evaluation`: arrays
        of length P.

    Raises:
        InvalidInputError: naming the argument, for bad input.
    """
    obstacle_types = (ObstacleGrid, Obstacles)
    if (configs is None or isinstance(configs, obstacle_types)) and not (
        obstacles is None or isinstance(obstacles, obstacle_types)
    ):
        configs, obstacles = obstacles, configs  # solve's order: (m, target, obstacles, configs)
    m = as_manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    rows = cv.as_config(configs, "configs", m.n_modules, batch=True)
    itself = cv.as_bool(self_collision, "self_collision")
    measured = m._core.evaluate(target, core_view(obstacles, collision, m), rows, cv.as_float(L, "L", 0.0), itself)
    return Evaluation(*(cv.read_only(a, owned=True) for a in measured))  # the core's fresh arrays: not copied


@dataclass(frozen=True)
class Contact:
    """The first collision of a configuration (`first_collision`).

    Attributes:
        module: The first module from the base that collides.
        other: The earlier module it meets, or None when it meets an obstacle
            (an obstacle is named when it meets both).
    """

    module: int
    other: int | None

    @property
    def obstacle(self) -> bool:
        """Whether the module meets an obstacle."""
        return self.other is None


def first_collision(
    m: Manipulator,
    config: Any,
    obstacles: Any = None,
    *,
    collision: str = Options.collision,
    self_collision: bool = True,
) -> Contact | None:
    """The first module from the base that collides, and what it meets.

    Args:
        m: The manipulator.
        config: One configuration index per module.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        collision: "grid" or "exact" (needs an Obstacles).
        self_collision: Whether a module that meets a module at least
            ``m.self_gap`` before it collides (docs/algorithm.md §16).
            Default True, as for the methods beyond the paper's (§16.3);
            the obstacles' own ``first_collision`` default to False.

    Returns:
        The first collision, or None when no module collides.

    Raises:
        InvalidInputError: naming the argument, for bad input.
    """
    contact = first_contact(m, config, core_view(obstacles, collision, m), self_collision)
    return None if contact is None else Contact(*contact)


def distance(g1: Any, g2: Any, L: float = Options.L) -> float:
    """D of [App. A] between two frames: sqrt(|b1 - b2|² + L²θ²), θ in
    radians the rotation angle of R1ᵀR2, lengths in the frames' units (not
    normalised).

    Args:
        g1: A (3, 3) or (4, 4) rigid frame.
        g2: A rigid frame of the same dimension.
        L: The length weighting the angle.

    Returns:
        The distance.

    Raises:
        InvalidInputError: naming the argument, for bad input (e.g. frames of
            different dimensions).
    """
    a = cv.as_array(g1, "g1")
    dim = a.shape[0] - 1 if a.ndim == 2 and a.shape[0] in (3, 4) else 2
    g1, g2 = cv.as_matrix(g1, "g1", dim, "frame pair"), cv.as_matrix(g2, "g2", dim, "frame pair")
    return _core.distance(dim, g1, g2, cv.as_float(L, "L", 0.0))
