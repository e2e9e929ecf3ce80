"""Bad input raises ``dahm.DahmError`` (a ValueError) naming the argument (docs/api/errors.md);
random garbage never raises anything else and never crashes the interpreter."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import dahm
from conftest import (
    BASE_BLOCKED,
    BEYOND_REACH,
    CASE_SPACE,
    IGNORED_OPTION,
    MEETS_ITSELF,
    W,
    allow,
    frame,
    rot2,
    rot3,
)
from dahm import DahmError
from dahm.options import read_by

M2 = dahm.Manipulator.vgt(5)
M3 = dahm.Manipulator.rps(4)
G2 = dahm.ObstacleGrid.p_field(2, 40, 0.3)
G3 = dahm.ObstacleGrid.s_field(3, 32, 0.25)
T2 = M2.forward([1, 2, 3, 4, 5])
T3 = M3.forward([1, 2, 3, 4])


# Random problems (hypothesis) meet every warning of a suspicious problem on the way.
pytestmark = allow(MEETS_ITSELF, CASE_SPACE, BEYOND_REACH, BASE_BLOCKED)


def raises(fn, *patterns):
    """fn() raises DahmError whose message matches one of the regex patterns."""
    with pytest.raises(DahmError) as info:
        fn()
    message = str(info.value)
    assert any(re.search(p, message) for p in patterns), f"{message!r} names none of {patterns}"
    return message


def test_dahm_error_is_a_value_error():
    assert issubclass(dahm.DahmError, ValueError)
    assert dahm.DahmError is dahm.errors.DahmError
    with pytest.raises(ValueError):
        dahm.solve(M2, np.eye(4))


# ------------------------------------------------------------------- the kinds of error
KINDS = (dahm.InvalidInputError, dahm.GeometryError, dahm.InfeasibleError)


def test_the_kinds_are_dahm_errors_and_distinct():
    for kind in KINDS:
        assert issubclass(kind, dahm.DahmError) and issubclass(kind, ValueError)
        assert kind.__doc__ and kind.__module__ == "dahm.errors"
    assert len({k for a in KINDS for k in KINDS if issubclass(a, k)}) == 3, "no kind is another's subclass"


def kind_of(fn) -> type:
    with pytest.raises(DahmError) as info:
        fn()
    return type(info.value)


def test_the_cores_kinds_stay_distinguishable():
    # Error::Invalid: a bad argument, checked by the core.
    assert kind_of(lambda: dahm.solve(M2, np.diag([1.1, 1.0, 1.0]))) is dahm.InvalidInputError
    assert kind_of(lambda: dahm.solve(M2, T2, method="multi-module", k=9)) is dahm.InvalidInputError
    # Error::Geometry: lengths that cannot make the module.
    assert kind_of(lambda: dahm.Module.vgt(link=1.0, ad=[0.01], ac=[0.01], bc=[0.01])) is dahm.GeometryError
    assert kind_of(lambda: dahm.Module.rps(a=1.0, b=0.01, legs=[[0.01]] * 3)) is dahm.GeometryError
    # Error::Infeasible: nothing of the kind asked for exists.
    full = dahm.ObstacleGrid(np.ones((32, 32), dtype=bool), M2.l_max)
    assert kind_of(lambda: dahm.real_targets(M2, full, 1)) is dahm.InfeasibleError
    # The same kinds from the plain-Python reference.
    assert kind_of(lambda: dahm.reference.Module.vgt(link=1.0, ad=[0.01], ac=[0.01], bc=[0.01])) is dahm.GeometryError
    assert kind_of(lambda: dahm.reference.real_targets(M2, full, 1, 0)) is dahm.InfeasibleError
    assert kind_of(lambda: dahm.reference.solve(M2, T2, iterations=-1)) is dahm.InvalidInputError


def test_python_checks_raise_invalid_input():
    for fn in (
        lambda: dahm.solve("m", T2),
        lambda: dahm.solve(M2, np.eye(4)),
        lambda: dahm.solve(M2, T2, seed=-1),
        lambda: dahm.Options(trace="yes"),
        lambda: dahm.solve_batch(M2, [T2], threads=0),
        lambda: dahm.ObstacleGrid(np.zeros((4, 4)), 1.0),
        lambda: dahm.Box([1.0]),
        lambda: dahm.Obstacles([]),
        lambda: dahm.evaluate(M2, T2, [[0.5] * 5]),
        lambda: dahm.distance(np.eye(3), np.eye(4)),
        lambda: dahm.Manipulator([]),
    ):
        assert kind_of(fn) is dahm.InvalidInputError
    # A wrapped message keeps its kind: a shape's own check, a scene's key.
    assert kind_of(lambda: dahm.ConvexHull([[0.1, 0.1]] * 3)) is dahm.InvalidInputError


def test_a_scene_keeps_the_kind_of_its_error(tmp_path):
    scene = tmp_path / "arm.toml"
    scene.write_text(
        '[manipulator]\n[[manipulator.module]]\nkind = "vgt"\nlink = 1.0\nad = [0.01]\nac = [0.01]\nbc = [0.01]\n'
        "[target]\nposition = [0.1, 0.1]\n"
    )
    with pytest.raises(dahm.GeometryError, match=r"scene .*arm.toml: manipulator.module\[0\]: VGT"):
        dahm.load_scene(scene)
    scene.write_text(
        '[manipulator]\nkind = "vgt"\nmodules = 3\n[target]\nposition = [0.1, 0.1]\n[solver]\nweight = -1\n'
    )
    with pytest.raises(dahm.InvalidInputError, match="solver.weight: weight must be"):
        dahm.load_scene(scene)


# ------------------------------------------------------------------------ targets
BAD_TARGETS_2D = {
    "shape-3x4": np.zeros((3, 4)),
    "shape-2x2": np.eye(2),
    "shape-9": np.eye(3).ravel(),
    "shape-1x3x3": np.eye(3)[None],
    "other-dimension": np.eye(4),
    "scalar": 1.0,
    "none": None,
    "strings": [["a", "b", "c"]] * 3,
    "nan": frame(np.eye(2), [np.nan, 0.0]),
    "inf": frame(np.eye(2), [0.0, np.inf]),
    "nan-rotation": frame([[np.nan, 0.0], [0.0, 1.0]], [0.0, 0.0]),
    "scaled-rotation": frame(2 * rot2(0.3), [0.1, 0.2]),
    "slightly-scaled": frame(1.001 * rot2(0.3), [0.1, 0.2]),
    "shear": frame([[1.0, 0.5], [0.0, 1.0]], [0.0, 0.0]),
    "reflection": frame([[1.0, 0.0], [0.0, -1.0]], [0.0, 0.0]),
    "zero": np.zeros((3, 3)),
    "bad-last-row": np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.2], [0.0, 0.0, 2.0]]),
    "bad-last-row-2": np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.2], [0.5, 0.0, 1.0]]),
}
BAD_TARGETS_3D = {
    "other-dimension": np.eye(3),
    "shape-4x3": np.zeros((4, 3)),
    "inf": frame(np.eye(3), [0.0, 0.0, -np.inf]),
    "scaled-rotation": frame(0.5 * rot3((1, 2, 3), 0.4), [0.0, 0.0, 0.1]),
    "reflection": frame(-np.eye(3), [0.0, 0.0, 0.0]),
    "bad-last-row": np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 1.0, 1.0]]),
}


@pytest.mark.parametrize("name", sorted(BAD_TARGETS_2D))
def test_bad_target_2d(name):
    target = BAD_TARGETS_2D[name]
    raises(lambda: dahm.solve(M2, target), r"\btarget\b")
    raises(lambda: dahm.solve(M2, target, G2, method="iteration"), r"\btarget\b")


@pytest.mark.parametrize("name", sorted(BAD_TARGETS_3D))
def test_bad_target_3d(name):
    raises(lambda: dahm.solve(M3, BAD_TARGETS_3D[name], G3), r"\btarget\b")


def test_nearly_rigid_target_is_accepted():
    g = T2.copy()
    g[0, 0] += 1e-13
    assert dahm.solve(M2, g, method="suthakorn").status == "ok"


# ------------------------------------------------------------------- occupancy grid
@pytest.mark.parametrize(
    "occupancy",
    [
        np.zeros(8, dtype=bool),
        np.zeros((4, 4, 4, 4), dtype=bool),
        np.array(True),
        np.zeros((4, 6), dtype=bool),
        np.zeros((4, 4, 6), dtype=bool),
        np.zeros((3, 3), dtype=bool),
        np.zeros((5, 5, 5), dtype=bool),
        np.zeros((0, 0), dtype=bool),
        np.zeros((4, 4), dtype=np.int64),
        np.zeros((4, 4), dtype=np.float64),
        np.zeros((4, 4), dtype=np.uint8),
        None,
        "occupancy",
    ],
    ids=[
        "1d",
        "4d",
        "0d",
        "non-square",
        "non-cube",
        "odd-n",
        "odd-n-3d",
        "empty",
        "int",
        "float",
        "uint8",
        "none",
        "string",
    ],
)
def test_bad_occupancy(occupancy):
    raises(lambda: dahm.ObstacleGrid(occupancy, 1.0), r"occupancy")


@pytest.mark.parametrize(
    "half_size",
    [0.0, -1.0, np.nan, np.inf, -np.inf, "abc", None, 10**400],
    ids=["0", "-1", "nan", "inf", "-inf", "string", "none", "10**400"],
)
def test_bad_half_size(half_size):
    occ = np.zeros((4, 4), dtype=bool)
    raises(lambda: dahm.ObstacleGrid(occ, half_size), r"half_size")
    raises(lambda: dahm.ObstacleGrid.p_field(2, 40, half_size), r"half_size")
    raises(lambda: dahm.ObstacleGrid.empty(3, 4, half_size), r"half_size")


@pytest.mark.parametrize("method", ["p_field", "s_field"])
@pytest.mark.parametrize("n", [33, 81, 30, 2, 0, -2])
def test_bad_field_n(method, n):
    raises(lambda: getattr(dahm.ObstacleGrid, method)(2, n, 1.5), r"\bn\b")
    raises(lambda: getattr(dahm.ObstacleGrid, method)(3, n, 1.5), r"\bn\b")


@pytest.mark.parametrize("dim", [1, 4, 0, -1, True, 2.0, "2"])
def test_bad_field_dim(dim):
    raises(lambda: dahm.ObstacleGrid.p_field(dim, 40, 1.5), r"\bdim\b")


# ------------------------------------------------------------------- solve options
@pytest.mark.parametrize("method", ["Paper", "", "genetic", "two_by_two", None, 3])
def test_unknown_method(method):
    raises(lambda: dahm.solve(M2, T2, method=method), r"\bmethod\b")


@pytest.mark.parametrize("mean", ["module_means", "", "mean", None, 1])
def test_unknown_mean(mean):
    raises(lambda: dahm.solve(M2, T2, mean=mean), r"\bmean\b")


@pytest.mark.parametrize("iterations", [-1, -(2**70), 1.5, "3", None, True])
def test_bad_iterations(iterations):
    raises(lambda: dahm.solve(M2, T2, iterations=iterations), r"\biterations\b")


@pytest.mark.parametrize("max_loops", [0, -1, 2.0, "10", None, False])
def test_bad_max_loops(max_loops):
    raises(lambda: dahm.solve(M2, T2, G2, max_loops=max_loops), r"\bmax_loops\b")


@pytest.mark.parametrize("seed", [-1, 2**64, 2**64 + 5, -(2**70), 1.0, "0", None, True])
def test_bad_seed(seed):
    raises(lambda: dahm.solve(M2, T2, seed=seed), r"\bseed\b")
    raises(lambda: dahm.real_targets(M2, None, 1, seed), r"\bseed\b")


def test_seed_bounds_are_accepted():
    for seed in (0, 2**64 - 1, np.uint64(2**64 - 1), np.int64(5)):
        assert dahm.solve(M2, T2, seed=seed).status == "ok"


@pytest.mark.parametrize("weight", [-0.5, np.nan, np.inf, "x", None])
def test_bad_weight(weight):
    raises(lambda: dahm.solve(M2, T2, G2, weight=weight), r"\bweight\b")


@pytest.mark.parametrize("L", [-0.1, np.nan, np.inf, "x", None])
def test_bad_L(L):
    raises(lambda: dahm.solve(M2, T2, L=L), r"\bL\b")
    raises(lambda: dahm.distance(T2, T2, L=L), r"\bL\b")


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(iterations=2**64), "iterations"),
        (dict(iterations=2**100), "iterations"),
        (dict(max_loops=2**64), "max_loops"),
        (dict(L=10**400), "L"),
        (dict(weight=10**400), "weight"),
    ],
    ids=["iterations-2**64", "iterations-2**100", "max_loops-2**64", "L-10**400", "weight-10**400"],
)
def test_huge_integers_are_dahm_errors(kwargs, name):
    """Out-of-range ints are bad input like any other (not OverflowError)."""
    raises(lambda: dahm.solve(M2, T2, G2, **kwargs), rf"\b{name}\b")


def test_solve_needs_a_manipulator():
    raises(lambda: dahm.solve(None, T2), r"\bm\b")
    raises(lambda: dahm.solve(dahm.reference.Manipulator.vgt(5), T2), r"\bm\b")
    raises(lambda: dahm.solve(M2, T2, obstacles="grid"), r"obstacles")
    raises(lambda: dahm.solve(M2, T2, obstacles=dahm.reference.ObstacleGrid.p_field()), r"obstacles")


# -------------------------------------------------------------------- configurations
BAD_CONFIGS = {
    "short": [0, 0, 0, 0],
    "long": [0, 0, 0, 0, 0, 0],
    "empty": [],
    "2d": [[0, 0, 0, 0, 0]],
    "negative": [0, -1, 0, 0, 0],
    "out-of-range": [0, 0, 8, 0, 0],
    "far-out-of-range": [0, 0, 2**40, 0, 0],
    "huge": [0, 0, 2**70, 0, 0],
    "float": np.zeros(5),
    "float-list": [0.0, 1.0, 2.0, 3.0, 4.0],
    "bool": np.zeros(5, dtype=bool),
    "string": "00000",
    "none": None,
    "uint64-huge": np.full(5, 2**63, dtype=np.uint64),
    "int64-min": np.array([np.iinfo(np.int64).min, 0, 0, 0, 0]),
    "int8-negative": np.array([0, 0, 0, 0, -1], dtype=np.int8),
}


@pytest.mark.parametrize("name", sorted(BAD_CONFIGS))
def test_bad_config(name):
    config = BAD_CONFIGS[name]
    raises(lambda: M2.forward(config), r"\bconfig")
    raises(lambda: M2.module_frames(config), r"\bconfig")
    raises(lambda: G2.first_collision(M2, config), r"\bconfig")
    raises(lambda: G2.collision_cells(M2, config), r"\bconfig")


def test_ragged_config_is_a_dahm_error():
    raises(lambda: M2.forward([[0, 1], [2]]), r"\bconfig")
    raises(lambda: G2.first_collision(M2, [0, 1, [2], 3, 4]), r"\bconfig")


def test_obstacles_of_the_other_dimension():
    raises(lambda: dahm.solve(M2, T2, G3), r"obstacles|grid|\b[23]D\b")
    raises(lambda: dahm.solve(M3, T3, G2), r"obstacles|grid|\b[23]D\b")
    raises(lambda: dahm.solve(M2, T2, G3, method="suthakorn"), r"obstacles|grid|\b[23]D\b")
    raises(lambda: G3.first_collision(M2, [0] * 5), r"obstacles|grid|\b[23]D\b")
    raises(lambda: G2.collision_cells(M3, [0] * 4), r"obstacles|grid|\b[23]D\b")
    raises(lambda: dahm.real_targets(M2, G3, 1, 0), r"obstacles|grid|\b[23]D\b")
    raises(lambda: G2.first_collision(None, [0] * 5), r"\bm\b")


# ---------------------------------------------------------------- modules, manipulators
def test_manipulator_errors():
    raises(lambda: dahm.Manipulator([dahm.Module.vgt(), dahm.Module.rps()]), r"module")
    raises(lambda: dahm.Manipulator([dahm.Module.rps()] * 3 + [dahm.Module.vgt()]), r"module")
    raises(lambda: dahm.Manipulator([]), r"module")
    raises(lambda: dahm.Manipulator(()), r"module")
    raises(lambda: dahm.Manipulator([dahm.Module.vgt(), "vgt"]), r"module")
    raises(lambda: dahm.Manipulator.vgt(0), r"n_modules")
    raises(lambda: dahm.Manipulator.rps(-3), r"n_modules")
    raises(lambda: dahm.Manipulator.vgt(2.5), r"n_modules")


def test_non_iterable_arguments_are_dahm_errors():
    raises(lambda: dahm.Manipulator(None), r"module")
    raises(lambda: dahm.Manipulator(5), r"module")
    raises(lambda: dahm.Module.rps(legs=None), r"legs")
    raises(lambda: dahm.Module.rps(legs=5), r"legs")
    f = np.eye(3)[None].copy()
    f[0, 1, 2] = 0.1
    raises(lambda: dahm.Module.from_table(f, None), r"corners")
    raises(lambda: dahm.Module.from_table(f, 5), r"corners")


def test_huge_counts_are_dahm_errors():
    raises(lambda: dahm.Manipulator.vgt(2**64), r"n_modules")
    raises(lambda: dahm.ObstacleGrid.p_field(2, 2**64, 1.5), r"\bn\b")
    raises(lambda: dahm.ObstacleGrid.p_field(2**64, 40, 1.5), r"\bdim\b")
    raises(lambda: dahm.real_targets(M2, None, 2**64, 0), r"\bcount\b")


def test_l_min_zero():
    g = np.eye(3)
    raises(lambda: dahm.Manipulator([dahm.Module.from_table(g[None], [np.zeros((1, 2))])]), r"L_min")


@pytest.mark.parametrize(
    "kw",
    [
        dict(ad=(1 / 20,), ac=(0.1 / 20,), bc=(3 / 20,)),  # AC + BC... ABC cannot close
        dict(ac=(1 / 20,), bc=(2.5 / 20,)),  # |AC - BC| > AB
        dict(ac=(0.2 / 20,), bc=(0.3 / 20,)),  # AC + BC < AB
        dict(ad=(3 / 20,)),  # ACD cannot close: AD > AC + CD
        dict(ad=(0.1 / 20,), ac=(1.5 / 20,)),  # AD + CD < AC
        dict(link=10.0),
    ],
)
def test_vgt_that_cannot_close(kw):
    raises(lambda: dahm.Module.vgt(**kw), r"VGT|triangle|close|\bad\b|\bac\b|\bbc\b|link")


@pytest.mark.parametrize("actuator", ["ad", "ac", "bc"])
@pytest.mark.parametrize(
    "states",
    [
        (1 / 20, 1 / 20),
        (1.5 / 20, 1 / 20, 1.5 / 20),
        (0.0, 1 / 20),
        (-1 / 20, 1 / 20),
        (np.nan,),
        (np.inf,),
        (),
        "abc",
        None,
        5,
    ],
    ids=["duplicate", "duplicate-unsorted", "zero", "negative", "nan", "inf", "empty", "string", "none", "scalar"],
)
def test_bad_vgt_states(actuator, states):
    raises(lambda: dahm.Module.vgt(**{actuator: states}), rf"\b{actuator}\b")


@pytest.mark.parametrize("link", [0.0, -W, np.nan, np.inf, "w", None])
def test_bad_vgt_link(link):
    raises(lambda: dahm.Module.vgt(link=link), r"\blink\b")


@pytest.mark.parametrize(
    "legs",
    [
        [(1 / 20, 1 / 20), (1 / 20,), (1 / 20,)],
        [(1 / 20,), (0.0,), (1 / 20,)],
        [(1 / 20,), (1 / 20,), (-1.0, 1 / 20)],
        [(1 / 20,), (np.nan,), (1 / 20,)],
        [(1 / 20,), (), (1 / 20,)],
        [(1 / 20,)] * 2,
        [(1 / 20,)] * 4,
    ],
    ids=["duplicate", "zero", "negative", "nan", "empty", "two-legs", "four-legs"],
)
def test_bad_rps_legs(legs):
    raises(lambda: dahm.Module.rps(legs=legs), r"\blegs?\b")


@pytest.mark.parametrize(
    "kw",
    [
        dict(a=1.0, b=0.01, legs=((0.01,),) * 3),  # the plate cannot reach
        dict(a=W, b=W, legs=((W,), (W,), (10 * W,))),  # one leg far too long for the plate
        dict(a=W, b=5 * W, legs=((W,),) * 3),  # a plate too large for the legs
    ],
    ids=["small-plate", "unequal-legs", "large-plate"],
)
def test_rps_that_cannot_assemble(kw):
    raises(lambda: dahm.Module.rps(**kw), r"3-RPS|assembl|Newton|legs?\b|plate")


@pytest.mark.parametrize("name,value", [("a", 0.0), ("a", -1.0), ("b", np.nan), ("b", 0.0), ("a", "x")])
def test_bad_rps_sizes(name, value):
    raises(lambda: dahm.Module.rps(**{name: value}), rf"\b{name}\b")


def _table(J=2, dim=2):
    frames = np.stack([np.eye(dim + 1)] * J)
    frames[:, 1, dim] = 0.05
    corners = [np.zeros((2, dim)) for _ in range(J)]
    return frames, corners


def test_from_table_errors():
    frames, corners = _table(3)
    raises(lambda: dahm.Module.from_table(frames, corners[:2]), r"corners")
    raises(lambda: dahm.Module.from_table(frames, corners + [np.zeros((1, 2))]), r"corners")
    raises(lambda: dahm.Module.from_table(frames, [np.zeros((2, 3))] * 3), r"corners")
    raises(lambda: dahm.Module.from_table(frames, [np.zeros((0, 2))] * 3), r"corners")
    raises(lambda: dahm.Module.from_table(frames, [np.full((2, 2), np.nan)] * 3), r"corners")
    raises(lambda: dahm.Module.from_table(frames, [np.zeros(2)] * 3), r"corners")
    raises(lambda: dahm.Module.from_table(frames[:0], []), r"configuration|frames")
    raises(lambda: dahm.Module.from_table(np.zeros((3, 3, 4)), corners), r"frames")
    raises(lambda: dahm.Module.from_table(np.zeros((3, 5, 5)), corners), r"frames")
    raises(lambda: dahm.Module.from_table(frames[0], corners), r"frames")
    bad = frames.copy()
    bad[1, :2, :2] *= 2.0
    raises(lambda: dahm.Module.from_table(bad, corners), r"frames")
    bad = frames.copy()
    bad[2, 2, 0] = 1.0
    raises(lambda: dahm.Module.from_table(bad, corners), r"frames")
    bad = frames.copy()
    bad[0, 0, 0] = np.nan
    raises(lambda: dahm.Module.from_table(bad, corners), r"frames")


def test_real_targets_without_a_free_configuration():
    for dim, m in ((2, M2), (3, M3)):
        full = dahm.ObstacleGrid(np.ones((32,) * dim, dtype=bool), 1.5)
        raises(lambda: dahm.real_targets(m, full, 1, 0), r"obstacles|collision-free|free")
    # a fence the manipulator can never pass ... unless it fits inside: module 0 is always blocked here
    occ = np.zeros((40, 40), dtype=bool)
    occ[19:21, 19:21] = True
    raises(lambda: dahm.real_targets(M2, dahm.ObstacleGrid(occ, 0.5), 3, 1), r"obstacles|collision-free|free")
    # count 0 needs no free configuration
    assert dahm.real_targets(M2, dahm.ObstacleGrid(occ, 0.5), 0, 1)[1].shape == (0, 5)


@pytest.mark.parametrize("count", [-1, 1.5, "3", None])
def test_bad_count(count):
    raises(lambda: dahm.real_targets(M2, None, count, 0), r"\bcount\b")


def test_distance_errors():
    raises(lambda: dahm.distance(np.eye(3), np.eye(4)), r"\bg[12]\b")
    raises(lambda: dahm.distance(np.eye(2), np.eye(2)), r"\bg[12]\b")
    raises(lambda: dahm.distance(None, np.eye(3)), r"\bg1\b")
    raises(lambda: dahm.distance(np.eye(3), 2 * np.eye(3)), r"\bg2\b")
    raises(lambda: dahm.distance(frame(np.eye(2), [np.nan, 0]), np.eye(3)), r"\bg1\b")
    raises(lambda: dahm.distance([[1, 0, 0], [0, 1]], np.eye(3)), r"\bg1\b")  # ragged


# ------------------------------------------------- crashes in a separate interpreter
def _run_isolated(code: str, timeout: float = 60.0):
    """Runs code in a fresh interpreter with a 3 GB address-space limit."""
    prelude = textwrap.dedent(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))
        import dahm
        """
    )
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={"RUST_BACKTRACE": "0", "PATH": ""},
    )


@pytest.mark.parametrize(
    "call",
    [
        "dahm.ObstacleGrid.empty(2, 2**63, 1.5).first_collision(dahm.Manipulator.vgt(3), [0, 0, 0])",
        "dahm.ObstacleGrid.empty(2, 2**32, 1.5)",
        "dahm.ObstacleGrid.p_field(3, 100000, 1.5)",
    ],
    ids=["n=2**63 (n² wraps)", "n=2**32 (2D)", "n=1e5 (3D)"],
)
def test_huge_grids_are_errors_not_crashes(call):
    """A grid too large to exist is bad input: a DahmError (or MemoryError), never a Rust
    panic (pyo3 PanicException, a BaseException) or an abort of the interpreter."""
    result = _run_isolated(
        f"""
        try:
            {call}
        except (dahm.DahmError, MemoryError) as e:
            print("CLEAN", type(e).__name__)
        except BaseException as e:
            print("BAD", type(e).__name__, e)
        else:
            print("BAD no error")
        """
    )
    out = result.stdout + result.stderr
    assert result.returncode == 0, f"interpreter died with {result.returncode}: {out[-500:]}"
    assert "CLEAN" in result.stdout, out[-500:]


# ------------------------------------------------------------------ random garbage
def only_dahm_errors(fn):
    try:
        fn()
    except DahmError:
        pass
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # noqa: BLE001 - a PanicException is a BaseException
        raise AssertionError(f"{type(e).__module__}.{type(e).__name__}: {e}") from None


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
weird_floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
array_dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.uint64, np.bool_, np.complex128])


@st.composite
def garbage_arrays(draw, max_dims=4):
    dtype = draw(array_dtypes)
    shape = draw(hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=5))
    return draw(hnp.arrays(dtype=dtype, shape=shape))


garbage = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    weird_floats,
    st.text(max_size=4),
    st.binary(max_size=4),
    st.lists(weird_floats, max_size=6),
    st.lists(st.lists(weird_floats, max_size=5), max_size=5),
    st.lists(st.one_of(st.integers(), st.lists(st.integers(), max_size=2)), max_size=5),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    garbage_arrays(),
)


@st.composite
def near_frames(draw, dim):
    """Rigid frames and corruptions of them."""
    if dim == 2:
        R = rot2(draw(st.floats(-4.0, 4.0)))
    else:
        axis = draw(
            st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
                lambda a: sum(x * x for x in a) > 1e-3
            )
        )
        R = rot3(axis, draw(st.floats(0.0, math.pi)))
    b = np.array(draw(st.lists(st.floats(-3.0, 3.0), min_size=dim, max_size=dim)))
    g = frame(R, b)
    how = draw(st.sampled_from(["none", "entry", "scale", "row", "transpose", "pad", "translation"]))
    if how == "entry":
        i, j = draw(st.integers(0, dim)), draw(st.integers(0, dim))
        g[i, j] = draw(weird_floats)
    elif how == "scale":
        g[:dim, :dim] *= draw(weird_floats)
    elif how == "row":
        g[dim, draw(st.integers(0, dim))] = draw(weird_floats)
    elif how == "transpose":
        g = g.T.copy()
    elif how == "pad":
        g = np.pad(g, ((0, draw(st.integers(0, 1))), (0, draw(st.integers(0, 1)))))
    elif how == "translation":
        g[:dim, dim] = draw(weird_floats)
    return g


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    target=st.one_of(garbage, near_frames(2), near_frames(3)),
    dim=st.sampled_from([2, 3]),
    method=st.sampled_from(["paper", "suthakorn", "two-by-two", "iteration"]),
    obstacles=st.booleans(),
)
@allow(BEYOND_REACH, CASE_SPACE)
def test_garbage_targets(target, dim, method, obstacles):
    m, g = (M2, G2) if dim == 2 else (M3, G3)
    options = read_by(method, {"max_loops": 20})
    only_dahm_errors(lambda: dahm.solve(m, target, g if obstacles else None, method=method, **options))


def mostly(valid, bad):
    """Valid values three times out of four, so that later checks are reached too
    (st.one_of would weight every leaf of ``bad`` like ``valid``)."""
    return st.integers(0, 3).flatmap(lambda k: bad if k == 0 else valid)


@settings(max_examples=400, deadline=None)
@given(
    method=mostly(
        st.sampled_from(["paper", "suthakorn", "two-by-two", "iteration"]),
        st.one_of(st.sampled_from(["bogus", "", "Paper"]), garbage),
    ),
    mean=mostly(st.sampled_from(["module-means", "workspace-mean"]), st.one_of(st.just("workspace"), garbage)),
    iterations=mostly(st.integers(0, 3), st.one_of(st.integers(-(2**80), -1), st.integers(2**64, 2**80), garbage)),
    max_loops=mostly(st.integers(1, 5), st.one_of(st.integers(-(2**80), 0), st.integers(2**64, 2**80), garbage)),
    weight=mostly(st.floats(0.0, 10.0), st.one_of(weird_floats, st.integers(), garbage)),
    seed=mostly(st.integers(0, 2**64 - 1), st.one_of(st.integers(), garbage)),
    L=mostly(st.floats(0.0, 10.0), st.one_of(weird_floats, st.integers(), garbage)),
    obstacles=mostly(st.sampled_from([None, G2]), st.one_of(st.just(G3), garbage)),
)
@allow(CASE_SPACE, BEYOND_REACH, IGNORED_OPTION)
def test_garbage_solve_options(method, mean, iterations, max_loops, weight, seed, L, obstacles):
    only_dahm_errors(
        lambda: dahm.solve(
            M2,
            T2,
            obstacles,
            method=method,
            iterations=iterations,
            weight=weight,
            seed=seed,
            mean=mean,
            max_loops=max_loops,
            L=L,
        )
    )


# the same, with the int-range overflow bug kept out (so that other failures show)
@settings(max_examples=400, deadline=None)
@given(
    method=mostly(
        st.sampled_from(["paper", "suthakorn", "two-by-two", "iteration"]),
        st.one_of(st.sampled_from(["bogus", "", "Paper"]), garbage),
    ),
    mean=mostly(st.sampled_from(["module-means", "workspace-mean"]), st.one_of(st.just("workspace"), garbage)),
    iterations=mostly(st.integers(0, 3), st.one_of(st.integers(-(2**80), -1), weird_floats, st.text(max_size=3))),
    max_loops=mostly(st.integers(1, 5), st.one_of(st.integers(-(2**80), 0), weird_floats, st.none())),
    weight=mostly(st.floats(0.0, 10.0), st.one_of(weird_floats, st.integers(-(10**300), 10**300))),
    seed=mostly(st.integers(0, 2**64 - 1), st.one_of(st.integers(), garbage)),
    L=mostly(st.floats(0.0, 10.0), st.one_of(weird_floats, st.integers(-(10**300), 10**300))),
    obstacles=st.sampled_from([None, G2, G3, "grid", 0]),
)
@allow(CASE_SPACE, BEYOND_REACH, IGNORED_OPTION)
def test_garbage_solve_options_within_int_ranges(method, mean, iterations, max_loops, weight, seed, L, obstacles):
    only_dahm_errors(
        lambda: dahm.solve(
            M2,
            T2,
            obstacles,
            method=method,
            iterations=iterations,
            weight=weight,
            seed=seed,
            mean=mean,
            max_loops=max_loops,
            L=L,
        )
    )


configs = st.one_of(
    garbage,
    st.lists(st.integers(), min_size=0, max_size=7),
    st.lists(st.integers(-2, 9), min_size=4, max_size=6),
    hnp.arrays(
        dtype=st.sampled_from([np.int64, np.uint64, np.int8, np.int32, np.uint8, np.float64]), shape=st.integers(0, 7)
    ),
)


@settings(max_examples=400, deadline=None)
@given(
    config=configs,
    dim=st.sampled_from([2, 3]),
    which=st.sampled_from(["forward", "module_frames", "first_collision", "collision_cells"]),
)
def test_garbage_configs(config, dim, which):
    m, g = (M2, G2) if dim == 2 else (M3, G3)
    if which in ("forward", "module_frames"):
        only_dahm_errors(lambda: getattr(m, which)(config))
    else:
        only_dahm_errors(lambda: getattr(g, which)(m, config))


@settings(max_examples=200, deadline=None)
@given(
    occupancy=st.one_of(
        garbage,
        garbage_arrays(max_dims=4),
        hnp.arrays(np.bool_, st.sampled_from([(2, 2), (4, 4), (6, 6, 6), (2, 2, 2), (8, 8)])),
    ),
    half_size=st.one_of(weird_floats, st.integers(-(10**300), 10**300), garbage),
    config=st.lists(st.integers(0, 7), min_size=4, max_size=5),
)
def test_garbage_grids(occupancy, half_size, config):
    def run():
        g = dahm.ObstacleGrid(occupancy, half_size)
        for m in (M2, M3):
            if m.n_modules == len(config):
                only_dahm_errors(lambda: g.first_collision(m, config))
                only_dahm_errors(lambda: g.collision_cells(m, config))
                only_dahm_errors(lambda: dahm.solve(m, m.forward(config), g, max_loops=5))

    only_dahm_errors(run)


@settings(max_examples=200, deadline=None)
@given(
    link=st.one_of(weird_floats, garbage),
    ad=st.one_of(st.lists(weird_floats, max_size=3), garbage),
    ac=st.one_of(st.lists(st.floats(0.01, 0.2), min_size=1, max_size=3), garbage),
    bc=st.one_of(st.lists(st.floats(0.01, 0.2), min_size=1, max_size=3), garbage),
)
def test_garbage_vgt_modules(link, ad, ac, bc):
    only_dahm_errors(lambda: dahm.Module.vgt(link=link, ad=ad, ac=ac, bc=bc))


@settings(max_examples=150, deadline=None)
@given(
    a=st.one_of(st.floats(0.001, 1.0), weird_floats),
    b=st.one_of(st.floats(0.001, 1.0), weird_floats),
    legs=st.one_of(
        st.lists(st.lists(st.floats(0.001, 1.0), min_size=1, max_size=2), min_size=3, max_size=3),
        st.lists(st.lists(weird_floats, max_size=2), max_size=4),
    ),
)
def test_garbage_rps_modules(a, b, legs):
    only_dahm_errors(lambda: dahm.Module.rps(a=a, b=b, legs=legs))


@settings(max_examples=200, deadline=None)
@given(
    frames=st.one_of(garbage, garbage_arrays(max_dims=3), st.builds(lambda k: _table(k)[0], st.integers(1, 3))),
    corners=st.one_of(st.lists(garbage_arrays(max_dims=3), max_size=3), st.lists(garbage, max_size=3)),
)
def test_garbage_tables(frames, corners):
    only_dahm_errors(lambda: dahm.Module.from_table(frames, corners))


@settings(max_examples=200, deadline=None)
@given(
    g1=st.one_of(garbage, near_frames(2), near_frames(3)),
    g2=st.one_of(garbage, near_frames(2), near_frames(3)),
    L=st.one_of(weird_floats, st.just(0.1)),
)
def test_garbage_distances(g1, g2, L):
    only_dahm_errors(lambda: dahm.distance(g1, g2, L=L))


def test_hand_typed_rigid_target_is_accepted_as_given():
    """A rotation typed to 7 digits passes the rigidity check (|RᵀR - I| <= 1e-6)
    and is used as given; a scaled one does not pass."""
    m = dahm.Manipulator.vgt(4)
    target = np.array([[0.8660254, -0.5, 0.0], [0.5, 0.8660254, 0.2], [0.0, 0.0, 1.0]])
    kept = target.copy()
    sol = dahm.solve(m, target)
    assert np.array_equal(target, kept)
    assert sol.status == "ok"
    with pytest.raises(dahm.DahmError, match="rigid"):
        dahm.solve(m, target * np.array([[1.001], [1.001], [1.0]]))


# ------------------------------------------------ hand-typed input
def test_a_scaled_target_is_refused_with_the_measured_deviation():
    m = dahm.Manipulator.vgt(4)
    g = np.eye(3)
    g[:2, :2] *= 1.01
    with pytest.raises(dahm.DahmError, match=r"target is not a rigid transform.*measured.*accepted up to"):
        dahm.solve(m, g)


def test_module_states_refuse_booleans():
    with pytest.raises(dahm.DahmError, match="booleans"):
        dahm.Module.vgt(ad=[True, 1.5 / 20])
    with pytest.raises(dahm.DahmError, match=r"legs\[1\]"):
        dahm.Module.rps(legs=[(0.05, 0.075), (np.True_, 0.075), (0.05, 0.075)])


def test_distance_errors_speak_of_frames():
    with pytest.raises(dahm.DahmError, match="g2 must have shape \\(3, 3\\) for a 2D frame pair") as e:
        dahm.distance(np.eye(3), np.eye(4))
    assert "manipulator" not in str(e.value)


# ------------------------------------------------- arguments at the limits (issue 20)
@pytest.mark.parametrize("half_size", [1e308, 1e10, 1e-10, 1e-300, 5e-324])
def test_grids_whose_cells_lose_precision_are_refused(half_size):
    """A grid is accepted only when its cells are finite, normal lengths."""
    occ = np.zeros((4, 4), dtype=bool)
    for make in (
        lambda: dahm.ObstacleGrid(occ, half_size),
        lambda: dahm.ObstacleGrid.s_field(2, 40, half_size),
        lambda: dahm.ObstacleGrid.empty(3, 4, half_size),
        lambda: dahm.Obstacles([dahm.Box([0.1, 0.1])], 16, half_size),
    ):
        raises(make, r"half_size must be a length from 1e-9 to 1e9")


@pytest.mark.parametrize("scale", [1e-8, 1.0, 6e8])
def test_the_grid_test_is_conservative_at_the_limits(scale):
    """At the smallest and largest scales accepted, every module the exact
    test sees meet a shape is seen by the grid test too (at or before it),
    and a grid-mode answer the grid calls free is free exactly."""
    s = scale
    mod = dahm.Module.vgt(0.05 * s, (0.05 * s, 0.075 * s), (0.05 * s, 0.075 * s), (0.05 * s, 0.075 * s))
    m = dahm.Manipulator([mod] * 10)
    rng = np.random.default_rng(1)
    shapes = [dahm.Ball(0.03 * s, rng.uniform(-0.6, 0.6, 2) * s) for _ in range(12)]
    obstacles = dahm.Obstacles(shapes, n=64, manipulator=m)
    assert obstacles.half_size >= 1e-9 and obstacles.half_size <= 1e9
    hits = 0
    for config in rng.integers(0, 8, (1500, 10)):
        exact = obstacles.first_collision(m, config, collision="exact")
        grid = obstacles.first_collision(m, config, collision="grid")
        if exact is not None:
            hits += 1
            assert grid is not None and grid <= exact
    assert hits > 100
    frames, _ = dahm.real_targets(m, obstacles, 5, seed=2)
    for k, target in enumerate(frames):
        sol = dahm.solve(m, target, obstacles, collision="grid", seed=k)
        assert math.isfinite(sol.error)
        if sol.collision_free:
            assert obstacles.first_collision(m, sol.config, collision="exact") is None


def test_modules_of_too_many_configurations_are_refused_before_they_are_made():
    states = [0.05 + k * 1e-4 for k in range(100)]
    raises(
        lambda: dahm.Module.vgt(0.05, states, states, states), r"at most 65536 configurations.*100·100·100 = 1000000"
    )
    raises(lambda: dahm.Module.rps(legs=[states] * 3), r"at most 65536 configurations")


def test_lengths_beyond_the_limit_are_refused_with_readable_numbers():
    message = raises(lambda: dahm.Module.vgt(1e-300, (1e-300, 2e-300), (1e-300,), (1e-300,)), r"link must be a length")
    assert len(message) < 200, message  # 1e-300 is not printed as 300 digits
    raises(lambda: dahm.Module.vgt(2e9), r"link must be a length from 1e-100 to 1e9, got 2000000000.0")
    raises(lambda: dahm.Module.vgt(ad=(0.05, 2e9)), r"ad states must be lengths from 1e-100 to 1e9")
    raises(lambda: dahm.Module.rps(a=2e9), r"a must be a length from 1e-100 to 1e9")
    # Adversarial run 8, H8: at 1e-170 squares underflowed, and closing triangles were called open ("sides 0.0").
    raises(lambda: dahm.Module.vgt(1e-170, (1e-170, 1.5e-170), (1e-170, 1.5e-170), (1e-170, 1.5e-170)), r"1e-170")
    raises(
        lambda: dahm.Module.rps(legs=[(5e-101, 1e-9)] * 3),
        r"leg 1 states must be lengths from 1e-100 to 1e9, got 5e-101",
    )
    assert dahm.Module.vgt(1e-100, (1e-100, 1.5e-100), (1e-100, 1.5e-100), (1e-100, 1.5e-100)).n_configs == 8


@allow(BEYOND_REACH)
def test_distances_never_overflow():
    """L beyond the lengths dahm takes is refused, by a solve and by a plain
    distance alike (L = 1e308 made a half turn inf); no solve is "ok" with
    an infinite error."""
    raises(lambda: dahm.solve(M2, T2, L=1e200), r"L must be a length from 0 to 1e9")
    raises(lambda: dahm.Options(L=1e10).core().check(5), r"\bL\b")
    half_turn = np.array([[-1.0, 0, 0], [0, -1, 0], [0, 0, 1]])
    raises(lambda: dahm.distance(np.eye(3), half_turn, L=1e200), r"L must be a length from 0 to 1e9")
    assert dahm.distance(np.eye(3), half_turn, L=1e9) == pytest.approx(math.pi * 1e9)
    far = np.eye(3)
    far[0, 2] = 1e9
    for method in ("paper", "refine", "iteration", "two-by-two", "suthakorn"):
        sol = dahm.solve(M2, far, method=method, L=1e9)
        assert math.isfinite(sol.error), method
    raises(lambda: dahm.solve(M2, np.diag([1.0, 1.0, 1.0]) + np.array([[0, 0, 1e155], [0, 0, 0], [0, 0, 0]])), "1e9")


def test_a_manipulator_too_short_to_normalise_by_is_refused():
    frames = np.tile(np.eye(3), (2, 1, 1))
    frames[1, 0, 2] = 1e-150  # L_min = 1e-150: a target 1e9 away would square to infinity
    frames[0, 0, 2] = 1e-150
    tiny = dahm.Module.from_table(frames, [np.zeros((1, 2))] * 2)
    raises(lambda: dahm.Manipulator([tiny]), r"L_min = 1e-150 is too small")


def test_a_bad_configuration_index_is_named():
    raises(lambda: M2.forward([0, 0, -1, 0, 0]), r"config\[2\] = -1 is out of range")
    raises(lambda: M2.forward([0, 0, 0, 2**63, 0]), r"config\[3\] = 9223372036854775808 is out of range")
    raises(lambda: M2.forward([0, 2**70, 0, 0, 0]), r"config\[1\] = 1180591620717411303424 is out of range")
    raises(lambda: M2.module_frames([0, 9, 0, 0, 0]), r"config\[1\] = 9")


def test_a_bad_module_count_says_what_it_wants():
    for n in (-3, 0):
        message = raises(lambda: dahm.Manipulator.vgt(n_modules=n), r"n_modules must be a positive integer")
        assert "2**63" not in message and "9223372036854775807" not in message
    raises(lambda: dahm.Manipulator.rps(2**40), r"at most 65536")


def test_seeds_as_a_list_of_python_ints_across_the_64_bit_range():
    targets = [T2] * 4
    seeds = [0, 5, 2**63 + 5, 2**64 - 1]  # a mixed list that NumPy alone would make floats
    got = dahm.solve_batch(M2, targets, seeds=seeds)
    for k, seed in enumerate(seeds):
        assert got.errors[k] == dahm.solve(M2, T2, seed=seed).error
    raises(lambda: dahm.solve_batch(M2, targets, seeds=[0, 1, 2, 2**64]), r"seeds\[3\]")
    raises(lambda: dahm.solve_batch(M2, targets, seeds=[0, 1.0, 2, 3]), r"seeds\[1\]")


def test_thread_counts_are_limited_before_any_thread_starts():
    raises(lambda: dahm.solve_batch(M2, [T2], threads=2**32), r"threads must be a positive integer at most 1024")
    raises(lambda: dahm.workspace(M2, threads=2**32), r"threads")


def test_an_unknown_keyword_is_a_type_error_in_solve_and_solve_batch():
    with pytest.raises(TypeError, match="bogus"):
        dahm.solve(M2, T2, bogus=1)
    with pytest.raises(TypeError, match="bogus"):
        dahm.solve_batch(M2, [T2], bogus=1)


def test_an_integer_beyond_64_bits_is_told_the_bound_and_a_negative_one_is_not():
    message = raises(
        lambda: dahm.solve(M2, T2, max_loops=10**23), r"max_loops must be a non-negative integer below 2\*\*63"
    )
    assert "100000000000000000000000" in message
    assert "2**63" not in raises(lambda: dahm.solve(M2, T2, max_loops=0), r"max_loops must be at least 1, got 0")
    assert "0" * 50 not in raises(lambda: dahm.Ball(1e300, [0, 0]), r"radius")


def test_numbers_given_as_text_are_refused():
    raises(lambda: dahm.solve(M2, T2, weight="0.5"), r"weight must be a number")
    raises(lambda: dahm.solve(M2, T2, L=b"0.1"), r"\bL\b")
    raises(lambda: dahm.Ball("0.1", [0.0, 1.0]), r"radius")


def test_a_bad_index_in_a_batch_names_its_row_and_column() -> None:
    m = dahm.Manipulator.vgt(5)
    configs = np.zeros((3, 5), dtype=np.int64)
    configs[2, 3] = 9
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.evaluate(m, np.eye(3), configs)
    assert str(e.value) == "configs[2][3] = 9 is out of range: module 3 has 8 configurations"
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.first_collision(m, [0, 0, 0, 0, 99])
    assert str(e.value) == "config[4] = 99 is out of range: module 4 has 8 configurations"
