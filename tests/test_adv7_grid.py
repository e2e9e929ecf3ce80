"""Adversarial run 7, G3: every read of a 1024³ grid's ``occupancy`` rebuilt
1 GB of bools cell by cell (5-6 s, deaf to Ctrl-C), and repr, == and hash
each read it."""

from __future__ import annotations

import pickle
import weakref

import numpy as np
import pytest

import dahm
from conftest import interrupted_within


def test_occupancy_while_held_is_one_array_and_is_not_kept() -> None:
    g = dahm.ObstacleGrid.s_field(dim=3, n=64)
    first = g.occupancy
    assert g.occupancy is first  # not rebuilt while held
    assert not first.flags.writeable
    gone = weakref.ref(first)
    del first
    assert gone() is None  # the grid keeps no bools of its own
    assert np.array_equal(g.occupancy, dahm.ObstacleGrid.s_field(dim=3, n=64).occupancy)


@pytest.mark.parametrize("n", [34, 64, 130])
def test_occupancy_reads_back_the_cells_given(n: int) -> None:
    # Rows of neither 8 nor 64 cells, of a whole word, of a word and a part.
    cells = np.random.default_rng(n).random((n, n)) < 0.3
    assert np.array_equal(dahm.ObstacleGrid(cells, 1.0).occupancy, cells)
    cube = np.random.default_rng(n).random((n, n, n)) < 0.1
    assert np.array_equal(dahm.ObstacleGrid(cube, 1.0).occupancy, cube)


def test_repr_eq_and_hash_do_not_unpack_the_cells(monkeypatch: pytest.MonkeyPatch) -> None:
    reads = []
    unpack = dahm.ObstacleGrid.occupancy.fget
    monkeypatch.setattr(dahm.ObstacleGrid, "occupancy", property(lambda g: reads.append(g) or unpack(g)))
    g, same = dahm.ObstacleGrid.s_field(dim=3, n=64), dahm.ObstacleGrid.s_field(dim=3, n=64)
    occupied = int(unpack(g).sum())  # not through the counted property
    assert repr(g) == f"ObstacleGrid(dim=3, n=64, half_size=1.5, occupied={occupied})"
    assert g == same and hash(g) == hash(same)
    assert g != dahm.ObstacleGrid.p_field(dim=3, n=64)
    assert reads == []


def test_grids_still_compare_and_hash_by_value() -> None:
    cells = np.random.default_rng(1).random((34, 34)) < 0.3
    g = dahm.ObstacleGrid(cells, 1.0)
    assert g == dahm.ObstacleGrid(cells.copy(), 1.0) and hash(g) == hash(dahm.ObstacleGrid(cells, 1.0))
    copy = pickle.loads(pickle.dumps(g))
    assert copy == g and hash(copy) == hash(g) and len({g, copy}) == 1
    flipped = cells.copy()
    flipped[33, 33] = not flipped[33, 33]  # the last cell of the last row
    assert g != dahm.ObstacleGrid(flipped, 1.0)
    assert g != dahm.ObstacleGrid(cells, 1.5)
    assert g != dahm.ObstacleGrid(np.zeros((34, 34, 34), bool), 1.0)
    assert dahm.ObstacleGrid.empty(dim=2, n=8) != dahm.ObstacleGrid.empty(dim=2, n=10)
    assert (g == "grid") is False


def test_ctrl_c_stops_reading_a_large_occupancy() -> None:
    # 2^30 cells: a read took 5 s deaf to Ctrl-C; the loop keeps the child
    # reading (a read held by no one is not kept) until the signal.
    setup = "import sys, dahm\ng = dahm.ObstacleGrid.s_field(dim=3, n=1024)\n"
    assert interrupted_within(setup, "while True: g.occupancy") < 1.5
