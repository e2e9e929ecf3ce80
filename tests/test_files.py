"""Files: manipulators, grids and obstacle sets saved to .npz and loaded back
(docs/algorithm.md §13), what a failed save leaves, and that a file and a
pickle hold the same state."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dahm
from conftest import cube, frame, rot3


def test_a_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    m = dahm.Manipulator.vgt(3)
    path = tmp_path / "arm.npz"
    m.save(path)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        dahm.Manipulator.vgt(5).save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.npz"], "no temporary file is left"
    monkeypatch.undo()
    assert dahm.Manipulator.load(path).n_modules == 3


def test_shapes_and_obstacles_pickle_and_save(tmp_path):
    v, t = cube(0.1)
    shapes3 = [
        dahm.Box([0.1, 0.2, 0.3], frame(rot3([0, 0, 1], 0.3), [0.1, 0, 0.4])),
        dahm.Ball(0.1, [0, 0.3, 0.5]),
        dahm.Capsule([0, 0, 0.2], [0.2, 0.1, 0.5], 0.05),
        dahm.Mesh(v, t, frame(np.eye(3), [0, -0.3, 0.5])),
        dahm.ConvexHull(np.random.default_rng(0).uniform(-0.2, 0.2, (10, 3)) + [0, 0, 0.6]),
    ]
    shapes2 = [dahm.Polygon([(0, 0), (0.3, 0), (0.3, 0.3), (0.2, 0.1)]), dahm.Box([0.1, 0.1])]
    for shapes in (shapes3, shapes2):
        obs = dahm.Obstacles(shapes, n=16, half_size=1.0, base=np.eye(len(shapes[0].pose)))
        again = pickle.loads(pickle.dumps(obs))
        assert again.shapes == obs.shapes and np.array_equal(again.grid.occupancy, obs.grid.occupancy)
        obs.save(tmp_path / "obs.npz")
        loaded = dahm.Obstacles.load(tmp_path / "obs.npz")
        assert loaded.shapes == obs.shapes and loaded.n == 16 and loaded.half_size == 1.0
        assert np.array_equal(loaded.grid.occupancy, obs.grid.occupancy)
    grid = dahm.ObstacleGrid.p_field(n=32)
    grid.save(tmp_path / "grid.npz")
    assert np.array_equal(dahm.ObstacleGrid.load(tmp_path / "grid.npz").occupancy, grid.occupancy)
    with pytest.raises(dahm.DahmError, match="expected 'dahm.Obstacles'"):
        dahm.Obstacles.load(tmp_path / "grid.npz")
    np.savez(tmp_path / "future.npz", format=np.array("dahm.ObstacleGrid"), version=np.array(99))
    with pytest.raises(dahm.DahmError, match="version"):
        dahm.ObstacleGrid.load(tmp_path / "future.npz")


def test_a_saved_manipulator_solves_configuration_for_configuration(tmp_path):
    m = dahm.Manipulator([dahm.Module.vgt()] * 6 + [dahm.Module.vgt(ad=(0.05, 0.06, 0.075))] * 4)
    m.save(tmp_path / "arm.npz")
    again = dahm.Manipulator.load(tmp_path / "arm.npz")
    assert again.n_modules == 10 and again.modules[0] is again.modules[5]
    grid = dahm.ObstacleGrid.s_field(n=40, half_size=m.l_max)
    frames, _ = dahm.real_targets(m, grid, 3, seed=2)
    for k, target in enumerate(frames):
        assert np.array_equal(
            dahm.solve(m, target, grid, seed=k).config, dahm.solve(again, target, grid, seed=k).config
        )
    with pytest.raises(FileNotFoundError):
        dahm.Manipulator.load(tmp_path / "none.npz")


def test_a_file_and_a_pickle_hold_one_state(tmp_path):
    """One serialisation path per class: the arrays of a saved file are the state the object pickles as."""
    v, t = cube(0.1)
    m = dahm.Manipulator([dahm.Module.vgt()] * 3 + [dahm.Module.vgt(ad=(0.05, 0.06, 0.075))] * 2)
    grid = dahm.ObstacleGrid.p_field(n=32)
    obs = dahm.Obstacles([dahm.Mesh(v, t), dahm.Ball(0.1, [0, 0.3, 0.5])], n=16, half_size=1.0)
    for thing in (m, grid, obs):
        path = tmp_path / f"{type(thing).__name__}.npz"
        thing.save(path)
        with np.load(path) as f:
            saved = {k: f[k] for k in f.files if k not in ("format", "version")}
        build, (state,) = thing.__reduce__()
        assert build == type(thing)._from_state
        assert sorted(saved) == sorted(state)
        assert all(np.array_equal(saved[k], np.asarray(state[k])) for k in state), type(thing).__name__
    # Equal modules are stored once in both (equal states count as one, not only the same object).
    assert sorted(k for k in m._state() if k.endswith("_kind")) == ["m0_kind", "m1_kind"]
    twins = dahm.Manipulator([dahm.Module.vgt(), dahm.Module.vgt()])
    assert sorted(k for k in twins._state() if k.endswith("_kind")) == ["m0_kind"]


def test_modules_travel_as_what_built_them(tmp_path):
    """A module built from actuators comes back with its actuators (the paper's lengths, its switches'
    motion); a table module as its tables; a file of the first format (every module a table) still loads."""
    vgt = dahm.Module.vgt(ad=(0.05, 0.06, 0.075))
    table = dahm.Module.from_table(vgt.frames[::-1], vgt.corners[::-1])
    m = dahm.Manipulator([vgt, vgt, table, dahm.Module.vgt()], self_gap=3)
    for again in (pickle.loads(pickle.dumps(m)), _saved_and_loaded(m, tmp_path / "m.npz")):
        assert [x.kind for x in again.modules] == ["vgt", "vgt", "table", "vgt"]
        assert (again.l_min, again.l_max, again.self_gap) == (m.l_min, m.l_max, 3)
        for x, y in zip(again.modules, m.modules):
            assert np.array_equal(x.frames, y.frames)
    old = {"module_index": np.array([0, 0]), "frames_0": vgt.frames}
    old["corners_0"], old["counts_0"] = np.concatenate(vgt.corners), np.array([len(c) for c in vgt.corners])
    np.savez_compressed(tmp_path / "v1.npz", format=np.array("dahm.Manipulator"), version=np.array(1), **old)
    first = dahm.Manipulator.load(tmp_path / "v1.npz")
    assert [x.kind for x in first.modules] == ["table", "table"] and first.self_gap == 2


def _saved_and_loaded(m, path):
    m.save(path)
    return dahm.Manipulator.load(path)


def test_a_grid_file_of_the_first_format_still_loads(tmp_path):
    grid = dahm.ObstacleGrid.s_field(n=40)
    np.savez_compressed(
        tmp_path / "old.npz",
        format=np.array("dahm.ObstacleGrid"),
        version=np.array(1),
        occupancy=grid.occupancy,
        half_size=np.array(grid.half_size),
    )
    again = dahm.ObstacleGrid.load(tmp_path / "old.npz")
    assert np.array_equal(again.occupancy, grid.occupancy) and again.half_size == grid.half_size


def test_bad_files_are_invalid_input_naming_the_file_and_key(tmp_path):
    np.savez(tmp_path / "empty.npz", format=np.array("dahm.Manipulator"), version=np.array(1))
    with pytest.raises(dahm.InvalidInputError, match=r"empty.npz lacks the key 'module_index'"):
        dahm.Manipulator.load(tmp_path / "empty.npz")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(dahm.InvalidInputError, match="is not a dahm .npz file"):
        dahm.ObstacleGrid.load(tmp_path / "text.npz")
    obs = dahm.Obstacles([dahm.Box([0.1, 0.1])], n=16, half_size=1.0)
    obs.save(tmp_path / "obs.npz")
    with np.load(tmp_path / "obs.npz") as f:
        data = {k: f[k] for k in f.files}
    data["shape0_class"] = np.array("Cone")
    np.savez(tmp_path / "cone.npz", **data)
    with pytest.raises(dahm.InvalidInputError, match=r"cone.npz: field 'shape0_class' must be one of .*got 'Cone'"):
        dahm.Obstacles.load(tmp_path / "cone.npz")
