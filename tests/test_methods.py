"""method="refine" (docs/algorithm.md §11): collision-free whenever it says
so, never worse than its paper start, deterministic, within its budget, honest
when it finds nothing, on every kind of manipulator."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import dahm
from conftest import manipulator, normalised_error, paper_case, random_frame

PAPER_CASES = ("vgt-P", "vgt-S", "rps-P", "rps-S")
BUDGET = 60_000  # smaller than the default: these tests check behaviour, not accuracy


@pytest.mark.parametrize("case", PAPER_CASES)
def test_ok_answers_are_collision_free_and_never_worse_than_the_paper_start(case):
    m_pair, g_pair = paper_case(case)
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 6, 4242)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, g, method="refine", seed=k, budget=BUDGET)
        assert s.status == "ok"
        assert s.collision_free and g.first_collision(m, s.config) is None
        assert s.evaluations <= BUDGET
        assert s.error == pytest.approx(normalised_error(m, s.end_frame, target), abs=1e-12)
        paper = dahm.solve(m, target, g, method="paper", seed=k)
        # The first start is this paper run whenever it needed no more loops
        # than refine allowed it (then refine reports the same loop count).
        if paper.collision_free and paper.loops == s.loops:
            assert s.error <= paper.error + 1e-12


def test_deterministic_for_a_seed_and_budget():
    m_pair, g_pair = paper_case("rps-S")
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 3, 5)
    for k, target in enumerate(frames):
        a = dahm.solve(m, target, g, method="refine", seed=k, budget=20_000)
        b = dahm.solve(m, target, g, method="refine", seed=k, budget=20_000)
        assert a.config.tolist() == b.config.tolist()
        assert (a.error, a.evaluations, a.status) == (b.error, b.evaluations, b.status)


@pytest.mark.parametrize("budget", [1, 10, 700, 5_000, 33_333])
def test_never_exceeds_the_budget(budget):
    m_pair, g_pair = paper_case("vgt-S")
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 4, 8)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, g, method="refine", seed=k, budget=budget)
        assert s.evaluations <= budget
        assert s.collision_free == (g.first_collision(m, s.config) is None)
        assert s.status == ("ok" if s.collision_free else "collides")


def test_a_larger_budget_is_more_accurate_on_average():
    m_pair, g_pair = paper_case("vgt-P")
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 8, 19)
    small = [dahm.solve(m, t, g, method="refine", seed=k, budget=3_000).error for k, t in enumerate(frames)]
    large = [dahm.solve(m, t, g, method="refine", seed=k, budget=150_000).error for k, t in enumerate(frames)]
    assert np.mean(large) < np.mean(small)


def test_honest_status_when_the_base_module_collides():
    """Every configuration collides: no collision-free answer exists."""
    m = dahm.Manipulator.vgt(6)
    occ = np.zeros((40, 40), dtype=bool)
    occ[19:21, 19:21] = True  # the cells around the base
    g = dahm.ObstacleGrid(occ, 0.5)
    target = m.forward([1, 2, 3, 4, 5, 6])
    s = dahm.solve(m, target, g, method="refine", budget=20_000)
    assert s.status == "collides"
    assert not s.collision_free
    assert g.first_collision(m, s.config) == 0
    assert s.evaluations <= 20_000


@pytest.mark.parametrize("name", ["vgt1", "rps1", "vgt2"])
def test_small_manipulators_get_the_exact_optimum(name):
    """With N modules in the tail table, refine's first query is exhaustive."""
    m = manipulator(name).rust
    g = dahm.ObstacleGrid.p_field(m.dim, 40, 0.3 if m.dim == 2 else 0.39)
    rng = np.random.default_rng(3)
    configs = list(itertools.product(*(range(c) for c in m.module_configs)))
    free = [c for c in configs if g.first_collision(m, list(c)) is None]
    for k in range(6):
        target = random_frame(rng, m.dim, scale=0.05 * m.n_modules)
        best = min(normalised_error(m, m.forward(list(c)), target) for c in free)
        s = dahm.solve(m, target, g, method="refine", seed=k)
        assert s.status == "ok" and s.collision_free
        assert s.error <= best + 1e-12
        unconstrained = min(normalised_error(m, m.forward(list(c)), target) for c in configs)
        assert dahm.solve(m, target, method="refine", seed=k).error <= unconstrained + 1e-12


def test_three_modules():
    m = dahm.Manipulator.vgt(3)
    g = dahm.ObstacleGrid.s_field(2, 32, 0.25)
    frames, _ = dahm.real_targets(m, g, 5, 2)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, g, method="refine", seed=k)
        assert s.status == "ok" and s.collision_free
        assert s.error < 1e-9  # the target's own configuration is in the table


@pytest.mark.parametrize(
    "name, field",
    [
        ("vgt11", "p_field"),
        ("rps11", "s_field"),
        ("vgt-dissimilar", "s_field"),
        ("rps-dissimilar", "p_field"),
        ("vgt-three12", "p_field"),
        ("rps-three12", "s_field"),
        ("vgt-table", "p_field"),
        ("rps-table", "s_field"),
    ],
)
def test_odd_dissimilar_and_multi_state_manipulators(name, field):
    m = manipulator(name).rust
    # A case space twice the reach: the paper's fields with room for the base.
    g = getattr(dahm.ObstacleGrid, field)(m.dim, 80, 2 * m.l_max)
    frames, _ = dahm.real_targets(m, g, 4, 13)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, g, method="refine", seed=k, budget=BUDGET)
        assert s.status == "ok"
        assert s.collision_free and g.first_collision(m, s.config) is None
        assert s.evaluations <= BUDGET
        paper = dahm.solve(m, target, g, method="paper", seed=k)
        if paper.collision_free and paper.loops == s.loops:
            assert s.error <= paper.error + 1e-12


def test_without_obstacles():
    m = manipulator("rps20").rust
    frames, _ = dahm.real_targets(m, None, 3, 4)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, method="refine", seed=k, budget=BUDGET)
        iteration = dahm.solve(m, target, method="iteration", seed=k)
        assert s.status == "ok" and s.collision_free
        assert s.error <= iteration.error + 1e-12


def test_tolerance_stops_early():
    m_pair, g_pair = paper_case("vgt-P")
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 4, 23)
    for k, target in enumerate(frames):
        full = dahm.solve(m, target, g, method="refine", seed=k)
        s = dahm.solve(m, target, g, method="refine", seed=k, tol=(0.02, 0.2))
        assert s.reached and s.collision_free
        assert s.position_error <= 0.02 and s.angle_error <= 0.2
        assert s.evaluations <= full.evaluations


def test_much_more_accurate_than_the_paper_method():
    m_pair, g_pair = paper_case("vgt-S")
    m, g = m_pair.rust, g_pair.rust
    frames, _ = dahm.real_targets(m, g, 10, 61)
    refine = [dahm.solve(m, t, g, method="refine", seed=k) for k, t in enumerate(frames)]
    paper = [dahm.solve(m, t, g, method="paper", seed=k) for k, t in enumerate(frames)]
    assert all(s.collision_free for s in refine)
    assert np.mean([s.error for s in refine]) < 0.2 * np.mean([s.error for s in paper])


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(budget=0), "budget"),
        (dict(budget=-5), "budget"),
        (dict(budget=1.5), "budget"),
        (dict(budget=True), "budget"),
        (dict(restarts=0), "restarts"),
        (dict(restarts="2"), "restarts"),
    ],
)
def test_bad_options_name_the_argument(kw, name):
    m = dahm.Manipulator.vgt(4)
    with pytest.raises(dahm.DahmError, match=name):
        dahm.solve(m, m.forward([0, 1, 2, 3]), method="refine", **kw)


def test_refine_is_listed():
    assert "refine" in dahm.api.METHODS
