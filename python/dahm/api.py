"""The functions of the public API: solve, real_targets, evaluate, distance."""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from .errors import DahmError, DahmWarning
from .model import Manipulator
from .obstacles import ObstacleGrid
from .solution import Solution

if TYPE_CHECKING:
    from .shapes import Obstacles

#: Every method name `solve` takes: the core's (suthakorn, two-by-two,
#: iteration, paper, multi-module, refine, exhaustive), then the NumPy GA
#: baseline "ga" — the one list of methods (docs/algorithm.md §6.9).
METHODS: tuple[str, ...] = (*_core.METHODS, "ga")
#: The frame estimates of undecided modules (docs/algorithm.md §3.5).
MEANS = ("module-means", "workspace-mean")

#: Checked solve options: the keywords of `_core.Options` plus "collision".
Options = dict[str, Any]


def _manipulator(m: object) -> Manipulator:
    if not isinstance(m, Manipulator):
        raise DahmError(f"m must be a dahm.Manipulator, got {type(m).__name__}")
    return m


class _InMode:
    """Obstacles and the collision mode to test them in (for the GA, which
    hands its obstacles to `evaluate`)."""

    __slots__ = ("obstacles", "collision")

    def __init__(self, obstacles: ObstacleGrid | Obstacles, collision: str):
        self.obstacles, self.collision = obstacles, collision

    def first_collision(self, m: Manipulator, config: npt.ArrayLike) -> int | None:
        """The obstacles' first collision in this mode."""
        return self.obstacles.first_collision(m, config, collision=self.collision)


def as_collision(collision: object) -> str:
    """A checked collision mode, "grid" or "exact"."""
    from .shapes import as_collision as check

    return check(collision)


def _obstacles(obstacles: object, collision: str = "grid") -> Any:
    """The core obstacles of an ObstacleGrid or Obstacles in a collision mode."""
    from .shapes import Obstacles, as_collision

    collision = as_collision(collision)
    if isinstance(obstacles, _InMode):
        in_mode: _InMode = obstacles
        obstacles, collision = in_mode.obstacles, in_mode.collision
    if obstacles is None:
        if collision == "exact":
            raise DahmError("collision='exact' needs obstacles: a dahm.Obstacles of shapes")
        return None
    if isinstance(obstacles, Obstacles):
        return obstacles._view(collision)
    if not isinstance(obstacles, ObstacleGrid):
        raise DahmError(
            f"obstacles must be a dahm.ObstacleGrid, a dahm.Obstacles or None, got {type(obstacles).__name__}"
        )
    if collision == "exact":
        raise DahmError("collision='exact' needs a dahm.Obstacles (shapes); an ObstacleGrid only has collision='grid'")
    return obstacles._core


def solve(
    m: Manipulator,
    target: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    method: str = "paper",
    iterations: int = 10,
    weight: float = 0.5,
    seed: int = 0,
    mean: str = "module-means",
    max_loops: int = 1000,
    L: float = 0.1,
    *,
    k: int = 3,
    tol: tuple[float, float] | None = None,
    trace: bool = True,
    collision: str = "grid",
    budget: int | None = None,
    restarts: int | None = None,
) -> Solution:
    """A configuration of `m` whose end frame is near `target`; with an
    obstacle-avoiding method, one whose modules also avoid the obstacles.

    Units: lengths (the target's translation, tol[0]) are in the
    manipulator's units, angles (tol[1]) in radians. The distance compared
    and reported (`Solution.error`) is D of docs/algorithm.md §1 with lengths
    divided by the manipulator's L_min.

    Parameters:
    m: the manipulator.
    target: one (d+1, d+1) rigid frame (a NumPy array or nested lists); a
    stack of several poses is an error, not its first.
    obstacles: the grid to avoid, or None.
    method: "suthakorn", "two-by-two", "iteration" (inverse kinematics only,
    obstacles ignored but reported), "paper" (docs/algorithm.md §6),
    "multi-module" (the paper's loop with `k` pending modules per search, §10),
    "refine" (the paper's answers improved by collision-aware local moves
    within a budget of evaluations, §11), "exhaustive" (the exact optimum by
    branch and bound, for small manipulators, §12) or "ga" (the genetic
    algorithm baseline, §7; iterations, mean and max_loops do not apply).
    iterations: N_itr, the iterations of the reconfiguration step.
    weight: W >= 0, the price of a collision. Escaping chooses the posterior
    module's configuration of least E = D + W·COL, COL being 1 while the
    colliding module still collides; the GA minimises F = D + W·C*, C* the
    number of occupied cells the modules cover. A larger weight trades
    accuracy for clearance; 0 ignores the obstacles in that choice.
    seed: the seed of the method's random draws (same seed, same answer).
    mean: the frame estimate of undecided modules, "module-means" or
    "workspace-mean" (§3).
    max_loops: the most passes of the loop before status "loop-limit".
    L: the length weighting the angle in D (not normalised).
    k: pending modules per search of "multi-module" (2 <= k <= N; 2 is "paper").
    tol: (position, angle) in length units and radians; the solution's
    `reached` is then whether it is collision-free and within both.
    trace: keep the steps in `Solution.trace` (False keeps none; "refine"
    and "exhaustive" keep none).
    budget: "refine" only: the most evaluations it may spend (an int >= 1;
    None: 200000). One evaluation is one distance, or lower bound of a
    distance, to the target computed for a candidate (§11); the answer
    depends only on the inputs, the seed and the budget, never on the machine.
    restarts: "refine" only: paper starts, seeds seed + 1000·r (an int >= 1;
    None: 8).
    obstacles: a dahm.ObstacleGrid, a dahm.Obstacles (shapes) or None.
    collision: "grid" (the paper's module-area test, on the grid of an
    Obstacles) or "exact" (a module collides when its body, the convex hull
    of its corners, meets a shape; needs an Obstacles; docs/algorithm.md §13).
    It decides first collision, escaping's COL, the GA's penalty and
    `collision_free`.

    Returns: a Solution. Its status (`dahm.solution.STATUSES`,
    docs/algorithm.md §6.9) is "ok" only for a collision-free answer;
    "collides" for an answer that collides (inverse kinematics only, the GA,
    refine without a collision-free find); the paper's loop ends in
    "no-escape" (the same module kept colliding and escaping stepped back
    past the base) or "loop-limit" (max_loops passes); exhaustive proves
    "infeasible" when no configuration is collision-free.

    Raises: DahmError naming the argument for bad input.
    """
    m = _manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    opts = options(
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
    )
    sol = solve_checked(m, target, obstacles, opts)
    for message in sol.warnings:
        warnings.warn(message, DahmWarning, stacklevel=2)
    return sol


def options(
    method: str = "paper",
    iterations: int = 10,
    weight: float = 0.5,
    seed: int = 0,
    mean: str = "module-means",
    max_loops: int = 1000,
    L: float = 0.1,
    *,
    k: int = 3,
    tol: tuple[float, float] | None = None,
    trace: bool = True,
    collision: str = "grid",
    budget: int | None = None,
    restarts: int | None = None,
) -> Options:
    """The solve options of `solve` (the same names and defaults), checked:
    the keywords of `_core.Options`. `dahm.solve_batch` checks its options
    here too, so both accept exactly the same ones.

    Raises DahmError naming the first bad option.
    """
    method = cv.as_name(method, "method")
    mean = cv.as_name(mean, "mean")
    if method not in METHODS:
        raise DahmError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    if mean not in MEANS:
        raise DahmError(f"unknown mean {mean!r}: expected one of {', '.join(MEANS)}")
    if not isinstance(trace, bool):
        raise DahmError(f"trace must be True or False, got {trace!r}")
    return dict(
        method=method,
        iterations=cv.as_int(iterations, "iterations"),
        weight=cv.as_float(weight, "weight", 0.0),
        seed=cv.as_seed(seed),
        mean=mean,
        max_loops=cv.as_int(max_loops, "max_loops", 1),
        l=cv.as_float(L, "L", 0.0),
        k=cv.as_int(k, "k"),
        trace=trace,
        tol=cv.as_tol(tol),
        collision=as_collision(collision),
        budget=None if budget is None else cv.as_int(budget, "budget", 1, 2**64),
        restarts=None if restarts is None else cv.as_int(restarts, "restarts", 1),
    )


def core_options(opts: Options) -> _core.Options:
    """The `_core.Options` of checked options (the collision mode goes with
    the obstacles instead)."""
    return _core.Options(**{key: value for key, value in opts.items() if key != "collision"})


def solve_checked(m: Manipulator, target: npt.NDArray[np.float64], obstacles: Any, opts: Options) -> Solution:
    """`solve` after its arguments are checked: `target` a float64 matrix,
    `opts` from `options`."""
    collision = opts["collision"]
    # The genetic-algorithm baseline (docs/algorithm.md §7, python/dahm/ga.py).
    if opts["method"] == "ga":
        from . import ga

        _obstacles(obstacles, collision)  # type check; the core checks dimensions and the target on the first evaluate
        in_mode = None if obstacles is None else _InMode(obstacles, collision)
        sol = ga.solve(m, target, in_mode, weight=opts["weight"], seed=opts["seed"], L=opts["l"], tol=opts["tol"])
        return sol if opts["trace"] else replace(sol, trace=[])
    core = m._core.solve(target, _obstacles(obstacles, collision), core_options(opts))
    return Solution.from_core(core, opts["method"])


def real_targets(
    m: Manipulator,
    obstacles: ObstacleGrid | Obstacles | None = None,
    count: int = 1,
    seed: int = 0,
    *,
    collision: str = "grid",
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """`count` real targets (docs/algorithm.md §8): end frames of random
    collision-free configurations, drawn from one generator.

    obstacles: a dahm.ObstacleGrid, a dahm.Obstacles or None.
    collision: "grid" or "exact" (free bodies; needs an Obstacles).
    Returns: (frames, configs), a (count, d+1, d+1) float64 array of end
    frames and the (count, N) int64 configurations that reach them.
    Raises: DahmError for bad arguments, or when the obstacles leave no
    collision-free configuration.
    """
    m = _manipulator(m)
    return m._core.real_targets(_obstacles(obstacles, collision), cv.as_int(count, "count"), cv.as_seed(seed))


def evaluate(
    m: Manipulator,
    target: Any,
    configs: Any,
    obstacles: Any = None,
    L: float = 0.1,
    *,
    collision: str = "grid",
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """For a (P, N) batch of configurations: the normalised distance D of each
    end frame to `target` and the obstacles' penalty (C* on a grid, 0 without
    obstacles; with collision="exact" the occupied grid cells met by colliding
    bodies, 0 exactly when every body is free), in one core call.

    The obstacles may also come third, in `solve`'s order
    (`evaluate(m, target, obstacles, configs)`): a grid, an Obstacles or
    None there, and an array fourth, cannot be mistaken for the other order.

    Returns: (D, penalty), two float64 arrays of length P.
    Raises: DahmError naming the argument for bad input.
    """
    from .shapes import Obstacles

    obstacle_types = (ObstacleGrid, Obstacles, _InMode)
    if (configs is None or isinstance(configs, obstacle_types)) and not (
        obstacles is None or isinstance(obstacles, obstacle_types)
    ):
        configs, obstacles = obstacles, configs  # solve's order: (m, target, obstacles, configs)
    m = _manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    rows = cv.as_config(configs, "configs", m.n_modules, batch=True)
    return m._core.evaluate(target, _obstacles(obstacles, collision), rows, cv.as_float(L, "L", 0.0))


def distance(g1: Any, g2: Any, L: float = 0.1) -> float:
    """D of [App. A]: sqrt(|b1 - b2|² + L²θ²), θ in radians the rotation angle
    of R1ᵀR2, lengths in the frames' units (not normalised).

    Returns: the distance (float). Raises: DahmError naming the argument for
    bad input (e.g. frames of different dimensions).
    """
    a = cv.as_array(g1, "g1")
    dim = a.shape[0] - 1 if a.ndim == 2 and a.shape[0] in (3, 4) else 2
    g1, g2 = cv.as_matrix(g1, "g1", dim, "frame pair"), cv.as_matrix(g2, "g2", dim, "frame pair")
    return _core.distance(dim, g1, g2, cv.as_float(L, "L", 0.0))
