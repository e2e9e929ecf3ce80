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

This module is the optimiser alone, in NumPy: `run` takes the cost as a
function of a (P, N) batch of genes and returns the best genes. `dahm.solve`
(python/dahm/api.py) evaluates each generation in ONE call to the core, a
(20, N) integer batch, and measures the answer as it measures every other
method's. A numpy Generator seeded with ``seed`` (``np.random.default_rng(seed)``)
drives every draw, so a seed names a run. The GA is exempt from the
cross-implementation identity of docs/algorithm.md §5 / §6.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

POPULATION = 20
GENERATIONS = 100
ELITES = 2
CROSSOVER_FRACTION = 0.8
MUTATION_RATE = 0.1
#: Evaluations of F in one run: the initial population and one per generation.
EVALUATIONS = POPULATION * (GENERATIONS + 1)

#: The cost parts of a (P, N) int64 batch of genes: (D, C*), two float arrays of length P.
Evaluate = Callable[[npt.NDArray[np.int64]], tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]


def rank_scaling(fitness: np.ndarray, n_parents: int) -> np.ndarray:
    """MATLAB ``fitscalingrank``: expectation ∝ 1/√rank, summing to n_parents.

    Args:
        fitness: F of each individual (less is better).
        n_parents: The number of parents to select.

    Returns:
        Each individual's expectation.
    """
    order = np.argsort(fitness, kind="stable")
    scores = np.empty(len(fitness))
    scores[order] = 1.0 / np.sqrt(np.arange(1, len(fitness) + 1))
    return scores * (n_parents / scores.sum())


def stochastic_uniform(expectation: np.ndarray, n_parents: int, rng: np.random.Generator) -> np.ndarray:
    """MATLAB ``selectionstochunif``: equally spaced pointers on the line of
    expectations, one uniform random offset.

    Args:
        expectation: Each individual's expectation (`rank_scaling`).
        n_parents: The number of parents.
        rng: The generator.

    Returns:
        The parents' indices.
    """
    edges = np.cumsum(expectation)
    step = edges[-1] / n_parents
    pointers = rng.uniform(0.0, step) + step * np.arange(n_parents)
    picks = np.searchsorted(edges, pointers, side="right")
    return np.minimum(picks, len(expectation) - 1)


def scattered_crossover(mothers: np.ndarray, fathers: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """MATLAB ``crossoverscattered``: each gene from either parent by a fair coin.

    Args:
        mothers: (P, N) genes.
        fathers: (P, N) genes.
        rng: The generator.

    Returns:
        The (P, N) children.
    """
    return np.where(rng.random(mothers.shape) < 0.5, mothers, fathers)


def uniform_mutation(parents: np.ndarray, radices: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
    """Each gene, with probability `rate`, re-drawn uniformly among the
    module's other configurations (a gene of a one-configuration module stays).

    Args:
        parents: (P, N) genes.
        radices: J_i of each gene.
        rate: The probability that a gene is re-drawn.
        rng: The generator.

    Returns:
        The (P, N) mutants (new arrays).
    """
    children = parents.copy()
    hit = (rng.random(parents.shape) < rate) & (radices > 1)
    # A uniform draw among the J - 1 other values: draw in [0, J - 1), skip the current one.
    shift = np.floor(rng.random(parents.shape) * (radices - 1)).astype(np.int64)
    redrawn = shift + (shift >= parents)
    children[hit] = redrawn[hit]
    return children


def run(
    evaluate: Evaluate,
    radices: npt.ArrayLike,
    weight: float,
    rng: np.random.Generator,
    population: int = POPULATION,
    generations: int = GENERATIONS,
    elites: int = ELITES,
    crossover_fraction: float = CROSSOVER_FRACTION,
    mutation_rate: float = MUTATION_RATE,
) -> npt.NDArray[np.int64]:
    """The GA loop: minimises F = D + weight·C* over integer genes.

    Args:
        evaluate: ``evaluate(batch) -> (D, C*)`` for a (P, N) int64 batch of genes.
        radices: J_i, the number of values of each gene (the module's configurations).
        weight: W, the price of a collision.
        rng: The generator that drives every draw.
        population: Individuals per generation.
        generations: Generations after the initial population.
        elites: Individuals of least F passed on unchanged.
        crossover_fraction: The share of the other children made by crossover.
        mutation_rate: The probability that a mutant's gene is re-drawn.

    Returns:
        The genes of least F in the last population (a new (N,) int64 array;
        ties go to the first in population order).
    """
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
    genes: npt.NDArray[np.int64] = pop[best].copy()
    return genes
