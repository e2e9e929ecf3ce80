"""Property tests of the public API on random problems (hypothesis; the
example counts are written beside each test): random manipulators of
dissimilar multi-state modules, random grids and targets, every core method.

For every answer: no crash (only a DahmError for input the API refuses);
a collision-free answer is confirmed by the independent reference grid; the
error equals the distance recomputed here; the same seed gives the same
answer; an answer that collides never reports status "ok"."""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import dahm
from conftest import BASE_BLOCKED, BEYOND_REACH, CASE_SPACE, MEETS_ITSELF, allow, normalised_error
from dahm import reference as ref

# Random problems (hypothesis) meet every warning of a suspicious problem on the way.
pytestmark = allow(MEETS_ITSELF, CASE_SPACE, BEYOND_REACH, BASE_BLOCKED)


LINK = 1 / 20


@st.composite
def states(draw, lo=0.8, hi=1.6):
    """1-3 distinct actuator lengths (in units of the paper's link 1/20)."""
    values = draw(st.lists(st.integers(int(lo * 20), int(hi * 20)), min_size=1, max_size=3, unique=True))
    return [v / 20 * LINK for v in values]


@st.composite
def modules(draw, dim: int):
    try:
        if dim == 2:
            return dahm.Module.vgt(LINK, draw(states()), draw(states()), draw(states()))
        a = draw(st.sampled_from([0.8, 1.0, 1.2])) * LINK
        return dahm.Module.rps(a, a, [draw(states(lo=0.9)) for _ in range(3)])
    except dahm.DahmError:
        assume(False)  # lengths that cannot close a triangle / assemble: a clear refusal, not a crash


@st.composite
def problems(draw):
    dim = draw(st.sampled_from([2, 3]))
    kinds = draw(st.lists(modules(dim), min_size=1, max_size=3))
    n_modules = draw(st.integers(1, 6))
    m = dahm.Manipulator([kinds[draw(st.integers(0, len(kinds) - 1))] for _ in range(n_modules)])
    n = draw(st.sampled_from([8, 12, 16]))
    density = draw(st.sampled_from([0.0, 0.05, 0.15]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = rng.random((n,) * dim) < density
    grid = dahm.ObstacleGrid(occ, m.l_max * draw(st.sampled_from([1.0, 1.3])))
    config = rng.integers(0, m.module_configs)
    target = m.forward(config)
    if draw(st.booleans()):  # off the workspace: a small random displacement
        target[:dim, dim] += rng.normal(size=dim) * 0.02
    return m, grid, target


def _methods(m) -> list[tuple[str, dict]]:
    out = [("suthakorn", {}), ("two-by-two", {}), ("iteration", {}), ("paper", {"max_loops": 50})]
    if m.n_modules >= 2:
        out.append(("multi-module", {"k": min(3, m.n_modules), "max_loops": 50}))
    if "exhaustive" in dahm.METHODS and math.prod(m.module_configs) <= 20_000:
        out.append(("exhaustive", {}))
    if "refine" in dahm.METHODS:
        out.append(("refine", {"budget": 3000}))
    return out


@settings(max_examples=200, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problems(), st.integers(0, 2**64 - 1))
def test_every_answer_is_what_it_claims(problem, seed):  # 200 random problems × every method
    m, grid, target = problem
    ref_grid = ref.ObstacleGrid(grid.occupancy, grid.half_size)
    for method, options in _methods(m):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", dahm.DahmWarning)
            sol = dahm.solve(m, target, grid, method=method, seed=seed, **options)
            again = dahm.solve(m, target, grid, method=method, seed=seed, **options)
        assert np.array_equal(sol.config, again.config), method
        assert (sol.status, sol.error) == (again.status, again.error), method
        free = ref_grid.first_collision(m, sol.config) is None
        assert sol.collision_free == free, method
        assert abs(sol.error - normalised_error(m, m.forward(sol.config), target)) < 1e-12, method
        if not sol.collision_free and method not in ("suthakorn", "two-by-two", "iteration"):
            assert sol.status != "ok", (method, sol.status)


@settings(max_examples=40)
@given(problems())
def test_real_targets_are_collision_free_or_refused(problem):  # 40 random problems
    m, grid, _ = problem
    ref_grid = ref.ObstacleGrid(grid.occupancy, grid.half_size)
    try:
        frames, configs = dahm.real_targets(m, grid, 3, 5)
    except dahm.DahmError as e:
        assert "real_targets" in str(e)
        return
    for g, c in zip(frames, configs):
        assert ref_grid.first_collision(m, c) is None
        np.testing.assert_allclose(g, m.forward(c), atol=1e-15)


@settings(max_examples=40, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problems(), st.sampled_from(["paper", "iteration", "refine"]), st.integers(1, 3))
def test_a_batch_is_the_single_solves(problem, method, threads):  # 40 random problems
    m, grid, target = problem
    targets = np.stack([target, m.forward(np.zeros(m.n_modules, dtype=np.int64))])
    options = {"budget": 2000} if method == "refine" else {"max_loops": 50}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        batch = dahm.solve_batch(m, targets, grid, method=method, seeds=[5, 6], threads=threads, **options)
        singles = [
            dahm.solve(m, t, grid, method=method, seed=s, trace=False, **options) for t, s in zip(targets, (5, 6))
        ]
    for i, single in enumerate(singles):
        assert np.array_equal(batch.configs[i], single.config)
        assert batch[i].status == single.status and batch.errors[i] == single.error
