"""Pickling: modules, manipulators and grids travel as their tables and
unpickle to objects that give identical answers."""

from __future__ import annotations

import pickle
import time

import numpy as np

import dahm
from conftest import MEETS_ITSELF, allow
from dahm.model import PAPER_STATES


def roundtrip(x):
    return pickle.loads(pickle.dumps(x))


def same_tables(a: dahm.Module, b: dahm.Module) -> bool:
    return (
        all(np.array_equal(getattr(a, n), getattr(b, n)) for n in ("frames", "centers", "radii", "mean_frame"))
        and len(a.corners) == len(b.corners)
        and all(np.array_equal(x, y) for x, y in zip(a.corners, b.corners))
    )


def test_modules_keep_their_tables():
    three = (1 / 20, 1.25 / 20, 1.5 / 20)
    for mod in (dahm.Module.vgt(), dahm.Module.vgt(ad=three), dahm.Module.rps(legs=(PAPER_STATES, three, three))):
        back = roundtrip(mod)
        assert isinstance(back, dahm.Module) and back is not mod
        assert same_tables(mod, back)
    table = dahm.Module.from_table(dahm.Module.vgt().frames[:3], dahm.Module.vgt().corners[:3])
    assert same_tables(table, roundtrip(table))


def test_equal_modules_pickle_once():
    one = len(pickle.dumps(dahm.Manipulator.vgt(1)))
    twenty = dahm.Manipulator.vgt(20)
    assert len(pickle.dumps(twenty)) < one + 200  # 19 more modules cost an index each
    # Equal tables in distinct objects count as one too; different ones do not.
    a, b = dahm.Module.vgt(), dahm.Module.vgt(ac=(1 / 20, 1.25 / 20))
    m = dahm.Manipulator([a, b, dahm.Module.vgt(), b])
    back = roundtrip(m)
    mods = back.modules
    assert mods[0] is mods[2] and mods[1] is mods[3] and mods[0] is not mods[1]
    assert back.module_configs == m.module_configs
    assert all(same_tables(x, y) for x, y in zip(m.modules, mods))


@allow(MEETS_ITSELF)
def test_manipulators_give_identical_answers():
    for m, grid in (
        (dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()),
        (dahm.Manipulator.rps(20), dahm.ObstacleGrid.s_field(dim=3)),
    ):
        m2, grid2 = roundtrip(m), roundtrip(grid)
        assert (m2.l_min, m2.l_max, m2.dim, m2.n_modules) == (m.l_min, m.l_max, m.dim, m.n_modules)
        frames, configs = dahm.real_targets(m, grid, 8, seed=4)
        frames2, configs2 = dahm.real_targets(m2, grid2, 8, seed=4)
        assert np.array_equal(frames, frames2) and np.array_equal(configs, configs2)
        for k, target in enumerate(frames):
            a = dahm.solve(m, target, grid, seed=k, max_loops=50)
            b = dahm.solve(m2, target, grid2, seed=k, max_loops=50)
            assert np.array_equal(a.config, b.config) and a.error == b.error and a.status == b.status
            assert np.array_equal(a.end_frame, b.end_frame)


def test_grids_pickle_as_packed_bits():
    rng = np.random.default_rng(0)
    for shape in ((6, 6), (34, 34), (10, 10, 10)):
        grid = dahm.ObstacleGrid(rng.random(shape) < 0.3, half_size=0.7)
        back = roundtrip(grid)
        assert np.array_equal(back.occupancy, grid.occupancy)
        assert (back.dim, back.n, back.half_size) == (grid.dim, grid.n, grid.half_size)
    field = dahm.ObstacleGrid.s_field(dim=3)  # 80³ cells
    data = pickle.dumps(field)
    assert len(data) < 80**3 // 8 + 400
    assert np.array_equal(pickle.loads(data).occupancy, field.occupancy)


def test_pickling_is_linear_in_the_distinct_modules():
    """5000 distinct modules (issue 20: 75 s once) pickle and load in seconds,
    each distinct module once; equal modules built apart pickle as one."""
    base = dahm.Module.vgt()
    mods = []
    for k in range(5000):
        frames = base.frames
        frames[:, :2, 2] *= 1 + 1e-6 * k
        mods.append(dahm.Module.from_table(frames, base.corners))
    m = dahm.Manipulator(mods)
    start = time.perf_counter()
    again = pickle.loads(pickle.dumps(m))
    assert time.perf_counter() - start < 30
    assert again.n_modules == 5000 and np.array_equal(again.forward([1] * 5000), m.forward([1] * 5000))
    twins = dahm.Manipulator([dahm.Module.vgt() for _ in range(3000)])  # equal content, distinct objects
    state = twins._state()
    assert sum(key.endswith("_kind") for key in state) == 1
    assert len(pickle.dumps(twins)) < 40_000  # the index of 3000 positions, one module


def _locked(a: np.ndarray) -> bool:
    """Whether ``a`` refuses ``setflags(write=True)`` (every array under it read-only)."""
    try:
        a.setflags(write=True)
    except ValueError:
        return True
    return False


def test_result_arrays_cannot_be_made_writable_again():
    # They were read-only views of writable arrays: setflags(write=True) made
    # them writable, and s.config[:] = 7 left status and end_frame describing
    # another answer (adversarial run 2, finding 29). Their pickled copies too.
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.empty(2, 16, 1.0)
    target = m.forward([1, 2, 0, 3, 1, 2])
    s = dahm.solve(m, target, grid, trace=True)
    b = dahm.solve_batch(m, [target, target], grid, trace=True)
    p = dahm.plan(m, [0] * 6, [3] * 6, grid)
    ws = dahm.workspace(m, grid, samples=500, seed=1)
    ev = dahm.evaluate(m, target, np.zeros((3, 6), dtype=np.int64), grid)
    t = dahm.track(m, [target], grid, start=[0] * 6)
    arrays = []
    for copied, (s_, b_, p_, ws_) in ((False, (s, b, p, ws)), (True, map(roundtrip, (s, b, p, ws)))):
        arrays += [(f"Solution.{name} {copied}", getattr(s_, name)) for name in ("config", "end_frame", "target")] + [
            (f"TraceStep.config {copied}", s_.trace[0].config),
            (f"Batch.configs {copied}", b_.configs),
            (f"Batch.collision_free {copied}", b_.collision_free),
            (f"Batch[0].config {copied}", b_[0].config),
            (f"Batch[0].end_frame {copied}", b_[0].end_frame),
            (f"Batch[0].trace[0].config {copied}", b_[0].trace[0].config),
            (f"Plan.configs {copied}", p_.configs),
            (f"Plan.clearances {copied}", p_.clearances),
            (f"Workspace.free {copied}", ws_.free),
            (f"Workspace.counts {copied}", ws_.counts),
        ]
    arrays += [("Evaluation.distance", ev.distance), ("Evaluation.penalty", ev.penalty)]
    arrays += [
        (f"Track.{name} {copied}", getattr(t_, name))
        for t_, copied in ((t, False), (roundtrip(t), True))
        for name in ("configs", "targets", "errors")
    ]
    for name, a in arrays:
        assert not a.flags.writeable and _locked(a), name


def test_a_users_array_given_to_a_result_is_copied_never_altered():
    # Nothing a user passed is altered: an array the library did not make is
    # copied (its flags stay, and later changes to it do not reach the result).
    m = dahm.Manipulator.vgt(3)
    s = dahm.solve(m, m.forward([1, 1, 1]), None)
    mine = np.array([1, 1, 1])
    t = dahm.Solution(mine, s.end_frame, s.error, s.collision_free, s.status, s.loops, 0.0)
    assert mine.flags.writeable and _locked(t.config)
    mine[0] = 2
    assert t.config.tolist() == [1, 1, 1]
    columns = {
        k: np.array(v) if isinstance(v, np.ndarray) else v
        for k, v in dahm.solve_batch(m, [m.forward([1, 1, 1])], None)._columns().items()
    }
    b = dahm.Batch(m, "paper", columns, 0.0)
    assert columns["configs"].flags.writeable and _locked(b.configs)
    columns["configs"][0, 0] = 2
    assert b.configs.tolist() == [[1, 1, 1]]
