"""The functions of the public API: solve, real_targets, evaluate, distance."""

from __future__ import annotations


from . import _convert as cv
from . import _core
from .errors import DahmError
from .model import Manipulator
from .obstacles import ObstacleGrid
from .solution import Solution, TraceStep

# The one list of methods: the core's, then the NumPy GA baseline.
METHODS = (*_core.METHODS, "ga")
MEANS = ("module-means", "workspace-mean")


def _manipulator(m) -> Manipulator:
    if not isinstance(m, Manipulator):
        raise DahmError(f"m must be a dahm.Manipulator, got {type(m).__name__}")
    return m


def _obstacles(obstacles):
    if obstacles is None:
        return None
    if not isinstance(obstacles, ObstacleGrid):
        raise DahmError(f"obstacles must be a dahm.ObstacleGrid or None, got {type(obstacles).__name__}")
    return obstacles._core


def solve(
    m: Manipulator,
    target,
    obstacles: ObstacleGrid | None = None,
    method: str = "paper",
    iterations: int = 10,
    weight: float = 0.5,
    seed: int = 0,
    mean: str = "module-means",
    max_loops: int = 1000,
    L: float = 0.1,
    *,
    k: int = 3,
    tol=None,
    trace: bool = True,
    budget: int | None = None,
    restarts: int | None = None,
) -> Solution:
    """A configuration of `m` whose end frame is near `target`; with an
    obstacle-avoiding method, one whose modules also avoid the obstacles.

    method: "suthakorn", "two-by-two", "iteration" (inverse kinematics only,
    obstacles ignored but reported), "paper" (docs/algorithm.md §6),
    "multi-module" (the paper's loop with `k` pending modules per search, §10),
    "refine" (the paper's answers improved by collision-aware local moves
    within a budget of evaluations, §11; status "collides" when it found no
    collision-free configuration) or "ga" (the genetic algorithm baseline, §7: F = D + weight·C*;
    iterations, mean and max_loops do not apply).
    k: pending modules per search of "multi-module" (2 <= k <= N; 2 is "paper").
    tol: (position, angle) in length units and radians; the solution's
    `reached` is then whether it is collision-free and within both.
    trace: keep the steps in `Solution.trace` (False keeps none; "refine"
    keeps none).
    budget: "refine" only: the most evaluations it may spend (an int >= 1;
    None: 200000). One evaluation is one distance, or lower bound of a
    distance, to the target computed for a candidate (§11); the answer
    depends only on the inputs, the seed and the budget, never on the machine.
    restarts: "refine" only: paper starts, seeds seed + 1000·r (an int >= 1;
    None: 8).

    Returns a dahm.Solution. Raises dahm.DahmError on bad input (the message
    names the argument).
    """
    m = _manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    method = cv.as_name(method, "method")
    mean = cv.as_name(mean, "mean")
    if method not in METHODS:
        raise DahmError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    if mean not in MEANS:
        raise DahmError(f"unknown mean {mean!r}: expected one of {', '.join(MEANS)}")
    tol = cv.as_tol(tol)
    if not isinstance(trace, bool):
        raise DahmError(f"trace must be True or False, got {trace!r}")
    # The genetic-algorithm baseline (docs/algorithm.md §7, python/dahm/ga.py).
    if method == "ga":
        from . import ga

        cv.as_int(iterations, "iterations")
        cv.as_int(max_loops, "max_loops", 1)
        _obstacles(obstacles)  # type check; the core checks dimensions and the target on the first evaluate
        return ga.solve(
            m, target, obstacles, weight=cv.as_float(weight, "weight", 0.0), seed=cv.as_seed(seed),
            L=cv.as_float(L, "L", 0.0), tol=tol,
        )
    options = _core.Options(
        method=method,
        iterations=cv.as_int(iterations, "iterations"),
        weight=cv.as_float(weight, "weight", 0.0),
        seed=cv.as_seed(seed),
        mean=mean,
        max_loops=cv.as_int(max_loops, "max_loops", 1),
        l=cv.as_float(L, "L", 0.0),
        k=cv.as_int(k, "k"),
        trace=trace,
        tol=tol,
        budget=None if budget is None else cv.as_int(budget, "budget", 1, 2**64),
        restarts=None if restarts is None else cv.as_int(restarts, "restarts", 1),
    )
    return Solution.from_core(m._core.solve(target, _obstacles(obstacles), options), method)


def real_targets(m: Manipulator, obstacles: ObstacleGrid | None, count: int, seed: int = 0):
    """`count` real targets (SPEC 8): end frames of random collision-free
    configurations, drawn from one generator. Returns (frames, configs)."""
    m = _manipulator(m)
    return m._core.real_targets(_obstacles(obstacles), cv.as_int(count, "count"), cv.as_seed(seed))


def evaluate(m: Manipulator, target, configs, obstacles: ObstacleGrid | None = None, L: float = 0.1):
    """For a (P, N) batch of configurations: the normalised distance D of each
    end frame to `target` and C* (0 without obstacles), in one core call."""
    m = _manipulator(m)
    target = cv.as_matrix(target, "target", m.dim)
    rows = cv.as_config(configs, "configs", m.n_modules, batch=True)
    return m._core.evaluate(target, _obstacles(obstacles), rows, cv.as_float(L, "L", 0.0))


def distance(g1, g2, L: float = 0.1) -> float:
    """D of [App. A]: sqrt(|b1 - b2|² + L²θ²), θ the angle of R1ᵀR2 (not normalised)."""
    a = cv.as_array(g1, "g1")
    dim = a.shape[0] - 1 if a.ndim == 2 and a.shape[0] in (3, 4) else 2
    return _core.distance(dim, cv.as_matrix(g1, "g1", dim), cv.as_matrix(g2, "g2", dim), cv.as_float(L, "L", 0.0))
