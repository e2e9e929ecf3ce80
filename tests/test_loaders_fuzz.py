"""Every loader against random and mutated bytes (issue 20): a `.npz` object
(`Manipulator.load`, `ObstacleGrid.load`, `Obstacles.load`), a scene
(`load_scene`), a mesh (`Mesh.load`) and an image (`ObstacleGrid.from_image`)
either loads or raises a `DahmError` naming the file, quickly; nothing else
escapes (no numpy, zipfile, tomllib or Unicode error, no crash, no hang)."""

from __future__ import annotations

import functools
import io
import tempfile
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dahm

FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,
)
#: Every load, good or bad, answers within this (the issue asks for a second).
SECONDS = 2.0


def _seeds(tmp: Path) -> dict[str, bytes]:
    """One good file of each kind, to be mutated."""
    m = dahm.Manipulator([dahm.Module.vgt()] * 2 + [dahm.Module.vgt(ad=(0.05, 0.06))])
    m.save(tmp / "m.npz")
    table = dahm.Module.vgt()
    dahm.Manipulator([dahm.Module.from_table(table.frames, table.corners)] * 2).save(tmp / "t.npz")
    dahm.ObstacleGrid.s_field(n=32).save(tmp / "g.npz")
    shapes = [dahm.Box([0.1, 0.2]), dahm.Ball(0.1, [0.5, 0.5])]
    dahm.Obstacles(shapes, n=16, half_size=1.0).save(tmp / "o.npz")
    (tmp / "cube.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
        "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"
    )
    (tmp / "s.toml").write_text(
        '[manipulator]\nkind = "vgt"\nmodules = 4\n'
        '[obstacles]\nn = 16\n[[obstacles.shape]]\ntype = "box"\nhalf_extents = [0.05, 0.05]\n'
        "pose = { position = [0.1, 0.2] }\n"
        "[target]\nposition = [0.1, 0.2]\nangle = 0.3\n"
        '[solver]\nmethod = "paper"\nseed = 3\n'
    )
    pytest.importorskip("matplotlib")
    import matplotlib.image

    matplotlib.image.imsave(tmp / "i.png", np.eye(8))
    return {p.name: p.read_bytes() for p in tmp.iterdir()}


LOADERS = {
    "m": dahm.Manipulator.load,
    "g": dahm.ObstacleGrid.load,
    "o": dahm.Obstacles.load,
    "s": dahm.load_scene,
    "mesh": dahm.Mesh.load,
    "image": lambda p: dahm.ObstacleGrid.from_image(p, 1.0),
}


SUFFIX = {"m": ".npz", "g": ".npz", "o": ".npz", "s": ".toml", "mesh": ".obj", "image": ".png"}


def _check(load, path: Path) -> None:
    """Loads, accepting an answer or a DahmError that names the file."""
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        try:
            load(path)
        except dahm.DahmError as e:
            assert path.name in str(e), f"the error does not name the file: {e}"
            assert "allow_pickle" not in str(e)
    assert time.perf_counter() - start < SECONDS, f"loading {path.name} took too long"


@functools.cache
def _seed_files() -> dict[str, bytes]:
    with tempfile.TemporaryDirectory() as tmp:
        return _seeds(Path(tmp))


def _mutate(data: bytes, edits: list[tuple[int, int]], cut: int | None) -> bytes:
    b = bytearray(data)
    for pos, value in edits:
        if b:
            b[pos % len(b)] = value
    if cut is not None and b:
        b = b[: cut % (len(b) + 1)]
    return bytes(b)


@pytest.mark.parametrize("kind", list(SUFFIX))
@FUZZ
@given(data=st.binary(max_size=2048))
def test_random_bytes_are_dahm_errors(tmp_path, kind, data):
    path = tmp_path / f"random{SUFFIX[kind]}"
    path.write_bytes(data)
    _check(LOADERS[kind], path)


@pytest.mark.parametrize(
    ("kind", "seed"),
    [
        ("m", "m.npz"),
        ("m", "t.npz"),
        ("g", "g.npz"),
        ("o", "o.npz"),
        ("s", "s.toml"),
        ("mesh", "cube.obj"),
        ("image", "i.png"),
    ],
)
@FUZZ
@given(
    edits=st.lists(st.tuples(st.integers(0, 2**20), st.integers(0, 255)), max_size=8),
    cut=st.none() | st.integers(0, 2**20),
)
def test_mutated_files_are_dahm_errors(tmp_path, kind, seed, edits, cut):
    path = tmp_path / f"mutated{SUFFIX[kind]}"
    path.write_bytes(_mutate(_seed_files()[seed], edits, cut))
    _check(LOADERS[kind], path)


# Fields of the wrong type, shape or range, each member of a saved file replaced.
VALUES = [
    np.array(-1),
    np.array(2**62),
    np.array(1.5),
    np.array(np.nan),
    np.array("x"),
    np.array(True),
    np.zeros(0),
    np.zeros((2, 2, 2)),
    np.array([-3, 1]),
    np.array([2**62, 0]),
    np.array(["a", "b"]),
    np.zeros(10**5, dtype=np.uint8),
]


def _members(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data)) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize(("kind", "seed"), [("m", "m.npz"), ("m", "t.npz"), ("g", "g.npz"), ("o", "o.npz")])
def test_every_field_of_the_wrong_type_shape_or_range_is_a_dahm_error(tmp_path, kind, seed):
    members = _members(_seed_files()[seed])
    load = LOADERS[kind]
    for key in members:
        for value in VALUES:
            path = tmp_path / f"{key}.npz"
            np.savez(path, **{**members, key: value})
            _check(load, path)
        path = tmp_path / f"without-{key}.npz"
        np.savez(path, **{k: v for k, v in members.items() if k != key})
        _check(load, path)


def test_a_pickled_field_is_refused_without_numpys_advice(tmp_path):
    members = _members(_seed_files()["m.npz"])
    path = tmp_path / "pickled.npz"
    np.savez(path, **{**members, "module_index": np.array([{"a": 1}], dtype=object)})
    with pytest.raises(dahm.InvalidInputError, match="module_index") as e:
        dahm.Manipulator.load(path)
    assert "allow_pickle" not in str(e.value) and "pickled.npz" in str(e.value)


def test_a_field_claiming_a_huge_array_is_refused_unread(tmp_path):
    """An .npy header claiming 2^40 entries is refused before anything is allocated."""
    members = _members(_seed_files()["g.npz"])
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as z:
        for key, value in members.items():
            with z.open(f"{key}.npy", "w") as f:
                np.lib.format.write_array(f, value)
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (2**40,)})
        z.writestr("extra.npy", header.getvalue())
    with pytest.raises(dahm.InvalidInputError, match="huge.npz"):
        dahm.ObstacleGrid.load(path)


# Scenes whose values are replaced by values of every other type and range.
SCENES = [
    '[manipulator]\nkind = "vgt"\nmodules = 4\n[obstacles]\nn = 16\nhalf_size = 0.5\n'
    '[[obstacles.shape]]\ntype = "box"\nhalf_extents = [0.05, 0.05]\npose = { position = [0.1, 0.2], angle = 0.1 }\n'
    '[[obstacles.shape]]\ntype = "polygon"\npoints = [[0.3, 0.0], [0.4, 0.0], [0.35, 0.1]]\n'
    '[target]\nposition = [0.1, 0.2]\nangle = 0.3\n[solver]\nmethod = "paper"\nseed = 3\ncollision = "exact"\n',
    '[manipulator]\n[[manipulator.module]]\nkind = "rps"\ncount = 3\na = 0.05\nb = 0.05\n'
    "legs = [[0.05, 0.075], [0.05, 0.075], [0.05, 0.075]]\n"
    '[obstacles]\nfield = "p"\nn = 40\nhalf_size = 1.0\n'
    '[target]\nreal = true\nseed = 1\n[solver]\nmethod = "refine"\nbudget = 500\n',
    '[manipulator]\nkind = "vgt"\nmodules = 3\n[obstacles]\nfield = "p"\nn = 32\n'
    "[plan]\nstart = [0, 0, 0]\ngoal = [1, 2, 3]\nparallel = 2\nlimit = 100\nmargin = 0.01\n",
    '[manipulator]\nkind = "vgt"\nmodules = 3\n'
    "[plan]\nstart = { real = true, seed = 0 }\n"
    "targets = [{ position = [0.1, 0.1] }, { matrix = [[1, 0, 0.1], [0, 1, 0.1], [0, 0, 1]] }]\n"
    '[solver]\nmethod = "paper"\n',
]
ODD_VALUES = [
    "true",
    '"x"',
    '""',
    "-1",
    "0",
    "2",
    "17",
    "1e400",
    "-inf",
    "nan",
    "1e300",
    "1e-300",
    "18446744073709551616",
    "9223372036854775807",
    "[]",
    "[[]]",
    "[1, 2]",
    '["a", 1]',
    "[true, false]",
    "{}",
    "{ real = true }",
    "{ real = 1, seed = -1 }",
    "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
    "1979-05-27",
]


@FUZZ
@given(
    scene=st.sampled_from(range(len(SCENES))),
    edits=st.lists(st.tuples(st.integers(0, 100), st.sampled_from(ODD_VALUES)), min_size=1, max_size=3),
)
def test_scene_values_of_every_type_and_range_are_dahm_errors(tmp_path, scene, edits):
    lines = SCENES[scene].splitlines()
    assigned = [k for k, line in enumerate(lines) if " = " in line]
    for pick, value in edits:
        k = assigned[pick % len(assigned)]
        lines[k] = lines[k].split(" = ", 1)[0] + " = " + value
    path = tmp_path / "odd.toml"
    path.write_text("\n".join(lines) + "\n")
    _check(dahm.load_scene, path)
