"""Obstacle grid, benchmark fields and collision checking (docs/algorithm.md §4)."""

from __future__ import annotations

import itertools
import math
import sys

import numpy as np
import pytest

import dahm
from conftest import (
    PAPER_H,
    cube,
    field,
    frame,
    grid_pair,
    interrupted_within,
    manipulator,
    random_configs,
    random_grid,
    rot2,
    rot3,
)
from dahm import reference as ref


# ------------------------------------------------------------------- the fields
def spec_p_field(n: int) -> np.ndarray:
    """docs/algorithm.md §4 written out: pluses centred at (5 + 10a, 5 + 10b), 5 + 10a <= n - 2."""
    occ = np.zeros((n, n), dtype=bool)
    centres = [5 + 10 * a for a in range(n) if 5 + 10 * a <= n - 2]
    for x in centres:
        for y in centres:
            for dx, dy in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
                occ[x + dx, y + dy] = True
    return occ


def spec_s_field(n: int) -> np.ndarray:
    c = n // 2
    idx = np.arange(n)
    wall = ((idx >= c + 12) & (idx <= c + 14)) | ((idx >= c - 15) & (idx <= c - 13))
    span = (idx >= c - 15) & (idx <= c + 14)
    corner = ((idx >= c + 11) & (idx <= c + 15)) | ((idx >= c - 16) & (idx <= c - 12))
    fence = (wall[:, None] & span[None, :]) | (span[:, None] & wall[None, :])
    opening = corner[:, None] & corner[None, :]
    return fence & ~opening


def test_paper_field_counts():
    p = dahm.ObstacleGrid.p_field(2, 80, 1.5)
    s = dahm.ObstacleGrid.s_field(2, 80, 1.5)
    assert int(p.occupancy.sum()) == 320
    assert int(s.occupancy.sum()) == 264
    assert int(dahm.ObstacleGrid.p_field(3, 80, 1.5).occupancy.sum()) == 80 * 320
    assert int(dahm.ObstacleGrid.s_field(3, 80, 1.5).occupancy.sum()) == 80 * 264
    assert int(ref.ObstacleGrid.p_field(2).occupancy.sum()) == 320
    assert int(ref.ObstacleGrid.s_field(2).occupancy.sum()) == 264


def test_field_defaults_are_the_paper_ones():
    for method in ("p_field", "s_field", "empty"):
        g = getattr(dahm.ObstacleGrid, method)()
        assert (g.dim, g.n, g.half_size) == (2, 80, 1.5)
        assert g.occupancy.shape == (80, 80)
        assert g.occupancy.dtype == np.bool_
    assert not dahm.ObstacleGrid.empty(3, 32, 0.7).occupancy.any()


@pytest.mark.parametrize("n", [32, 40, 80, 34, 62])
def test_fields_follow_the_spec(n):
    np.testing.assert_array_equal(dahm.ObstacleGrid.p_field(2, n, 1.5).occupancy, spec_p_field(n))
    np.testing.assert_array_equal(dahm.ObstacleGrid.s_field(2, n, 1.5).occupancy, spec_s_field(n))


@pytest.mark.parametrize("n", [32, 40, 80])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kind", ["p", "s", "empty"])
def test_fields_agree_with_reference(kind, dim, n):
    pair = field(kind, dim, n, PAPER_H)
    a, b = pair.rust, pair.ref
    assert a.occupancy.shape == (n,) * dim
    np.testing.assert_array_equal(a.occupancy, b.occupancy)
    assert (a.dim, a.n, a.half_size) == (b.dim, b.n, b.half_size) == (dim, n, PAPER_H)


@pytest.mark.parametrize("n", [32, 40, 80])
@pytest.mark.parametrize("kind", ["p_field", "s_field"])
def test_3d_fields_are_extrusions(kind, n):
    occ2 = getattr(dahm.ObstacleGrid, kind)(2, n, 1.5).occupancy
    occ3 = getattr(dahm.ObstacleGrid, kind)(3, n, 1.5).occupancy
    ix, iy, iz = np.indices((n, n, n))
    np.testing.assert_array_equal(occ3[ix, iy, iz], occ2[iy, iz])


def test_s_field_leaves_the_base_and_the_openings_free():
    occ = dahm.ObstacleGrid.s_field(2, 80, 1.5).occupancy
    c = 40
    assert not occ[c - 12 : c + 12, c - 12 : c + 12].any()  # inside the fence
    for lo in (c + 11, c - 16):
        for lo2 in (c + 11, c - 16):
            assert not occ[lo : lo + 5, lo2 : lo2 + 5].any()  # the four corner openings
    assert occ[c, c + 12] and occ[c + 12, c] and occ[c, c - 13] and occ[c - 15, c]


def test_custom_grid_round_trips():
    rng = np.random.default_rng(3)
    occ = rng.random((6, 6, 6)) < 0.3
    g = dahm.ObstacleGrid(occ, 0.9)
    assert (g.dim, g.n, g.half_size) == (3, 6, 0.9)
    np.testing.assert_array_equal(g.occupancy, occ)
    # the grid keeps a copy of its input ...
    occ[:] = False
    assert g.occupancy.sum() > 0
    # ... and does not hand out its own storage
    out = g.occupancy
    saved = out.copy()
    try:
        out[:] = True
    except ValueError:
        pass
    np.testing.assert_array_equal(g.occupancy, saved)


def test_non_contiguous_and_fortran_occupancy():
    rng = np.random.default_rng(4)
    occ = rng.random((12, 12)) < 0.4
    g1 = dahm.ObstacleGrid(occ, 1.0)
    g2 = dahm.ObstacleGrid(np.asfortranarray(occ), 1.0)
    big = np.zeros((24, 12), dtype=bool)
    big[::2] = occ
    g3 = dahm.ObstacleGrid(big[::2], 1.0)
    np.testing.assert_array_equal(g2.occupancy, occ)
    np.testing.assert_array_equal(g3.occupancy, occ)
    m = dahm.Manipulator.vgt(8)
    for config in random_configs(m, 30, seed=1):
        assert g1.first_collision(m, config) == g2.first_collision(m, config) == g3.first_collision(m, config)


# ----------------------------------------------------------- the cell rule of docs/algorithm.md §4
def _probe_manipulator(dim, centre, radius):
    """A one-module manipulator whose area is the box [centre - radius, centre + radius]."""
    centre = np.asarray(centre, dtype=float)
    b = 2 * centre
    g = frame(np.eye(dim), b)
    corner = centre.copy()
    corner[0] += radius
    mod = dahm.Module.from_table(g[None], [np.array([corner])])
    rmod = ref.Module.from_table(g[None], [np.array([corner])])
    return dahm.Manipulator([mod]), ref.Manipulator([rmod])


def _spec_range(lo, hi, n, h):
    delta = (2 * h) / n
    first = max(math.ceil(lo / delta) + n // 2 - 1, 0)
    last = min(math.ceil(hi / delta) + n // 2 - 1, n - 1)
    return first, last


@pytest.mark.parametrize(
    "centre,radius,expect",
    [
        # n = 4, h = 1: cells (-1,-0.5], (-0.5,0], (0,0.5], (0.5,1]
        ((0.1, -0.7), 0.05, [(2, 2), (0, 0)]),
        ((0.25, 0.25), 0.25, [(1, 2), (1, 2)]),  # box ends exactly on the boundary 0.5
        ((0.375, 0.375), 0.125, [(2, 2), (2, 2)]),  # [0.25, 0.5]: 0.5 belongs to cell 2
        ((-0.75, 0.75), 0.25, [(0, 0), (2, 3)]),  # [-1, -0.5]: ceil(-2)+1 = -1 -> 0; -0.5 is in cell 0
        ((0.0625, 0.0), 3.0, [(0, 3), (0, 3)]),  # clipped
        ((3.0, 0.0), 0.1, None),  # outside: covers nothing
        ((-1.2, 0.0), 0.1, None),  # [-1.3, -1.1]: cell -1, clipped away
    ],
)
def test_cell_rule(centre, radius, expect):
    n, h = 4, 1.0
    m, rm = _probe_manipulator(2, centre, radius)
    c = np.asarray(centre)
    ranges = [_spec_range(c[k] - radius, c[k] + radius, n, h) for k in range(2)]
    if any(f > l for f, l in ranges):
        ranges = None
    assert ranges == expect
    for ix in range(n):
        for iy in range(n):
            occ = np.zeros((n, n), dtype=bool)
            occ[ix, iy] = True
            g = dahm.ObstacleGrid(occ, h)
            rg = ref.ObstacleGrid(occ, h)
            covered = expect is not None and expect[0][0] <= ix <= expect[0][1] and expect[1][0] <= iy <= expect[1][1]
            assert g.first_collision(m, [0]) == (0 if covered else None), (ix, iy)
            assert rg.first_collision(rm, [0]) == (0 if covered else None), (ix, iy)
            assert g.collision_cells(m, [0]) == int(covered)


def test_cell_rule_3d_and_union_count():
    """C* counts the cells of the union of module areas once."""
    n, h = 8, 1.0
    occ = np.ones((n, n, n), dtype=bool)
    g = dahm.ObstacleGrid(occ, h)
    m, rm = _probe_manipulator(3, (0.125, 0.125, 0.125), 0.25)
    # box [-0.125, 0.375]^3, Δ = 0.25: ceil(-0.5) + 3 = 3 … ceil(1.5) + 3 = 5 → 3 cells per axis
    assert g.collision_cells(m, [0]) == 27
    two = dahm.Manipulator([m.modules[0], m.modules[0]])
    # second module: centre (0.375,)*3 → box [0.125, 0.625]: cells 4 … 6; overlap 4 … 5
    assert g.collision_cells(two, [0, 0]) == 27 + 27 - 8
    assert ref.ObstacleGrid(occ, h).collision_cells(ref.Manipulator([rm.modules[0]] * 2), [0, 0]) == 46
    assert g.first_collision(two, [0, 0]) == 0
    occ2 = np.zeros((n, n, n), dtype=bool)
    occ2[6, 6, 6] = True  # only in the second module's area
    assert dahm.ObstacleGrid(occ2, h).first_collision(two, [0, 0]) == 1
    assert dahm.ObstacleGrid(occ2, h).collision_cells(two, [0, 0]) == 1


# -------------------------------------------------------- agreement with the reference
def _check_agreement(m_pair, g_pair, configs):
    m, rm = m_pair.rust, m_pair.ref
    g, rg = g_pair.rust, g_pair.ref
    hits = 0
    for config in configs:
        fc = g.first_collision(m, config)
        assert fc == rg.first_collision(rm, config), config
        cells = g.collision_cells(m, config)
        assert cells == rg.collision_cells(rm, config), config
        assert isinstance(cells, int)
        assert (fc is None) == (cells == 0)
        hits += fc is not None
    return hits


PAPER_AGREEMENT = [
    ("vgt20", "p", 2, 1.5),
    ("vgt20", "s", 2, 1.5),
    ("rps20", "p", 3, 1.5),
    ("rps20", "s", 3, 1.5),
    ("vgt-dissimilar", "s", 2, 1.5),
    ("rps-dissimilar", "p", 3, 1.5),
    ("vgt-three12", "s", 2, 1.5),
    ("vgt-table", "p", 2, 1.5),
    ("rps-table", "s", 3, 0.6),
    ("vgt7", "s", 2, 0.6),
    ("rps11", "s", 3, 0.9),
]


@pytest.mark.parametrize("m_name,kind,dim,half_size", PAPER_AGREEMENT)
def test_collisions_agree_on_fields(m_name, kind, dim, half_size):
    m_pair = manipulator(m_name)
    g_pair = field(kind, dim, 80, half_size)
    configs = random_configs(m_pair.rust, 150, seed=11)
    hits = _check_agreement(m_pair, g_pair, configs)
    assert hits > 0  # the sample exercises collisions


@pytest.mark.parametrize("m_name,kind,dim,half_size", PAPER_AGREEMENT[:4])
def test_collisions_agree_on_real_targets(m_name, kind, dim, half_size):
    """Collision-free configurations too (random ones mostly collide)."""
    m_pair = manipulator(m_name)
    g_pair = field(kind, dim)
    _, configs = dahm.real_targets(m_pair.rust, g_pair.rust, 25, 5)
    _check_agreement(m_pair, g_pair, configs)
    for config in configs:
        assert g_pair.rust.first_collision(m_pair.rust, config) is None


@pytest.mark.parametrize("seed", range(12))
def test_collisions_agree_on_random_grids(seed):
    rng = np.random.default_rng(1000 + seed)
    dim = 2 if seed % 2 == 0 else 3
    names = (
        ["vgt20", "vgt-dissimilar", "vgt-table", "vgt7"]
        if dim == 2
        else ["rps20", "rps-dissimilar", "rps-table", "rps11"]
    )
    m_pair = manipulator(names[seed // 2 % 4])
    n = int(rng.choice([2, 4, 6, 10, 16, 24, 40]))
    # small half sizes put most of the manipulator outside the case space
    half_size = float(rng.choice([0.05, 0.2, 0.5, 1.0, 1.5, 3.0]) * rng.uniform(0.7, 1.3))
    density = float(rng.choice([0.02, 0.1, 0.5, 0.9]))
    g_pair = random_grid(rng, dim, n, half_size, density)
    configs = random_configs(m_pair.rust, 60, seed=seed)
    _check_agreement(m_pair, g_pair, configs)


@pytest.mark.parametrize("half_size", [0.01, 0.07, 0.3, 0.9])
def test_collisions_agree_reaching_outside_the_case_space(half_size):
    rng = np.random.default_rng(int(half_size * 1000))
    for m_name, dim in (("vgt20", 2), ("rps20", 3)):
        g_pair = random_grid(rng, dim, 8, half_size, 0.3)
        m_pair = manipulator(m_name)
        configs = random_configs(m_pair.rust, 40, seed=3)
        _check_agreement(m_pair, g_pair, configs)
        # a fully occupied small grid: only the modules inside it collide
        full = grid_pair(np.ones((8,) * dim, dtype=bool), half_size)
        _check_agreement(m_pair, full, configs)
        assert full.rust.first_collision(m_pair.rust, configs[0]) == 0  # module 0 starts at the base


@pytest.mark.parametrize("m_name,dim", [("vgt20", 2), ("rps20", 3), ("vgt-dissimilar", 2), ("rps-table", 3)])
def test_empty_grid_has_no_collision(m_name, dim):
    m = manipulator(m_name).rust
    g = dahm.ObstacleGrid.empty(dim, 40, 1.5)
    for config in random_configs(m, 50, seed=2):
        assert g.first_collision(m, config) is None
        assert g.collision_cells(m, config) == 0


def test_first_collision_is_the_first_colliding_module():
    """Checked module by module with one-module prefixes of the same chain."""
    pair = manipulator("vgt20")
    m = pair.rust
    g = dahm.ObstacleGrid.s_field(2)
    rg = ref.ObstacleGrid.s_field(2)
    for config in random_configs(m, 40, seed=9):
        fc = g.first_collision(m, config)
        collides = [rg.module_collides(pair.ref, config, i) for i in range(m.n_modules)]
        expected = collides.index(True) if any(collides) else None
        assert fc == expected


def test_first_collision_accepts_lists_and_returns_python_ints():
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.p_field(2)
    found = None
    for config in random_configs(m, 50, seed=1):
        fc = g.first_collision(m, list(int(j) for j in config))
        if fc is not None:
            found = fc
            assert type(fc) is int
            assert 0 <= fc < 20
    assert found is not None


# --------------------------------------- shapes: errors and Ctrl-C
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_stops_building_a_fine_scene():
    # 300 balls on a 512³ grid take ~15 s to rasterise (40 take 2 s here):
    # an answer within 5 s means the work stopped, not that it ended.
    setup = """
        import sys, dahm
        balls = [dahm.Ball(0.2, [0.002 * i - 0.3, 0, 0]) for i in range(300)]
        """
    assert interrupted_within(setup, "dahm.Obstacles(balls, n=512, half_size=1.0)") < 5


@pytest.mark.parametrize(
    "points",
    [
        [[0.1, 0.1]] * 3,
        [[0.0, 0.0], [0.1, 0.1], [0.2, 0.2]],
        [[0.1, 0.1, 0.1]] * 4,
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
    ],
)
def test_a_degenerate_convex_hull_is_an_error_not_a_crash(points):
    # Found by fuzzing: parry's hull asserts on point sets that span no area/volume.
    with pytest.raises(dahm.DahmError, match="convex hull"):
        dahm.Obstacles([dahm.ConvexHull(np.array(points, dtype=float) * 0.1)], n=16, half_size=1.0)


# ---------------------------------- shapes (docs/algorithm.md §13)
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
    from dahm._hull import hull2

    ring = hull2(corners)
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


def test_obstacles_for_a_manipulator_cover_its_extent():
    m = dahm.Manipulator.vgt(10)
    ball = dahm.Ball(0.05, [0.2, 0.3])
    assert dahm.Obstacles([ball], n=40).half_size < m.reach  # sized to the shapes alone
    grid = dahm.Obstacles([ball], n=40, manipulator=m)
    assert grid.half_size == m.extent > m.reach  # a VGT's top corners lie beside its end
    assert dahm.Obstacles([ball], n=40, half_size=2.0, manipulator=m).half_size == 2.0
    # A chain built from tables: the extent bound, not the length of its all-first configuration.
    mod = dahm.Module.vgt()
    table = dahm.Module.from_table(mod.frames[::-1], mod.corners[::-1])
    chain = dahm.Manipulator([table] * 15)
    assert dahm.Obstacles([ball], n=40, manipulator=chain).half_size == chain.extent > chain.reach > 1.0


def test_obstacles_for_a_manipulator_of_another_dimension_are_refused():
    with pytest.raises(dahm.InvalidInputError, match="3D"):
        dahm.Obstacles([dahm.Ball(0.1, [0.0, 1.0])], manipulator=dahm.Manipulator.rps(5))


def test_a_polygon_on_one_line_is_refused_not_an_obstacle_only_the_grid_sees():
    # Its grid marked cells while the exact test met nothing there.
    with pytest.raises(dahm.InvalidInputError, match="must enclose an area: its 3 points lie on one line"):
        dahm.Polygon([(0.2, 0.0), (0.6, 0.0), (1.0, 0.0)])
    # A bow tie has zero signed area too, and is named for its crossing.
    with pytest.raises(dahm.InvalidInputError, match="edges 0 and 2 cross"):
        dahm.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])
