"""Switching (docs/algorithm.md §17): transitions, plans between
configurations, their proofs, their dense re-checks, exact mode and the
errors."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dahm
from dahm.plan import check_plan, components


def walk(m, g, start, steps, seed):
    """A goal a walk of free switches (one cell of clearance) from `start`, or None."""
    rng = np.random.default_rng(seed)
    config, made = start.copy(), 0
    for _ in range(200 * steps):
        i, j = int(rng.integers(m.n_modules)), int(rng.integers(8))
        goal = config.copy()
        goal[i] = j
        if j == config[i] or dahm.first_collision(m, goal, g) is not None:
            continue
        p = dahm.plan(m, config, goal, g, limit=2)
        if p.status == "ok" and p.clearances[0] >= g.cell_size:
            config, made = goal, made + 1
            if made == steps:
                return config
    return None


@pytest.fixture(scope="module")
def pairs():
    """Connected pairs of the paper's VGT in the P-field."""
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.p_field()
    _, configs = dahm.real_targets(m, g, 30, seed=12)
    found = []
    for k, start in enumerate(configs):
        if dahm.first_collision(m, start, g) is None:
            goal = walk(m, g, start, 12, k)
            if goal is not None and np.any(goal != start):
                found.append((start, goal))
        if len(found) == 4:
            break
    assert len(found) == 4
    return m, g, found


def test_transitions_end_at_the_configurations():
    for mod in (dahm.Module.vgt(), dahm.Module.rps()):
        for a, b in ((0, 7), (3, 5), (6, 1)):
            for s, j in ((0.0, a), (1.0, b)):
                frame, corners = mod.transition(a, b, s)
                assert np.array_equal(frame, mod.frames[j]) and np.array_equal(corners, mod.corners[j])
            mid, _ = mod.transition(a, b, 0.5)
            assert not np.array_equal(mid, mod.frames[a])
    with pytest.raises(dahm.InvalidInputError):
        dahm.Module.vgt().transition(0, 8, 0.5)
    with pytest.raises(dahm.InvalidInputError):
        dahm.Module.vgt().transition(0, 1, 1.5)


def test_connected_pairs_are_planned(pairs):
    m, g, found = pairs
    for start, goal in found:
        p = dahm.plan(m, start, goal, g)
        assert p.status == "ok" and p.collision_free and p.proven is None
        assert np.array_equal(p.configs[0], start) and np.array_equal(p.configs[-1], goal)
        for k, step in enumerate(p.switches):
            after = p.configs[k].copy()
            for i, a, b in step:
                assert p.configs[k][i] == a
                after[i] = b
            assert np.array_equal(after, p.configs[k + 1])
        assert p.n_switches >= int(np.sum(start != goal)) and len(p.clearances) == p.n_steps
        assert check_plan(m, p, g) is None
        assert dahm.plan(m, start, goal, g) == p  # deterministic
        p3 = dahm.plan(m, start, goal, g, parallel=3)
        assert p3.n_steps <= p.n_steps and max(len(s) for s in p3.switches) <= 3
        assert check_plan(m, p3, g) is None
        assert pickle.loads(pickle.dumps(p3)) == p3


def test_empty_plans_and_colliding_ends():
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    _, configs = dahm.real_targets(m, g, 1, seed=2)
    p = dahm.plan(m, configs[0], configs[0], g, self_collision=False)
    assert (p.status, p.n_steps, p.strategy) == ("ok", 0, "empty")
    blocked = np.zeros(20, dtype=np.int64)  # straight up, through the fence
    assert dahm.first_collision(m, blocked, g) is not None
    with pytest.raises(dahm.InvalidInputError, match="the start configuration collides"):
        dahm.plan(m, blocked, configs[0], g)
    with pytest.raises(dahm.InvalidInputError, match="goal"):
        dahm.plan(m, configs[0], configs[0][:5], g)
    with pytest.raises(dahm.InvalidInputError, match="parallel"):
        dahm.plan(m, configs[0], configs[0], g, parallel=0)


def test_no_plan_is_proven_across_components_and_undecided_at_the_limit():
    m = dahm.Manipulator.vgt(4)
    g = dahm.ObstacleGrid.s_field(n=40, half_size=1.4 * m.reach)
    labels = components(m, g)
    free = np.flatnonzero(labels >= 0)
    apart = [(a, b) for a in free[::7] for b in free[::11] if labels[a] != labels[b]]
    assert apart, "the field should separate some configurations"
    a, b = apart[0]
    ca, cb = (np.array(np.unravel_index(x, m.module_configs)) for x in (a, b))
    p = dahm.plan(m, ca, cb, g, limit=10**7)
    assert (p.status, p.proven, p.n_steps) == ("no-plan", True, 0) and not p.collision_free
    same = [(x, y) for x in free[::5] for y in free[::3] if x != y and labels[x] == labels[y]]
    x, y = same[0]
    cx, cy = (np.array(np.unravel_index(v, m.module_configs)) for v in (x, y))
    assert dahm.plan(m, cx, cy, g, limit=10**7).status == "ok"
    limited = dahm.plan(m, ca, cb, g, limit=3)
    assert (limited.status, limited.proven) == ("no-plan", False) and limited.checks <= 3


def test_plans_among_shapes_in_exact_mode():
    m = dahm.Manipulator.vgt(12)
    obs = dahm.Obstacles([dahm.Box([0.05, 0.05], pose=np.array([[1, 0, 0.3], [0, 1, 0.5], [0, 0, 1.0]]))], n=40)
    start = np.zeros(12, dtype=np.int64)
    goal = start.copy()
    goal[-3:] = [3, 5, 6]
    for collision in ("grid", "exact"):
        p = dahm.plan(m, start, goal, obs, collision=collision)
        assert p.status == "ok"
        assert check_plan(m, p, obs, collision=collision) is None


def test_a_proof_at_the_default_margin_is_tried_again_finer():
    """Near the S-field's fence the default margin (a quarter cell) can wall a
    configuration in; a plan is then looked for with finer margins (and
    the same margin given proves nothing, adversarial run 7, G7)."""
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    start = np.array([4, 7, 7, 1, 2, 1, 5, 3, 4, 1, 3, 1, 5, 1, 4, 0, 3, 3, 2, 0])
    goal = start.copy()
    goal[17:19] = [0, 3]
    coarse = dahm.plan(m, start, goal, g, margin=g.cell_size / 4)
    assert (coarse.status, coarse.proven, coarse.margin) == ("no-plan", False, g.cell_size / 4)
    p = dahm.plan(m, start, goal, g)
    assert p.status == "ok" and p.margin < g.cell_size / 4
    assert check_plan(m, p, g) is None
