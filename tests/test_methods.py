"""method="refine" (docs/algorithm.md §11): collision-free whenever it says
so, never worse than its paper start, deterministic, within its budget, honest
when it finds nothing, on every kind of manipulator."""

from __future__ import annotations

import itertools
import time
import warnings

import numpy as np
import pytest

import dahm
from conftest import (
    BASE_BLOCKED,
    BEYOND_REACH,
    CASE_SPACE,
    MEETS_ITSELF,
    NOT_REFINED,
    RPS_PAPER,
    RPS_SMALL_PLATE,
    VGT_MIXED,
    VGT_PAPER,
    VGT_THREE,
    allow,
    manipulator,
    module_pair,
    normalised_error,
    paper_case,
    random_frame,
    random_grid,
)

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


@allow(NOT_REFINED)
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
@allow(NOT_REFINED)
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
    with pytest.warns(dahm.DahmWarning) as caught:
        s = dahm.solve(m, target, g, method="refine", budget=20_000)
    said = [str(w.message) for w in caught]
    assert any(BASE_BLOCKED in x for x in said), said
    # The answer was never searched (nothing was free to search from): refine says so.
    assert any(x.startswith("refine's searches found no collision-free configuration") for x in said), said
    assert s.status == "collides"
    assert not s.collision_free
    assert g.first_collision(m, s.config) == 0
    assert s.evaluations <= 20_000


@pytest.mark.parametrize("name", ["vgt1", "rps1", "vgt2"])
@allow(BEYOND_REACH)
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
    assert "refine" in dahm.METHODS


# ----------------------------------- every method: honest statuses
@pytest.mark.parametrize("method", ["suthakorn", "two-by-two", "iteration", "ga"])
@allow(MEETS_ITSELF)
def test_a_colliding_answer_never_reads_as_success(method):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 12, 31)
    seen = set()
    for k, t in enumerate(frames):
        sol = dahm.solve(m, t, grid, method=method, seed=k)
        assert sol.status == ("ok" if sol.collision_free else "collides")
        seen.add(sol.status)
    assert "collides" in seen or method == "ga"


HOPELESS_METHODS = ["suthakorn", "two-by-two", "iteration", "paper", "multi-module", "refine", "ga"]


@pytest.mark.parametrize("method", HOPELESS_METHODS)
@pytest.mark.parametrize("problem", ["blocked", "base-in-obstacle", "far-target"])
def test_hopeless_problems_get_an_honest_answer_quickly(method, problem):
    m = dahm.Manipulator.vgt(20)
    n = 80
    if problem == "blocked":
        grid = dahm.ObstacleGrid(np.ones((n, n), dtype=bool), m.l_max)
        target = m.forward([3] * 20)
    elif problem == "base-in-obstacle":
        occ = np.zeros((n, n), dtype=bool)
        occ[38:42, 38:42] = True
        grid = dahm.ObstacleGrid(occ, m.l_max)
        target = m.forward([3] * 20)
    else:
        grid = dahm.ObstacleGrid.p_field()
        target = np.eye(3)
        target[:2, 2] = [50.0, 0.0]
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        sol = dahm.solve(m, target, grid, method=method, seed=1)
    assert time.perf_counter() - start < 10  # the goal is well under a second; the machine may be loaded
    assert (sol.status == "ok") == sol.collision_free
    if problem != "far-target":
        assert not sol.collision_free and sol.status != "ok"
    else:
        assert sol.error > 10


# -------------------------------------------------------------- ga
def test_ga_is_deterministic_and_consistent(vgt_s):
    m, grid, frames, _ = vgt_s
    a = dahm.solve(m, frames[1], grid, method="ga", seed=4)
    b = dahm.solve(m, frames[1], grid, method="ga", seed=4)
    assert np.array_equal(a.config, b.config) and a.error == b.error
    assert a.method == "ga" and a.status == ("ok" if a.collision_free else "collides") and a.loops == 0
    assert a.collision_free == (grid.first_collision(m, a.config) is None)
    assert np.allclose(a.end_frame, m.forward(a.config))
    assert a.error == pytest.approx(dahm.evaluate(m, frames[1], a.config[None])[0][0], abs=1e-15)


def test_ga_beats_random_configurations_without_obstacles():
    m = dahm.Manipulator.rps(10)
    frames, _ = dahm.real_targets(m, None, 6, seed=5)
    random = np.random.default_rng(0).integers(0, 8, size=(200, 10))
    for k, target in enumerate(frames):
        sol = dahm.solve(m, target, method="ga", seed=k)
        d = dahm.evaluate(m, target, random).distance
        assert sol.error < np.quantile(d, 0.01)


# ------------------------------ exhaustive (docs/algorithm.md §12)
TIE = 1e-12


def all_configs(m) -> np.ndarray:
    """Every configuration in scan order (module 0 most significant)."""
    return np.array(list(itertools.product(*(range(c) for c in m.module_configs))), dtype=np.int64)


def brute_force(m, target, grid, itself=True):
    """The first configuration in scan order within 1e-12 of the least D
    among those without collision (C* = 0, i.e. no first collision, and, with
    `itself`, no two modules that meet: exhaustive's default), or None."""
    configs = all_configs(m)
    d, cells, apart = dahm.evaluate(m, target, configs, grid)
    d, free = np.asarray(d), (np.asarray(cells) == 0) & (apart | (not itself))
    if not free.any():
        return None
    least = d[free].min()
    return configs[np.flatnonzero(free & (d <= least + TIE))[0]]


def chain(*specs):
    return dahm.Manipulator([module_pair(s).rust for s in specs])


SMALL = {
    "vgt3": chain(VGT_PAPER, VGT_PAPER, VGT_PAPER),
    "vgt4": chain(VGT_PAPER, VGT_PAPER, VGT_PAPER, VGT_PAPER),
    "vgt-multi-state": chain(VGT_THREE, VGT_MIXED, VGT_PAPER),
    "rps3": chain(RPS_PAPER, RPS_PAPER, RPS_PAPER),
    "rps-dissimilar": chain(RPS_PAPER, RPS_SMALL_PLATE, RPS_PAPER),
}


def targets(m, rng, count):
    """Real targets without obstacles, half of them moved off the workspace's
    points (so the optimum is not always 0)."""
    frames, _ = dahm.real_targets(m, None, count, int(rng.integers(2**32)))
    frames = np.array(frames)
    frames[::2, : m.dim, m.dim] += rng.normal(scale=0.2 * m.l_min / m.n_modules, size=(len(frames[::2]), m.dim))
    return frames


@pytest.mark.parametrize("name", sorted(SMALL))
@allow(CASE_SPACE, BEYOND_REACH, BASE_BLOCKED)
def test_exhaustive_equals_brute_force(name):
    m = SMALL[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    n = 16 if m.dim == 2 else 8
    grids = [None] + [random_grid(rng, m.dim, n, m.l_max, density).rust for density in (0.01, 0.03, 0.06, 0.12)]
    outcomes = {"ok": 0, "infeasible": 0}
    for grid in grids:
        for target in targets(m, rng, 12):
            want = brute_force(m, target, grid)
            sol = dahm.solve(m, target, grid, method="exhaustive")
            if want is None:
                assert sol.status == "infeasible" and not sol.collision_free
            else:
                assert sol.status == "ok" and sol.collision_free
                np.testing.assert_array_equal(sol.config, want)
                assert sol.error == pytest.approx(dahm.evaluate(m, target, want[None, :])[0][0], abs=0)
            assert sol.evaluations > 0
            outcomes[sol.status] += 1
    # The grids make both kinds of problem (the test would be vacuous otherwise).
    assert outcomes["ok"] >= 30 and outcomes["infeasible"] >= 1, outcomes


def test_no_method_beats_the_optimum():
    m = SMALL["vgt4"]
    grid = dahm.ObstacleGrid.p_field(dim=2, n=40, half_size=m.l_max)
    frames, _ = dahm.real_targets(m, grid, 10, 3)
    for k, t in enumerate(frames):
        best = dahm.solve(m, t, grid, method="exhaustive").error
        for method in ("paper", "multi-module", "suthakorn"):
            s = dahm.solve(m, t, grid, method=method, seed=k)
            if s.collision_free:
                assert s.error >= best - TIE


def test_infeasible_returns_the_optimum_without_obstacles():
    for m in (SMALL["vgt3"], SMALL["rps3"]):
        blocked = dahm.ObstacleGrid(np.ones((8,) * m.dim, dtype=bool), m.l_max)
        target = m.forward(np.ones(m.n_modules, dtype=np.int64))
        with pytest.warns(dahm.DahmWarning, match=BASE_BLOCKED):
            sol = dahm.solve(m, target, blocked, method="exhaustive")
        assert sol.status == "infeasible" and not sol.collision_free
        np.testing.assert_array_equal(sol.config, brute_force(m, target, None, itself=False))


def test_deterministic_and_independent_of_seed():
    m = manipulator("vgt7").rust
    grid = dahm.ObstacleGrid.s_field(dim=2, n=40, half_size=m.l_max)
    frames, _ = dahm.real_targets(m, grid, 3, 11)
    for t in frames:
        a = dahm.solve(m, t, grid, method="exhaustive", seed=0)
        b = dahm.solve(m, t, grid, method="exhaustive", seed=5)
        np.testing.assert_array_equal(a.config, b.config)
        assert (a.error, a.evaluations) == (b.error, b.evaluations)
        assert a.collision_free and a.error < 1e-9  # a real target is reached exactly


def test_size_limit_is_refused():
    m = dahm.Manipulator.vgt(9)  # 8^9 = 2^27 configurations > 2^24
    with pytest.raises(dahm.DahmError, match="MAX_CONFIGURATIONS"):
        dahm.solve(m, m.forward(np.zeros(9, dtype=np.int64)), None, method="exhaustive")
    at_limit = dahm.Manipulator.vgt(8)  # 8^8 = 2^24: accepted
    frames, configs = dahm.real_targets(at_limit, None, 1, 4)
    assert dahm.solve(at_limit, frames[0], None, method="exhaustive").error < 1e-9
