"""Files: manipulators, grids and obstacle sets saved to .npz and loaded back
(docs/algorithm.md §13), what a failed save leaves, and that a file and a
pickle hold the same state."""

from __future__ import annotations

import io
import os
import pickle
import stat
import time

import numpy as np
import pytest

import dahm
from conftest import cube, frame, rot3, write_scene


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


def test_a_saved_file_has_the_umask_s_permissions(tmp_path):
    # It was 0600 whatever the umask (tempfile.mkstemp, renamed into place):
    # colleagues and workers under another user could not read it.
    m = dahm.Manipulator.vgt(3)
    before = os.umask(0o022)
    try:
        for mask, mode in ((0o022, 0o644), (0o027, 0o640), (0o077, 0o600)):
            os.umask(mask)
            for obj in (m, dahm.ObstacleGrid.empty(2, 4, 1.0)):
                path = tmp_path / f"{type(obj).__name__}-{mask:o}.npz"
                obj.save(path)
                assert stat.S_IMODE(path.stat().st_mode) == mode, (obj, oct(mask))
    finally:
        os.umask(before)


def test_save_refuses_an_empty_name_and_special_files(tmp_path, monkeypatch):
    # save("") wrote ".npz" in the current folder; save("/dev/null") wrote
    # /dev/null.npz; a FIFO "fifo.obj" got a "fifo.obj.npz" beside it.
    monkeypatch.chdir(tmp_path)
    m = dahm.Manipulator.vgt(3)
    os.mkfifo("fifo.obj")
    os.mkfifo("pipe.npz")
    for path, says in (
        ("", "cannot save to an empty file name"),
        ("/dev/null", r"cannot save to /dev/null: it is not a regular file \(a character device\)"),
        ("fifo.obj", r"cannot save to fifo.obj: it is not a regular file \(a FIFO\)"),
        ("pipe", r"cannot save to pipe.npz: it is not a regular file \(a FIFO\)"),
    ):
        with pytest.raises(dahm.InvalidInputError, match=says):
            m.save(path)
    assert sorted(os.listdir()) == ["fifo.obj", "pipe.npz"] and not os.path.exists("/dev/null.npz")
    with pytest.raises(dahm.InvalidInputError, match="cannot load an empty file name"):
        dahm.Manipulator.load("")


def test_load_finds_the_file_save_named(tmp_path, monkeypatch):
    # save("arm") writes arm.npz; load("arm") said there was no file "arm".
    monkeypatch.chdir(tmp_path)
    dahm.Manipulator.vgt(4).save("arm")
    dahm.ObstacleGrid.empty(2, 8, 1.0).save(tmp_path / "grid")
    assert dahm.Manipulator.load("arm").n_modules == 4
    assert dahm.ObstacleGrid.load(tmp_path / "grid").n == 8
    # A file of the very name given is read, not its .npz namesake.
    dahm.Manipulator.vgt(5).save("arm2.npz")
    os.rename("arm2.npz", "arm")
    assert dahm.Manipulator.load("arm").n_modules == 5
    with pytest.raises(FileNotFoundError):
        dahm.Manipulator.load("none")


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


# ------------------------------------------------ every file a user can get wrong (issue 20)
def test_npz_files_of_another_format_are_one_invalid_input_error(tmp_path):
    m = dahm.Manipulator.vgt(3)
    m.save(tmp_path / "arm.npz")
    good = (tmp_path / "arm.npz").read_bytes()
    np.save(tmp_path / "array.npy", np.zeros(3))
    pickled = pickle.dumps({"format": "dahm.Manipulator"})
    cases = {"empty.npz": b"", "truncated.npz": good[: len(good) // 2], "text.npz": b"hello", "pickle.npz": pickled}
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
    cases["array.npy"] = b""
    (tmp_path / "folder.npz").mkdir()
    for name in [*cases, "folder.npz"]:
        for load in (dahm.Manipulator.load, dahm.ObstacleGrid.load, dahm.Obstacles.load):
            with pytest.raises(dahm.InvalidInputError, match=rf"{name} is (not a dahm .npz file|a folder)") as e:
                load(tmp_path / name)
            assert "allow_pickle" not in str(e.value)


def _members(path):
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def test_a_negative_or_huge_module_index_is_refused_not_loaded(tmp_path):
    m = dahm.Manipulator([dahm.Module.vgt(), dahm.Module.vgt(ad=(0.05, 0.06))] * 2)
    m.save(tmp_path / "arm.npz")
    state = _members(tmp_path / "arm.npz")
    for index, says in [
        ([0, 1, 0, -1], r"field 'module_index' must hold integers from 0 to 65535, got -1"),
        ([0, 2**62], r"got 4611686018427387904"),  # refused before anything is allocated
        ([0, 2, 0, 2], r"must number its 3 distinct modules 0 to 2, each used"),
        ([0.0, 1.0], r"must be a 1-D array of integers"),
        ([], r"must give 1 to 65536 modules"),
    ]:
        np.savez(tmp_path / "bad.npz", **{**state, "module_index": np.array(index)})
        with pytest.raises(dahm.InvalidInputError, match=says):
            dahm.Manipulator.load(tmp_path / "bad.npz")


@pytest.mark.parametrize(
    ("field", "value", "says"),
    [
        ("version", np.array("2"), r"format version '2'"),
        ("version", np.array(2.0), r"format version 2.0"),
        ("version", np.array([2, 2]), r"format version \[2, 2\]"),
        ("n", np.array(2**40), r"field 'n' must be an integer from 2 to 32768"),
        ("n", np.array(33), r"field 'n' must be even"),
        ("dim", np.array(7), r"field 'dim'"),
        ("half_size", np.array(np.nan), r"field 'half_size' must be a finite number"),
        ("half_size", np.array(1e300), r"half_size must be a length"),
        ("bits", np.zeros(3, dtype=np.uint8), r"field 'bits' must hold 128 bytes"),
        ("bits", np.zeros(128), r"field 'bits' must be a 1-D array of bytes"),
    ],
)
def test_grid_fields_of_the_wrong_type_shape_or_range_are_named(tmp_path, field, value, says):
    dahm.ObstacleGrid.s_field(n=32).save(tmp_path / "grid.npz")
    np.savez(tmp_path / "bad.npz", **{**_members(tmp_path / "grid.npz"), field: value})
    with pytest.raises(dahm.InvalidInputError, match=rf"bad.npz.*{says}"):
        dahm.ObstacleGrid.load(tmp_path / "bad.npz")


def test_obstacle_fields_are_named(tmp_path):
    dahm.Obstacles([dahm.Box([0.1, 0.1]), dahm.Ball(0.1, [0.5, 0])], n=16, half_size=1.0).save(tmp_path / "o.npz")
    state = _members(tmp_path / "o.npz")
    for field, value, says in [
        ("count", np.array(10**9), r"field 'count' must be an integer from 1 to"),
        ("count", np.array(3), r"lacks the key 'shape2_class'"),
        ("shape1_radius", np.array("x"), r"field 'shape1_radius' must be one number"),
        ("shape0_points", np.zeros((2, 2, 2)), r"field 'shape0_points' must be a 2-D array"),
        ("base", np.eye(4), r"base"),
    ]:
        np.savez(tmp_path / "bad.npz", **{**state, field: value})
        with pytest.raises(dahm.InvalidInputError, match=rf"bad.npz.*{says}"):
            dahm.Obstacles.load(tmp_path / "bad.npz")


def test_obstacles_of_many_shapes_load_in_linear_time(tmp_path):
    shapes = [dahm.Ball(0.01, [0.0004 * k, 0.5]) for k in range(2000)]  # all inside the grid: none warns
    obstacles = dahm.Obstacles(shapes, n=16, half_size=1.0)
    start = time.perf_counter()
    again = pickle.loads(pickle.dumps(obstacles))
    assert again.shapes == obstacles.shapes
    assert time.perf_counter() - start < 20


SCENE = '[manipulator]\nkind = "vgt"\nmodules = 5\n'


@pytest.mark.parametrize(
    ("text", "says"),
    [
        (
            SCENE + "[target]\nmatrix = [[1, 0, 0], [0, 1, '0'], [0, 0, 1]]\n",
            r"target.matrix: expected an array of numbers",
        ),
        (
            SCENE + "[target]\nmatrix = [[true, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
            r"target.matrix: expected an array of numbers",
        ),
        (SCENE + "[target]\nposition = [inf, 0]\n", r"target.position: expected an array of finite numbers"),
        (
            SCENE + "[target]\nmatrix = [[2, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
            r"target: the pose is not a rigid transform",
        ),
        (SCENE + "[target]\nposition = [1e300, 0]\n", r"target: the pose has a translation beyond 1e9"),
        (
            SCENE + "[plan]\nstart = [0, 0, 0, 0, 0]\ntargets = [{ matrix = [[2, 0, 0], [0, 1, 0], [0, 0, 1]] }]\n",
            r"plan.targets\[0\]: the pose is not a rigid transform",
        ),
        (SCENE + "[solver]\nmethod = 'multi-module'\nk = 50\n", r"solver: k must be in 2..=5"),
        (SCENE + "[solver]\nL = 1e300\n", r"solver.L: L must be a length from 0 to 1e9"),
        (
            SCENE + "[obstacles]\n[[obstacles.shape]]\ntype = 'box'\nhalf_extents = ['0.1', 0.1]\n",
            r"obstacles.shape\[0\].half_extents: expected an array of numbers",
        ),
        (SCENE + "[obstacles]\nfield = 's'\nn = 40\nhalf_size = 1e-300\n", r"obstacles: half_size must be a length"),
        (
            "[manipulator]\n[[manipulator.module]]\nkind = 'vgt'\ncount = 100000000\n",
            r"manipulator.module\[0\].count: expected at most 65536 modules in all",
        ),
        ("a = " + "[" * 5000 + "]" * 5000 + "\n", r"nested too deeply"),
        ("a = " + "{ b = " * 5000 + "1" + " }" * 5000 + "\n", r"nested too deeply"),
    ],
)
def test_a_scene_is_checked_whole_at_load_naming_the_file_and_key(tmp_path, text, says):
    path = write_scene(tmp_path, text, "bad.toml")
    start = time.perf_counter()
    with pytest.raises(dahm.DahmError, match=rf"scene .*bad.toml.*{says}"):
        dahm.load_scene(path)
    assert time.perf_counter() - start < 1.0


def test_a_scene_that_is_a_folder_not_utf8_or_too_large_is_one_invalid_input_error(tmp_path):
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(dahm.InvalidInputError, match=r"folder.toml is a folder"):
        dahm.load_scene(tmp_path / "folder.toml")
    (tmp_path / "latin.toml").write_bytes(b'[manipulator]\nkind = "vgt"\n# caf\xe9\n')
    with pytest.raises(dahm.InvalidInputError, match=r"latin.toml: line 3: not UTF-8 text \(byte 0xe9"):
        dahm.load_scene(tmp_path / "latin.toml")
    (tmp_path / "big.toml").write_text(SCENE + "# padding\n" * 200_000)
    with pytest.raises(dahm.InvalidInputError, match=r"big.toml is larger than 1048576 bytes"):
        dahm.load_scene(tmp_path / "big.toml")
    with pytest.raises(FileNotFoundError):
        dahm.load_scene(tmp_path / "none.toml")


def test_a_long_bad_array_is_shown_shortened(tmp_path):
    points = ", ".join(["[0.1, 0.2]"] * 2000 + ["[0.1, 'x']"])
    path = write_scene(tmp_path, SCENE + f"[obstacles]\n[[obstacles.shape]]\ntype = 'polygon'\npoints = [{points}]\n")
    with pytest.raises(dahm.InvalidInputError, match="points") as e:
        dahm.load_scene(path)
    assert len(str(e.value)) < 400


def test_a_mesh_file_error_names_the_file(tmp_path):
    (tmp_path / "open.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(dahm.InvalidInputError, match=r"mesh file .*open.obj: Mesh: a mesh must be closed"):
        dahm.Mesh.load(tmp_path / "open.obj")
    (tmp_path / "folder.stl").mkdir()
    with pytest.raises(dahm.InvalidInputError, match=r"folder.stl is a folder"):
        dahm.Mesh.load(tmp_path / "folder.stl")


def test_a_huge_image_is_refused_from_its_header(tmp_path):
    image = pytest.importorskip("PIL.Image")
    image.new("1", (9000, 9000)).save(tmp_path / "huge.png")
    start = time.perf_counter()
    with pytest.raises(dahm.InvalidInputError, match=r"huge.png has 9000x9000 pixels; at most 67108864"):
        dahm.ObstacleGrid.from_image(tmp_path / "huge.png", 1.0)
    assert time.perf_counter() - start < 1.0
    (tmp_path / "folder.png").mkdir()
    with pytest.raises(dahm.InvalidInputError, match=r"folder.png is a folder"):
        dahm.ObstacleGrid.from_image(tmp_path / "folder.png", 1.0)


def test_an_image_of_several_frames_is_refused_naming_them(tmp_path):
    # An animated GIF's first frame was read without a word.
    image = pytest.importorskip("PIL.Image")
    black, white = image.new("L", (8, 8), 0), image.new("L", (8, 8), 255)
    black.save(tmp_path / "anim.gif", save_all=True, append_images=[white])
    black.save(tmp_path / "pages.tif", save_all=True, append_images=[white, white])
    for name, frames in (("anim.gif", 2), ("pages.tif", 3)):
        with pytest.raises(dahm.InvalidInputError, match=rf"{name} has {frames} frames \(an animation or a multi-page"):
            dahm.ObstacleGrid.from_image(tmp_path / name, 1.0)
    black.save(tmp_path / "still.gif")
    assert int(dahm.ObstacleGrid.from_image(tmp_path / "still.gif", 1.0).occupancy.sum()) == 64


def test_a_scene_asking_exhaustive_of_too_large_a_manipulator_fails_at_load(tmp_path):
    path = write_scene(tmp_path, '[manipulator]\nkind = "vgt"\nmodules = 20\n[solver]\nmethod = "exhaustive"\n')
    with pytest.raises(
        dahm.InvalidInputError,
        match=r"solver: method \"exhaustive\" is limited to MAX_CONFIGURATIONS = 16777216 .* = 1152921504606846976$",
    ):
        dahm.load_scene(path)


def test_a_scenes_occupancy_file_is_never_unpickled_nor_over_allocated(tmp_path):
    path = write_scene(tmp_path, SCENE + '[obstacles]\noccupancy = "occ.npy"\n')
    np.save(tmp_path / "occ.npy", np.zeros((40, 40), dtype=bool))
    assert dahm.load_scene(path).obstacles.n == 40
    np.save(tmp_path / "occ.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(dahm.InvalidInputError, match=r"obstacles.occupancy: .*never loads") as e:
        dahm.load_scene(path)
    assert "allow_pickle" not in str(e.value)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "|b1", "fortran_order": False, "shape": (2**20, 2**20)})
    (tmp_path / "occ.npy").write_bytes(header.getvalue())
    with pytest.raises(dahm.InvalidInputError, match=r"obstacles.occupancy: .*claims 1099511627776 entries"):
        dahm.load_scene(path)


def test_a_plans_limits_are_checked_at_load(tmp_path):
    for key, value, says in [
        ("limit", 2**70, r"plan.limit: limit must be a positive integer below 2\*\*64"),
        ("parallel", 2**63, r"plan.parallel"),
    ]:
        path = write_scene(
            tmp_path, SCENE + f"[plan]\nstart = [0, 0, 0, 0, 0]\ngoal = [1, 1, 1, 1, 1]\n{key} = {value}\n"
        )
        with pytest.raises(dahm.InvalidInputError, match=says):
            dahm.load_scene(path)
