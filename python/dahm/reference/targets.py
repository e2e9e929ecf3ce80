"""Real targets [2.4], [4.2] (docs/algorithm.md §8): end frames of random collision-free configurations."""

from __future__ import annotations

import operator
from typing import Any

import numpy as np

from ..errors import InfeasibleError, InvalidInputError
from .grid import as_grid
from .manipulator import Manipulator, as_manipulator
from .rng import SplitMix64


def grow_configuration(m: Manipulator, grid, rng: SplitMix64) -> list[int]:
    """One random collision-free configuration, grown depth-first from the base.

    Each time the growth reaches module i (also again after a step back past it),
    ``list(range(J_i))`` is shuffled and tried in that order: the first untried
    configuration whose own area is free (given the chosen prefix) is taken. When none
    is left, step back to module i-1 and go on with its next untried configuration.

    Args:
        m: The manipulator.
        grid: The obstacle grid, or None.
        rng: The generator.

    Returns:
        The configuration.

    Raises:
        InfeasibleError: when the obstacles leave no collision-free configuration.
    """
    n = m.n_modules
    chosen: list[Any] = [None] * n
    orders: list[Any] = [None] * n  # the shuffled list of each reached module
    tried = [0] * n  # how many of that list were tried
    bases = [np.eye(m.dim + 1)] + [None] * n  # bases[i]: the frame module i sits on

    def reach(i):
        order = list(range(m.modules[i].n_configs))
        rng.shuffle(order)
        orders[i] = order
        tried[i] = 0

    i = 0
    reach(0)
    while i < n:
        module = m.modules[i]
        taken = None
        while tried[i] < len(orders[i]):
            j = orders[i][tried[i]]
            tried[i] += 1
            if grid is None or not grid.area_collides(bases[i], module, j):
                taken = j
                break
        if taken is None:
            if i == 0:
                raise InfeasibleError("obstacles leave no collision-free configuration")
            i -= 1  # step back; its list and position are kept
            continue
        chosen[i] = taken
        bases[i + 1] = bases[i] @ module.frames[taken]
        i += 1
        if i < n:
            reach(i)
    return chosen


def real_targets(m: Any, obstacles: Any, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` real targets drawn one after another from one SplitMix64(seed).

    Returns ``(frames (count, d+1, d+1), configs (count, N) int64)``; ``obstacles``
    may be None (no obstacles: uniform random configurations, the same draws).

    Args:
        m: The manipulator.
        obstacles: The obstacles, or None.
        count: The number of targets.
        seed: The seed.

    Returns:
        (frames, configs).

    Raises:
        InfeasibleError: when the obstacles leave no collision-free configuration.
    """
    m = as_manipulator(m)
    grid = as_grid(m, obstacles)
    if isinstance(count, bool):
        raise InvalidInputError("count must be an int, not a bool")
    try:
        count = operator.index(count)
    except TypeError:
        raise InvalidInputError(f"count must be an int, got {count!r}") from None
    if count < 0:
        raise InvalidInputError(f"count must be >= 0, got {count}")
    rng = SplitMix64(seed)
    d = m.dim
    frames = np.zeros((count, d + 1, d + 1))
    configs = np.zeros((count, m.n_modules), dtype=np.int64)
    for s in range(count):
        config = grow_configuration(m, grid, rng)
        configs[s] = config
        frames[s] = m.forward(configs[s])
    return frames, configs
