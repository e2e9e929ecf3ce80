"""The package as Python users expect it: version, Solution values, one pose per target."""

from __future__ import annotations

import copy
import dataclasses
import importlib.util
import pickle
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.solution import STATUSES, Solution, TraceStep


@pytest.fixture(scope="module")
def problem():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 2, 7)
    return m, frames, grid


@pytest.fixture(scope="module")
def sol(problem):
    m, frames, grid = problem
    return dahm.solve(m, frames[0], grid, seed=7)


# ----------------------------------------------------------------- version


def test_version_is_the_distribution_version():
    assert dahm.__version__ == version("dahm")
    assert dahm.__version__.count(".") >= 2


def test_console_script_reports_the_version():
    script = Path(sys.executable).with_name("dahm")
    if not script.exists():
        pytest.skip("the dahm console script is not beside this interpreter")
    r = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stdout.strip(), r.stderr) == (0, f"dahm {dahm.__version__}", "")


# ----------------------------------------------------------------- Solution


def test_repr_is_short_and_says_what_matters(sol):
    text = repr(sol)
    assert len(sol.trace) > 10
    assert len(text) < 200 and "\n" not in text
    assert text.startswith("Solution(method='paper', status='ok', collision_free=True")
    assert f"trace=<{len(sol.trace)} steps>" in text
    assert "config=[" in text


def test_repr_of_a_long_config_is_summarised():
    m = dahm.Manipulator.vgt(200)
    s = dahm.solve(m, m.forward(np.zeros(200, dtype=np.int64)), method="suthakorn")
    assert len(repr(s)) < 200 and "..." in repr(s)


def test_equal_solutions_compare_equal(problem, sol):
    m, frames, grid = problem
    again = dahm.solve(m, frames[0], grid, seed=7)
    assert again is not sol
    assert again == sol and not (again != sol)
    assert again.online_seconds >= 0  # the solve time is not part of the value


def test_different_solutions_compare_unequal(problem, sol):
    m, frames, grid = problem
    assert dahm.solve(m, frames[1], grid, seed=7) != sol
    assert dataclasses.replace(sol, loops=sol.loops + 1) != sol
    assert dataclasses.replace(sol, method="ga") != sol
    changed = sol.config.copy()
    changed[3] = (changed[3] + 1) % 8
    assert dataclasses.replace(sol, config=changed) != sol
    assert dataclasses.replace(sol, config=sol.config[:-1], trace=()) != sol  # shapes differ: unequal, no error
    assert dataclasses.replace(sol, trace=sol.trace[:-1]) != sol
    assert sol != "a solution" and sol != sol.to_dict()


def test_equality_compares_the_trace_configurations(sol):
    steps = list(sol.trace)
    last = steps[-1]
    config = last.config.copy()
    config[0] = (config[0] + 1) % 8
    steps[-1] = TraceStep(last.step, last.m_col, last.m_pos, config)
    assert dataclasses.replace(sol, trace=steps) != sol
    assert TraceStep(last.step, last.m_col, last.m_pos, last.config.copy()) == last


def test_a_trace_is_a_tuple_made_when_first_read(problem):
    m, frames, grid = problem
    sol = dahm.solve(m, frames[0], grid, seed=7)
    assert type(sol.__dict__["_trace"]).__name__ == "_TraceColumns"  # no step objects yet
    trace = sol.trace
    assert isinstance(trace, tuple) and sol.trace is trace and len(trace) > 3
    assert trace[0].step == "inverse-kinematics" and trace[0].m_col is None
    assert all(isinstance(s.m_col, (int, type(None))) and isinstance(s.m_pos, (int, type(None))) for s in trace)
    assert {s.step for s in trace} <= {"inverse-kinematics", "first-collision", "escaping", "reconfiguration"}
    assert np.array_equal(trace[-1].config, sol.config)  # the last step's configuration is the answer
    # Each step has its own configuration, read-only (issue 20: a result's arrays cannot be changed).
    assert not any(np.shares_memory(a.config, b.config) for a, b in zip(trace, trace[1:]))
    assert not any(s.config.flags.writeable for s in trace)
    # Unread traces pickle, copy and compare as their tuples.
    fresh = dahm.solve(m, frames[0], grid, seed=7)
    again = pickle.loads(pickle.dumps(fresh))
    assert isinstance(again.trace, tuple) and again == dahm.solve(m, frames[0], grid, seed=7)
    assert copy.deepcopy(dahm.solve(m, frames[0], grid, seed=7)) == fresh
    assert Solution(np.zeros(2, np.int64), np.eye(3), 0.5, True, "ok", 1, 0.1).trace == ()


def test_trace_field_edge_cases(problem):
    import threading

    m, frames, grid = problem
    made = Solution(np.zeros(2, np.int64), np.eye(3), 0.5, True, "ok", 1, 0.1, trace=(s for s in []))
    assert made.trace == ()
    # Concurrent first reads all get the one tuple.
    sol = dahm.solve(m, frames[0], grid, seed=7)
    seen = []
    readers = [threading.Thread(target=lambda: seen.append(sol.trace)) for _ in range(8)]
    for r in readers:
        r.start()
    for r in readers:
        r.join()
    assert len({id(t) for t in seen}) == 1 and seen[0] is sol.trace
    # A solution whose state names the trace "trace" (pickled before) still reads it; none at all is an AttributeError.
    old = object.__new__(Solution)
    old.__dict__.update(sol.__dict__)
    old.__dict__["trace"] = old.__dict__.pop("_trace")
    assert old.trace == sol.trace
    bare = object.__new__(Solution)
    assert getattr(bare, "trace", "none") == "none" and not hasattr(bare, "trace")
    assert "steps>" in repr(dahm.solve(m, frames[0], grid, seed=7))


def test_unset_errors_compare_equal():
    a = Solution(np.zeros(2, np.int64), np.eye(3), 0.5, True, "ok", 1, 0.1)
    b = Solution(np.zeros(2, np.int64), np.eye(3), 0.5, True, "ok", 1, 0.2)
    assert np.isnan(a.position_error) and a == b


def test_solutions_are_not_hashable(sol):
    with pytest.raises(TypeError):
        hash(sol)


def test_pickle_and_copy_keep_the_value(sol):
    for twin in (pickle.loads(pickle.dumps(sol)), copy.deepcopy(sol)):
        assert twin == sol
        assert twin.online_seconds == sol.online_seconds
        assert repr(twin) == repr(sol)


def test_to_dict_is_plain_and_rebuilds_the_solution(sol):
    d = sol.to_dict()
    assert list(d) == [f.name for f in dataclasses.fields(Solution)]
    for key, value in d.items():
        if key in ("config", "end_frame", "target"):
            assert type(value) is np.ndarray
        elif key == "warnings":
            assert type(value) is tuple and all(type(w) is str for w in value)
        elif key == "trace":
            assert all(type(step) is dict and type(step["config"]) is np.ndarray for step in value)
        else:
            assert value is None or type(value) in (bool, int, float, str), (key, type(value))
    assert d["status"] == "ok" and d["collision_free"] is True and d["loops"] == sol.loops
    d["config"][0] += 1  # a copy: the solution is unchanged
    assert d["config"][0] != sol.config[0]
    d = sol.to_dict()
    rebuilt = Solution(**{**d, "trace": [TraceStep(**step) for step in d["trace"]]})
    assert rebuilt == sol


def test_status_values_are_documented(sol):
    assert sol.status in STATUSES
    # Every status the core can report is documented, and no other.
    assert set(STATUSES) == set(dahm._core.STATUSES)
    assert all(text for text in STATUSES.values())
    assert "STATUSES" in Solution.__doc__


# ----------------------------------------------------------------- one pose per target


class Poses:
    """A stand-in for a spatialmath SE2/SE3: its `.A` is one matrix or a list of them."""

    def __init__(self, matrices):
        self.A = matrices[0] if len(matrices) == 1 else list(matrices)


@pytest.mark.parametrize("k", [2, 5])
def test_several_poses_are_not_one_target(problem, k):
    m, frames, grid = problem
    for value in ([frames[0]] * k, np.stack([frames[0]] * k), Poses([frames[0]] * k)):
        with pytest.raises(dahm.DahmError, match=rf"^target must be one pose, a \(3, 3\) matrix, got {k} poses$"):
            dahm.solve(m, value, grid)
    with pytest.raises(dahm.DahmError, match="got 2 poses"):
        dahm.evaluate(m, [frames[0], frames[1]], np.zeros((1, 20), dtype=np.int64))


def test_several_3d_poses_are_not_one_target():
    m = dahm.Manipulator.rps(3)
    with pytest.raises(dahm.DahmError, match=r"one pose, a \(4, 4\) matrix, got 3 poses"):
        dahm.solve(m, [np.eye(4)] * 3)


def test_one_pose_is_still_accepted(problem, sol):
    m, frames, grid = problem
    assert dahm.solve(m, frames[0].tolist(), grid, seed=7) == sol
    with pytest.raises(dahm.DahmError, match=r"must have shape \(3, 3\)"):
        dahm.solve(m, np.eye(4), grid)  # the wrong size is still a shape error


# ----------------------------------------------------------------- documentation of what cannot be guessed


def test_docstrings_state_geometry_weight_and_units():
    rps = dahm.Module.rps.__doc__ or ""
    assert "circumradius" in rps and "centroid" in rps and "B1" in rps
    solve = dahm.solve.__doc__ or ""
    assert "weight" in solve and "COL" in solve and "C*" in solve
    assert "radians" in solve and "L_min" in solve
    for name in STATUSES:
        assert name in solve


# ----------------------------------------------------------------- layout
def test_no_import_circle_between_the_package_modules(tmp_path):
    """scripts/check_imports.py (also in scripts/lint.sh): the modules import each other in one direction, at the
    top of the module (inside functions only the optional matplotlib, tqdm, distributed and the bench)."""
    root = Path(__file__).parent.parent
    spec = importlib.util.spec_from_file_location("check_imports", root / "scripts" / "check_imports.py")
    check_imports = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(check_imports)
    assert check_imports.check(Path(dahm.__file__).parent) == []
    # The checker finds a circle and a misplaced import.
    fake = tmp_path / "pkg"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "a.py").write_text("from .b import x\n")
    (fake / "b.py").write_text("x = 1\n\n\ndef f():\n    from . import a\n    import json\n")
    found = check_imports.check(fake)
    assert [p.split(": ")[0] for p in found] == [f"{fake / 'b.py'}:5", f"{fake / 'b.py'}:6"]
    assert all("import inside a function" in p for p in found)
    (fake / "b.py").write_text("from .a import y\nx = 1\n")
    assert check_imports.check(fake) == ["import circle: pkg.a <-> pkg.b"]


def test_public_names():
    for name in ("Options", "Scene", "InvalidInputError", "GeometryError", "InfeasibleError", "METHODS", "plot"):
        assert name in dahm.__all__ and hasattr(dahm, name)
    assert all(hasattr(dahm, name) for name in dahm.__all__)
