"""Workspace maps (docs/algorithm.md §18): exact by enumeration, sampled
from one generator, free shares with obstacles, and bad arguments."""

from __future__ import annotations

import copy
import itertools
import pickle

import numpy as np
import pytest

import dahm


def cell_of(w: dahm.Workspace, p: np.ndarray) -> tuple[int, ...] | None:
    idx = np.floor((p + w.half_size) / w.cell_size).astype(int)
    idx = np.where(p == w.half_size, w.n - 1, idx)
    return tuple(idx) if np.all((idx >= 0) & (idx < w.n)) else None


def test_an_exact_map_counts_every_configuration():
    m = dahm.Manipulator.vgt(4)
    grid = dahm.ObstacleGrid.p_field(n=40, half_size=m.reach)
    w = dahm.workspace(m, grid, n=12)
    assert w.exact and w.total == 8**4 and w.counts.shape == (12, 12)
    counts, free = np.zeros((12, 12), dtype=np.uint64), np.zeros((12, 12), dtype=np.uint64)
    for c in itertools.product(range(8), repeat=4):
        cell = cell_of(w, m.forward(c)[:2, 2])
        assert cell is not None
        counts[cell] += 1
        if dahm.first_collision(m, c, grid) is None:
            free[cell] += 1
    assert np.array_equal(w.counts, counts) and np.array_equal(w.free, free)
    assert w.free_total == int(free.sum()) and 0 < w.free_fraction < 1 and w.free_fraction_error == 0
    assert np.isclose(w.density.sum(), 1.0) and np.all(w.free <= w.counts)
    assert np.array_equal(w.density, counts / 8**4) and np.array_equal(w.free_density, free / 8**4)


def test_a_sampled_map_is_the_same_on_any_number_of_threads():
    m = dahm.Manipulator.rps(12)
    grid = dahm.ObstacleGrid.s_field(dim=3, n=48, half_size=m.reach)
    a = dahm.workspace(m, grid, n=16, samples=30_000, seed=3, threads=1)
    b = dahm.workspace(m, grid, n=16, samples=30_000, seed=3, threads=2)
    assert not a.exact and a.total == 30_000
    assert np.array_equal(a.counts, b.counts) and np.array_equal(a.free, b.free)
    c = dahm.workspace(m, grid, n=16, samples=30_000, seed=4)
    assert not np.array_equal(a.counts, c.counts)
    assert abs(a.free_fraction - c.free_fraction) < 5 * (a.free_fraction_error + c.free_fraction_error)
    assert a.free_fraction_error > 0


def test_without_obstacles_every_configuration_is_free_unless_it_meets_itself():
    m = dahm.Manipulator.vgt(5)
    w = dahm.workspace(m, n=8, self_collision=False)
    assert np.array_equal(w.free, w.counts) and w.free_total == w.total
    assert w.edges[0] == -m.reach and w.edges[-1] == m.reach and len(w.centers) == 8


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n": 0},
        {"n": 1 << 13},
        {"samples": 0},
        {"half_size": -1.0},
        {"half_size": 1e-300},
        {"threads": 0},
        {"threads": 1 << 20},
    ],
)
def test_bad_arguments_are_named(kwargs):
    m = dahm.Manipulator.vgt(3)
    with pytest.raises(dahm.InvalidInputError):
        dahm.workspace(m, **kwargs)


def test_a_map_and_an_evaluation_hand_out_read_only_arrays():
    # ws.free[:] = 0 left free_total and free_fraction describing another map.
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.s_field()
    ws = dahm.workspace(m, grid, samples=1000, seed=1)
    copies = [pickle.loads(pickle.dumps(ws)), copy.deepcopy(ws)]
    for w in (ws, *copies):
        for name in ("counts", "free"):
            with pytest.raises(ValueError, match="read-only"):
                getattr(w, name)[...] = 0
    assert all(int(w.free.sum()) == ws.free_total for w in (ws, *copies))
    changed = np.array(ws.free)  # a copy to change
    changed[...] = 0
    assert int(ws.free.sum()) == ws.free_total > 0
    ev = dahm.evaluate(m, m.forward([1] * 6), np.zeros((2, 6), int), grid)
    for values in ev:
        with pytest.raises(ValueError, match="read-only"):
            values[...] = 0
