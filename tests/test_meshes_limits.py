"""Mesh files at and beyond their limits (issue 20, adversarial run 2,
findings 21, 24 and 30): the triangle limit, Ctrl-C during a large load,
headers that disagree with their files, and paths given as bytes or links."""

import os
import struct
import textwrap

import numpy as np
import pytest

import dahm
from conftest import cube, interrupted_within

LIMIT = 2**20


def binary_stl(vertices: np.ndarray, triangles: np.ndarray, count: int | None = None) -> bytes:
    """A binary STL of the triangles, its header saying `count` (default: as many)."""
    records = np.zeros(len(triangles), dtype=[("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    records["v"] = vertices[triangles]
    n = len(triangles) if count is None else count
    return b"\0" * 80 + struct.pack("<I", n) + records.tobytes()


def test_a_binary_stl_beyond_the_limit_is_refused_by_its_header(tmp_path):
    # 4 M triangles (200 MB) took 47 s and 2.7 GB to be refused, as not closed.
    path = tmp_path / "big.stl"
    path.write_bytes(b"\0" * 80 + struct.pack("<I", LIMIT + 1))
    with pytest.raises(
        dahm.InvalidInputError,
        match=f"big.stl holds {LIMIT + 1} triangles by its header; a mesh may have at most {LIMIT}",
    ):
        dahm.Mesh.load(path)


def test_an_obj_beyond_the_limit_is_refused_as_its_faces_pass_it(tmp_path):
    path = tmp_path / "big.obj"
    corners = " ".join(str(i) for i in range(1, LIMIT + 4))  # one face of LIMIT + 1 triangles
    path.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf {corners}\n")
    with pytest.raises(dahm.InvalidInputError, match=f"big.obj holds more than {LIMIT} triangles"):
        dahm.Mesh.load(path)


def test_a_binary_stl_with_more_triangles_than_its_header_says_is_refused(tmp_path):
    # Its header's 3 of 12 were read, then the mesh was "not closed".
    v, t = cube(0.5)
    path = tmp_path / "short_count.stl"
    path.write_bytes(binary_stl(v, t, count=3))
    with pytest.raises(
        dahm.InvalidInputError, match=r"its header claims 3 triangles \(234 bytes\), the file holds 684 bytes"
    ):
        dahm.Mesh.load(path)
    path.write_bytes(binary_stl(v, t) + b"\0")  # a byte after the last triangle
    with pytest.raises(dahm.InvalidInputError, match=r"claims 12 triangles \(684 bytes\), the file holds 685 bytes"):
        dahm.Mesh.load(path)
    path.write_bytes(binary_stl(v, t))
    assert len(dahm.Mesh.load(path).triangles) == 12


def test_a_mesh_path_may_be_bytes_or_path_like(tmp_path):
    v, t = cube(0.5)
    path = tmp_path / "cube.stl"
    path.write_bytes(binary_stl(v, t))
    for given in (path, str(path), os.fsencode(path)):
        assert len(dahm.Mesh.load(given).triangles) == 12
    with pytest.raises(dahm.InvalidInputError, match="path must be a str, bytes or os.PathLike, got int"):
        dahm.Mesh.load(3)  # type: ignore[arg-type]


def test_a_link_loop_or_a_dangling_link_is_named(tmp_path):
    loop = tmp_path / "loop1.obj"
    loop.symlink_to(tmp_path / "loop2.obj")
    (tmp_path / "loop2.obj").symlink_to(loop)
    with pytest.raises(dahm.InvalidInputError, match="loop1.obj is a loop of symbolic links"):
        dahm.Mesh.load(loop)
    dangling = tmp_path / "dangling.obj"
    dangling.symlink_to(tmp_path / "gone.obj")
    with pytest.raises(FileNotFoundError, match="dangling.obj is a symbolic link to .*gone.obj, which does not exist"):
        dahm.Mesh.load(dangling)
    with pytest.raises(FileNotFoundError, match="missing.obj does not exist"):
        dahm.Mesh.load(tmp_path / "missing.obj")


def test_a_polygon_with_a_repeated_point_names_the_points():
    # It was "its edges 0 and 2 cross": nothing crosses, edge 1 has no length.
    with pytest.raises(dahm.InvalidInputError, match="its points 1 and 2 are equal"):
        dahm.Polygon([[0, 0], [1, 0], [1, 0], [1, 1]])


# A closed torus of 2^20 triangles, the limit, as arrays and as a binary STL.
TORUS = f"""
import struct, sys
import numpy as np
import dahm
a, b = 512, 1024
i, j = (k.ravel() for k in np.meshgrid(np.arange(a), np.arange(b), indexing="ij"))
u, w = 2 * np.pi * i / a, 2 * np.pi * j / b
r = 0.3 + 0.1 * np.cos(w)
points = np.stack([r * np.cos(u), r * np.sin(u), 0.1 * np.sin(w)], -1)
at = lambda i, j: (i % a) * b + j % b
t = np.concatenate([np.stack([at(i, j), at(i + 1, j), at(i + 1, j + 1)], -1),
                    np.stack([at(i, j), at(i + 1, j + 1), at(i, j + 1)], -1)])
assert len(t) == {LIMIT}
"""


def test_a_mesh_file_at_the_limit_loads_and_stops_on_ctrl_c(tmp_path):
    # It loads in about 3 s; the SIGINT comes 0.5 s in, as it is read or checked.
    path = tmp_path / "torus.stl"
    setup = TORUS + textwrap.dedent(f"""
    records = np.zeros(len(t), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = points[t]
    path = {str(path)!r}
    open(path, "wb").write(b"\\0" * 80 + struct.pack("<I", len(t)) + records.tobytes())
    assert len(dahm.Mesh.load(path).triangles) == {LIMIT}
    """)
    assert interrupted_within(setup, "dahm.Mesh.load(path)") < 1.5


def test_the_closedness_check_of_a_large_mesh_stops_on_ctrl_c():
    # The SIGINT comes while the core checks the mesh for closedness or
    # parry builds it (neither polled at first: a 2^20-triangle mesh
    # answered about 2.5 s late). The core is called directly: through
    # dahm.Mesh the SIGINT would come while Python still hands the triangles
    # over.
    setup = TORUS + "flat = ('mesh', points, 0.0, t.ravel().tolist(), np.eye(4))\n"
    assert interrupted_within(setup, "dahm._core.Scene(3, [flat], np.eye(4), 2, 1.0)") < 1.5
