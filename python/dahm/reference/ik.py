"""Inverse kinematics without obstacles [2.2.1], [3.2 A], [3.2 D] (docs/algorithm.md §6).

A configuration in progress is a list with one entry per module: a configuration
index (decided module) or None (undecided module, replaced by the docs/algorithm.md §3
estimate). Every candidate is scored by the normalised distance D of the
(estimated) end frame to the target.

Tie rule: candidates are scanned in loop order; the first is the incumbent, and a
later one replaces it only if its value is below the incumbent's by more than 1e-12.
A search never starts from the module's current configuration, so it depends only on
the other modules.
"""

from __future__ import annotations

from typing import Any, cast

from .rng import SplitMix64

#: A later candidate must beat the incumbent by more than this (docs/algorithm.md §6).
TIE_TOLERANCE = 1e-12


def improves(value: float, incumbent: float | None) -> bool:
    """The tie rule: does ``value`` replace ``incumbent`` (None: no candidate yet)?

    Args:
        value: A candidate's value.
        incumbent: The best value so far, or None.

    Returns:
        Whether the candidate wins (docs/algorithm.md §6.2).
    """
    return incumbent is None or value < incumbent - TIE_TOLERANCE


def score(m, partial, target, mean: str, L: float) -> float:
    """Normalised D between the estimated end frame of ``partial`` and the target.

    Args:
        m: The manipulator.
        partial: One configuration index or None (undecided) per module.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.

    Returns:
        The normalised D.
    """
    return m.normalized_distance(m.estimate(partial, mean), target, L)


def search_module(m, partial: list, i: int, target, mean: str, L: float) -> int:
    """Choose module i alone: try every j, keep the least D (the pending module [2.2.1]).

    Args:
        m: The manipulator.
        partial: The partial configuration (module i is set to the winner).
        i: The module.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.

    Returns:
        The winning configuration of module i.
    """
    best_j, best_value = None, None
    for j in range(m.modules[i].n_configs):
        partial[i] = j
        value = score(m, partial, target, mean, L)
        if improves(value, best_value):
            best_j, best_value = j, value
    assert best_j is not None  # a module has at least one configuration
    partial[i] = best_j
    return best_j


def search_pair(m, partial: list, i1: int, i2: int, target, mean: str, L: float) -> tuple[int, int]:
    """Choose the pending pair (i1 < i2) together, j outer over i1, k inner over i2 (A.4).

    The chain below i1, and for each j the chain below i2, are shared between
    candidates; the products are the same left-to-right products as ``score``'s.

    Args:
        m: The manipulator.
        partial: The partial configuration (modules i1 and i2 are set to the winners).
        i1: The first module.
        i2: The second module, i1 < i2.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.

    Returns:
        The winning (j, k).
    """
    best: tuple[int, int] | None = None
    best_value = None
    below_i1 = m.chain(partial, mean, hi=i1)
    for j in range(m.modules[i1].n_configs):
        partial[i1] = j
        below_i2 = m.chain(partial, mean, start=below_i1, lo=i1, hi=i2)
        for k in range(m.modules[i2].n_configs):
            partial[i2] = k
            end = m.chain(partial, mean, start=below_i2, lo=i2)
            estimate = m.finish_estimate(end, partial, mean)
            value = m.normalized_distance(estimate, target, L)
            if improves(value, best_value):
                best, best_value = (j, k), value
    assert best is not None  # a module has at least one configuration
    partial[i1], partial[i2] = best
    return best


def suthakorn(m, target, mean: str, L: float) -> list[int]:
    """Suthakorn and Chirikjian [14]: module i = 0 … N-1 pending in turn; no draws.

    Args:
        m: The manipulator.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.

    Returns:
        The configuration.
    """
    partial: list[Any] = [None] * m.n_modules
    for i in range(m.n_modules):
        search_module(m, partial, i, target, mean, L)
    return partial


def order_pairs(n_modules: int, rng: SplitMix64) -> list[tuple[int, int]]:
    """The order list of A.2: shuffle [0 … N-1], pair items (0,1), (2,3), …, each sorted.

    Odd N: after all other pairs, ``sorted(L[N-1], L[below(N-1)])``. N = 1: no draws,
    no pairs (the single module is searched alone).

    Args:
        n_modules: N.
        rng: The generator.

    Returns:
        The pairs, in order.
    """
    if n_modules == 1:
        return []
    order = list(range(n_modules))
    rng.shuffle(order)
    pairs = [tuple(sorted((order[p], order[p + 1]))) for p in range(0, n_modules - 1, 2)]
    if n_modules % 2:
        partner = order[rng.below(n_modules - 1)]
        pairs.append(tuple(sorted((order[n_modules - 1], partner))))
    return cast("list[tuple[int, int]]", pairs)  # each a sorted pair


def two_by_two(m, target, mean: str, L: float, rng: SplitMix64) -> list[int]:
    """The two-by-two searching method [2.2.1], steps A.2 - A.5.

    Args:
        m: The manipulator.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.
        rng: The generator.

    Returns:
        The configuration.
    """
    partial: list[Any] = [None] * m.n_modules
    if m.n_modules == 1:
        search_module(m, partial, 0, target, mean, L)
        return partial
    for i1, i2 in order_pairs(m.n_modules, rng):
        search_pair(m, partial, i1, i2, target, mean, L)
    return partial


def iterate(m, config: list, lo: int, iterations: int, target, L: float, rng: SplitMix64) -> list[int]:
    """``iterations`` re-choices among the (all decided) modules lo … N-1 (D.3 - D.5).

    Two or more allowed: a random pair (docs/algorithm.md §5) searched as in A.4; exactly one: it is
    searched alone (no draw); none: nothing.

    Args:
        m: The manipulator.
        config: The full configuration, changed in place.
        lo: The first module that may change.
        iterations: N_itr.
        target: The target frame.
        L: The length weighting the angle.
        rng: The generator.

    Returns:
        ``config``.
    """
    allowed = m.n_modules - lo
    for _ in range(iterations):
        if allowed >= 2:
            i1, i2 = rng.random_pair(lo, m.n_modules)
            search_pair(m, config, i1, i2, target, "module-means", L)
        elif allowed == 1:
            search_module(m, config, lo, target, "module-means", L)
    return config


def iteration_method(m, target, mean: str, L: float, iterations: int, rng: SplitMix64) -> list[int]:
    """The iteration method [2.2.1]: two-by-two, then ``iterations`` random pairs over all modules.

    Args:
        m: The manipulator.
        target: The target frame.
        mean: The frame estimate of undecided modules.
        L: The length weighting the angle.
        iterations: N_itr.
        rng: The generator.

    Returns:
        The configuration.
    """
    config = two_by_two(m, target, mean, L, rng)
    return iterate(m, config, 0, iterations, target, L, rng)
