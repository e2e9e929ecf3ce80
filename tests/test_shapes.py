"""Obstacle shapes (docs/algorithm.md §13): conservative rasterisation against
independent computations, exact collision against the bodies by hand, the
grid helpers, save/load and pickling."""

from __future__ import annotations

import itertools
import math
import pickle

import numpy as np
import pytest

import dahm
from conftest import frame, rot2, rot3


# ----------------------------------------------------------------- independent geometry
def cell_boxes(n: int, h: float, dim: int):
    """lo, hi (n, …, n, dim) of every cell's closed box, by the §4 layout."""
    d = 2 * h / n
    idx = np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), axis=-1)
    return -h + idx * d, -h + (idx + 1) * d


def sat_boxes(lo, hi, pose, half):
    """Separating-axis test of every cell box with a rotated box (vectorised)."""
    dim = len(half)
    c, e = (lo + hi) / 2, (hi - lo) / 2
    R, b = pose[:dim, :dim], pose[:dim, dim]
    axes = [np.eye(dim)[k] for k in range(dim)] + [R[:, k] for k in range(dim)]
    if dim == 3:
        axes += [w for a in np.eye(3) for v in R.T if np.linalg.norm(w := np.cross(a, v)) > 1e-9]
    ok = np.ones(lo.shape[:-1], dtype=bool)
    for a in axes:
        r1 = (e * np.abs(a)).sum(-1)
        r2 = (half * np.abs(R.T @ a)).sum()
        ok &= np.abs((b - c) @ a) <= r1 + r2 + 1e-12
    return ok


def box_distance(p, lo, hi):
    return np.linalg.norm(p - np.clip(p, lo, hi), axis=-1)


def segment_box_distance(a, b, lo, hi, steps: int = 80):
    """min over the segment of the distance to each box (convex in t: golden search)."""
    x, y = np.zeros(lo.shape[:-1]), np.ones(lo.shape[:-1])
    f = lambda t: box_distance(a + (b - a) * t[..., None], lo, hi)  # noqa: E731
    for _ in range(steps):
        m1, m2 = x + (y - x) / 3, y - (y - x) / 3
        left = f(m1) < f(m2)
        y = np.where(left, m2, y)
        x = np.where(left, x, m1)
    return np.minimum(f(x), np.minimum(f(np.zeros_like(x)), f(np.ones_like(x))))


def cube(half: float):
    v = np.array(list(itertools.product(*[(-half, half)] * 3)))[:, ::-1]  # bit 0 = x
    t = np.array(
        [
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ]
    )
    return v, t


# ----------------------------------------------------------------- rasterisation
@pytest.mark.parametrize("seed", range(4))
def test_rotated_boxes_rasterise_as_the_separating_axis_test(seed):
    rng = np.random.default_rng(seed)
    pose2 = frame(rot2(rng.uniform(0, 6)), rng.uniform(-0.5, 0.5, 2))
    half2 = rng.uniform(0.05, 0.5, 2)
    obs = dahm.Obstacles([dahm.Box(half2, pose2)], n=48, half_size=1.0)
    assert np.array_equal(obs.grid.occupancy, sat_boxes(*cell_boxes(48, 1.0, 2), pose2, half2))
    pose3 = frame(rot3(rng.normal(size=3), rng.uniform(0, 3)), rng.uniform(-0.4, 0.4, 3))
    half3 = rng.uniform(0.05, 0.4, 3)
    obs = dahm.Obstacles([dahm.Box(half3, pose3)], n=32, half_size=1.0)
    assert np.array_equal(obs.grid.occupancy, sat_boxes(*cell_boxes(32, 1.0, 3), pose3, half3))


def test_balls_and_capsules_rasterise_by_distance():
    rng = np.random.default_rng(4)
    for dim, n in ((2, 64), (3, 24)):
        c, r = rng.uniform(-0.5, 0.5, dim), rng.uniform(0.05, 0.4)
        lo, hi = cell_boxes(n, 1.0, dim)
        got = dahm.Obstacles([dahm.Ball(r, c)], n=n, half_size=1.0).grid.occupancy
        assert np.array_equal(got, box_distance(c, lo, hi) <= r)
        a, b, r = rng.uniform(-0.7, 0.7, dim), rng.uniform(-0.7, 0.7, dim), rng.uniform(0.02, 0.2)
        got = dahm.Obstacles([dahm.Capsule(a, b, r)], n=n, half_size=1.0).grid.occupancy
        want = segment_box_distance(a, b, lo, hi)
        clear = np.abs(want - r) > 1e-9  # the search is exact to ~1e-12; skip razor-thin ties
        assert np.array_equal(got[clear], (want <= r)[clear])


def test_a_rotated_mesh_rasterises_as_its_solid_and_a_file_loads_the_same(tmp_path):
    v, t = cube(0.3)
    pose = frame(rot3([1, 2, 0.5], 0.8), [0.1, -0.05, 0.2])
    mesh = dahm.Mesh(v, t, pose)
    got = dahm.Obstacles([mesh], n=32, half_size=1.0).grid.occupancy
    assert np.array_equal(got, sat_boxes(*cell_boxes(32, 1.0, 3), pose, np.full(3, 0.3)))
    # An STL and an OBJ file of the same cube give the same grid.
    world = v @ pose[:3, :3].T + pose[:3, 3]
    stl = tmp_path / "cube.stl"
    with open(stl, "w") as f:
        f.write("solid cube\n")
        for tri in t:
            f.write(" facet normal 0 0 0\n  outer loop\n")
            for p in world[tri]:
                f.write(f"   vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
            f.write("  endloop\n endfacet\n")
        f.write("endsolid cube\n")
    obj = tmp_path / "cube.obj"
    obj.write_text(
        "".join(f"v {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n" for p in world)
        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in t)
    )
    binary = tmp_path / "cube_binary.stl"
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
    rows = np.zeros(len(t), dtype=record)
    rows["vertices"] = world[t]
    binary.write_bytes(b"\0" * 80 + np.uint32(len(t)).tobytes() + rows.tobytes())
    for path in (stl, obj, binary):
        loaded = dahm.Mesh.load(path)
        assert len(loaded.triangles) == 12
        grid = dahm.Obstacles([loaded], n=32, half_size=1.0).grid.occupancy
        # The STL holds float32 coordinates: compare away from the boundary.
        assert (grid != got).sum() <= (0 if path.suffix == ".obj" else 8)
    assert np.allclose(dahm.Mesh.load(binary).vertices, dahm.Mesh.load(stl).vertices)
    with pytest.raises(FileNotFoundError):
        dahm.Mesh.load(tmp_path / "missing.stl")
    (tmp_path / "bad.ply").write_text("ply")
    with pytest.raises(dahm.DahmError, match="stl or .obj"):
        dahm.Mesh.load(tmp_path / "bad.ply")


def test_a_non_convex_polygon_and_a_hull_rasterise_as_their_solids():
    l_shape = [(-0.5, -0.5), (0.5, -0.5), (0.5, -0.1), (-0.1, -0.1), (-0.1, 0.5), (-0.5, 0.5)]
    pose = frame(rot2(0.4), [0.05, 0.1])
    got = dahm.Obstacles([dahm.Polygon(l_shape, pose)], n=64, half_size=1.0).grid.occupancy
    lo, hi = cell_boxes(64, 1.0, 2)
    parts = [(np.array([0.0, -0.3]), np.array([0.5, 0.2])), (np.array([-0.3, 0.0]), np.array([0.2, 0.5]))]
    want = np.zeros_like(got)
    for c, half in parts:
        want |= sat_boxes(lo, hi, frame(pose[:2, :2], pose[:2, :2] @ c + pose[:2, 2]), half)
    assert np.array_equal(got, want)
    # A convex hull of a box's corners is the box.
    corners = np.array(list(itertools.product((-0.2, 0.3), (-0.1, 0.4))))
    hull = dahm.Obstacles([dahm.ConvexHull(corners)], n=64, half_size=1.0).grid.occupancy
    box = dahm.Obstacles([dahm.Box([0.25, 0.25], frame(np.eye(2), [0.05, 0.15]))], n=64, half_size=1.0).grid.occupancy
    assert np.array_equal(hull, box)


def test_a_shape_touching_cell_faces_occupies_the_cells_beyond():
    # n = 8, h = 1: faces every 0.25. The box [-0.25, 0.5]^2 touches the cells beyond its faces.
    obs = dahm.Obstacles([dahm.Box([0.375, 0.375], frame(np.eye(2), [0.125, 0.125]))], n=8, half_size=1.0)
    assert obs.grid.occupancy.sum() == 25
    assert obs.grid.occupancy[2:7, 2:7].all()


def test_the_base_pose_builds_the_grid_in_the_base_frame():
    base = frame(rot2(math.pi / 2), [1.0, 0.0])
    # World (1, 0.5) is (0.5, 0) in a base at (1, 0) turned by 90 degrees.
    moved = dahm.Obstacles([dahm.Ball(0.2, [1.0, 0.5])], n=20, half_size=1.0, base=base)
    here = dahm.Obstacles([dahm.Ball(0.2, [0.5, 0.0])], n=20, half_size=1.0)
    assert np.array_equal(moved.grid.occupancy, here.grid.occupancy)
    assert np.array_equal(moved.base, base)


def test_poses_accept_objects_holding_a_matrix():
    class SE2:
        def __init__(self, g):
            self.A = g

    g = frame(rot2(0.3), [0.2, 0.1])
    a = dahm.Obstacles([dahm.Box([0.1, 0.2], SE2(g))], n=20, half_size=1.0)
    b = dahm.Obstacles([dahm.Box([0.1, 0.2], g)], n=20, half_size=1.0)
    assert np.array_equal(a.grid.occupancy, b.grid.occupancy)
    m = dahm.Manipulator.vgt(3)
    target = m.forward([1, 2, 3])
    assert dahm.solve(m, SE2(target), method="two-by-two").error == dahm.solve(m, target, method="two-by-two").error


def test_default_half_size_holds_every_shape():
    obs = dahm.Obstacles([dahm.Ball(0.1, [0.5, -0.2]), dahm.Box([0.1, 0.3])], n=10)
    assert obs.half_size == pytest.approx(0.6)


def test_bad_shapes_are_errors_naming_the_problem():
    with pytest.raises(dahm.DahmError, match="radius"):
        dahm.Ball(-1.0, [0, 0])
    with pytest.raises(dahm.DahmError, match="half extents"):
        dahm.Box([0.1, 0.0])
    with pytest.raises(dahm.DahmError, match="simple"):
        dahm.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])
    with pytest.raises(dahm.DahmError, match="line"):
        dahm.ConvexHull([(0, 0), (1, 1), (2, 2)])
    v, t = cube(0.2)
    with pytest.raises(dahm.DahmError, match="closed"):
        dahm.Mesh(v, t[1:])
    with pytest.raises(dahm.DahmError, match="vertices"):
        dahm.Mesh(v, t + 10)
    with pytest.raises(dahm.DahmError, match="pose"):
        dahm.Box([0.1, 0.1], pose=np.ones((3, 3)))
    with pytest.raises(dahm.DahmError, match="one dimension"):
        dahm.Obstacles([dahm.Ball(0.1, [0, 0]), dahm.Ball(0.1, [0, 0, 0])])
    with pytest.raises(dahm.DahmError, match="even"):
        dahm.Obstacles([dahm.Ball(0.1, [0, 0])], n=7)
    with pytest.raises(dahm.DahmError, match="shape"):
        dahm.Obstacles([np.zeros(2)])


# ----------------------------------------------------------------- exact collision
def convex_distance(p, corners):
    """Distance from p to the convex hull of 2D corners (0 inside)."""
    from dahm.plot import _hull2

    ring = _hull2(corners)
    edges = np.roll(ring, -1, axis=0) - ring
    if np.all(edges[:, 0] * (p[1] - ring[:, 1]) - edges[:, 1] * (p[0] - ring[:, 0]) >= 0):
        return 0.0
    t = np.clip(((p - ring) * edges).sum(1) / (edges**2).sum(1), 0, 1)
    return np.linalg.norm(ring + edges * t[:, None] - p, axis=1).min()


def test_exact_collision_is_the_body_against_the_shape():
    m = dahm.Manipulator.vgt(10)
    c, r = np.array([0.1, 0.45]), 0.08
    obs = dahm.Obstacles([dahm.Ball(r, c)], n=40, half_size=1.0)
    rng = np.random.default_rng(3)
    grid_only = 0
    for config in rng.integers(0, 8, size=(300, 10)):
        frames = m.module_frames(config)
        by_hand = next(
            (
                i
                for i, (mod, j) in enumerate(zip(m.modules, config))
                if convex_distance(c, mod.corners[j] @ frames[i][:2, :2].T + frames[i][:2, 2]) <= r
            ),
            None,
        )
        exact = obs.first_collision(m, config, collision="exact")
        assert exact == by_hand
        assert (obs.penalty(m, config, collision="exact") == 0) == (exact is None)
        grid = obs.first_collision(m, config)
        assert obs.grid.first_collision(m, config) == grid
        if exact is not None:
            assert grid is not None and grid <= exact  # the grid test is conservative
        grid_only += exact is None and grid is not None
    assert grid_only > 10


@pytest.mark.parametrize("method", ["paper", "ga"])
def test_exact_solves_are_exactly_free_and_grid_solves_unchanged(method):
    m = dahm.Manipulator.vgt(20)
    shapes = [dahm.Box([0.25, 0.05], frame(rot2(0.3), [0.2, 0.55])), dahm.Ball(0.12, [-0.35, 0.7])]
    obs = dahm.Obstacles(shapes, n=80, half_size=m.l_max)
    frames, configs = dahm.real_targets(m, obs, 3, seed=5, collision="exact")
    for config in configs:
        assert obs.first_collision(m, config, collision="exact") is None
    for k, target in enumerate(frames):
        exact = dahm.solve(m, target, obs, method=method, seed=k, collision="exact")
        assert exact.collision_free == (obs.first_collision(m, exact.config, collision="exact") is None)
        # The grid mode of an Obstacles is the paper's test on its grid.
        on_grid = dahm.solve(m, target, obs, method=method, seed=k)
        same = dahm.solve(m, target, obs.grid, method=method, seed=k)
        assert np.array_equal(on_grid.config, same.config)
        if method == "paper":
            assert exact.collision_free or exact.status != "ok"


def test_the_reference_takes_an_obstacles_as_its_grid():
    m = dahm.Manipulator.vgt(12)
    obs = dahm.Obstacles(
        [dahm.Box([0.2, 0.04], frame(rot2(0.2), [0.1, 0.35])), dahm.Ball(0.08, [-0.2, 0.4])], n=48, half_size=m.l_max
    )
    frames, _ = dahm.real_targets(m, obs, 3, seed=8)
    for k, target in enumerate(frames):
        a, b = dahm.solve(m, target, obs, seed=k), dahm.reference.solve(m, target, obs, seed=k)
        assert np.array_equal(a.config, b.config) and a.status == b.status


def test_exact_collision_needs_shapes():
    m = dahm.Manipulator.vgt(3)
    grid = dahm.ObstacleGrid.s_field(n=32)
    with pytest.raises(dahm.DahmError, match="needs a dahm.Obstacles"):
        dahm.solve(m, m.forward([0, 0, 0]), grid, collision="exact")
    with pytest.raises(dahm.DahmError, match="needs a dahm.Obstacles"):
        grid.first_collision(m, [0, 0, 0], collision="exact")
    with pytest.raises(dahm.DahmError, match="collision"):
        dahm.solve(m, m.forward([0, 0, 0]), grid, collision="bodies")
    obs3 = dahm.Obstacles([dahm.Ball(0.1, [0, 0, 0.5])], n=12)
    with pytest.raises(dahm.DahmError, match="3D"):
        dahm.solve(m, m.forward([0, 0, 0]), obs3, collision="exact")


def test_exact_3d_mesh_collision_is_bounded_by_the_grid():
    m = dahm.Manipulator.rps(8)
    v, t = cube(0.1)
    obs = dahm.Obstacles([dahm.Mesh(v, t, frame(rot3([1, 1, 0], 0.5), [0.05, -0.02, 0.45]))], n=32, half_size=1.0)
    rng = np.random.default_rng(1)
    hits = 0
    for config in rng.integers(0, 8, size=(200, 8)):
        exact = obs.first_collision(m, config, collision="exact")
        if exact is not None:
            hits += 1
            assert obs.first_collision(m, config) <= exact
        penalties = dahm.evaluate(m, m.forward(config), config[None], obs, collision="exact")[1]
        assert (penalties[0] == 0) == (exact is None)
    assert hits > 5


# ----------------------------------------------------------------- grid helpers
def test_cell_helpers_follow_the_cell_convention():
    grid = dahm.ObstacleGrid.empty(2, n=8, half_size=1.0)
    assert grid.cell_size == 0.25
    # Cell i holds (-h + i d, -h + (i+1) d]: 0 is the top of cell 3, 0.25 of cell 4.
    assert grid.cell_of([0.0, 0.25]).tolist() == [3, 4]
    assert grid.cell_of([[1e-9, -1.0 + 1e-9]]).tolist() == [[4, 0]]
    assert np.allclose(grid.cell_center([[0, 7]]), [[-0.875, 0.875]])
    centres = grid.cell_center(np.argwhere(np.ones((8, 8), bool)))
    assert np.array_equal(grid.cell_of(centres), np.argwhere(np.ones((8, 8), bool)))
    with pytest.raises(dahm.DahmError, match="case space"):
        grid.cell_of([1.5, 0.0])
    with pytest.raises(dahm.DahmError, match="index"):
        grid.cell_center([8, 0])


def test_occupancy_is_read_only():
    grid = dahm.ObstacleGrid.s_field(n=40)
    with pytest.raises(ValueError):
        grid.occupancy[0, 0] = True
    edited = grid.occupancy.copy()
    edited[0, 0] = True
    assert dahm.ObstacleGrid(edited, 1.5).occupancy.sum() == grid.occupancy.sum() + 1


def test_a_grid_from_an_image_has_x_along_columns_and_y_up(tmp_path):
    mpl_image = pytest.importorskip("matplotlib.image")
    pixels = np.ones((6, 6, 3))
    pixels[0, 4] = 0.0  # top row, fifth column: x = 4, y = 5
    pixels[5, 1] = 0.2  # bottom row, second column: x = 1, y = 0
    pixels[2, 2] = 0.7  # light grey: free at threshold 0.5
    path = tmp_path / "plan.png"
    mpl_image.imsave(path, pixels)
    grid = dahm.ObstacleGrid.from_image(path, half_size=1.5)
    assert sorted(map(tuple, np.argwhere(grid.occupancy))) == [(1, 0), (4, 5)]
    assert dahm.ObstacleGrid.from_image(path, 1.5, threshold=0.8).occupancy[2, 3]
    mpl_image.imsave(tmp_path / "odd.png", np.ones((5, 5, 3)))
    with pytest.raises(dahm.DahmError, match="even"):
        dahm.ObstacleGrid.from_image(tmp_path / "odd.png", 1.5)
    with pytest.raises(FileNotFoundError):
        dahm.ObstacleGrid.from_image(tmp_path / "missing.png", 1.5)


# ----------------------------------------------------------------- save, load, pickle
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


@pytest.mark.parametrize(
    "corners",
    [
        [[0, 0], [0, 0.05]],
        [[0, 0], [0, 0.025], [0, 0.05]],  # flat bodies in 2D: segments
        [[0, 0, 0], [0, 0, 0.05]],
        [[0, 0, 0], [0.02, 0, 0], [0, 0, 0.05]],  # and in 3D: a segment, a triangle
    ],
)
def test_flat_module_bodies_collide_as_their_points_hull(corners):
    dim = len(corners[0])
    g = np.eye(dim + 1)
    g[dim - 1, dim] = 0.05  # each module stacks 0.05 along its last axis
    m = dahm.Manipulator([dahm.Module.from_table([g], [np.array(corners, float)])] * 4)
    centre = np.zeros(dim)
    centre[dim - 1] = 0.075  # beside module 1, which spans 0.05 … 0.1
    for gap, want in ((0.011, None), (0.009, 1)):
        centre[dim - 2] = -gap  # off the body's side away from the triangle's extra corner
        obs = dahm.Obstacles([dahm.Ball(0.01, centre)], n=16, half_size=1.0)
        assert obs.first_collision(m, [0] * 4, collision="exact") == want
