"""Properties of ``dahm.solve`` that hold whatever the reference says (docs/algorithm.md §6, docs/api/index.md)."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import inspect
import itertools
import math
import sys
import time

import numpy as np
import pytest

import dahm
from conftest import (
    BASE_BLOCKED,
    BEYOND_REACH,
    CASE_SPACE,
    MEETS_ITSELF,
    PAPER_CASES,
    allow,
    field,
    interrupted_within,
    manipulator,
    normalised_error,
    paper_case,
    random_frame,
)
from dahm import reference as ref
from dahm.options import read_by

IK_METHODS = ("suthakorn", "two-by-two", "iteration")
STEPS = ("inverse-kinematics", "first-collision", "escaping", "reconfiguration")


def case_targets(case: str, count: int = 20, seed: int = 31):
    m_pair, g_pair = paper_case(case)
    frames, configs = dahm.real_targets(m_pair.rust, g_pair.rust, count, seed)
    return m_pair.rust, g_pair.rust, frames


def solution_fields(s):
    return (
        s.config.tolist(),
        s.end_frame.tolist(),
        s.error,
        s.collision_free,
        s.status,
        s.loops,
        s.method,
        [(t.step, t.m_col, t.m_pos, t.config.tolist()) for t in s.trace],
    )


# ------------------------------------------------------------------ determinism
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
@allow(MEETS_ITSELF)
def test_same_inputs_same_solution(case):
    m, g, frames = case_targets(case, 6)
    for k, target in enumerate(frames):
        for method in IK_METHODS + ("paper",):
            options = read_by(method, dict(seed=k, max_loops=200))
            a = dahm.solve(m, target, g, method=method, **options)
            b = dahm.solve(m, target, g, method=method, **options)
            assert solution_fields(a) == solution_fields(b)


def test_deterministic_across_threads():
    m, g, frames = case_targets("vgt-S", 8)
    m3, g3, frames3 = case_targets("rps-P", 8)
    jobs = [(m, g, f, k) for k, f in enumerate(frames)] + [(m3, g3, f, k) for k, f in enumerate(frames3)]

    def run(job):
        mm, gg, f, k = job
        return solution_fields(dahm.solve(mm, f, gg, seed=k, max_loops=300))

    serial = [run(job) for job in jobs]
    with concurrent.futures.ThreadPoolExecutor(max_workers=8) as pool:
        for _ in range(3):
            parallel = list(pool.map(run, jobs * 2))
            assert parallel == serial * 2


def test_different_seeds_give_different_draws():
    """The seed drives the two-by-two order: over many seeds answers differ."""
    m, g, frames = case_targets("vgt-P", 1)
    configs = {tuple(dahm.solve(m, frames[0], method="two-by-two", seed=s).config) for s in range(12)}
    assert len(configs) > 1
    # suthakorn draws nothing: the seed does not matter
    configs = {tuple(dahm.solve(m, frames[0], method="suthakorn", seed=s).config) for s in range(5)}
    assert len(configs) == 1


# ------------------------------------------------------- what a Solution reports
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
@allow(MEETS_ITSELF)
def test_solution_fields_are_consistent(case):
    m, g, frames = case_targets(case, 12)
    d = m.dim
    statuses = set()
    for k, target in enumerate(frames):
        for method in IK_METHODS + ("paper",):
            for L in (0.1, 0.4):
                s = dahm.solve(m, target, g, method=method, **read_by(method, dict(seed=k, L=L, max_loops=200)))
                assert s.method == method
                assert s.config.shape == (m.n_modules,)
                assert np.issubdtype(s.config.dtype, np.integer)
                assert all(0 <= j < n for j, n in zip(s.config, m.module_configs))
                assert s.end_frame.shape == (d + 1, d + 1)
                np.testing.assert_allclose(s.end_frame, m.forward(s.config), rtol=0, atol=1e-12)
                assert isinstance(s.error, float)
                assert abs(s.error - normalised_error(m, s.end_frame, target, L)) <= 1e-12
                assert abs(s.error - normalised_error(m, m.forward(s.config), target, L)) <= 1e-12
                assert s.collision_free == (g.first_collision(m, s.config) is None)
                assert s.status in (("ok", "no-escape", "loop-limit") if method == "paper" else ("ok", "collides"))
                assert (s.status == "ok") <= s.collision_free
                assert math.isfinite(s.online_seconds) and s.online_seconds >= 0
                np.testing.assert_array_equal(s.trace[-1].config, s.config)
                if s.status == "ok" and method == "paper":
                    assert s.collision_free
                    assert g.first_collision(m, s.config) is None
                if method == "paper":
                    statuses.add(s.status)
                    if s.status != "ok":
                        assert not s.collision_free
    assert "ok" in statuses


def test_error_uses_translations_over_l_min():
    """A manipulator with L_min != 1: the error divides translations by L_min only."""
    pair = manipulator("vgt7")
    m = pair.rust
    assert abs(m.l_min - 0.35) < 1e-12
    target = m.forward([3, 1, 4, 1, 5, 2, 6])
    target = target @ np.array(
        [[math.cos(0.2), -math.sin(0.2), 0.01], [math.sin(0.2), math.cos(0.2), -0.02], [0, 0, 1]]
    )
    for L in (0.0, 0.1, 1.0):
        s = dahm.solve(m, target, method="suthakorn", L=L)
        d = 2
        theta = ref.rotation_angle(s.end_frame[:d, :d].T @ target[:d, :d])
        t2 = float(np.sum((s.end_frame[:d, d] - target[:d, d]) ** 2))
        assert abs(s.error - math.sqrt(t2 / 0.35**2 + L * L * theta * theta)) <= 1e-12
        # not the plain D
        if t2 > 1e-8:
            assert abs(s.error - dahm.distance(s.end_frame, target, L=L)) > 1e-6


@pytest.mark.parametrize("dim", [2, 3])
def test_without_obstacles_paper_is_ok_in_one_loop(dim):
    m = dahm.Manipulator.vgt(20) if dim == 2 else dahm.Manipulator.rps(20)
    frames, _ = dahm.real_targets(m, None, 10, 4)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, seed=k)
        assert s.status == "ok"
        assert s.loops == 1
        assert s.collision_free
        assert [t.step for t in s.trace] == ["inverse-kinematics", "first-collision"]
        assert s.trace[1].m_col is None and s.trace[1].m_pos is None
        # the paper method's step A is the two-by-two method with the same draws
        two = dahm.solve(m, target, method="two-by-two", seed=k)
        np.testing.assert_array_equal(s.config, two.config)
    # an empty grid behaves as no grid
    g = dahm.ObstacleGrid.empty(dim, 80, 1.5)
    s = dahm.solve(m, frames[0], g, seed=3)
    assert s.status == "ok" and s.loops == 1 and s.collision_free


@pytest.mark.parametrize("method", IK_METHODS)
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
@allow(MEETS_ITSELF)
def test_ik_only_methods(case, method):
    m, g, frames = case_targets(case, 5)
    for k, target in enumerate(frames):
        for obstacles in (g, None):
            s = dahm.solve(m, target, obstacles, method=method, seed=k)
            assert s.status == ("ok" if s.collision_free else "collides")
            assert s.loops == 0
            assert len(s.trace) == 1
            step = s.trace[0]
            assert step.step == "inverse-kinematics"
            assert step.m_col is None and step.m_pos is None
            np.testing.assert_array_equal(step.config, s.config)
            if obstacles is None:
                assert s.collision_free
            else:
                assert s.collision_free == (g.first_collision(m, s.config) is None)
        # obstacles are ignored by the search itself
        a = dahm.solve(m, target, g, method=method, seed=k)
        b = dahm.solve(m, target, None, method=method, seed=k)
        np.testing.assert_array_equal(a.config, b.config)


def test_trace_items_read_by_key():
    m, g, frames = case_targets("vgt-S", 3)
    s = dahm.solve(m, frames[0], g, seed=0, max_loops=50)
    for t in s.trace:
        assert t["step"] == t.step
        assert t["m_col"] == t.m_col
        assert t["m_pos"] == t.m_pos
        np.testing.assert_array_equal(t["config"], t.config)
    with pytest.raises(KeyError):
        s.trace[0]["nope"]


# ------------------------------------------------------------ the paper trace
def check_paper_trace(m, g, s, max_loops, iterations=10):
    trace = s.trace
    assert trace[0].step == "inverse-kinematics"
    assert trace[0].m_col is None and trace[0].m_pos is None
    rest = trace[1:]
    # groups of (first-collision, escaping, reconfiguration), then a last first-collision
    assert len(rest) % 3 == 1
    groups = [rest[i : i + 3] for i in range(0, len(rest) - 1, 3)]
    last = rest[-1]
    assert last.step == "first-collision"
    assert s.loops == len(groups) + 1
    previous = None
    config = trace[0].config
    for fc, esc, rec in groups:
        assert (fc.step, esc.step, rec.step) == ("first-collision", "escaping", "reconfiguration")
        np.testing.assert_array_equal(fc.config, config)
        assert fc.m_col is not None and fc.m_pos is None
        assert fc.m_col == g.first_collision(m, fc.config)
        assert esc.m_col == fc.m_col == rec.m_col
        assert rec.m_pos is None
        assert 0 <= esc.m_pos < esc.m_col
        # [D.7]: the same first collision again steps the posterior module back
        if previous is not None and previous[0] == fc.m_col:
            assert esc.m_pos == previous[1] - 1
        else:
            assert esc.m_pos == fc.m_col - 1
        # escaping re-chooses only m_pos; reconfiguration only modules after m_col
        changed = np.flatnonzero(esc.config != fc.config)
        assert set(changed) <= {esc.m_pos}
        changed = np.flatnonzero(rec.config != esc.config)
        assert all(i > rec.m_col for i in changed)
        previous = (fc.m_col, esc.m_pos)
        config = rec.config
    np.testing.assert_array_equal(last.config, config)
    np.testing.assert_array_equal(s.config, last.config)
    assert last.m_pos is None
    assert last.m_col == g.first_collision(m, last.config)
    assert (last.m_col is None) == (s.status == "ok")
    if s.status == "loop-limit":
        assert s.loops == max_loops
    elif s.status == "no-escape":
        assert s.loops < max_loops
        # the next m_pos would be negative
        if previous is not None and previous[0] == last.m_col:
            assert previous[1] - 1 < 0
        else:
            assert last.m_col == 0
    else:
        assert s.loops <= max_loops
    assert s.collision_free == (s.status == "ok")


@pytest.mark.parametrize("case", sorted(PAPER_CASES))
@allow(MEETS_ITSELF)
def test_paper_trace_structure(case):
    m, g, frames = case_targets(case, 20)
    seen = set()
    for k, target in enumerate(frames):
        for max_loops in (60, 3):
            s = dahm.solve(m, target, g, seed=k, max_loops=max_loops)
            check_paper_trace(m, g, s, max_loops)
            seen.add(s.status)
            # step A of the paper method is the two-by-two method with the same seed
            two = dahm.solve(m, target, g, method="two-by-two", seed=k)
            np.testing.assert_array_equal(s.trace[0].config, two.config)
    assert "ok" in seen


@allow(CASE_SPACE)
def test_paper_trace_structure_other_manipulators():
    cases = [
        ("vgt7", ("s", 2, 40, 0.5)),
        ("vgt-dissimilar", ("s", 2, 80, 1.3)),
        ("rps-table", ("s", 3, 32, 0.35)),
        ("vgt-three6", ("p", 2, 40, 0.45)),
    ]
    statuses = set()
    for m_name, grid_key in cases:
        m, g = manipulator(m_name).rust, field(*grid_key).rust
        frames, _ = dahm.real_targets(m, g, 10, 12)
        for k, target in enumerate(frames):
            for weight, iterations in ((0.5, 10), (0.0, 0), (3.0, 2)):
                s = dahm.solve(m, target, g, seed=k, weight=weight, iterations=iterations, max_loops=80)
                check_paper_trace(m, g, s, 80)
                statuses.add(s.status)
    assert "ok" in statuses and len(statuses) > 1


def test_no_escape_when_the_base_module_collides():
    """An obstacle on the first module: m_col = 0, no posterior module, 'no-escape'."""
    m = dahm.Manipulator.vgt(6)
    occ = np.zeros((40, 40), dtype=bool)
    occ[19:21, 19:21] = True  # the cells around the base
    g = dahm.ObstacleGrid(occ, 0.5)
    target = m.forward([1, 2, 3, 4, 5, 6])
    with pytest.warns(dahm.DahmWarning, match=BASE_BLOCKED):
        s = dahm.solve(m, target, g)
    assert s.status == "no-escape"
    assert s.loops == 1
    assert not s.collision_free
    assert [t.step for t in s.trace] == ["inverse-kinematics", "first-collision"]
    assert s.trace[-1].m_col == 0
    r = ref.solve(ref.Manipulator.vgt(6), target, ref.ObstacleGrid(occ, 0.5))
    assert (r.status, r.loops) == (s.status, s.loops)


@allow(MEETS_ITSELF)
def test_max_loops_one():
    m, g, frames = case_targets("vgt-S", 20)
    for k, target in enumerate(frames):
        s = dahm.solve(m, target, g, seed=k, max_loops=1)
        assert s.loops == 1
        assert len(s.trace) == 2
        # the limit is checked before escaping: never "no-escape" with one loop
        assert s.status == ("ok" if s.trace[-1].m_col is None else "loop-limit")


# -------------------------------------------------------- quality claims [4.2]
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
@allow(MEETS_ITSELF)
def test_iteration_beats_suthakorn_on_real_targets(case):
    """The paper's claim: the iteration method is more accurate than Suthakorn's."""
    m, g, frames = case_targets(case, 20, seed=77)
    suth = [dahm.solve(m, t, method="suthakorn").error for t in frames]
    two = [dahm.solve(m, t, method="two-by-two", seed=k).error for k, t in enumerate(frames)]
    itr = [dahm.solve(m, t, method="iteration", seed=k).error for k, t in enumerate(frames)]
    assert np.mean(itr) < np.mean(suth)
    assert np.mean(two) < np.mean(suth)


@pytest.mark.parametrize("case", sorted(PAPER_CASES))
def test_iterations_never_worsen_the_two_by_two_answer(case):
    """Each iteration re-chooses a pair including its current configuration: D cannot rise
    by more than the tie tolerance."""
    m, g, frames = case_targets(case, 10, seed=78)
    for k, t in enumerate(frames):
        two = dahm.solve(m, t, method="two-by-two", seed=k).error
        prev = two
        for n in (1, 5, 20):
            e = dahm.solve(m, t, method="iteration", seed=k, iterations=n).error
            assert e <= two + 1e-9
        assert dahm.solve(m, t, method="iteration", seed=k, iterations=0).error == prev


# --------------------------------------------------------------- small manipulators
@pytest.mark.parametrize("builder", ["vgt", "rps"])
@allow(BEYOND_REACH)
def test_single_module_manipulator(builder):
    m = getattr(dahm.Manipulator, builder)(1)
    assert m.n_modules == 1 and m.n_configs == 8
    rng = np.random.default_rng(5)
    for k in range(10):
        target = random_frame(rng, m.dim, scale=0.05)
        best = min(range(8), key=lambda j: normalised_error(m, m.forward([j]), target))
        best_error = normalised_error(m, m.forward([best]), target)
        for method in IK_METHODS + ("paper",):
            s = dahm.solve(m, target, method=method, seed=k)
            assert s.config.shape == (1,)
            # searched alone: the global optimum (ties within 1e-12)
            assert s.error <= best_error + 1e-12
            assert s.status == "ok"
    # with obstacles: the single module either fits or there is no escape
    g = dahm.ObstacleGrid.p_field(m.dim, 40, 0.3 if builder == "vgt" else 0.39)
    for k in range(8):
        target = m.forward([k])
        s = dahm.solve(m, target, g, seed=k)
        assert s.status in ("ok", "no-escape")
        assert s.loops == 1
        assert s.collision_free == (g.first_collision(m, s.config) is None)
        assert (s.status == "ok") == s.collision_free


@allow(BEYOND_REACH)
def test_two_module_two_by_two_is_exhaustive():
    """With N = 2, two-by-two searches the single pair over all 64 configurations."""
    m = dahm.Manipulator.vgt(2)
    rng = np.random.default_rng(6)
    for k in range(10):
        target = random_frame(rng, 2, scale=0.1)
        errors = {c: normalised_error(m, m.forward(list(c)), target) for c in itertools.product(range(8), repeat=2)}
        s = dahm.solve(m, target, method="two-by-two", seed=k)
        assert s.error <= min(errors.values()) + 1e-12


def test_suthakorn_exhaustive_on_the_last_module():
    """Suthakorn decides module N-1 last with all others decided: that choice is optimal
    given the others."""
    m = dahm.Manipulator.rps(6)
    frames, _ = dahm.real_targets(m, None, 5, 2)
    for t in frames:
        s = dahm.solve(m, t, method="suthakorn")
        cfg = s.config.copy()
        errs = []
        for j in range(8):
            cfg[-1] = j
            errs.append(normalised_error(m, m.forward(cfg), t))
        assert s.error <= min(errs) + 1e-12


def test_target_given_as_nested_lists_and_other_dtypes():
    m = dahm.Manipulator.vgt(5)
    target = m.forward([1, 2, 3, 4, 5])
    a = dahm.solve(m, target, method="iteration")
    b = dahm.solve(m, target.tolist(), method="iteration")
    c = dahm.solve(m, tuple(map(tuple, target)), method="iteration")
    assert a.config.tolist() == b.config.tolist() == c.config.tolist()
    assert a.error == b.error == c.error


def test_solve_does_not_mutate_its_inputs():
    m, g, frames = case_targets("vgt-S", 2)
    target = frames[0].copy()
    saved = target.copy()
    occ_before = g.occupancy.copy()
    dahm.solve(m, target, g, max_loops=30)
    np.testing.assert_array_equal(target, saved)
    np.testing.assert_array_equal(g.occupancy, occ_before)
    lst = target.tolist()
    lst_saved = [row[:] for row in lst]
    dahm.solve(m, lst, g, max_loops=30)
    assert lst == lst_saved


# ---------------------------------------------------------------- multi-module (docs/algorithm.md §10)


@pytest.mark.parametrize("case", ["vgt-S", "rps-P"])
def test_multi_module_with_k2_is_the_paper_method(case):
    mp, gp = paper_case(case)
    m, grid = mp.rust, gp.rust
    frames, _ = dahm.real_targets(m, grid, 10, 17)
    for k, target in enumerate(frames):
        a = dahm.solve(m, target, grid, seed=k)
        b = dahm.solve(m, target, grid, method="multi-module", k=2, seed=k)
        assert np.array_equal(a.config, b.config) and (a.status, a.loops) == (b.status, b.loops)
        assert [s.step for s in a.trace] == [s.step for s in b.trace]


def test_multi_module_with_k_n_is_the_exact_obstacle_free_optimum():
    m = dahm.Manipulator.vgt(4)
    configs = np.array(list(itertools.product(range(8), repeat=4)), dtype=np.int64)
    frames, _ = dahm.real_targets(m, None, 5, 3)
    for seed, target in enumerate(frames):
        sol = dahm.solve(m, target, method="multi-module", k=4, seed=seed)
        d = dahm.evaluate(m, target, configs).distance
        assert sol.error == pytest.approx(d.min(), abs=1e-12)
        assert sol.error < 1e-9  # a real target is reachable exactly


def test_multi_module_checks_k():
    m = dahm.Manipulator.vgt(5)
    t = m.forward([0] * 5)
    for bad in (1, 6, -1):
        with pytest.raises(dahm.DahmError, match="k"):
            dahm.solve(m, t, method="multi-module", k=bad)


def test_pose_errors_and_reached():
    m = dahm.Manipulator.vgt(6)
    target = m.forward([1, 2, 3, 4, 5, 6])
    sol = dahm.solve(m, target, method="two-by-two", tol=(1e-3, 1e-3))
    end = sol.end_frame
    assert sol.position_error == pytest.approx(np.linalg.norm(end[:2, 2] - target[:2, 2]), abs=1e-15)
    angle = abs(np.arctan2(end[1, 0], end[0, 0]) - np.arctan2(target[1, 0], target[0, 0]))
    assert sol.angle_error == pytest.approx(min(angle, 2 * np.pi - angle), abs=1e-12)
    assert sol.reached == (sol.position_error <= 1e-3 and sol.angle_error <= 1e-3)
    assert dahm.solve(m, target).reached is None
    assert dahm.solve(m, target, trace=False).trace == ()
    with pytest.raises(dahm.DahmError, match="tol"):
        dahm.solve(m, target, tol=(1.0, float("nan")))


# ------------------------------ targets, real targets and evaluate
def test_hand_typed_target_is_projected_and_reported():
    m = dahm.Manipulator.vgt(6)
    typed = np.array([[0.866, -0.5, 0.1], [0.5, 0.866, 0.4], [0.0, 0.0, 1.0]])
    kept = typed.copy()
    sol = dahm.solve(m, typed)
    assert np.array_equal(typed, kept), "the argument is not modified"
    r = sol.target[:2, :2]
    assert np.abs(r.T @ r - np.eye(2)).max() < 1e-12
    assert np.allclose(sol.target, typed, atol=1e-3)
    assert sol.position_error == pytest.approx(np.linalg.norm(sol.end_frame[:2, 2] - sol.target[:2, 2]), abs=1e-15)
    assert sol.error == pytest.approx(np.hypot(sol.position_error / m.l_min, 0.1 * sol.angle_error), rel=1e-12)


def test_a_rigid_target_is_used_as_given():
    m = dahm.Manipulator.vgt(6)
    target = m.forward([1, 2, 3, 4, 5, 6])
    assert np.array_equal(dahm.solve(m, target).target, target)


def test_real_targets_give_up_when_nothing_is_free():
    m = dahm.Manipulator.vgt(4)
    grid = dahm.ObstacleGrid(np.ones((32, 32), dtype=bool), m.l_max)
    with pytest.raises(dahm.DahmError, match="real_targets.*no configuration that is collision-free"):
        dahm.real_targets(m, grid, 1, 0)


def test_real_targets_growth_is_bounded():
    # Only module 0's own cell row is free: every deeper module collides, so
    # unbounded backtracking would take 8^11 steps.
    m = dahm.Manipulator.vgt(12)
    occ = np.ones((32, 32), dtype=bool)
    occ[14:18, 14:18] = False
    grid = dahm.ObstacleGrid(occ, m.l_max)
    start = time.perf_counter()
    with pytest.raises(dahm.DahmError, match="real_targets"):
        dahm.real_targets(m, grid, 1, 0)
    assert time.perf_counter() - start < 60  # generous: the machine may be loaded


def test_evaluate_takes_obstacles_in_either_place():
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.p_field(2, 32, m.l_max)
    configs = np.array([[0] * 6, [7] * 6, [1, 2, 3, 4, 5, 6]], dtype=np.int64)
    target = m.forward([1, 2, 3, 4, 5, 6])
    d1, c1, _ = dahm.evaluate(m, target, configs, grid)
    d2, c2, _ = dahm.evaluate(m, target, grid, configs)
    assert np.array_equal(d1, d2) and np.array_equal(c1, c2)
    assert c1.max() > 0, "the P-field at n = 32 covers the base: penalties are not all 0"
    d3, c3, _ = dahm.evaluate(m, target, None, configs)
    assert np.array_equal(d1, d3) and not c3.any()


@pytest.mark.parametrize("bad", [1e308, 1e10, -1.0, math.inf])
def test_distance_and_evaluate_take_l_with_the_bound_of_a_solve(bad):
    # One check for all three: a half turn weighted by L = 1e308 was inf.
    m = dahm.Manipulator.vgt(4)
    half_turn = m.forward([0] * 4)
    half_turn[:2, :2] *= -1
    message = "L must be a length from 0 to 1e9|L must be a finite number"
    for call in (
        lambda: dahm.solve(m, half_turn, L=bad),
        lambda: dahm.distance(half_turn, np.eye(3), L=bad),
        lambda: dahm.evaluate(m, half_turn, np.zeros((1, 4), int), L=bad),
    ):
        with pytest.raises(dahm.DahmError, match=message):
            call()
    at_bound = dahm.distance(half_turn, m.forward([0] * 4), L=1e9)
    assert math.isfinite(at_bound) and at_bound == pytest.approx(math.pi * 1e9)


def test_multi_module_with_more_pending_modules_than_the_chain_says_which_k():
    two = dahm.Manipulator.vgt(2)
    with pytest.raises(dahm.DahmError, match=r"got 3 \(multi-module's default k = 3 needs at least 3 modules\)$"):
        dahm.solve(two, two.forward([1, 2]), method="multi-module")
    assert dahm.solve(two, two.forward([1, 2]), method="multi-module", k=2).status == "ok"
    four = dahm.Manipulator.vgt(4)
    with pytest.raises(dahm.DahmError, match=r"^k must be in 2..=4 \(the number of modules\), got 5$"):
        dahm.solve(four, four.forward([1] * 4), method="multi-module", k=5)


# -------------------------------------------------------- warnings
def test_a_grid_smaller_than_the_reach_warns():
    m = dahm.Manipulator.vgt(8)
    small = dahm.ObstacleGrid.empty(2, 32, 0.2)
    with pytest.warns(dahm.DahmWarning, match="does not contain the manipulator's reach"):
        sol = dahm.solve(m, m.forward([1] * 8), small)
    assert sol.warnings


def test_a_target_out_of_reach_warns():
    m = dahm.Manipulator.vgt(8)
    far = np.eye(3)
    far[:2, 2] = [5.0, 5.0]
    with pytest.warns(dahm.DahmWarning, match="beyond the manipulator's reach"):
        sol = dahm.solve(m, far)
    assert sol.status == "ok" and sol.error > 1


def test_an_obstacle_at_the_base_warns_and_answers_honestly():
    m = dahm.Manipulator.vgt(8)
    full = dahm.ObstacleGrid(np.ones((32, 32), dtype=bool), m.l_max)
    with pytest.warns(dahm.DahmWarning, match="module 0 collides"):
        sol = dahm.solve(m, m.forward([1] * 8), full)
    assert not sol.collision_free and sol.status != "ok"


def test_an_ordinary_problem_does_not_warn(recwarn):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 3, 1)
    for t in frames:
        assert dahm.solve(m, t, grid).warnings == ()
    assert not [w for w in recwarn if issubclass(w.category, dahm.DahmWarning)]


# ---------------------------------------------------------- Ctrl-C
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize(
    "long_call",
    [
        "dahm.solve(m, t, grid, seed=k, max_loops=10**9)",
        "dahm.real_targets(m, grid, 10**6, 1)",
    ],
)
def test_ctrl_c_stops_a_long_solve(long_call):
    setup = """
        import sys, numpy as np, dahm
        m = dahm.Manipulator.vgt(20)
        grid = dahm.ObstacleGrid.s_field()
        frames, _ = dahm.real_targets(m, grid, 40, 202)
        # A run that cycles: the paper method on a problem that hits the loop limit.
        for k, t in enumerate(frames):
            if dahm.solve(m, t, grid, seed=k, max_loops=300).status == "loop-limit":
                break
        else:
            sys.exit(3)
        """
    assert interrupted_within(setup, long_call) < 10


# ----------------------------------------------------------------- one options object
def test_the_options_defaults_are_the_cores():
    core = dahm._core.Options.defaults()
    python = {f.name: f.default for f in dataclasses.fields(dahm.Options)}
    # Every core option is an Options field of the same default (the core calls L `l`); "collision" goes with the
    # obstacles, not to the core.
    assert {("l" if name == "L" else name): value for name, value in python.items() if name != "collision"} == core
    assert python["collision"] == "grid" == dahm.options.COLLISIONS[0]
    assert dahm.Options() == dahm.Options(**python)
    assert (core["method"], core["mean"]) == ("paper", "module-means")
    assert dahm.METHODS[: len(dahm._core.METHODS)] == tuple(dahm._core.METHODS) and dahm.METHODS[-1] == "ga"
    assert dahm.options.MEANS == tuple(dahm._core.MEANS)
    # The core's own defaults give the answers of dahm.Options() (the Rust side of the agreement).
    m = dahm.Manipulator.vgt(8)
    grid = dahm.ObstacleGrid.p_field(n=40, half_size=m.l_max)
    target = dahm.real_targets(m, grid, 1, seed=4)[0][0]
    direct = m._core.solve(target, grid._core, dahm._core.Options(**core))
    assert dahm.Solution.from_core(direct, "paper") == dahm.solve(m, target, grid)


def test_solve_and_the_reference_take_the_options_with_their_defaults():
    fields = {f.name: f.default for f in dataclasses.fields(dahm.Options)}
    params = inspect.signature(dahm.solve).parameters
    # The problem, the options, then where the manipulator is now (for a goal chosen with the plan in
    # mind) and the threads of this one solve.
    assert list(params)[:3] == ["m", "target", "obstacles"] and list(params)[-2:] == ["start", "threads"]
    assert {name: p.default for name, p in list(params.items())[3:-2]} == fields
    assert list(fields) == list(params)[3:-2], "the fields are in solve's order"
    ref_params = inspect.signature(ref.solve).parameters
    assert {name: p.default for name, p in list(ref_params.items())[3:]} == {k: fields[k] for k in list(ref_params)[3:]}
    # The documentation (the Attributes section) states each default as it is.
    entries: dict[str, str] = {}
    for line in dahm.Options.__doc__.split("Attributes:\n", 1)[1].splitlines():
        if line.startswith(" " * 8) and not line.startswith(" " * 9):
            name, text = line.strip().split(": ", 1)
            entries[name] = text
        elif line.startswith(" " * 12):
            entries[name] += " " + line.strip()
    assert list(entries) == list(fields)
    # solve's docstring states refine's defaults for None as the core has them.
    budget = f"{dahm._core.DEFAULT_BUDGET:,}".replace(",", " ")
    assert f"``DEFAULT_BUDGET``, {budget})" in dahm.solve.__doc__
    assert f"``DEFAULT_RESTARTS``, {dahm._core.DEFAULT_RESTARTS})" in dahm.solve.__doc__
    for name, default in fields.items():
        assert entries[name].endswith(f"Default `{default!r}`."), (name, entries[name])


def test_options_are_checked_frozen_and_replaced():
    o = dahm.Options(method="refine", tol=[0.01, 0.1], L=1, budget=500)
    assert o.tol == (0.01, 0.1) and type(o.L) is float and o.budget == 500
    assert hash(o) == hash(dahm.Options(method="refine", tol=(0.01, 0.1), L=1.0, budget=500))
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.method = "paper"
    assert o.replace(seed=3).seed == 3 and o.seed == 0
    with pytest.raises(dahm.InvalidInputError, match="unknown method 'nope'"):
        o.replace(method="nope")
    with pytest.raises(TypeError):
        dahm.Options(sed=3)
    with pytest.raises(TypeError):
        dahm.Options("paper")  # keywords only
    with pytest.raises(dahm.InvalidInputError, match="collision"):
        dahm.Options(collision="close")
    # Options solve as their keywords.
    m = dahm.Manipulator.vgt(6)
    target = m.forward([1, 2, 3, 4, 5, 6])
    assert dahm.solve(m, target, **dataclasses.asdict(o)) == dahm.solve(
        m, target, method="refine", tol=(0.01, 0.1), L=1, budget=500
    )


def test_an_unknown_keyword_is_a_type_error():
    m = dahm.Manipulator.vgt(3)
    with pytest.raises(TypeError, match="unexpected keyword argument 'iteration'"):
        dahm.solve(m, np.eye(3), iteration=3)
    with pytest.raises(TypeError, match="unexpected keyword argument 'iteration'"):
        dahm.solve_batch(m, [np.eye(3)], iteration=3)
    with pytest.raises(TypeError, match="seeds="):
        dahm.solve_batch(m, [np.eye(3)], seed=3)


def test_refine_on_threads_gives_the_same_answer():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 3, seed=19)
    for k, target in enumerate(frames):
        one = dahm.solve(m, target, grid, method="refine", seed=k)
        assert dahm.solve(m, target, grid, method="refine", seed=k, threads=2) == one
        assert dahm.solve(m, target, grid, method="refine", seed=k, threads=None) == one
    with pytest.raises(dahm.InvalidInputError, match="threads"):
        dahm.solve(m, frames[0], grid, threads=0)
