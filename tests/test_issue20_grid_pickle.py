"""Grids pickle as the core's packed bits (issue 20): NumPy's packbits of the
occupancy, never unpacked to bools on the way, equal grids to equal bytes,
and a damaged state a DahmError naming what is wrong."""

import pickle

import numpy as np
import pytest

import dahm


def _grids():
    rng = np.random.default_rng(4)
    # Rows of a multiple of 64 cells, of 8 and of neither (a last byte partly used).
    for n in (2, 6, 10, 64, 66):
        yield dahm.ObstacleGrid(rng.random((n, n)) < 0.3, 1.0)
    yield dahm.ObstacleGrid(rng.random((6, 6, 6)) < 0.3, 0.5)
    yield dahm.ObstacleGrid.p_field()
    yield dahm.ObstacleGrid.s_field(dim=3, n=40)


@pytest.mark.parametrize("grid", list(_grids()), ids=repr)
def test_a_grid_round_trips_through_its_packed_bits(grid):
    data = pickle.dumps(grid)
    back = pickle.loads(data)
    assert back == grid and np.array_equal(back.occupancy, grid.occupancy)
    assert back.half_size == grid.half_size and back.dim == grid.dim
    # Equal objects give equal pickles: the copy, and a grid built apart from the same cells.
    assert pickle.dumps(back) == data
    assert pickle.dumps(dahm.ObstacleGrid(grid.occupancy.copy(), grid.half_size)) == data
    # The state holds NumPy's packbits of the occupancy, C order (what .npz files of version 2 hold).
    assert np.array_equal(grid._state()["bits"], np.packbits(grid.occupancy, axis=None))


def test_pickling_never_unpacks_the_cells(monkeypatch):
    grid = dahm.ObstacleGrid.s_field(dim=3, n=64)
    data = pickle.dumps(grid)

    def unpacked(*args, **kwargs):
        raise AssertionError("the cells were unpacked to bools")

    monkeypatch.setattr(type(grid._core), "occupancy", property(unpacked))
    monkeypatch.setattr(np, "unpackbits", unpacked)
    assert pickle.dumps(grid) == data and pickle.loads(data) == grid


def _state(grid):
    return dict(grid.__reduce__()[1][0])


@pytest.mark.parametrize(
    ("change", "says"),
    [
        (lambda s: s.pop("bits"), r"a pickled dahm.ObstacleGrid lacks the key 'bits'"),
        (lambda s: s.pop("n"), r"lacks the key 'n'"),
        (lambda s: s.update(bits=s["bits"][:-1]), r"field 'bits' must hold 5 bytes for 6\^2 cells, got 4"),
        (lambda s: s.update(bits=s["bits"][:0]), r"field 'bits' must hold 5 bytes"),
        (lambda s: s.update(bits=s["bits"] | np.uint8(1)), r"set a bit after the last cell"),
        (lambda s: s.update(bits=s["bits"].astype(np.int64)), r"field 'bits' must be a 1-D array of bytes"),
        (lambda s: s.update(bits="junk"), r"field 'bits' must be a 1-D array of bytes"),
        (lambda s: s.update(n=7), r"field 'n' must be even"),
        (lambda s: s.update(n=8), r"field 'bits' must hold 8 bytes"),
        (lambda s: s.update(n=2**40), r"field 'n' must be an integer from 2 to"),
        (lambda s: s.update(dim=5), r"field 'dim'"),
        (lambda s: s.update(half_size=-1.0), r"half_size must be a length"),
        (lambda s: s.update(half_size=float("nan")), r"field 'half_size' must be a finite number"),
    ],
)
def test_a_damaged_state_is_a_dahm_error(change, says):
    grid = dahm.ObstacleGrid(np.eye(6, dtype=bool), 1.0)
    state = _state(grid)
    change(state)
    with pytest.raises(dahm.DahmError, match=says):
        dahm.ObstacleGrid._from_state(state)


def test_a_truncated_or_flipped_pickle_fails_cleanly_or_loads_a_valid_grid():
    grid = dahm.ObstacleGrid.s_field(n=32)
    data = pickle.dumps(grid)
    rng = np.random.default_rng(0)
    for cut in range(1, len(data), 7):
        with pytest.raises(Exception) as e:  # pickle's own errors for a cut stream, or a DahmError
            pickle.loads(data[:cut])
        assert not isinstance(e.value, (SystemError, AssertionError)), e.value
    for _ in range(300):
        flipped = bytearray(data)
        flipped[rng.integers(len(data))] ^= 1 << rng.integers(8)
        try:
            back = pickle.loads(bytes(flipped))
        except Exception as e:  # noqa: BLE001 - any error but a crash; a panic is a BaseException
            assert not isinstance(e, (SystemError, AssertionError)), e
        else:
            # A flip pickle cannot see (in a cell's bit, in half_size) gives another grid, whole.
            if isinstance(back, dahm.ObstacleGrid):
                assert back._core.n_occupied == int(back.occupancy.sum())


def test_a_grid_saved_before_is_still_loaded(tmp_path):
    """A .npz of version 2 (bits from NumPy's packbits) loads to the same grid."""
    grid = dahm.ObstacleGrid.p_field(dim=3, n=34)
    grid.save(tmp_path / "g.npz")
    with np.load(tmp_path / "g.npz") as f:
        assert np.array_equal(f["bits"], np.packbits(grid.occupancy, axis=None))
    assert dahm.ObstacleGrid.load(tmp_path / "g.npz") == grid
