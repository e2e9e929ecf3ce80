"""Obstacle grid, benchmark fields and collision checking (docs/algorithm.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dahm
from conftest import (
    PAPER_H,
    field,
    frame,
    grid_pair,
    manipulator,
    random_configs,
    random_grid,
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
