"""Findings of the independent adversarial run of issue 20 (/tmp/adv/report.md),
one test each that failed before its fix."""

from __future__ import annotations

import dataclasses
import os
import pickle
import re
import subprocess
import sys
import textwrap
import zlib

import numpy as np
import pytest

import dahm
from conftest import BASIC_SCENE
from dahm.plan import Hit, fingerprint


def _in_child(code: str) -> subprocess.CompletedProcess[str]:
    """Runs `code` in a fresh interpreter (for limits that must not touch this one)."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120)


def test_a_grid_too_large_is_refused_before_any_cell_is_copied() -> None:
    # A broadcast view of 2^31 cells takes one byte; a copy of it 2 GiB. With
    # the address space capped 1 GiB above what the interpreter holds, any
    # copy before the size check fails as a MemoryError (it took 35 s before).
    r = _in_child(
        """
        import resource, numpy as np, dahm
        with open("/proc/self/statm") as f:
            held = int(f.read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (held + 2**30, resource.RLIM_INFINITY))
        a = np.broadcast_to(np.zeros(1, bool), (46342, 46342))
        try:
            dahm.ObstacleGrid(a, 1.0)
        except dahm.DahmError as e:
            print("refused:", e)
        """
    )
    assert "refused: a grid of n = 46342 divisions per axis in 2D is too large" in r.stdout, r.stderr


@pytest.mark.parametrize("view", [lambda z: z.T, lambda z: z[::-1], lambda z: z[:, ::2].repeat(2, axis=1)])
def test_a_grid_from_a_strided_view_holds_its_cells_in_c_order(view) -> None:
    z = np.zeros((64, 64), bool)
    z[3, 5] = z[60, 1] = True
    v = view(z)
    np.testing.assert_array_equal(dahm.ObstacleGrid(v, 1.0).occupancy, v)
    z3 = np.zeros((8, 8, 8), bool)
    z3[1, 2, 3] = True
    np.testing.assert_array_equal(dahm.ObstacleGrid(z3.transpose(2, 0, 1), 1.0).occupancy, z3.transpose(2, 0, 1))


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "fifo"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize(
    "load",
    [
        dahm.Manipulator.load,
        dahm.ObstacleGrid.load,
        dahm.Obstacles.load,
        dahm.load_scene,
        dahm.Mesh.load,
        lambda p: dahm.ObstacleGrid.from_image(p, 1.0),
    ],
    ids=["manipulator", "grid", "obstacles", "scene", "mesh", "image"],
)
def test_loaders_refuse_a_fifo_and_a_device_before_opening_them(fifo, load) -> None:
    # Opening a FIFO waited for a writer forever; /dev/zero was read for 10 s and called "empty".
    with pytest.raises(dahm.InvalidInputError, match=r"fifo is not a regular file \(a FIFO\)"):
        load(fifo)
    with pytest.raises(dahm.InvalidInputError, match=r"/dev/zero is not a regular file \(a character device\)") as e:
        load("/dev/zero")
    assert "empty" not in str(e.value)


def test_a_scene_naming_a_fifo_as_its_occupancy_is_refused(tmp_path, fifo) -> None:
    scene = tmp_path / "s.toml"
    scene.write_text(f'[manipulator]\nkind = "vgt"\nmodules = 4\n[obstacles]\noccupancy = "{fifo}"\nhalf_size = 1.0\n')
    with pytest.raises(dahm.InvalidInputError, match="occupancy: expected a regular file, not a folder"):
        dahm.load_scene(scene)


def _edited_obstacles(tmp_path, **edits):
    ob = dahm.Obstacles([dahm.Ball(0.05, [0.1, 0.1]), dahm.Ball(0.05, [-0.1, 0.2])], n=16, half_size=0.5)
    ob.save(tmp_path / "two.npz")
    d = dict(np.load(tmp_path / "two.npz"))
    d.update(edits)
    for key in [k for k, v in edits.items() if v is None]:
        del d[key]
    np.savez(tmp_path / "edited.npz", **d)
    return tmp_path / "edited.npz"


@pytest.mark.parametrize(
    ("edits", "says"),
    [
        ({"count": np.array(1)}, r"field 'shape1_class' is of part 1, beyond the 1 the file counts"),
        ({"dim": np.array(3)}, r"field 'dim' is 3, but the shapes are 2D"),
        ({"dim": np.array("junk")}, r"field 'dim' must be one integer"),
        ({"dim": None}, r"lacks the key 'dim'"),  # "edited.npz lacks": no colon
    ],
)
def test_an_obstacles_file_checks_dim_and_refuses_shapes_beyond_its_count(tmp_path, edits, says) -> None:
    # A count of 1 silently dropped the second ball; dim was never read.
    path = _edited_obstacles(tmp_path, **edits)
    with pytest.raises(dahm.InvalidInputError, match=rf"edited.npz:? {says}"):
        dahm.Obstacles.load(path)


def test_solutions_batches_and_steps_hand_out_read_only_arrays() -> None:
    # s.config[:] = 7 was allowed: status "ok" then described another configuration.
    m = dahm.Manipulator.vgt(6)
    g = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, g, count=3, seed=4)
    s = dahm.solve(m, frames[0], g)
    b = dahm.solve_batch(m, frames, g, trace=True)
    arrays = [s.config, s.end_frame, s.target, s.trace[0].config, b.configs, b.errors, b.targets, b.status_codes]
    arrays += [b[0].config, b[0].trace[-1].config, b.collision_free, b.loops, b.evaluations, b.online_seconds]
    for a in arrays:
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0
    given = np.zeros(6, dtype=np.int64)
    step = dahm.TraceStep("escaping", 1, 2, given)
    assert given.flags.writeable and not step.config.flags.writeable  # the caller's array keeps its flags
    assert np.shares_memory(b[1].config, b.configs) and b[1] == dahm.solve(m, frames[1], g, seed=1)
    assert pickle.loads(pickle.dumps(b)).configs.flags.writeable is False
    assert pickle.loads(pickle.dumps(s)).config.flags.writeable is False


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: dahm.Ball(0.1, [True, False]), "center"),
        (lambda: dahm.Box([True, True]), "half_extents"),
        (lambda: dahm.Capsule([True, False], [0, 0], 0.1), "a"),
        (lambda: dahm.Polygon(np.array([[0, 0], [1, 0], [0, 1]], bool)), "points"),
        (lambda: dahm.ConvexHull(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], bool)), "points"),
        (lambda: dahm.Module.from_table(dahm.Module.vgt().frames > 0, dahm.Module.vgt().corners), "frames"),
        (
            lambda: dahm.Module.from_table(dahm.Module.vgt().frames, [c > 0 for c in dahm.Module.vgt().corners]),
            "corners",
        ),
        (lambda: dahm.solve(dahm.Manipulator.vgt(6), np.eye(3, dtype=bool)), "target"),
        (lambda: dahm.Ball(0.1, [0, 0], pose=np.eye(3, dtype=bool)), "pose"),
    ],
)
def test_booleans_are_refused_where_numbers_go(call, name) -> None:
    with pytest.raises(dahm.InvalidInputError, match=rf"^{name}(\[0\])? must be numbers, got booleans$"):
        call()


@pytest.mark.parametrize("threshold", [1.5, 2, -1, -1e-9])
def test_from_image_refuses_a_threshold_outside_0_1(tmp_path, threshold) -> None:
    plt = pytest.importorskip("matplotlib.pyplot")
    path = tmp_path / "grey.png"
    plt.imsave(path, np.full((4, 4), 0.5), cmap="gray", vmin=0, vmax=1)
    assert dahm.ObstacleGrid.from_image(path, 1.0, threshold=1).occupancy.all()  # the ends are grey levels
    with pytest.raises(dahm.InvalidInputError, match=rf"threshold must be a grey level in \[0, 1\], got {threshold}"):
        dahm.ObstacleGrid.from_image(path, 1.0, threshold=threshold)


@pytest.fixture(scope="module")
def drawn():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    m = dahm.Manipulator.vgt(6)
    g = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, count=2, seed=2)
    return m, g, frames[0], dahm.solve(m, frames[0], g), dahm.plan(m, configs[0], configs[1], g)


def test_picture_paths_are_checked_before_drawing(tmp_path, drawn) -> None:
    import matplotlib.pyplot as plt

    m, g, target, sol, _ = drawn
    (tmp_path / "somedir").mkdir()
    before = plt.get_fignums()
    for path, says in [
        (tmp_path / "x.xyz", r"path: .*x.xyz' has no picture format matplotlib writes"),  # was matplotlib's ValueError
        (tmp_path / "somedir", r"path: .*somedir' is a folder"),  # was written beside it as somedir.png
        (tmp_path / "no" / "x.png", r"path: folder .*no' does not exist"),
        ("", r"path: an empty file name"),
    ]:
        with pytest.raises(dahm.InvalidInputError, match=says):
            dahm.plot.draw_steps(m, sol, g, target, path=path)
    assert plt.get_fignums() == before  # refused before a figure was made
    assert sorted(p.name for p in tmp_path.iterdir()) == ["somedir"]
    with pytest.raises(dahm.InvalidInputError, match=r"cannot save to .*somedir: it is a folder"):
        m.save(tmp_path / "somedir")  # was written as somedir.npz beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["somedir"]


def test_file_names_are_taken_as_open_takes_them(tmp_path, drawn) -> None:
    # Adversarial run 2, finding 24: a bytes path was a TypeError ('bytes' object is not an instance of 'str').
    Image = pytest.importorskip("PIL.Image")
    m, g, target, sol, _ = drawn
    for kind, name in ((str, "s"), (os.fsencode, "b"), (lambda p: p, "p")):  # str, bytes, os.PathLike
        as_given = lambda file: kind(tmp_path / f"{name}-{file}")  # noqa: E731
        m.save(as_given("arm.npz"))
        assert np.array_equal(dahm.Manipulator.load(as_given("arm.npz")).forward(sol.config), m.forward(sol.config))
        g.save(as_given("grid.npz"))
        assert np.array_equal(dahm.ObstacleGrid.load(as_given("grid.npz")).occupancy, g.occupancy)
        dahm.plot.draw_steps(m, sol, g, target, path=as_given("steps.png"))
        dahm.plot.save(dahm.plot.draw(m, sol.config, g, target), as_given("answer.png"))
        Image.fromarray(np.zeros((16, 16), dtype=np.uint8)).save(tmp_path / f"{name}-cells.png")
        assert dahm.ObstacleGrid.from_image(as_given("cells.png"), 1.0).occupancy.all()
        (tmp_path / f"{name}-scene.toml").write_text(BASIC_SCENE)
        assert dahm.load_scene(as_given("scene.toml")).manipulator.n_modules == 10
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{name}-{file}"
        for name in "sbp"
        for file in ("arm.npz", "grid.npz", "steps.png", "answer.png", "cells.png", "scene.toml")
    )
    for call in (
        lambda: m.save(5),
        lambda: dahm.Manipulator.load(5),
        lambda: dahm.load_scene(5),
        lambda: dahm.ObstacleGrid.from_image(5, 1.0),
        lambda: dahm.plot.draw_steps(m, sol, g, target, path=5),
    ):
        with pytest.raises(dahm.InvalidInputError, match=r"must be a str, bytes or os.PathLike, got int"):
            call()


def test_plot_arguments_of_the_wrong_kind_are_named(drawn) -> None:
    m, g, target, sol, plan = drawn
    cases = [
        (lambda: dahm.plot.draw_plan(m, "x", g), r"plan must be a dahm.Plan or a dahm.Track, got str"),
        (lambda: dahm.plot.draw(m, sol.config, g, ax="x"), r"ax must be matplotlib axes, got str"),
        (lambda: dahm.plot.draw_steps(m, "x", g, target), r"sol must be a dahm.Solution, got str"),
        (lambda: dahm.plot.draw_steps(m, sol, g, target, max_panels=0), r"max_panels must be a positive integer"),
        (lambda: dahm.plot.draw_steps(m, sol, g, target, max_panels=-1), r"max_panels must be a positive integer"),
        (lambda: dahm.plot.draw_plan(m, plan, g, max_panels=1), r"max_panels must be an integer of at least 2"),
    ]
    ws = dahm.workspace(m, g, samples=2000, seed=1)
    cases += [
        (lambda: dahm.plot.workspace(ws, vmin=5, vmax=1), r"vmin must not exceed vmax: .* from 5 down to 1"),
        (lambda: dahm.plot.workspace(ws, vmin=1), r"vmin must not exceed vmax"),
        (lambda: dahm.plot.workspace(ws, vmin=float("nan")), r"vmin must be a finite number"),
        (lambda: dahm.plot.workspace(ws, vmax=float("inf")), r"vmax must be a finite number"),
        (lambda: dahm.plot.workspace(ws, axes=["x"]), r"axes\[0\] must be matplotlib axes, got str"),
    ]
    for call, says in cases:
        with pytest.raises(dahm.InvalidInputError, match=says):
            call()


def test_messages_of_the_adversarial_table(tmp_path) -> None:
    m = dahm.Manipulator.vgt(6)
    cases = [
        (
            lambda: dahm.solve(dahm.Manipulator.vgt(1), np.eye(3), method="multi-module"),
            r"^method multi-module moves 2 or more modules at a time and needs at least 2 modules, got 1$",
        ),
        (lambda: m.forward([0, 0, 0, 99, 0, 0]), r"^config\[3\] = 99 is out of range: module 3 has 8 configurations$"),
        (lambda: dahm.evaluate(m, np.eye(3), np.full((2, 6), 8)), r"^configs\[0\]\[0\] = 8 is out of range"),
        (
            lambda: dahm.Obstacles([dahm.Ball(0.1, [0, 0])], manipulator="m"),
            r"^manipulator must be a dahm.Manipulator, got str$",
        ),
        (
            lambda: dahm.Obstacles([dahm.Ball(1e-12, [0, 0])]),
            r"^half_size not given, and its default .* is refused: .*got 1e-12.*; pass half_size= or manipulator=$",
        ),
        (lambda: dahm.view(m, "x"), r"got str$"),
    ]
    for call, says in cases:
        with pytest.raises(dahm.InvalidInputError, match=says):
            call()


def test_a_scene_with_a_byte_order_mark_loads(tmp_path) -> None:
    # Windows editors write one: "not valid TOML: Invalid statement (at line 1, column 1)" before.
    text = '[manipulator]\nkind = "vgt"\nmodules = 4\n'
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert dahm.load_scene(tmp_path / "bom.toml").manipulator.n_modules == 4
    (tmp_path / "bad.toml").write_bytes(b"\xef\xbb\xbf# caf\xe9\n" + text.encode())
    with pytest.raises(dahm.InvalidInputError, match=r"line 1: not UTF-8 text \(byte 0xe9 at offset 8\)"):
        dahm.load_scene(tmp_path / "bad.toml")


def test_mesh_files_that_are_not_text_or_truncated_say_so(tmp_path) -> None:
    (tmp_path / "latin.obj").write_bytes(b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(dahm.InvalidInputError, match=r"not UTF-8 text \(byte 0xe9 at offset 5\)"):
        dahm.Mesh.load(tmp_path / "latin.obj")  # was "read error"
    (tmp_path / "trunc.stl").write_bytes(bytes(80) + (1000).to_bytes(4, "little"))
    with pytest.raises(dahm.InvalidInputError, match=r"truncated: its header claims 1000 triangles"):
        dahm.Mesh.load(tmp_path / "trunc.stl")  # was "failed to fill whole buffer"
    # A count beyond the mesh limit is refused by it, before any size is compared.
    (tmp_path / "huge.stl").write_bytes(bytes(80) + (2**31).to_bytes(4, "little"))
    with pytest.raises(dahm.InvalidInputError, match=r"holds 2147483648 triangles by its header; a mesh may have at"):
        dahm.Mesh.load(tmp_path / "huge.stl")


@pytest.mark.parametrize("keyword", ["method", "mean", "collision", "iterations", "trace", "weight"])
def test_messages_echo_a_long_value_shortened(keyword) -> None:
    # method="p" * 10**6 made a message of a megabyte.
    m = dahm.Manipulator.vgt(6)
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.solve(m, np.eye(3), **{keyword: "p" * 10**6})
    assert len(str(e.value)) < 250 and "(1000002 characters)" in str(e.value), str(e.value)[:300]


def test_a_scene_with_a_long_value_is_one_short_line(tmp_path) -> None:
    path = tmp_path / "long.toml"
    path.write_text(f'[manipulator]\nkind = "vgt"\nmodules = 4\n[solver]\nmethod = "{"p" * 500_000}"\n')
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.load_scene(path)
    assert len(str(e.value)) < 250 + len(str(path)) and "characters)" in str(e.value)


def test_a_dask_client_as_executor_gets_the_hint() -> None:
    class Client:  # what matters of distributed.Client: not an Executor, but it has one
        def get_executor(self) -> None: ...

    m = dahm.Manipulator.vgt(6)
    with pytest.raises(dahm.InvalidInputError, match=r"got Client \(use client.get_executor\(\)\)$"):
        dahm.solve_batch(m, [np.eye(3)], executor=Client())


def test_a_sampled_free_fraction_of_0_or_1_has_an_uncertainty() -> None:
    # One sample gave 0 ± 0 (sqrt(p (1 - p) / samples) vanishes at p = 0 and 1).
    m = dahm.Manipulator.vgt(8)
    ob = dahm.Obstacles([dahm.Ball(0.1, [0.1, 0.3])], n=32, manipulator=m)
    for samples in (1, 10, 1000):
        for obstacles, p in ((ob, None), (None, 1.0)):
            w = dahm.workspace(m, obstacles, samples=samples, seed=1)
            assert not w.exact and (p is None or w.free_fraction == p)
            if w.free_fraction in (0.0, 1.0):  # the Wilson interval's far end, 1 / (samples + 1)
                assert w.free_fraction_error == pytest.approx(1 / (samples + 1))
    # Away from the ends it is about the standard error.
    w = dahm.workspace(m, ob, samples=20000, seed=1)
    p = w.free_fraction
    assert 0.05 < p < 0.95
    assert w.free_fraction_error == pytest.approx((p * (1 - p) / 20000) ** 0.5, rel=0.02)


@pytest.fixture(scope="module")
def planned() -> tuple[dahm.Manipulator, dahm.Plan]:
    m = dahm.Manipulator.vgt(n_modules=6)
    start = np.zeros(6, dtype=np.int64)
    return m, dahm.plan(m, start, np.array([0, 0, 0, 0, 1, 3]))


def test_check_plan_refuses_more_samples_than_it_can_take(planned) -> None:
    # samples=2**62 ran until killed (an interruptible loop of 2^62 instants).
    m, p = planned
    with pytest.raises(dahm.DahmError, match=r"samples must be .*, got 4611686018427387904"):
        dahm.check_plan(m, p, samples=2**62)
    assert dahm.check_plan(m, p, samples=1000) is None


def test_check_plan_names_a_plan_for_another_manipulator(planned) -> None:
    m, p = planned
    with pytest.raises(dahm.DahmError, match="p is a plan for 6 modules, m has 7"):
        dahm.check_plan(dahm.Manipulator.vgt(n_modules=7), p)


def test_plans_and_tracks_hand_out_read_only_arrays(planned) -> None:
    m, p = planned
    for a in (p.configs, p.clearances, p.goal):
        with pytest.raises(ValueError, match="read-only"):
            a.flat[0] = 1
    t = dahm.track(m, [m.forward(p.goal)], start=p.configs[0])
    for a in (t.configs, t.targets, t.errors):
        with pytest.raises(ValueError, match="read-only"):
            a.flat[0] = 1
    # and so do their copies
    p2, t2 = pickle.loads(pickle.dumps((p, t)))
    assert p2 == p and t2 == t
    for a in (p2.configs, p2.clearances, p2.goal, t2.configs, t2.targets, t2.errors, t2.plans[0].configs):
        with pytest.raises(ValueError, match="read-only"):
            a.flat[0] = 1


def test_a_tiny_margin_is_echoed_in_a_few_characters(planned) -> None:
    # Rust's plain float format wrote 1e-300 with 300 zeros.
    m, p = planned
    with pytest.raises(dahm.DahmError, match=r"got 1e-300$"):
        dahm.plan(m, p.configs[0], p.goal, margin=1e-300)


# Adversarial run 2 (/tmp/adv2/report.md), findings 1-4, 6-10.


def test_duplicate_states_are_named_by_the_first_repeat_not_the_list() -> None:
    # The whole list was echoed: 600 000 characters for 100 000 states.
    with pytest.raises(dahm.DahmError, match=r"^ad has duplicate states: 0.05 appears 100000 times$"):
        dahm.Module.vgt(ad=[0.05] * 100000)
    with pytest.raises(dahm.DahmError, match=r"leg 2 has duplicate states: 0.2 appears 2 times$"):
        dahm.Module.rps(legs=[[0.1, 0.2], [0.2, 0.2, 0.3], [0.1, 0.2]])


_CUBE_OBJ = (
    "".join(f"v {x} {y} {z}\n" for x, y, z in ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)))
    + "".join(f"v {x} {y} {z}\n" for x, y, z in ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)))
    + "".join(
        f"f {a} {b} {c}\n"
        for a, b, c in ((1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5))
        + ((2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8))
    )
)


def test_an_obj_with_a_byte_order_mark_loads(tmp_path) -> None:
    # The BOM hid the first `v` line: "face vertex index out of bounds".
    (tmp_path / "plain.obj").write_text(_CUBE_OBJ)
    (tmp_path / "bom.obj").write_bytes(b"\xef\xbb\xbf" + _CUBE_OBJ.encode())
    plain, marked = dahm.Mesh.load(tmp_path / "plain.obj"), dahm.Mesh.load(tmp_path / "bom.obj")
    assert np.array_equal(marked.vertices, plain.vertices) and len(plain.vertices) == 8
    assert np.array_equal(marked.triangles, plain.triangles)


def test_a_truncated_ascii_stl_is_named_ascii_not_binary(tmp_path) -> None:
    # It was "its header claims 808333344 triangles": the text read as a binary count.
    v = [line.split()[1:] for line in _CUBE_OBJ.splitlines() if line.startswith("v ")]
    facets = [line.split()[1:] for line in _CUBE_OBJ.splitlines() if line.startswith("f ")]
    lines = ["solid cube"]
    for f in facets:
        lines += ["facet normal 0 0 0", "outer loop", *(f"vertex {' '.join(v[int(i) - 1])}" for i in f)]
        lines += ["endloop", "endfacet"]
    (tmp_path / "cube.stl").write_text("\n".join([*lines, "endsolid cube", ""]))
    assert len(dahm.Mesh.load(tmp_path / "cube.stl").triangles) == 12
    (tmp_path / "half.stl").write_text("\n".join(lines[:40]) + "\n")
    with pytest.raises(dahm.DahmError, match=r"half.stl is not a valid ASCII STL file: it ends after line 40 without"):
        dahm.Mesh.load(tmp_path / "half.stl")
    bad = lines[:30] + ["vertex 1 1 nope"] + lines[31:]
    (tmp_path / "bad.stl").write_text("\n".join([*bad, "endsolid cube", ""]))
    with pytest.raises(dahm.DahmError, match=r"bad.stl is not a valid ASCII STL file: line 31: "):
        dahm.Mesh.load(tmp_path / "bad.stl")


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("v 1 0 0\n", "v 1 0\n", r'line 2: position parse error: "v 1 0"$'),
        ("v 1 1 1\n", "v 1 1\x001\n", r'line 7: position parse error: "v 1 1\\01"$'),
        ("f 4 5 8\n", "f 4 5 99999999999999999999\n", r'line 20: face parse error: "f 4 5 99999999999999999999"$'),
        (
            "f 4 5 8\n",
            "f 4 5 " + "8" * 10**5 + "\n",
            r'line 20: face parse error: "f 4 5 8{50,}8 \.\.\.\(100006 characters\)',
        ),
    ],
)
def test_an_obj_parse_error_names_its_line_and_echoes_it_shortened(tmp_path, old, new, expected) -> None:
    # It said only "position parse error" / "face parse error".
    (tmp_path / "bad.obj").write_text(_CUBE_OBJ.replace(old, new, 1))
    with pytest.raises(dahm.DahmError, match=expected) as e:
        dahm.Mesh.load(tmp_path / "bad.obj")
    assert len(str(e.value).split(": line ", 1)[1]) < 130


def _png_header_only(path, width: int, height: int) -> None:
    """A PNG whose header claims width x height grey pixels (its data a few bytes)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return len(data).to_bytes(4, "big") + kind + data + (zlib.crc32(kind + data) & 0xFFFFFFFF).to_bytes(4, "big")

    header = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 0, 0, 0, 0])
    idat = chunk(b"IDAT", zlib.compress(b"\0" * 10))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + idat + chunk(b"IEND", b""))


@pytest.mark.parametrize(("side", "pixels"), [(100000, "10000000000"), (10000, "10000x10000")])
def test_an_image_claiming_too_many_pixels_is_refused_from_its_header(tmp_path, side, pixels) -> None:
    # Beyond Pillow's own limit its error was taken for "not an image Pillow
    # knows": matplotlib then decoded 10^10 pixels (30 s), to an empty reason.
    pytest.importorskip("PIL")
    _png_header_only(tmp_path / "big.png", side, side)
    with pytest.raises(dahm.DahmError, match=rf"image .*big.png has {pixels} pixels; at most 67108864 \(8192x8192\)"):
        dahm.ObstacleGrid.from_image(tmp_path / "big.png", 1.5)


def test_image_grey_levels_are_scaled_by_bit_depth_not_content(tmp_path) -> None:
    # Levels were divided by 255 when some exceeded 1: 16-bit dark pixels read
    # as white, an 8-bit image of levels 0 and 1 as all white, and a float
    # TIFF (through matplotlib) as all black.
    image = pytest.importorskip("PIL.Image")
    dark16 = np.full((80, 80), 65535, np.uint16)
    dark16[:10, :10] = 1000
    near_black = np.full((80, 80), 1, np.uint8)
    near_black[:10, :10] = 0
    floats = np.where(np.random.default_rng(0).random((80, 80)) > 0.9, 0.0, 1.0).astype(np.float32)
    for name, pixels, dark in [
        ("dark16.tiff", dark16, 100),
        ("dark16.png", dark16, 100),
        ("nearblack.bmp", near_black, 6400),
        ("float.tiff", floats, int((floats < 0.5).sum())),
    ]:
        image.fromarray(pixels).save(tmp_path / name)
        assert dahm.ObstacleGrid.from_image(tmp_path / name, 1.5).occupancy.sum() == dark, name
    image.fromarray(floats * 255).save(tmp_path / "float255.tiff")
    with pytest.raises(dahm.DahmError, match="float255.tiff holds floating-point grey levels from 0 to 255; they must"):
        dahm.ObstacleGrid.from_image(tmp_path / "float255.tiff", 1.5)
    image.fromarray(np.zeros((8, 8), np.int32)).save(tmp_path / "i32.tiff")
    with pytest.raises(dahm.DahmError, match=r"i32.tiff holds grey levels of type int32 \(mode I\), of no known range"):
        dahm.ObstacleGrid.from_image(tmp_path / "i32.tiff", 1.5)


@pytest.mark.parametrize(
    ("collision", "expected"),
    [
        ("exactt", "unknown collision 'exactt': expected one of grid, exact"),
        ("Grid", "unknown collision 'Grid'"),
        (None, "collision must be a string, got None"),
        (True, "collision must be a string, got True"),
        ("exact", "collision='exact' needs a dahm.Obstacles"),
    ],
)
def test_grid_first_collision_checks_collision_as_every_entry_point(collision, expected) -> None:
    # Anything but 'grid' was taken for 'exact': "needs a dahm.Obstacles".
    g, m = dahm.ObstacleGrid.s_field(), dahm.Manipulator.vgt(20)
    with pytest.raises(dahm.DahmError, match=re.escape(expected)):
        g.first_collision(m, [0] * 20, collision)
    assert g.first_collision(m, [0] * 20, "grid") == dahm.first_collision(m, [0] * 20, g).module == 9


def _scene(tmp_path, text: str):
    (tmp_path / "s.toml").write_text('[manipulator]\nkind = "vgt"\nmodules = 20\n' + textwrap.dedent(text))
    return dahm.load_scene(tmp_path / "s.toml")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[target]\n", r"target: expected matrix, position and/or angle, or real = true \(an empty \[target\]"),
        (
            "[target]\nreal = true\n[obstacles]\nbase = {}\n"
            "[[obstacles.shape]]\ntype = 'ball'\nradius = 0.1\ncenter = [0.5, 0.5]\n",
            r"obstacles.base: ",
        ),
        ("[plan]\nstart = { real = true }\ntargets = [{}]\n", r"plan.targets\[0\]: expected a table with matrix"),
    ],
)
def test_an_empty_pose_table_is_refused(tmp_path, text, expected) -> None:
    # An empty [target] was the identity frame (the base), silently solved.
    with pytest.raises(dahm.DahmError, match=r"^scene .*s.toml: " + expected):
        _scene(tmp_path, text)


def test_a_pose_with_one_half_takes_the_identity_s_other(tmp_path) -> None:
    # The documented defaults: a missing position is the origin, a missing angle 0.
    turned = _scene(tmp_path, "[target]\nangle = 0.3\n").target
    assert np.allclose(turned[:2, 2], 0) and np.isclose(np.arctan2(turned[1, 0], turned[0, 0]), 0.3)
    moved = _scene(tmp_path, "[target]\nposition = [0.3, 1.0]\n").target
    assert np.allclose(moved, [[1, 0, 0.3], [0, 1, 1.0], [0, 0, 1]])


def test_a_scene_plan_margin_is_checked_at_load_with_the_core_s_bound(tmp_path) -> None:
    # 1e-300 loaded, and run_plan failed without naming the file or key.
    plan = "[target]\nposition = [0.3, 1.0]\n[plan]\nstart = { real = true }\nmargin = %r\n"
    with pytest.raises(
        dahm.DahmError,
        match=r"s.toml: plan.margin: margin must be a finite length of at least 1e-9 of the reach, got 1e-300",
    ):
        _scene(tmp_path, plan % 1e-300)
    m = dahm.Manipulator.vgt(20)
    low = dahm._core.MIN_MARGIN * m.reach
    with pytest.raises(dahm.DahmError, match="plan.margin"):
        _scene(tmp_path, plan % (low * 0.99))
    assert _scene(tmp_path, plan % (low * 1.01)).plan.margin == low * 1.01
    # The same bound as the core's: just below it a plan is refused there too.
    m = dahm.Manipulator.vgt(n_modules=6)
    low = dahm._core.MIN_MARGIN * m.reach
    start, goal = np.zeros(6, dtype=np.int64), np.array([0, 0, 0, 0, 1, 3])
    with pytest.raises(dahm.DahmError, match="margin must be a finite length of at least 1e-9 of the reach"):
        dahm.plan(m, start, goal, margin=low * 0.99)


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("m0_states_0", np.full(1000, 0.05), r"module 0: ad has duplicate states: 0.05 appears 1000 times$"),
        ("m0_kind", np.array("x" * 10**6), r"field 'm0_kind' must be one of 'vgt', 'rps', 'table', got 'xxx"),
        ("format", np.array("y" * 10**6), r"holds 'yyy"),
    ],
)
def test_a_file_s_long_values_are_echoed_shortened(tmp_path, key, value, expected) -> None:
    # A file's list or string was echoed whole (6 000 and 10^6 characters).
    dahm.Manipulator.vgt(n_modules=3).save(tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz") as saved:
        state = dict(saved)
    state[key] = value
    np.savez(tmp_path / "edited.npz", **state)
    with pytest.raises(dahm.DahmError, match=expected) as e:
        dahm.Manipulator.load(tmp_path / "edited.npz")
    assert len(str(e.value)) < 200 + len(str(tmp_path))


def test_check_plan_refuses_a_plan_made_for_another_manipulator_of_as_many_modules() -> None:
    # Adversarial run 2: check_plan took any manipulator of the plan's module count.
    m = dahm.Manipulator.vgt(6)
    g = dahm.ObstacleGrid.s_field()
    _, configs = dahm.real_targets(m, g, count=2, seed=2)
    p = dahm.plan(m, configs[0], configs[1], g)
    assert p.status == "ok"
    same = [dahm.Manipulator.vgt(6), pickle.loads(pickle.dumps(m)), dahm.Manipulator(m.modules, self_gap=3)]
    for chain in same:  # the same chain, however made (self_gap decides what is checked, not the chain)
        assert dahm.check_plan(chain, p, g) is None
    assert pickle.loads(pickle.dumps(p)).made_for == p.made_for == fingerprint(m)
    longer = dahm.Module.vgt(link=0.06)
    others = [
        dahm.Manipulator([longer] * 6),  # other lengths
        dahm.Manipulator([*m.modules[:5], longer]),  # one module other
        dahm.Manipulator([longer, *m.modules[:5]]),  # one module other, at the base
    ]
    for chain in others:
        with pytest.raises(dahm.InvalidInputError, match="p is a plan for another manipulator of 6 modules"):
            dahm.check_plan(chain, p, g)
    by_hand = dataclasses.replace(p, made_for=None)  # no fingerprint: checked against any chain of its count
    assert isinstance(dahm.check_plan(others[0], by_hand, g), (Hit, type(None)))
    with pytest.raises(dahm.InvalidInputError, match="made_for must be a fingerprint"):
        dataclasses.replace(p, made_for=5)
    track = dahm.track(m, [m.forward(configs[1])], g, start=configs[0])
    assert all(leg.made_for == p.made_for for leg in track.plans)
