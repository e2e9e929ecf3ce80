"""The obstacle-avoidance solver [2.2], [3.2] (docs/algorithm.md §6).

Paper method: A inverse kinematics (two-by-two), then the loop
B first collision → C escaping → D reconfiguration, until no collision is found.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInputError
from ..options import Options
from ..solution import Solution, TraceStep
from .grid import as_grid
from .ik import improves, iterate, iteration_method, suthakorn, two_by_two
from .manipulator import Manipulator, as_manipulator
from .rng import SplitMix64

METHODS = ("suthakorn", "two-by-two", "iteration", "paper")


# How far a target's rotation block may be from orthonormal (as in the core).
RIGID_TOLERANCE = 1e-6


def _check_target(m: Manipulator, target) -> np.ndarray:
    try:
        target = np.array(target, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError("target must be a numeric frame") from None
    if target.shape != (m.dim + 1, m.dim + 1):
        raise InvalidInputError(f"target must have shape {(m.dim + 1, m.dim + 1)}, got {target.shape}")
    if not np.all(np.isfinite(target)):
        raise InvalidInputError("target must be finite")
    d = m.dim
    r = target[:d, :d]
    rigid = np.abs(r.T @ r - np.eye(d)).max() <= RIGID_TOLERANCE and np.linalg.det(r) > 0
    if not rigid or not np.array_equal(target[d], np.eye(d + 1)[d]):
        raise InvalidInputError(
            "target is not a rigid transform (rotation block orthonormal, det +1, last row [0 ... 0 1])"
        )
    return target


def _snapshot(config: list) -> np.ndarray:
    return np.array(config, dtype=np.int64)


def escape(m, config: list, m_col: int, m_pos: int, target, grid, weight: float, L: float) -> int:
    """Step C: re-choose the posterior module m_pos (C.2 - C.5).

    ``E_j = D(end frame, target) + W·COL_j``, COL_j = 1 when module m_col's area
    collides with m_pos in configuration j; the least E wins (tie rule).

    Args:
        m: The manipulator.
        config: The full configuration (module m_pos is set to the winner).
        m_col: The colliding module.
        m_pos: The posterior module to re-choose.
        target: The target frame.
        grid: The obstacle grid.
        weight: W.
        L: The length weighting the angle.

    Returns:
        The winning configuration of m_pos.
    """
    best_j, best_value = None, None
    for j in range(m.modules[m_pos].n_configs):
        config[m_pos] = j
        frames = m.module_frames(config)
        collides = grid.area_collides(frames[m_col], m.modules[m_col], config[m_col])
        value = m.normalized_distance(frames[-1], target, L) + weight * (1.0 if collides else 0.0)
        if improves(value, best_value):
            best_j, best_value = j, value
    assert best_j is not None  # a module has at least one configuration
    config[m_pos] = best_j
    return best_j


def paper_method(m, target, grid, iterations, weight, mean, max_loops, L, rng):
    """Steps A - D [3.2]; returns (config, status, loops, trace).

    Args:
        m: The manipulator.
        target: The target frame.
        grid: The obstacle grid, or None.
        iterations: N_itr.
        weight: W.
        mean: The frame estimate of undecided modules.
        max_loops: The most passes of the loop.
        L: The length weighting the angle.
        rng: The generator.

    Returns:
        (config, status, loops, trace).
    """
    config = two_by_two(m, target, mean, L, rng)  # A
    trace = [TraceStep("inverse-kinematics", None, None, _snapshot(config))]
    loops = 0
    previous_m_col = None
    m_pos = None
    while True:
        # B: first collision, scanning from the base.
        loops += 1
        m_col = grid.first_collision(m, config) if grid is not None else None
        trace.append(TraceStep("first-collision", m_col, None, _snapshot(config)))
        if m_col is None:
            return config, "ok", loops, trace
        if loops == max_loops:
            return config, "loop-limit", loops, trace
        # C: escaping (C.1, with D.7 from the second loop on).
        if previous_m_col is None or m_col != previous_m_col:
            m_pos = m_col - 1
        else:
            assert m_pos is not None  # set in the loop that found previous_m_col
            m_pos = m_pos - 1
        if m_pos < 0:
            return config, "no-escape", loops, trace
        escape(m, config, m_col, m_pos, target, grid, weight, L)
        trace.append(TraceStep("escaping", m_col, m_pos, _snapshot(config)))
        # D: reconfiguration of the anterior part m_col+1 … N-1 (D.1 - D.6).
        iterate(m, config, m_col + 1, iterations, target, L, rng)
        trace.append(TraceStep("reconfiguration", m_col, None, _snapshot(config)))
        previous_m_col = m_col


def solve(
    m: Any,
    target: npt.ArrayLike,
    obstacles: Any = None,
    method: str = Options.method,
    iterations: int = Options.iterations,
    weight: float = Options.weight,
    seed: int = Options.seed,
    mean: str = Options.mean,
    max_loops: int = Options.max_loops,
    L: float = Options.L,
) -> Solution:
    """Solve one problem with the plain-Python reference (docs/algorithm.md §6).

    The options are those of `dahm.solve` (the same names, defaults and
    checks: `dahm.Options`), for the methods the reference implements.

    Args:
        m: A `dahm.reference.Manipulator`, or a `dahm.Manipulator` (rebuilt from its tables).
        target: One (d+1, d+1) rigid frame.
        obstacles: A `dahm.reference.ObstacleGrid`, anything with a grid's
            cells (a `dahm.ObstacleGrid`, a `dahm.Obstacles`) or None.
        method: "suthakorn", "two-by-two", "iteration" (inverse kinematics
            only; obstacles are ignored but reported) or "paper" (steps A - D).
        iterations: N_itr, the iterations of the reconfiguration step.
        weight: W >= 0, the price of a collision in escaping.
        seed: The seed of the SplitMix64 draws.
        mean: The frame estimate of undecided modules.
        max_loops: The most passes of the loop before status "loop-limit".
        L: The length weighting the angle in D.

    Returns:
        A `dahm.Solution` (without ``position_error``, ``angle_error``,
        ``evaluations``, ``target`` or ``warnings``).

    Raises:
        InvalidInputError: naming the bad argument.
    """
    m = as_manipulator(m)
    if method not in METHODS:
        raise InvalidInputError(f"method must be one of {METHODS}, got {method!r}")
    opts = Options(method=method, iterations=iterations, weight=weight, seed=seed, mean=mean, max_loops=max_loops, L=L)
    iterations, max_loops, weight, L, mean, seed = (
        opts.iterations,
        opts.max_loops,
        opts.weight,
        opts.L,
        opts.mean,
        opts.seed,
    )
    target = _check_target(m, target)
    grid = as_grid(m, obstacles)
    rng = SplitMix64(seed)

    start = time.perf_counter()
    if method == "paper":
        config, status, loops, trace = paper_method(m, target, grid, iterations, weight, mean, max_loops, L, rng)
    else:
        if method == "suthakorn":
            config = suthakorn(m, target, mean, L)
        elif method == "two-by-two":
            config = two_by_two(m, target, mean, L, rng)
        else:
            config = iteration_method(m, target, mean, L, iterations, rng)
        status, loops = "ok", 0
        trace = [TraceStep("inverse-kinematics", None, None, _snapshot(config))]
    end_frame = m.forward(config)
    error = m.normalized_distance(end_frame, target, L)
    collision_free = grid is None or grid.first_collision(m, config) is None
    if status == "ok" and not collision_free:
        status = "collides"  # inverse kinematics only: the answer is not collision-free
    online_seconds = time.perf_counter() - start
    return Solution(
        config=_snapshot(config),
        end_frame=end_frame,
        error=float(error),
        collision_free=bool(collision_free),
        status=status,
        loops=loops,
        online_seconds=online_seconds,
        trace=trace,
        method=method,
    )
