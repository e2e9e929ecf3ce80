"""The genetic-algorithm baseline of [2.3], [4.2] (docs/algorithm.md §7), NumPy-based.

The paper compares its method with MATLAB's ``ga`` run with population 20,
100 generations, elite count 2 and crossover fraction 0.8; the genes are the
configuration indices of the modules and the cost to minimise is

    F = D + W·C*                                  (eq. 2)

D the normalised distance from the end frame to the target [2.4], C* the
number of occupied cells covered by the union of all module areas, W the
weighting factor (0.5 in the paper). Without obstacles F = D. The paper does
not name its operators beyond these numbers, so this module uses MATLAB's
``ga`` defaults where they make sense for integer genes:

- Initial population: every gene drawn uniformly from the module's
  configurations 0 … J_i - 1.
- Fitness scaling: rank (MATLAB ``fitscalingrank``). The individuals are
  sorted by F (stable sort, so ties keep population order); the one of rank r
  (1 = best) gets the raw score 1/√r, scaled so that the scores add up to
  the number of parents needed.
- Selection: stochastic uniform (MATLAB ``selectionstochunif``). The scaled
  scores are laid end to end on a line; one uniform offset in [0, step)
  starts equally spaced pointers, step = total / parents; each pointer picks
  the individual whose segment it falls in. The parents are then shuffled
  (as MATLAB does) and used in order: the first pairs for crossover, the rest
  for mutation.
- Elites: the 2 individuals of least F pass unchanged.
- Crossover: scattered (MATLAB ``crossoverscattered``): of the other 18
  children, round(0.8·18) = 14 are crossover children, each gene taken from
  the first or the second parent by a fair coin.
- Mutation (the remaining 4 children; MATLAB's default Gaussian mutation does
  not fit integer genes): every gene of the parent copy is, with probability
  ``MUTATION_RATE`` (0.1, two genes per child on average for 20 modules),
  re-drawn uniformly among the module's OTHER configurations, so a mutated
  gene always changes.
- Stopping: exactly 100 generations after the initial population (2020
  evaluations of F). MATLAB's stall and tolerance criteria are not used.
- Answer: the individual of least F in the last population (with elitism it
  is the best ever seen); ties go to the first in population order.

Each generation is evaluated in ONE call to the core (``dahm.evaluate``), a
(20, N) integer batch. A numpy Generator seeded with ``seed``
(``np.random.default_rng(seed)``) drives every draw, so a seed names a run.
The GA is exempt from the cross-implementation identity of docs/algorithm.md §5 / §6.
"""

from __future__ import annotations

import time

import numpy as np

from .solution import Solution, TraceStep, pose_errors

POPULATION = 20
GENERATIONS = 100
ELITES = 2
CROSSOVER_FRACTION = 0.8
MUTATION_RATE = 0.1


def rank_scaling(fitness: np.ndarray, n_parents: int) -> np.ndarray:
    """MATLAB ``fitscalingrank``: expectation ∝ 1/√rank, summing to n_parents."""
    order = np.argsort(fitness, kind="stable")
    scores = np.empty(len(fitness))
    scores[order] = 1.0 / np.sqrt(np.arange(1, len(fitness) + 1))
    return scores * (n_parents / scores.sum())


def stochastic_uniform(expectation: np.ndarray, n_parents: int, rng: np.random.Generator) -> np.ndarray:
    """MATLAB ``selectionstochunif``: equally spaced pointers on the line of
    expectations, one uniform random offset. Returns parent indices."""
    edges = np.cumsum(expectation)
    step = edges[-1] / n_parents
    pointers = rng.uniform(0.0, step) + step * np.arange(n_parents)
    picks = np.searchsorted(edges, pointers, side="right")
    return np.minimum(picks, len(expectation) - 1)


def scattered_crossover(mothers: np.ndarray, fathers: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """MATLAB ``crossoverscattered``: each gene from either parent by a fair coin."""
    return np.where(rng.random(mothers.shape) < 0.5, mothers, fathers)


def uniform_mutation(parents: np.ndarray, radices: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
    """Each gene, with probability `rate`, re-drawn uniformly among the
    module's other configurations (a gene of a one-configuration module stays)."""
    children = parents.copy()
    hit = (rng.random(parents.shape) < rate) & (radices > 1)
    # A uniform draw among the J - 1 other values: draw in [0, J - 1), skip the current one.
    shift = np.floor(rng.random(parents.shape) * (radices - 1)).astype(np.int64)
    redrawn = shift + (shift >= parents)
    children[hit] = redrawn[hit]
    return children


def run(
    evaluate,
    radices,
    weight: float,
    rng: np.random.Generator,
    population: int = POPULATION,
    generations: int = GENERATIONS,
    elites: int = ELITES,
    crossover_fraction: float = CROSSOVER_FRACTION,
    mutation_rate: float = MUTATION_RATE,
):
    """The GA loop. `evaluate(batch) -> (D, C*)` for a (P, N) int64 batch.
    Returns (best configuration, its D, its C*)."""
    radices = np.asarray(radices, dtype=np.int64)
    n_kids = population - elites
    n_xover = int(round(crossover_fraction * n_kids))
    n_mutate = n_kids - n_xover
    n_parents = 2 * n_xover + n_mutate

    pop = np.floor(rng.random((population, len(radices))) * radices).astype(np.int64)
    d, c = evaluate(pop)
    fitness = d + weight * c
    for _ in range(generations):
        order = np.argsort(fitness, kind="stable")
        parents = stochastic_uniform(rank_scaling(fitness, n_parents), n_parents, rng)
        parents = parents[rng.permutation(n_parents)]
        xover = scattered_crossover(pop[parents[0 : 2 * n_xover : 2]], pop[parents[1 : 2 * n_xover : 2]], rng)
        mutants = uniform_mutation(pop[parents[2 * n_xover :]], radices, mutation_rate, rng)
        pop = np.concatenate([pop[order[:elites]], xover, mutants])
        d, c = evaluate(pop)
        fitness = d + weight * c
    best = int(np.argmin(fitness))
    return pop[best].copy(), float(d[best]), float(c[best])


def solve(m, target, obstacles=None, weight: float = 0.5, seed: int = 0, L: float = 0.1, tol=None) -> Solution:
    """The GA answer as a ``Solution`` (status "ok", or "collides" when the best
    individual collides; loops 0). Arguments are
    expected already checked by ``dahm.solve``, which dispatches here."""
    from .api import evaluate  # late: api imports this module

    rng = np.random.default_rng(seed)
    radices = np.array(m.module_configs, dtype=np.int64)
    use_cells = obstacles is not None

    def batch(configs):
        d, c = evaluate(m, target, configs, obstacles, L)
        return d, (c if use_cells else np.zeros_like(d))

    start = time.perf_counter()
    config, error, _ = run(batch, radices, weight, rng)
    end_frame = m.forward(config)
    collision_free = obstacles is None or obstacles.first_collision(m, config) is None
    seconds = time.perf_counter() - start
    position_error, angle_error = pose_errors(end_frame, target)
    reached = None if tol is None else bool(collision_free and position_error <= tol[0] and angle_error <= tol[1])
    return Solution(
        config=config,
        end_frame=end_frame,
        error=error,
        collision_free=bool(collision_free),
        status="ok" if collision_free else "collides",
        loops=0,
        online_seconds=seconds,
        trace=[TraceStep("inverse-kinematics", None, None, config.copy())],
        method="ga",
        position_error=position_error,
        angle_error=angle_error,
        reached=reached,
        evaluations=POPULATION * (GENERATIONS + 1),
        target=target,
    )
