"""Findings of the independent adversarial run of issue 20 (/tmp/adv/report.md),
one test each that failed before its fix."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dahm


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
