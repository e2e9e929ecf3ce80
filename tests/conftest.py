"""Shared builders: the same manipulators and obstacle grids in the Rust-backed
package (``dahm``) and in the plain-Python reference (``dahm.reference``).

Every builder returns a ``Pair(rust, ref)`` so that a test can run one input
through both implementations. Builders are cached: modules and grids are
immutable, and the paper fields are not cheap to build in the reference.
"""

from __future__ import annotations

import functools
import itertools
import math
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass

import numpy as np
import pytest

import dahm
from dahm import reference as ref

# A run started in the background (`nohup pytest &`, a CI job) may inherit SIGINT
# ignored, and every child Python the Ctrl-C tests start would ignore it too; a
# handler of our own makes the children start with the default disposition.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

W = 1 / 20  # the paper's link length
PAPER_STATES = (1 / 20, 1.5 / 20)
THREE_STATES = (1 / 20, 1.25 / 20, 1.5 / 20)
PAPER_N = 80
PAPER_H = 1.5


# Warnings (dahm.DahmWarning) a test meets on the way, by the start of their
# message; the test configuration turns every other DahmWarning into an error.
# A test whose point is the warning asserts it with pytest.warns instead.
MEETS_ITSELF = "the answer meets itself"  # answers of the paper's and the IK-only methods (self_collision off)
CASE_SPACE = "the obstacles' case space"  # small grids made on purpose
BEYOND_REACH = "the target is"  # random targets, some out of reach
BASE_BLOCKED = "module 0 collides in every configuration"
IGNORED_OPTION = r"\w+ is ignored by method"  # random options given to a method that does not read them
NOT_REFINED = "refine's budget of"  # budgets too small for one of refine's searches, on purpose


def allow(*starts: str) -> pytest.MarkDecorator:
    """A mark that lets a test meet DahmWarnings whose message starts with one of `starts`."""
    marks = [f"ignore:{start}:dahm.errors.DahmWarning" for start in starts]
    return pytest.mark.filterwarnings(*marks)


@dataclass(frozen=True)
class Pair:
    """One object in both implementations."""

    rust: object
    ref: object
    name: str = ""


# --------------------------------------------------------------------------- modules
# A module "spec" is a hashable description that both implementations can build.
#   ("vgt", link, ad, ac, bc)    ("rps", a, b, legs)    ("table", name)


def _table_data(name: str):
    """(frames, corners) of the table modules used by the tests.

    "planar-arm": a planar serial 2-link arm with joint angles from a small set
    (4 × 3 = 12 configurations), corners the base, the elbow and the tip.
    "spatial-arm": a spatial analogue (a link along z with a tilt about x and a
    twist about z), 6 configurations.
    """
    if name == "planar-arm":
        frames, corners = [], []
        l1, l2 = 0.03, 0.025
        for q1 in (-0.4, -0.1, 0.2, 0.5):
            for q2 in (-0.3, 0.0, 0.35):
                # the arm points along +y at q = 0
                e = np.array([-l1 * math.sin(q1), l1 * math.cos(q1)])
                t = e + np.array([-l2 * math.sin(q1 + q2), l2 * math.cos(q1 + q2)])
                c, s = math.cos(q1 + q2), math.sin(q1 + q2)
                g = np.array([[c, -s, t[0]], [s, c, t[1]], [0.0, 0.0, 1.0]])
                frames.append(g)
                corners.append(np.array([[0.0, 0.0], e, t, [0.01, 0.0], [-0.01, 0.0]]))
        return np.array(frames), corners
    if name == "spatial-arm":
        frames, corners = [], []
        length = 0.06
        for tilt in (-0.3, 0.0, 0.4):
            for twist in (0.0, 0.7):
                cz, sz = math.cos(twist), math.sin(twist)
                ct, st = math.cos(tilt), math.sin(tilt)
                rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
                rx = np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])
                r = rz @ rx
                b = r @ np.array([0.0, 0.0, length])
                g = np.eye(4)
                g[:3, :3] = r
                g[:3, 3] = b
                frames.append(g)
                corners.append(np.array([[0.0, 0.0, 0.0], b, [0.02, 0.0, 0.0], [0.0, 0.02, 0.0]]))
        return np.array(frames), corners
    raise KeyError(name)


@functools.cache
def module_pair(spec) -> Pair:
    kind = spec[0]
    if kind == "vgt":
        _, link, ad, ac, bc = spec
        kw = dict(link=link, ad=list(ad), ac=list(ac), bc=list(bc))
        return Pair(dahm.Module.vgt(**kw), ref.Module.vgt(**kw), f"vgt{spec[1:]}")
    if kind == "rps":
        _, a, b, legs = spec
        kw = dict(a=a, b=b, legs=[list(leg) for leg in legs])
        return Pair(dahm.Module.rps(**kw), ref.Module.rps(**kw), f"rps{spec[1:]}")
    if kind == "table":
        frames, corners = _table_data(spec[1])
        return Pair(dahm.Module.from_table(frames, corners), ref.Module.from_table(frames, corners), spec[1])
    raise KeyError(spec)


VGT_PAPER = ("vgt", W, PAPER_STATES, PAPER_STATES, PAPER_STATES)
RPS_PAPER = ("rps", W, W, (PAPER_STATES,) * 3)
VGT_THREE = ("vgt", W, THREE_STATES, THREE_STATES, THREE_STATES)
RPS_THREE = ("rps", W, W, (THREE_STATES,) * 3)
# Dissimilar VGT modules: other link length, other and unequal state counts.
VGT_WIDE = ("vgt", 1.2 / 20, (1.1 / 20, 1.6 / 20), (1.1 / 20, 1.6 / 20), (1.1 / 20, 1.6 / 20))
VGT_MIXED = ("vgt", W, THREE_STATES, PAPER_STATES, (1.05 / 20, 1.45 / 20))
VGT_ONE_STATE = ("vgt", W, (1.2 / 20,), PAPER_STATES, PAPER_STATES)
# Dissimilar 3-RPS modules: plate smaller than the base, unequal legs.
RPS_SMALL_PLATE = ("rps", W, 0.8 / 20, ((1.0 / 20, 1.4 / 20), THREE_STATES, (1.1 / 20, 1.5 / 20)))
TABLE_2D = ("table", "planar-arm")
TABLE_3D = ("table", "spatial-arm")

MODULE_SPECS = {
    "vgt-paper": VGT_PAPER,
    "rps-paper": RPS_PAPER,
    "vgt-three": VGT_THREE,
    "rps-three": RPS_THREE,
    "vgt-wide": VGT_WIDE,
    "vgt-mixed": VGT_MIXED,
    "vgt-one-state": VGT_ONE_STATE,
    "rps-small-plate": RPS_SMALL_PLATE,
    "table-2d": TABLE_2D,
    "table-3d": TABLE_3D,
}

# ---------------------------------------------------------------------- manipulators
MANIPULATOR_SPECS = {
    "vgt20": (VGT_PAPER,) * 20,
    "rps20": (RPS_PAPER,) * 20,
    "vgt7": (VGT_PAPER,) * 7,
    "vgt11": (VGT_PAPER,) * 11,
    "rps11": (RPS_PAPER,) * 11,
    "vgt-dissimilar": (
        VGT_PAPER,
        VGT_WIDE,
        VGT_MIXED,
        VGT_PAPER,
        VGT_ONE_STATE,
        VGT_WIDE,
        VGT_MIXED,
        VGT_PAPER,
        VGT_THREE,
        VGT_WIDE,
        VGT_PAPER,
        VGT_MIXED,
        VGT_PAPER,
        VGT_WIDE,
        VGT_ONE_STATE,
        VGT_PAPER,
        VGT_THREE,
    ),
    "rps-dissimilar": (
        RPS_PAPER,
        RPS_SMALL_PLATE,
        RPS_THREE,
        RPS_PAPER,
        RPS_SMALL_PLATE,
        RPS_PAPER,
        RPS_THREE,
        RPS_SMALL_PLATE,
        RPS_PAPER,
    ),
    "vgt-three6": (VGT_THREE,) * 6,
    "rps-three6": (RPS_THREE,) * 6,
    "vgt-three12": (VGT_THREE,) * 12,
    "rps-three12": (RPS_THREE,) * 12,
    "vgt-table": (VGT_PAPER, TABLE_2D, VGT_PAPER, VGT_PAPER, TABLE_2D, VGT_WIDE, VGT_PAPER, TABLE_2D),
    "rps-table": (RPS_PAPER, TABLE_3D, RPS_PAPER, TABLE_3D, RPS_PAPER, RPS_PAPER),
    "vgt1": (VGT_PAPER,),
    "rps1": (RPS_PAPER,),
    "vgt2": (VGT_PAPER,) * 2,
}


@functools.cache
def manipulator(name: str) -> Pair:
    specs = MANIPULATOR_SPECS[name]
    pairs = [module_pair(s) for s in specs]
    return Pair(dahm.Manipulator([p.rust for p in pairs]), ref.Manipulator([p.ref for p in pairs]), name)


# ------------------------------------------------------------------------------ grids
@functools.cache
def field(kind: str, dim: int, n: int = PAPER_N, half_size: float = PAPER_H) -> Pair:
    """kind: "p", "s" or "empty"."""
    method = {"p": "p_field", "s": "s_field", "empty": "empty"}[kind]
    return Pair(
        getattr(dahm.ObstacleGrid, method)(dim=dim, n=n, half_size=half_size),
        getattr(ref.ObstacleGrid, method)(dim=dim, n=n, half_size=half_size),
        f"{kind}{dim}d-n{n}-h{half_size}",
    )


def grid_pair(occupancy, half_size) -> Pair:
    occupancy = np.asarray(occupancy, dtype=bool)
    return Pair(dahm.ObstacleGrid(occupancy, half_size), ref.ObstacleGrid(occupancy, half_size), "custom")


def random_grid(rng: np.random.Generator, dim: int, n: int, half_size: float, density: float) -> Pair:
    return grid_pair(rng.random((n,) * dim) < density, half_size)


# The paper's four case studies [4.1]: manipulator name, grid kind, dim.
PAPER_CASES = {
    "vgt-P": ("vgt20", "p", 2),
    "vgt-S": ("vgt20", "s", 2),
    "rps-P": ("rps20", "p", 3),
    "rps-S": ("rps20", "s", 3),
}


def paper_case(name: str):
    """(manipulator Pair, grid Pair) of one of the four paper cases."""
    m_name, kind, dim = PAPER_CASES[name]
    return manipulator(m_name), field(kind, dim)


# ---------------------------------------------------------------------------- helpers
def random_configs(m, count: int, seed: int) -> np.ndarray:
    """``count`` uniformly random configurations of the (Rust) manipulator ``m``."""
    rng = np.random.default_rng(seed)
    sizes = np.array(m.module_configs)
    return (rng.random((count, len(sizes))) * sizes).astype(np.int64)


def rot2(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def rot3(axis, theta: float) -> np.ndarray:
    """Rodrigues' formula."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)


def frame(R, b) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    d = R.shape[0]
    g = np.eye(d + 1)
    g[:d, :d] = R
    g[:d, d] = b
    return g


def random_frame(rng: np.random.Generator, dim: int, scale: float = 1.0) -> np.ndarray:
    if dim == 2:
        return frame(rot2(rng.uniform(-math.pi, math.pi)), rng.normal(size=2) * scale)
    return frame(rot3(rng.normal(size=3), rng.uniform(0.0, math.pi)), rng.normal(size=3) * scale)


def normalised_error(m, g, target, L: float = 0.1) -> float:
    """docs/algorithm.md §6: D with translations divided by L_min, written out here from docs/algorithm.md §1."""
    g = np.asarray(g, dtype=float)
    target = np.asarray(target, dtype=float)
    d = g.shape[0] - 1
    theta = ref.rotation_angle(g[:d, :d].T @ target[:d, :d])
    t = float(np.sum((g[:d, d] - target[:d, d]) ** 2)) / m.l_min**2
    return math.sqrt(t + L * L * theta * theta)


def assert_same_solution(a, b, tol: float = 1e-12):
    """Two Solutions agree to the last configuration index (docs/algorithm.md §6)."""
    assert a.status == b.status, (a.status, b.status)
    assert a.loops == b.loops, (a.loops, b.loops)
    np.testing.assert_array_equal(a.config, b.config)
    assert a.collision_free == b.collision_free
    assert a.method == b.method
    assert abs(a.error - b.error) <= tol, (a.error, b.error)
    np.testing.assert_allclose(a.end_frame, b.end_frame, rtol=0, atol=tol)
    assert len(a.trace) == len(b.trace), ([s.step for s in a.trace], [s.step for s in b.trace])
    for k, (s, t) in enumerate(zip(a.trace, b.trace)):
        assert (s.step, s.m_col, s.m_pos) == (t.step, t.m_col, t.m_pos), (k, s, t)
        np.testing.assert_array_equal(s.config, t.config, err_msg=f"trace step {k} ({s.step})")


@pytest.fixture(params=sorted(PAPER_CASES))
def paper_case_pair(request):
    return paper_case(request.param)


# Hypothesis: no example database, its caches in the temp dir (the suite writes nothing
# into the repository),
# derandomised so that a run is reproducible.
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

from hypothesis import settings as _hyp_settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "dahm-tests-hypothesis")

_hyp_settings.register_profile("dahm", database=None, derandomize=True, deadline=None)
_hyp_settings.load_profile("dahm")


# --------------------------------------------------------------------------- Ctrl-C in a child interpreter
def interrupted_within(setup: str, long_call: str) -> float:
    """Runs ``setup`` then ``long_call`` in a child Python, sends SIGINT 0.5 s
    into the call and returns the seconds until the child, having caught
    KeyboardInterrupt from the call, exits."""
    code = textwrap.dedent(setup) + textwrap.dedent(
        """
        print("ready", flush=True)
        try:
            LONG_CALL
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        sys.exit(4)
        """
    ).replace("LONG_CALL", long_call)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 0 and "interrupted" in out
    return time.perf_counter() - sent


@pytest.fixture(scope="session")
def vgt_s_targets():
    """A factory of real targets of the paper's problem, the 20-module VGT in
    the S-field: ``vgt_s_targets(count, seed)`` is (m, grid, frames, configs),
    `dahm.real_targets`' count targets of that seed. Each (count, seed) is
    made once for the session and its arrays are read-only, as tests share
    them; each test file asks for its own count and seed, since its asserts
    depend on its targets."""
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()

    @functools.cache
    def make(count: int, seed: int):
        frames, configs = dahm.real_targets(m, grid, count, seed=seed)
        frames.setflags(write=False)
        configs.setflags(write=False)
        return m, grid, frames, configs

    return make


@pytest.fixture(scope="module")
def vgt_s(vgt_s_targets):
    return vgt_s_targets(5, 21)


# ---------------------------------------------------------- shapes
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


# ----------------------------------------------------- scene files
def write_scene(tmp_path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


BASIC_SCENE = """
[manipulator]
kind = "vgt"
modules = 10

[obstacles]
n = 40
base = { position = [0.0, 0.0], angle = 0.0 }

[[obstacles.shape]]
type = "box"
half_extents = [0.2, 0.05]
pose = { position = [0.2, 0.4], angle = 0.5 }

[[obstacles.shape]]
type = "ball"
radius = 0.1
center = [-0.2, 0.5]

[target]
position = [0.1, 0.6]
angle = 0.2

[solver]
method = "paper"
collision = "exact"
seed = 4
"""


class Deadline(Exception):
    """The exception of the test's own SIGALRM handler."""


@pytest.fixture
def alarm_raises_deadline():
    """SIGALRM raises Deadline("my deadline") for the test's duration."""

    def on_alarm(signum, frame):
        raise Deadline("my deadline")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
