"""``dahm.solve`` against ``dahm.reference.solve``: the same configuration, status,
loops and trace, to the last index (docs/algorithm.md §5, §6, §8).

The reference costs ~9 ms per loop in 2D, so the S-field problems (which may cycle
to the loop limit) run with max_loops=40 and the P-field ones with max_loops=100;
the loop-limit status must then agree as well.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import dahm
from conftest import (
    BEYOND_REACH,
    CASE_SPACE,
    MEETS_ITSELF,
    PAPER_CASES,
    allow,
    assert_same_solution,
    field,
    manipulator,
    paper_case,
)
from dahm import reference as ref
from dahm.options import read_by

N_PROBLEMS = 20


def max_loops_for(kind: str) -> int:
    return 40 if kind == "s" else 100


@functools.cache
def targets(m_name: str, grid_key, count: int, seed: int):
    """Real targets from the Rust implementation (checked against the reference below)."""
    m = manipulator(m_name).rust
    g = None if grid_key is None else field(*grid_key).rust
    return dahm.real_targets(m, g, count, seed)


def solve_both(m_pair, target, g_pair=None, **kw):
    a = dahm.solve(m_pair.rust, target, None if g_pair is None else g_pair.rust, **kw)
    b = ref.solve(m_pair.ref, target, None if g_pair is None else g_pair.ref, **kw)
    return a, b


# ------------------------------------------------------------------ real targets
REAL_TARGET_CASES = {
    "vgt-P": ("vgt20", ("p", 2)),
    "vgt-S": ("vgt20", ("s", 2)),
    "rps-P": ("rps20", ("p", 3)),
    "rps-S": ("rps20", ("s", 3)),
    "vgt-free": ("vgt20", None),
    "rps-free": ("rps20", None),
    "vgt7-S": ("vgt7", ("s", 2, 40, 0.5)),
    "rps11-S": ("rps11", ("s", 3, 44, 0.8)),
    "vgt-dissimilar-S": ("vgt-dissimilar", ("s", 2, 80, 1.3)),
    "rps-dissimilar-S": ("rps-dissimilar", ("s", 3, 40, 0.7)),
    "vgt-three-P": ("vgt-three6", ("p", 2, 40, 0.45)),
    "vgt-table-P": ("vgt-table", ("p", 2, 40, 0.45)),
}


@pytest.mark.parametrize("seed", [0, 1, 2**64 - 1])
@pytest.mark.parametrize("case", sorted(REAL_TARGET_CASES))
def test_real_targets_agree(case, seed):
    m_name, grid_key = REAL_TARGET_CASES[case]
    m_pair = manipulator(m_name)
    g_pair = None if grid_key is None else field(*grid_key)
    frames, configs = dahm.real_targets(m_pair.rust, None if g_pair is None else g_pair.rust, 20, seed)
    rframes, rconfigs = ref.real_targets(m_pair.ref, None if g_pair is None else g_pair.ref, 20, seed)
    d = m_pair.rust.dim
    assert frames.shape == (20, d + 1, d + 1) and frames.dtype == np.float64
    assert configs.shape == (20, m_pair.rust.n_modules)
    assert np.issubdtype(configs.dtype, np.integer)
    np.testing.assert_array_equal(configs, rconfigs)
    np.testing.assert_allclose(frames, rframes, rtol=0, atol=1e-12)
    for f, c in zip(frames, configs):
        np.testing.assert_allclose(f, m_pair.rust.forward(c), rtol=0, atol=1e-12)
        if g_pair is not None:
            assert g_pair.rust.first_collision(m_pair.rust, c) is None
    assert len({tuple(c) for c in configs}) > 1  # not a constant


def test_real_targets_draw_one_after_another_from_one_generator():
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field(2)
    f20, c20 = dahm.real_targets(m, g, 20, 42)
    f5, c5 = dahm.real_targets(m, g, 5, 42)
    np.testing.assert_array_equal(c20[:5], c5)
    np.testing.assert_array_equal(f20[:5], f5)
    _, other = dahm.real_targets(m, g, 5, 43)
    assert not np.array_equal(other, c5)
    frames, configs = dahm.real_targets(m, g, 0, 1)
    assert frames.shape == (0, 3, 3) and configs.shape == (0, 20)


def test_real_targets_without_obstacles_are_spread_uniformly():
    """docs/algorithm.md §8: with no obstacles a target is a uniform random configuration."""
    m = dahm.Manipulator.vgt(20)
    _, configs = dahm.real_targets(m, None, 400, 3)
    counts = np.bincount(configs.ravel(), minlength=8)
    expected = configs.size / 8
    # chi-square with 7 degrees of freedom; 24.3 is the 0.1 % quantile
    chi2 = float(np.sum((counts - expected) ** 2 / expected))
    assert chi2 < 24.3, counts


# --------------------------------------------------------- the four paper cases
@pytest.mark.parametrize("k", range(N_PROBLEMS))
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
def test_paper_cases_agree(case, k):
    m_pair, g_pair = paper_case(case)
    _, kind, dim = PAPER_CASES[case]
    frames, _ = targets(m_pair.name, (kind, dim), N_PROBLEMS, 2024)
    a, b = solve_both(m_pair, frames[k], g_pair, seed=k, max_loops=max_loops_for(kind))
    assert_same_solution(a, b)
    assert a.method == "paper"


# -------------------------------------------------- odd count and dissimilar modules
OTHER_CASES = {
    "vgt7-S": ("vgt7", ("s", 2, 40, 0.5)),
    "vgt7-P": ("vgt7", ("p", 2, 40, 0.5)),
    "vgt11-S": ("vgt11", ("s", 2, 56, 0.7)),
    "rps11-S": ("rps11", ("s", 3, 44, 0.8)),
    "vgt-dissimilar-S": ("vgt-dissimilar", ("s", 2, 80, 1.3)),
    "vgt-dissimilar-P": ("vgt-dissimilar", ("p", 2, 60, 1.3)),
    "rps-dissimilar-S": ("rps-dissimilar", ("s", 3, 40, 0.7)),
    "vgt-three-P": ("vgt-three6", ("p", 2, 40, 0.45)),
    "rps-three-S": ("rps-three6", ("s", 3, 32, 0.4)),
    "vgt-table-P": ("vgt-table", ("p", 2, 40, 0.45)),
    "rps-table-S": ("rps-table", ("s", 3, 32, 0.35)),
}


@pytest.mark.parametrize("k", range(8))
@pytest.mark.parametrize("case", sorted(OTHER_CASES))
@allow(CASE_SPACE)
def test_other_manipulators_agree(case, k):
    m_name, grid_key = OTHER_CASES[case]
    m_pair, g_pair = manipulator(m_name), field(*grid_key)
    frames, _ = targets(m_name, grid_key, 8, 77)
    a, b = solve_both(m_pair, frames[k], g_pair, seed=1000 + k, max_loops=max_loops_for(grid_key[0]))
    assert_same_solution(a, b)


def test_agreement_cases_exercise_every_status():
    """The problems above are not all trivial: collisions, escapes and limits occur."""
    statuses, loops = set(), []
    for case in PAPER_CASES:
        m_pair, g_pair = paper_case(case)
        _, kind, dim = PAPER_CASES[case]
        frames, _ = targets(m_pair.name, (kind, dim), N_PROBLEMS, 2024)
        for k in range(N_PROBLEMS):
            s = dahm.solve(m_pair.rust, frames[k], g_pair.rust, seed=k, max_loops=max_loops_for(kind))
            statuses.add(s.status)
            loops.append(s.loops)
    assert "ok" in statuses
    assert statuses & {"loop-limit", "no-escape"}
    assert max(loops) > 3


# ------------------------------------------------- IK methods and the two mean modes
IK_MANIPULATORS = {
    "vgt20": ("p", 2),
    "rps20": ("s", 3),
    "vgt7": ("s", 2, 40, 0.5),
    "rps11": ("p", 3, 40, 0.8),
    "vgt-dissimilar": ("s", 2, 80, 1.3),
    "rps-dissimilar": ("p", 3, 40, 0.5),
    "vgt-three6": ("p", 2, 40, 0.45),
    "rps-three6": ("s", 3, 32, 0.4),
    "vgt-table": ("p", 2, 40, 0.45),
    "rps-table": ("s", 3, 32, 0.35),
    "vgt1": ("p", 2, 40, 0.3),
    "rps1": ("p", 3, 40, 0.39),
    "vgt2": ("p", 2, 40, 0.5),
}


@pytest.mark.parametrize("mean", ["module-means", "workspace-mean"])
@pytest.mark.parametrize("method", ["suthakorn", "two-by-two", "iteration"])
@pytest.mark.parametrize("m_name", sorted(IK_MANIPULATORS))
@allow(MEETS_ITSELF, CASE_SPACE)
def test_ik_methods_agree(m_name, method, mean):
    m_pair = manipulator(m_name)
    grid_key = IK_MANIPULATORS[m_name]
    g_pair = field(*grid_key)
    frames, _ = targets(m_name, grid_key, 3, 5)
    rng = np.random.default_rng(len(m_name))
    for k, target in enumerate(frames):
        obstacles = g_pair if k != 1 else None  # obstacles are reported, not avoided
        a, b = solve_both(m_pair, target, obstacles, method=method, mean=mean, seed=int(rng.integers(2**63)))
        assert_same_solution(a, b)
        assert a.status == ("ok" if a.collision_free else "collides") and a.loops == 0


@pytest.mark.parametrize("k", range(5))
@pytest.mark.parametrize("case", sorted(PAPER_CASES))
def test_paper_method_workspace_mean_agrees(case, k):
    m_pair, g_pair = paper_case(case)
    _, kind, dim = PAPER_CASES[case]
    frames, _ = targets(m_pair.name, (kind, dim), N_PROBLEMS, 2024)
    a, b = solve_both(m_pair, frames[k], g_pair, seed=50 + k, mean="workspace-mean", max_loops=40)
    assert_same_solution(a, b)


@pytest.mark.parametrize("mean", ["module-means", "workspace-mean"])
@pytest.mark.parametrize("m_name", ["vgt-dissimilar", "rps-dissimilar", "vgt-table"])
@allow(CASE_SPACE)
def test_paper_method_on_other_manipulators_workspace_mean(m_name, mean):
    m_pair = manipulator(m_name)
    grid_key = IK_MANIPULATORS[m_name]
    frames, _ = targets(m_name, grid_key, 3, 5)
    for k, target in enumerate(frames):
        a, b = solve_both(m_pair, target, field(*grid_key), seed=k, mean=mean, max_loops=40)
        assert_same_solution(a, b)


# ---------------------------------------------------------- non-default parameters
PARAMETERS = [
    dict(iterations=0),
    dict(iterations=1),
    dict(iterations=3),
    dict(iterations=25),
    dict(weight=0.0),
    dict(weight=0.1),
    dict(weight=2.0),
    dict(L=0.0),
    dict(L=0.5),
    dict(L=1.0),
    dict(seed=2**64 - 1),
    dict(seed=2**63),
    dict(seed=123456789),
    dict(iterations=5, weight=1.0, L=0.3, seed=99),
    dict(method="iteration", iterations=0),
    dict(method="iteration", iterations=40, L=0.0),
    dict(method="two-by-two", L=2.0, seed=2**64 - 1),
    dict(method="suthakorn", L=0.0),
]


@pytest.mark.parametrize("case", ["vgt-S", "rps-P", "vgt-P"])
@pytest.mark.parametrize("params", PARAMETERS, ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
@allow(MEETS_ITSELF)
def test_non_default_parameters_agree(params, case):
    m_pair, g_pair = paper_case(case)
    _, kind, dim = PAPER_CASES[case]
    frames, _ = targets(m_pair.name, (kind, dim), N_PROBLEMS, 2024)
    kw = read_by(params.get("method", "paper"), {"seed": 7, "max_loops": 30, **params})
    for target in frames[:2]:
        a, b = solve_both(m_pair, target, g_pair, **kw)
        assert_same_solution(a, b)


@pytest.mark.parametrize("max_loops", [1, 2, 5])
def test_small_loop_limits_agree(max_loops):
    m_pair, g_pair = paper_case("vgt-S")
    frames, _ = targets("vgt20", ("s", 2), N_PROBLEMS, 2024)
    limited = 0
    for k in range(6):
        a, b = solve_both(m_pair, frames[k], g_pair, seed=k, max_loops=max_loops)
        assert_same_solution(a, b)
        assert a.loops <= max_loops
        limited += a.status == "loop-limit"
    if max_loops == 1:
        assert limited > 0


@allow(BEYOND_REACH)
def test_arbitrary_targets_agree():
    """Targets that are not end frames of any configuration (far, rotated)."""
    rng = np.random.default_rng(8)
    for m_name, dim, grid_key in (("vgt20", 2, ("p", 2)), ("rps20", 3, ("p", 3))):
        m_pair = manipulator(m_name)
        for k in range(4):
            from conftest import random_frame

            target = random_frame(rng, dim, scale=0.8)
            a, b = solve_both(m_pair, target, field(*grid_key), seed=k, max_loops=20)
            assert_same_solution(a, b)
            a, b = solve_both(m_pair, target, None, method="iteration", seed=k)
            assert_same_solution(a, b)


# ------------------------------------------------- the shared generator (docs/algorithm.md §5)
def test_splitmix64_published_values():
    r = ref.SplitMix64(0)
    assert [r.next() for _ in range(3)] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    r = ref.SplitMix64(2**64 - 1)  # the state wraps
    first = r.next()
    assert 0 <= first < 2**64


def _spec_next(state):
    mask = 2**64 - 1
    state = (state + 0x9E3779B97F4A7C15) & mask
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
    return state, z ^ (z >> 31)


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63, 2**64 - 1])
def test_reference_generator_follows_spec_5(seed):
    """The reference is the oracle: check its draws against docs/algorithm.md §5 written out here."""
    r = ref.SplitMix64(seed)
    state = seed
    for n in (1, 1, 2, 3, 7, 20, 2**40, 1):
        state, z = _spec_next(state)
        assert r.below(n) == (z * n) >> 64  # below(1) consumes a draw too
    items = list(range(9))
    r.shuffle(items)
    expected = list(range(9))
    for i in range(8, 0, -1):
        state, z = _spec_next(state)
        k = (z * (i + 1)) >> 64
        expected[i], expected[k] = expected[k], expected[i]
    assert items == expected
    for lo, n in ((0, 20), (5, 7), (18, 20)):
        a_b = r.random_pair(lo, n)
        state, z = _spec_next(state)
        a = lo + ((z * (n - lo)) >> 64)
        state, z = _spec_next(state)
        b = lo + ((z * (n - lo - 1)) >> 64)
        if b >= a:
            b += 1
        assert a_b == (min(a, b), max(a, b))
        assert lo <= a_b[0] < a_b[1] < n


# --------------- evaluate, and the reference on dahm's own objects
def test_evaluate_agrees_with_the_reference(vgt_s):
    m, grid, frames, _ = vgt_s
    rm, rg = ref.Manipulator.vgt(20), ref.ObstacleGrid.s_field()
    batch = np.random.default_rng(3).integers(0, 8, size=(12, 20))
    d, cells, _ = dahm.evaluate(m, frames[0], batch, grid)
    for row, di, ci in zip(batch, d, cells):
        g = rm.forward(row)
        b = (g[:2, 2] - frames[0][:2, 2]) / rm.l_min
        want = np.hypot(np.linalg.norm(b), 0.1 * ref.rotation_angle(g[:2, :2].T @ frames[0][:2, :2]))
        assert di == pytest.approx(want, abs=1e-12)
        assert ci == rg.collision_cells(rm, row)
    d0, c0, _ = dahm.evaluate(m, frames[0], batch)
    assert np.array_equal(d0, d) and not c0.any()


@allow(MEETS_ITSELF)
def test_reference_accepts_the_same_objects(vgt_s):
    """dahm.reference.solve has dahm.solve's signature: it takes the very same
    manipulator and grid objects (rebuilt from their tables)."""
    m, grid, frames, configs = vgt_s
    rf, rc = ref.real_targets(m, grid, 5, seed=21)
    assert np.array_equal(rc, configs)
    for k, target in enumerate(frames[:3]):
        a = dahm.solve(m, target, grid, seed=k, max_loops=40)
        b = ref.solve(m, target, grid, seed=k, max_loops=40)
        assert np.array_equal(a.config, b.config) and a.status == b.status
        assert a.error == pytest.approx(b.error, abs=1e-12)
    assert ref.ObstacleGrid.s_field().first_collision(m, configs[0]) is None
