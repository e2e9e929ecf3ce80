"""The chain against itself (docs/algorithm.md §16): which pairs meet, the
option's default per method, what answers report, and the Python surface
(first_collision's contact, evaluate's verdict, batches, self_gap)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dahm
from conftest import MEETS_ITSELF, allow
from dahm.options import SELF_COLLISION_METHODS, read_by


def folded(m: dahm.Manipulator, rng: np.random.Generator) -> np.ndarray:
    """A configuration of runs of equal configurations: runs of a turning one fold the chain."""
    config: list[int] = []
    while len(config) < m.n_modules:
        config += [int(rng.integers(8))] * int(rng.integers(1, 12))
    return np.array(config[: m.n_modules])


@pytest.fixture(scope="module")
def meeting():
    """A 30-module VGT and folded configurations of it, some that meet themselves and some that do not."""
    m = dahm.Manipulator.vgt(30)
    rng = np.random.default_rng(4)
    configs = np.array([folded(m, rng) for _ in range(300)])
    return m, configs


def test_the_default_is_on_beyond_the_paper():
    assert set(SELF_COLLISION_METHODS) == {"multi-module", "refine", "exhaustive", "ga"}
    for method in dahm.METHODS:
        assert dahm.Options(method=method).avoids_itself == (method in SELF_COLLISION_METHODS)
        assert dahm.Options(method=method, self_collision=True).avoids_itself
        assert not dahm.Options(method=method, self_collision=False).avoids_itself
    with pytest.raises(dahm.InvalidInputError, match="self_collision"):
        dahm.Options(self_collision=1)


@allow(MEETS_ITSELF)
def test_the_paper_method_keeps_the_papers_answers():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 20, seed=31)
    for k, target in enumerate(frames):
        for method in ("paper", "two-by-two"):
            default = dahm.solve(m, target, grid, method=method, seed=k)
            off = dahm.solve(m, target, grid, method=method, seed=k, self_collision=False)
            assert default == off


def test_answers_that_avoid_themselves_never_meet_themselves():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 12, seed=5)
    for k, target in enumerate(frames):
        for method in ("refine", "multi-module", "ga"):
            s = dahm.solve(m, target, grid, method=method, **read_by(method, dict(seed=k, max_loops=100)))
            assert s.self_collision_free == (dahm.first_collision(m, s.config, self_collision=True) is None)
            if s.status == "ok":
                assert s.collision_free and s.self_collision_free, (method, k)


def test_an_answer_that_meets_itself_says_so(meeting):
    m, configs = meeting
    apart = dahm.evaluate(m, np.eye(3), configs).self_collision_free
    assert 20 < int(apart.sum()) < 280, "the folded chains should both meet and miss themselves"
    for config, free in zip(configs, apart):
        contact = dahm.first_collision(m, config)
        assert (contact is None) == free
        if contact is not None:
            assert not contact.obstacle and contact.other is not None
            assert contact.module - contact.other >= m.self_gap
            # Off, the obstacles alone decide (there are none).
            assert dahm.first_collision(m, config, self_collision=False) is None


def snake(n: int) -> dahm.Manipulator:
    """A planar snake: a link of 0.05 turning by one of five angles, its body the segment it spans."""
    frames, corners = [], []
    for q in (-1.6, -0.8, 0.0, 0.8, 1.6):
        tip = np.array([-0.05 * np.sin(q), 0.05 * np.cos(q)])
        frames.append(np.array([[np.cos(q), -np.sin(q), tip[0]], [np.sin(q), np.cos(q), tip[1]], [0, 0, 1]]))
        corners.append(np.array([[0.0, 0.0], tip]))
    return dahm.Manipulator([dahm.Module.from_table(np.array(frames), corners)] * n)


def test_a_solve_that_lets_the_chain_meet_itself_warns():
    m = snake(6)
    curled = np.array([0, 4, 4, 4, 4, 4])  # turning by 1.6 rad five times: the tip comes back over the base
    assert dahm.first_collision(m, curled) is not None
    target = m.forward(curled)
    with pytest.warns(dahm.DahmWarning, match="meets itself: modules"):
        s = dahm.solve(m, target, method="exhaustive", self_collision=False)
    assert s.error < 1e-12 and not s.self_collision_free and s.status == "ok"
    avoided = dahm.solve(m, target, method="exhaustive")
    assert avoided.self_collision_free and avoided.status == "ok" and avoided.error > s.error


def test_the_penalty_counts_pairs_that_meet(meeting):
    m, configs = meeting
    plain = dahm.evaluate(m, np.eye(3), configs)
    counted = dahm.evaluate(m, np.eye(3), configs, self_collision=True)
    assert np.array_equal(plain.distance, counted.distance)
    assert np.array_equal(counted.penalty == 0, counted.self_collision_free)
    assert np.all(plain.penalty == 0)
    pairs = np.array([len(m._core.self_collisions(c)) for c in configs])
    assert np.array_equal(counted.penalty, pairs)
    # With obstacles the two add up.
    grid = dahm.ObstacleGrid.p_field(n=80, half_size=m.reach)
    cells = dahm.evaluate(m, np.eye(3), configs, grid).penalty
    both = dahm.evaluate(m, np.eye(3), configs, grid, self_collision=True).penalty
    assert np.array_equal(both, cells + pairs) and np.any(cells > 0)


def test_a_larger_gap_tests_fewer_pairs(meeting):
    m, configs = meeting
    # A VGT chain folds back onto itself over 8 modules or more: a gap of 10 ignores the tightest folds.
    wide = dahm.Manipulator(m.modules, self_gap=10)
    assert wide.self_gap == 10 and pickle.loads(pickle.dumps(wide)).self_gap == 10
    narrow_free = dahm.evaluate(m, np.eye(3), configs).self_collision_free
    wide_free = dahm.evaluate(wide, np.eye(3), configs).self_collision_free
    assert np.all(wide_free >= narrow_free) and np.any(wide_free > narrow_free)
    with pytest.raises(dahm.InvalidInputError, match="self_gap"):
        dahm.Manipulator(m.modules, self_gap=1)


def test_batches_report_it_as_single_solves_do():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 6, seed=8)
    for method, budget in (("paper", None), ("refine", 20_000)):
        batch = dahm.solve_batch(m, frames, grid, method=method, budget=budget)
        for i, target in enumerate(frames):
            single = dahm.solve(m, target, grid, method=method, seed=i, trace=False, budget=budget)
            assert batch.self_collision_free[i] == single.self_collision_free
            assert batch[i] == single
