"""Adversarial run 7, G3 and G6: a large grid's occupancy and a large
evaluate batch, heard by Ctrl-C and read once.

G3: every read of a 1024³ grid's ``occupancy`` rebuilt 1 GB of bools cell by
cell (5-6 s, deaf to Ctrl-C), and repr, == and hash each read it; the
viewer's faces of a large grid were as deaf. G6:
``evaluate`` at its cap ran whole-array min, max and copy over the indices
before the core saw them, deaf to Ctrl-C for seconds."""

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


def test_ctrl_c_stops_drawing_a_large_grid() -> None:
    # The faces of a 512³ grid (the viewer's first step) took 4-5 s with the
    # GIL held, deaf to Ctrl-C.
    pytest.importorskip("plotly")
    setup = "import sys, dahm, numpy as np\nm = dahm.Manipulator.rps(10)\ng = dahm.ObstacleGrid.s_field(dim=3, n=512)\n"
    assert interrupted_within(setup, "while True: dahm.view(m, np.zeros(10, int), g)") < 1.5


def test_ctrl_c_stops_a_large_evaluate_in_its_checks() -> None:
    # 2^27 indices (a broadcast view, no memory of its own): whole-array min,
    # max and copy before the core took seconds, deaf to Ctrl-C.
    setup = (
        "import sys, dahm, numpy as np\n"
        "m = dahm.Manipulator.vgt(8)\n"
        "target = m.forward(np.zeros(8, int))\n"
        "configs = np.broadcast_to(np.arange(8) % 3, (2**24, 8))\n"
    )
    assert interrupted_within(setup, "while True: dahm.evaluate(m, target, configs)") < 1.0


def test_out_of_range_indices_are_named_from_any_block() -> None:
    m = dahm.Manipulator.vgt(8)
    configs = np.zeros((2**18, 8), np.int64)  # more than one block of indices
    configs[2**17 + 3, 5] = -4
    with pytest.raises(dahm.DahmError, match=r"configs\[131075, 5\] = -4 is out of range"):
        dahm.evaluate(m, m.forward(np.zeros(8, int)), configs)
    huge = configs.astype(np.uint64)
    huge[2**17 + 3, 5] = 2**63
    with pytest.raises(dahm.DahmError, match=r"configs\[131075, 5\] = 9223372036854775808 is out of range"):
        dahm.evaluate(m, m.forward(np.zeros(8, int)), huge)
    assert np.array_equal(configs[2**17 + 3], [0, 0, 0, 0, 0, -4, 0, 0])  # not altered


def test_a_broadcast_batch_takes_one_copy() -> None:
    # 256 MiB of indices from a view of none: copied once in C order (the
    # binding reads it in place), where the Python layer's copy in the
    # view's layout was copied again by the binding and did not fit.
    from test_memory_limits import CONFIGS, under

    out = under(400, CONFIGS.format(configs="np.broadcast_to(np.zeros(32, np.int64), (2**20, 32))"))
    assert out == "(1048576,)\n"
