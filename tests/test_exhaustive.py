"""method="exhaustive" (docs/algorithm.md §12): the exact optimum equals a brute
force over every configuration, infeasible problems are reported, and the
size limit is refused before any work."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import dahm
from conftest import RPS_PAPER, RPS_SMALL_PLATE, VGT_MIXED, VGT_PAPER, VGT_THREE, manipulator, module_pair, random_grid

TIE = 1e-12


def all_configs(m) -> np.ndarray:
    """Every configuration in scan order (module 0 most significant)."""
    return np.array(list(itertools.product(*(range(c) for c in m.module_configs))), dtype=np.int64)


def brute_force(m, target, grid):
    """The first configuration in scan order within 1e-12 of the least D
    among those without collision (C* = 0, i.e. no first collision), or None."""
    configs = all_configs(m)
    d, cells = dahm.evaluate(m, target, configs, grid)
    d, free = np.asarray(d), np.asarray(cells) == 0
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
        sol = dahm.solve(m, target, blocked, method="exhaustive")
        assert sol.status == "infeasible" and not sol.collision_free
        np.testing.assert_array_equal(sol.config, brute_force(m, target, None))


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
