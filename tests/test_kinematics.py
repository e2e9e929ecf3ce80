"""Modules, manipulators and the distance D (docs/algorithm.md §1, §2, §3)."""

from __future__ import annotations

import copy
import itertools
import math
import zlib

import numpy as np
import pytest

import dahm
from conftest import (
    MANIPULATOR_SPECS,
    MODULE_SPECS,
    PAPER_STATES,
    THREE_STATES,
    W,
    frame,
    manipulator,
    module_pair,
    random_configs,
    random_frame,
    rot2,
    rot3,
)
from dahm import reference as ref

TOL = 1e-12
IMPLS = {"rust": dahm, "ref": ref}


# ------------------------------------------------------------------ docs/algorithm.md §2 check values
@pytest.mark.parametrize("impl", sorted(IMPLS))
def test_vgt_check_values(impl):
    mod = IMPLS[impl].Module.vgt()
    assert mod.n_configs == 8
    frames = np.asarray(mod.frames)
    assert frames.shape == (8, 3, 3)
    np.testing.assert_allclose(frames[0][:2, 2], [-W / 2, W * math.sqrt(3) / 2], atol=TOL)
    np.testing.assert_allclose(frames[0][:2, :2], np.eye(2), atol=TOL)
    np.testing.assert_allclose(frames[7][:2, 2], [-W / 2, math.sqrt(2) * W], atol=TOL)
    np.testing.assert_allclose(frames[7][:2, :2], np.eye(2), atol=TOL)
    np.testing.assert_array_equal(frames[:, 2, :], np.tile([0.0, 0.0, 1.0], (8, 1)))


@pytest.mark.parametrize("impl", sorted(IMPLS))
@pytest.mark.parametrize("states", [PAPER_STATES, THREE_STATES], ids=["2-states", "3-states"])
def test_rps_equal_legs_translate(impl, states):
    mod = IMPLS[impl].Module.rps(a=W, b=W, legs=(states,) * 3)
    n = len(states)
    assert mod.n_configs == n**3
    frames = np.asarray(mod.frames)
    for s, length in enumerate(states):
        j = (s * n + s) * n + s  # every leg in state s
        np.testing.assert_allclose(frames[j][:3, 3], [0.0, 0.0, length], atol=TOL)
        np.testing.assert_allclose(frames[j][:3, :3], np.eye(3), atol=TOL)


@pytest.mark.parametrize("impl", sorted(IMPLS))
@pytest.mark.parametrize("builder", ["vgt", "rps"])
def test_paper_manipulator_lengths(impl, builder):
    m = getattr(IMPLS[impl].Manipulator, builder)(20)
    assert abs(m.l_min - 1.0) <= TOL
    assert abs(m.l_max - 1.5) <= TOL
    assert m.n_modules == 20
    assert m.dim == (2 if builder == "vgt" else 3)


def test_default_manipulators_are_the_paper_ones():
    for builder in ("vgt", "rps"):
        m = getattr(dahm.Manipulator, builder)()
        assert m.n_modules == 20
        assert abs(m.l_min - 1.0) <= TOL and abs(m.l_max - 1.5) <= TOL


# -------------------------------------------------------- geometry checked from docs/algorithm.md §2
def _digits(j, radices):
    out = []
    for n in reversed(radices):
        out.append(j % n)
        j //= n
    return out[::-1]


@pytest.mark.parametrize("impl", sorted(IMPLS))
def test_vgt_mixed_radix_and_geometry(impl):
    """Distinct states per actuator (given unsorted) tell which lengths give which j."""
    w = 1.1 / 20
    ad = [1.3 / 20, 1.0 / 20]  # unsorted on purpose: the constructor sorts
    ac = [1.4 / 20, 1.2 / 20, 1.3 / 20]
    bc = [1.15 / 20, 1.05 / 20]
    mod = IMPLS[impl].Module.vgt(link=w, ad=ad, ac=ac, bc=bc)
    states = [sorted(ad), sorted(ac), sorted(bc)]
    radices = [2, 3, 2]
    assert mod.n_configs == 12
    frames = np.asarray(mod.frames)
    for j in range(12):
        s_ad, s_ac, s_bc = _digits(j, radices)
        A, B, C, D = np.asarray(mod.corners[j])
        np.testing.assert_allclose(A, [-w / 2, 0.0], atol=TOL)
        np.testing.assert_allclose(B, [w / 2, 0.0], atol=TOL)
        assert abs(np.linalg.norm(D - A) - states[0][s_ad]) <= TOL
        assert abs(np.linalg.norm(C - A) - states[1][s_ac]) <= TOL
        assert abs(np.linalg.norm(C - B) - states[2][s_bc]) <= TOL
        assert abs(np.linalg.norm(C - D) - w) <= TOL
        assert C[1] > 0  # left of A→B
        u, v = C - A, D - A
        assert u[0] * v[1] - u[1] * v[0] > 0  # D on the left of A→C
        g = frames[j]
        np.testing.assert_allclose(g[:2, 2], (C + D) / 2, atol=TOL)
        x = (C - D) / np.linalg.norm(C - D)
        np.testing.assert_allclose(g[:2, 0], x, atol=TOL)
        np.testing.assert_allclose(g[:2, 1], [-x[1], x[0]], atol=TOL)
        assert abs(np.linalg.det(g[:2, :2]) - 1.0) <= TOL


@pytest.mark.parametrize("impl", sorted(IMPLS))
def test_rps_mixed_radix_and_geometry(impl):
    a, b = 1 / 20, 0.9 / 20
    legs = [[1.2 / 20, 1.0 / 20], [1.1 / 20, 1.4 / 20, 1.25 / 20], [1.5 / 20, 1.05 / 20]]
    mod = IMPLS[impl].Module.rps(a=a, b=b, legs=legs)
    states = [sorted(leg) for leg in legs]
    radices = [2, 3, 2]
    assert mod.n_configs == 12
    frames = np.asarray(mod.frames)
    for j in range(12):
        digits = _digits(j, radices)
        corners = np.asarray(mod.corners[j])
        assert corners.shape == (6, 3)
        A, B = corners[:3], corners[3:]
        for i in range(3):
            phi = 2 * math.pi * i / 3
            radial = np.array([math.cos(phi), math.sin(phi), 0.0])
            np.testing.assert_allclose(A[i], a * radial, atol=TOL)
            assert abs(np.linalg.norm(B[i] - A[i]) - states[i][digits[i]]) <= TOL
            # leg i stays in the vertical plane through z and A_i
            assert abs(np.dot(B[i], np.cross([0.0, 0.0, 1.0], radial))) <= TOL
            assert B[i][2] > 0
        for i, k in ((0, 1), (1, 2), (2, 0)):
            assert abs(np.linalg.norm(B[i] - B[k]) - math.sqrt(3) * b) <= 1e-10
        g = frames[j]
        centroid = B.mean(axis=0)
        np.testing.assert_allclose(g[:3, 3], centroid, atol=TOL)
        z = np.cross(B[1] - B[0], B[2] - B[0])
        np.testing.assert_allclose(g[:3, 2], z / np.linalg.norm(z), atol=1e-10)
        x = (B[0] - centroid) / np.linalg.norm(B[0] - centroid)
        np.testing.assert_allclose(g[:3, 0], x, atol=1e-10)
        np.testing.assert_allclose(g[:3, 1], np.cross(g[:3, 2], g[:3, 0]), atol=1e-10)


@pytest.mark.parametrize("impl", sorted(IMPLS))
@pytest.mark.parametrize("name", sorted(MODULE_SPECS))
def test_offline_tables_follow_their_definition(impl, name):
    """[3.1 (4)], App. B: C_j = b_j / 2, R_j = max corner distance, g_mean = (b_m, polar(M))."""
    pair = module_pair(MODULE_SPECS[name])
    mod = getattr(pair, impl)
    frames = np.asarray(mod.frames)
    d = frames.shape[1] - 1
    centers = np.asarray(mod.centers)
    np.testing.assert_allclose(centers, frames[:, :d, d] / 2, atol=TOL)
    for j in range(mod.n_configs):
        corners = np.asarray(mod.corners[j])
        assert abs(mod.radii[j] - np.max(np.linalg.norm(corners - centers[j], axis=1))) <= TOL
    g = np.asarray(mod.mean_frame)
    np.testing.assert_allclose(g[:d, d], frames[:, :d, d].mean(axis=0), atol=TOL)
    M = frames[:, :d, :d].mean(axis=0)
    U, _, Vt = np.linalg.svd(M)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    np.testing.assert_allclose(g[:d, :d], R, atol=1e-10)
    np.testing.assert_allclose(g[:d, :d].T @ g[:d, :d], np.eye(d), atol=1e-12)
    assert np.linalg.det(g[:d, :d]) > 0


# --------------------------------------------------------------- Rust vs reference
@pytest.mark.parametrize("name", sorted(MODULE_SPECS))
def test_module_tables_agree(name):
    pair = module_pair(MODULE_SPECS[name])
    a, b = pair.rust, pair.ref
    assert a.dim == b.dim
    assert a.n_configs == b.n_configs
    np.testing.assert_allclose(a.frames, b.frames, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.centers, b.centers, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.radii, b.radii, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.mean_frame, b.mean_frame, rtol=0, atol=TOL)
    assert len(a.corners) == len(b.corners) == a.n_configs
    for ca, cb in zip(a.corners, b.corners):
        assert np.asarray(ca).shape == np.asarray(cb).shape
        np.testing.assert_allclose(ca, cb, rtol=0, atol=TOL)
    assert np.asarray(a.frames).shape == (a.n_configs, a.dim + 1, a.dim + 1)
    assert np.asarray(a.centers).shape == (a.n_configs, a.dim)
    assert np.asarray(a.radii).shape == (a.n_configs,)
    assert np.asarray(a.mean_frame).shape == (a.dim + 1, a.dim + 1)


KINEMATIC_MANIPULATORS = [
    "vgt20",
    "rps20",
    "vgt11",
    "vgt-dissimilar",
    "rps-dissimilar",
    "vgt-three12",
    "rps-three12",
    "vgt-table",
    "rps-table",
    "vgt1",
]


@pytest.mark.parametrize("name", KINEMATIC_MANIPULATORS)
def test_manipulator_properties_agree(name):
    pair = manipulator(name)
    a, b = pair.rust, pair.ref
    assert a.dim == b.dim
    assert a.n_modules == b.n_modules == len(MANIPULATOR_SPECS[name])
    assert a.n_configs == b.n_configs
    assert abs(a.l_min - b.l_min) <= TOL
    assert abs(a.l_max - b.l_max) <= TOL
    assert len(a.modules) == a.n_modules
    assert a.module_configs == tuple(mod.n_configs for mod in b.modules)
    for ma, mb in zip(a.modules, b.modules):
        np.testing.assert_allclose(ma.frames, mb.frames, rtol=0, atol=TOL)


@pytest.mark.parametrize("name", KINEMATIC_MANIPULATORS)
def test_forward_and_module_frames_agree(name):
    pair = manipulator(name)
    a, b = pair.rust, pair.ref
    d = a.dim
    configs = random_configs(a, 60, seed=zlib.crc32(name.encode()))
    configs[0] = 0
    configs[1] = np.array(a.module_configs) - 1
    for config in configs:
        fa, fb = a.forward(config), b.forward(config)
        assert fa.shape == (d + 1, d + 1) and fa.dtype == np.float64
        np.testing.assert_allclose(fa, fb, rtol=0, atol=TOL)
        mfa, mfb = a.module_frames(config), b.module_frames(config)
        assert mfa.shape == (a.n_modules + 1, d + 1, d + 1)
        np.testing.assert_allclose(mfa, mfb, rtol=0, atol=TOL)
        np.testing.assert_array_equal(mfa[0], np.eye(d + 1))
        np.testing.assert_allclose(mfa[-1], fa, rtol=0, atol=TOL)
        # the end frame is g(1) ∘ … ∘ g(N), built here from the module tables
        g = np.eye(d + 1)
        for k, (mod, j) in enumerate(zip(a.modules, config)):
            g = g @ np.asarray(mod.frames)[j]
            np.testing.assert_allclose(mfa[k + 1], g, rtol=0, atol=TOL)
        # rigid
        R = fa[:d, :d]
        np.testing.assert_allclose(R.T @ R, np.eye(d), atol=1e-12)
        assert abs(np.linalg.det(R) - 1.0) <= 1e-12


@pytest.mark.parametrize("name", ["vgt20", "rps20", "vgt-dissimilar"])
def test_l_min_l_max_are_the_extreme_configurations(name):
    # Modules built from actuators: the paper's L_min and L_max (docs/algorithm.md §3.2).
    m = manipulator(name).rust
    d = m.dim
    lo = m.forward(np.zeros(m.n_modules, dtype=np.int64))
    hi = m.forward(np.array(m.module_configs) - 1)
    assert abs(np.linalg.norm(lo[:d, d]) - m.l_min) <= TOL
    assert abs(np.linalg.norm(hi[:d, d]) - m.l_max) <= TOL


def test_a_chain_with_a_table_module_is_measured_by_its_module_offsets():
    # docs/algorithm.md §16.5: the sums of the shortest and longest end offsets, in any row order.
    pair = manipulator("vgt-table")
    m, d = pair.rust, pair.rust.dim
    offsets = [np.linalg.norm(x.frames[:, :d, d], axis=1) for x in m.modules]
    assert m.l_min == pytest.approx(sum(o.min() for o in offsets), abs=TOL)
    assert m.l_max == pytest.approx(sum(o.max() for o in offsets), abs=TOL)
    assert m.reach == pytest.approx(m.l_max, abs=TOL)
    assert (pair.ref.l_min, pair.ref.l_max) == pytest.approx((m.l_min, m.l_max), abs=TOL)
    table = m.modules[-1]
    order = np.random.default_rng(3).permutation(table.n_configs)
    shuffled = dahm.Module.from_table(table.frames[order], [table.corners[j] for j in order])
    again = dahm.Manipulator([*m.modules[:-1], shuffled])
    assert (again.l_min, again.l_max, again.reach) == pytest.approx((m.l_min, m.l_max, m.reach), abs=TOL)


def test_n_configs():
    assert dahm.Module.vgt().n_configs == 8
    assert dahm.Module.rps().n_configs == 8
    assert dahm.Module.vgt(ad=THREE_STATES, ac=THREE_STATES, bc=THREE_STATES).n_configs == 27
    assert dahm.Module.rps(legs=(THREE_STATES,) * 3).n_configs == 27
    assert dahm.Module.vgt(ad=(1 / 20,), ac=THREE_STATES, bc=PAPER_STATES).n_configs == 6
    for builder in ("vgt", "rps"):
        m = getattr(dahm.Manipulator, builder)(20)
        assert m.n_configs == 8**20
        assert isinstance(m.n_configs, int)
        assert m.module_configs == (8,) * 20
        assert isinstance(m.module_configs, tuple)
    m = manipulator("vgt-dissimilar").rust
    assert m.n_configs == math.prod(m.module_configs) == manipulator("vgt-dissimilar").ref.n_configs
    m = manipulator("vgt-three12").rust
    assert m.n_configs == 27**12
    m = dahm.Manipulator.vgt(40)
    assert m.n_configs == 8**40  # exact, larger than any machine integer


def test_manipulator_of_dissimilar_modules_keeps_them():
    pair = manipulator("vgt-dissimilar")
    specs = MANIPULATOR_SPECS["vgt-dissimilar"]
    for mod, spec in zip(pair.rust.modules, specs):
        np.testing.assert_allclose(mod.frames, module_pair(spec).ref.frames, atol=TOL)


# -------------------------------------------------------------------- distance
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("L", [0.1, 0.0, 0.37, 2.0])
def test_distance_agrees_with_reference(dim, L):
    rng = np.random.default_rng(100 + dim)
    for _ in range(200):
        g1, g2 = random_frame(rng, dim), random_frame(rng, dim)
        a = dahm.distance(g1, g2, L=L)
        b = ref.distance(g1, g2, L=L)
        assert isinstance(a, float)
        assert abs(a - b) <= TOL
        # docs/algorithm.md §1 written out
        d = dim
        theta = ref.rotation_angle(g1[:d, :d].T @ g2[:d, :d])
        assert 0.0 <= theta <= math.pi
        expected = math.sqrt(np.sum((g1[:d, d] - g2[:d, d]) ** 2) + L * L * theta * theta)
        assert abs(a - expected) <= TOL


def test_distance_default_L_is_0_1():
    g1 = frame(rot2(0.5), [0.0, 0.0])
    g2 = np.eye(3)
    assert abs(dahm.distance(g1, g2) - 0.05) <= TOL
    assert abs(ref.distance(g1, g2) - 0.05) <= TOL


@pytest.mark.parametrize("dim", [2, 3])
def test_distance_properties(dim):
    rng = np.random.default_rng(7 + dim)
    for _ in range(100):
        g1, g2, h = (random_frame(rng, dim) for _ in range(3))
        d12 = dahm.distance(g1, g2)
        assert d12 >= 0
        assert abs(d12 - dahm.distance(g2, g1)) <= TOL  # symmetric
        assert dahm.distance(g1, g1) <= 1e-7  # zero on identical
        # left invariance D(h g1, h g2) = D(g1, g2)
        assert abs(dahm.distance(h @ g1, h @ g2) - d12) <= 1e-9
    assert dahm.distance(np.eye(dim + 1), np.eye(dim + 1)) == 0.0


@pytest.mark.parametrize("theta", [1e-9, 1e-4, 0.3, 1.0, 2.5, math.pi - 1e-6, math.pi])
@pytest.mark.parametrize("L", [0.1, 0.7])
def test_distance_of_a_pure_rotation_2d(theta, L):
    for sign in (1, -1):
        g = frame(rot2(sign * theta), [0.0, 0.0])
        got = dahm.distance(np.eye(3), g, L=L)
        assert abs(got - L * theta) <= 1e-12 * max(1.0, L * theta) + 1e-15 * L
        assert abs(ref.distance(np.eye(3), g, L=L) - L * theta) <= 1e-12


@pytest.mark.parametrize("theta", [0.7, 4.0, 2 * math.pi - 0.2])
def test_distance_2d_angle_wraps_into_0_pi(theta):
    g = frame(rot2(theta), [0.0, 0.0])
    wrapped = abs(math.atan2(math.sin(theta), math.cos(theta)))
    assert abs(dahm.distance(np.eye(3), g, L=1.0) - wrapped) <= 1e-12


@pytest.mark.parametrize("theta", [1e-9, 1e-6, 0.3, 1.0, 2.5, math.pi - 1e-5])
@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 0, 0), (1, 2, 3), (-0.3, 0.5, -2)])
def test_distance_of_a_pure_rotation_3d(theta, axis):
    """The axis-angle norm θ, not the Frobenius norm √2·θ, well conditioned near 0."""
    L = 0.1
    g = frame(rot3(axis, theta), [0.0, 0.0, 0.0])
    got = dahm.distance(np.eye(4), g, L=L)
    assert abs(got - L * theta) <= 1e-11 * L * theta + 1e-13 * L
    assert abs(ref.distance(np.eye(4), g, L=L) - L * theta) <= 1e-11 * L * theta + 1e-13 * L


@pytest.mark.parametrize("dim", [2, 3])
def test_distance_of_a_pure_translation_and_a_combination(dim):
    b = np.array([0.3, -0.4, 1.2][:dim])
    g = frame(np.eye(dim), b)
    assert abs(dahm.distance(np.eye(dim + 1), g) - np.linalg.norm(b)) <= TOL
    theta = 0.8
    R = rot2(theta) if dim == 2 else rot3((0, 1, 1), theta)
    g = frame(R, b)
    L = 0.25
    expected = math.sqrt(float(np.dot(b, b)) + (L * theta) ** 2)
    assert abs(dahm.distance(np.eye(dim + 1), g, L=L) - expected) <= TOL
    # the rotation is R1ᵀ R2: moving both frames by the same rotation leaves D unchanged
    h = frame(R, np.zeros(dim))
    assert abs(dahm.distance(h, h @ g, L=L) - expected) <= TOL


def test_distance_with_L_zero_ignores_rotation():
    g = frame(rot3((1, 1, 0), 2.0), [0.1, 0.2, 0.2])
    assert abs(dahm.distance(np.eye(4), g, L=0.0) - 0.3) <= TOL


# ------------------------------------------------------------ inputs are not mutated
def test_inputs_are_not_mutated():
    ad = [1.5 / 20, 1.0 / 20]  # unsorted
    ac = [1.0 / 20, 1.5 / 20]
    bc = (1.5 / 20, 1.0 / 20)
    saved = (list(ad), list(ac), tuple(bc))
    dahm.Module.vgt(link=W, ad=ad, ac=ac, bc=bc)
    assert (ad, ac, bc) == saved
    legs = [[1.5 / 20, 1.0 / 20], [1.0 / 20, 1.5 / 20], [1.5 / 20, 1.0 / 20]]
    legs_saved = copy.deepcopy(legs)
    dahm.Module.rps(legs=legs)
    assert legs == legs_saved
    states_arr = np.array([1.5 / 20, 1.0 / 20])
    dahm.Module.vgt(ad=states_arr)
    np.testing.assert_array_equal(states_arr, [1.5 / 20, 1.0 / 20])

    from conftest import _table_data

    frames, corners = _table_data("planar-arm")
    frames_saved, corners_saved = frames.copy(), [c.copy() for c in corners]
    dahm.Module.from_table(frames, corners)
    np.testing.assert_array_equal(frames, frames_saved)
    for c, s in zip(corners, corners_saved):
        np.testing.assert_array_equal(c, s)

    modules = [dahm.Module.vgt()] * 3
    modules_saved = list(modules)
    dahm.Manipulator(modules)
    assert modules == modules_saved

    m = dahm.Manipulator.vgt(5)
    config = np.array([7, 0, 3, 2, 5])
    config_list = [7, 0, 3, 2, 5]
    m.forward(config)
    m.module_frames(config)
    m.forward(config_list)
    np.testing.assert_array_equal(config, [7, 0, 3, 2, 5])
    assert config_list == [7, 0, 3, 2, 5]

    g1 = frame(rot2(0.4), [0.1, 0.2])
    g2 = frame(rot2(-0.2), [0.0, 0.3])
    s1, s2 = g1.copy(), g2.copy()
    dahm.distance(g1, g2)
    np.testing.assert_array_equal(g1, s1)
    np.testing.assert_array_equal(g2, s2)


def test_returned_tables_are_not_views_of_the_module():
    """Writing into an array a getter returned must not change the module."""
    mod = dahm.Module.vgt()
    frames = np.asarray(mod.frames)
    before = frames.copy()
    try:
        frames[0, 0, 2] = 99.0
    except ValueError:
        pass  # read-only is fine too
    np.testing.assert_array_equal(mod.frames, before)
    m = dahm.Manipulator([mod] * 4)
    g = m.forward([0, 1, 2, 3])
    g_before = g.copy()
    try:
        g[0, 2] = 99.0
    except ValueError:
        pass
    np.testing.assert_array_equal(m.forward([0, 1, 2, 3]), g_before)
    corners = mod.corners
    c_before = np.asarray(corners[0]).copy()
    try:
        corners[0][0, 0] = 99.0
    except ValueError:
        pass
    np.testing.assert_array_equal(mod.corners[0], c_before)


def test_config_dtypes_accepted():
    m = dahm.Manipulator.vgt(4)
    expected = m.forward(np.array([1, 2, 3, 4]))
    for dtype in (np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint32, np.uint64):
        np.testing.assert_array_equal(m.forward(np.array([1, 2, 3, 4], dtype=dtype)), expected)
    np.testing.assert_array_equal(m.forward([1, 2, 3, 4]), expected)
    np.testing.assert_array_equal(m.forward((1, 2, 3, 4)), expected)
    # a non-contiguous view
    np.testing.assert_array_equal(m.forward(np.array([1, 9, 2, 9, 3, 9, 4, 9])[::2]), expected)


@pytest.mark.parametrize("name", ["vgt-three6", "rps-three6"])
def test_all_configurations_of_a_three_state_module_agree(name):
    pair = manipulator(name)
    a, b = pair.rust, pair.ref
    for j, k in itertools.product(range(27), (0, 13, 26)):
        config = np.array([j, k, 26 - j, 0, 13, j])
        np.testing.assert_allclose(a.forward(config), b.forward(config), rtol=0, atol=TOL)


def test_from_table_accepts_a_corner_array_and_a_list_alike():
    from conftest import _table_data

    frames, corners = _table_data("spatial-arm")
    as_list = dahm.Module.from_table(frames, corners)
    as_array = dahm.Module.from_table(frames, np.stack(corners))
    as_nested = dahm.Module.from_table(frames.tolist(), [c.tolist() for c in corners])
    for mod in (as_array, as_nested):
        assert mod.dim == 3 and mod.n_configs == 6
        np.testing.assert_array_equal(mod.frames, as_list.frames)
        np.testing.assert_array_equal(mod.radii, as_list.radii)
        np.testing.assert_array_equal(mod.mean_frame, as_list.mean_frame)
    # tables of different corner counts per configuration
    frames2, _ = _table_data("planar-arm")
    ragged = [np.zeros((1 + j % 3, 2)) + 0.01 * j for j in range(len(frames2))]
    a = dahm.Module.from_table(frames2, ragged)
    b = ref.Module.from_table(frames2, ragged)
    assert [np.asarray(c).shape for c in a.corners] == [c.shape for c in ragged]
    np.testing.assert_allclose(a.radii, b.radii, rtol=0, atol=TOL)


def test_manipulator_builders_pass_module_options():
    m = dahm.Manipulator.vgt(3, ad=THREE_STATES, link=W)
    assert m.module_configs == (12, 12, 12)
    r = ref.Manipulator.vgt(3, ad=THREE_STATES, link=W)
    np.testing.assert_allclose(m.forward([11, 5, 0]), r.forward([11, 5, 0]), rtol=0, atol=TOL)
    m = dahm.Manipulator.rps(2, legs=(THREE_STATES, PAPER_STATES, PAPER_STATES))
    assert m.module_configs == (12, 12)
    assert m.dim == 3


def test_polar_with_tied_smallest_singular_values_agrees():
    """A mean of three half-turns has three equal singular values and a negative
    determinant: the sign fix then goes to the last column (NumPy's order)."""
    rotations = [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0])]
    frames = np.zeros((3, 4, 4))
    for j, r in enumerate(rotations):
        frames[j, :3, :3], frames[j, :3, 3], frames[j, 3, 3] = r, (0.0, 0.0, 0.05), 1.0
    corners = [np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.05]])] * 3
    rust = dahm.Module.from_table(frames, corners).mean_frame
    reference = ref.Module.from_table(frames, corners).mean_frame
    np.testing.assert_allclose(rust, reference, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rust[:3, :3]), 1.0, atol=1e-12)


# --------------------------------------------------- table modules
@pytest.mark.parametrize("angles", [(0.0, np.pi), (np.pi / 2, -np.pi / 2)])
def test_a_table_module_whose_mean_rotation_is_not_unique_is_accepted(angles):
    frames = []
    for a in angles:
        g = np.eye(3)
        g[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
        g[:2, 2] = [0.0, 0.05]
        frames.append(g)
    corners = [np.array([[0.0, 0.0], [0.0, 0.05]])] * 2
    mod = dahm.Module.from_table(np.array(frames), corners)
    r = mod.mean_frame[:2, :2]
    assert np.abs(r.T @ r - np.eye(2)).max() < 1e-12 and np.linalg.det(r) > 0
    again = dahm.Module.from_table(np.array(frames), corners)
    assert np.array_equal(again.mean_frame, mod.mean_frame), "deterministic"
    m = dahm.Manipulator([mod] * 3)
    assert dahm.solve(m, m.forward([0, 1, 0])).error < 1e-12
