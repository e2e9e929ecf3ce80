"""Regression tests of the hardening fixes: near-rigid input, non-unique mean
rotations, bounded real-target growth, interrupts."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

import dahm


def test_hand_typed_target_is_projected_and_reported():
    m = dahm.Manipulator.vgt(6)
    typed = np.array([[0.866, -0.5, 0.1], [0.5, 0.866, 0.4], [0.0, 0.0, 1.0]])
    kept = typed.copy()
    sol = dahm.solve(m, typed)
    assert np.array_equal(typed, kept), "the argument is not modified"
    r = sol.target[:2, :2]
    assert np.abs(r.T @ r - np.eye(2)).max() < 1e-12
    assert np.allclose(sol.target, typed, atol=1e-3)
    assert sol.position_error == pytest.approx(np.linalg.norm(sol.end_frame[:2, 2] - sol.target[:2, 2]), abs=1e-15)
    assert sol.error == pytest.approx(np.hypot(sol.position_error / m.l_min, 0.1 * sol.angle_error), rel=1e-12)


def test_a_rigid_target_is_used_as_given():
    m = dahm.Manipulator.vgt(6)
    target = m.forward([1, 2, 3, 4, 5, 6])
    assert np.array_equal(dahm.solve(m, target).target, target)


def test_a_scaled_target_is_refused_with_the_measured_deviation():
    m = dahm.Manipulator.vgt(4)
    g = np.eye(3)
    g[:2, :2] *= 1.01
    with pytest.raises(dahm.DahmError, match=r"target is not a rigid transform.*measured.*accepted up to"):
        dahm.solve(m, g)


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


def test_real_targets_give_up_when_nothing_is_free():
    m = dahm.Manipulator.vgt(4)
    grid = dahm.ObstacleGrid(np.ones((32, 32), dtype=bool), m.l_max)
    with pytest.raises(dahm.DahmError, match="real_targets.*no collision-free"):
        dahm.real_targets(m, grid, 1, 0)


def test_real_targets_growth_is_bounded():
    # Only module 0's own cell row is free: every deeper module collides, so
    # unbounded backtracking would take 8^11 steps.
    m = dahm.Manipulator.vgt(12)
    occ = np.ones((32, 32), dtype=bool)
    occ[14:18, 14:18] = False
    grid = dahm.ObstacleGrid(occ, m.l_max)
    start = time.perf_counter()
    with pytest.raises(dahm.DahmError, match="real_targets"):
        dahm.real_targets(m, grid, 1, 0)
    assert time.perf_counter() - start < 60  # generous: the machine may be loaded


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


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize(
    "long_call",
    [
        "dahm.solve(m, t, grid, seed=k, max_loops=10**9)",
        "dahm.real_targets(m, grid, 10**6, 1)",
    ],
)
def test_ctrl_c_stops_a_long_solve(long_call):
    setup = """
        import sys, numpy as np, dahm
        m = dahm.Manipulator.vgt(20)
        grid = dahm.ObstacleGrid.s_field()
        frames, _ = dahm.real_targets(m, grid, 40, 202)
        # A run that cycles: the paper method on a problem that hits the loop limit.
        for k, t in enumerate(frames):
            if dahm.solve(m, t, grid, seed=k, max_loops=300).status == "loop-limit":
                break
        else:
            sys.exit(3)
        """
    assert interrupted_within(setup, long_call) < 10


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_stops_building_a_fine_scene():
    # 300 balls on a 512³ grid take ~15 s to rasterise (40 take 2 s here):
    # an answer within 5 s means the work stopped, not that it ended.
    setup = """
        import sys, dahm
        balls = [dahm.Ball(0.2, [0.002 * i - 0.3, 0, 0]) for i in range(300)]
        """
    assert interrupted_within(setup, "dahm.Obstacles(balls, n=512, half_size=1.0)") < 5


def test_a_grid_smaller_than_the_reach_warns():
    m = dahm.Manipulator.vgt(8)
    small = dahm.ObstacleGrid.empty(2, 32, 0.2)
    with pytest.warns(dahm.DahmWarning, match="does not contain the manipulator's reach"):
        sol = dahm.solve(m, m.forward([1] * 8), small)
    assert sol.warnings


def test_a_target_out_of_reach_warns():
    m = dahm.Manipulator.vgt(8)
    far = np.eye(3)
    far[:2, 2] = [5.0, 5.0]
    with pytest.warns(dahm.DahmWarning, match="beyond the manipulator's reach"):
        sol = dahm.solve(m, far)
    assert sol.status == "ok" and sol.error > 1


def test_an_obstacle_at_the_base_warns_and_answers_honestly():
    m = dahm.Manipulator.vgt(8)
    full = dahm.ObstacleGrid(np.ones((32, 32), dtype=bool), m.l_max)
    with pytest.warns(dahm.DahmWarning, match="module 0 collides"):
        sol = dahm.solve(m, m.forward([1] * 8), full)
    assert not sol.collision_free and sol.status != "ok"


def test_an_ordinary_problem_does_not_warn(recwarn):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 3, 1)
    for t in frames:
        assert dahm.solve(m, t, grid).warnings == ()
    assert not [w for w in recwarn if issubclass(w.category, dahm.DahmWarning)]


@pytest.mark.parametrize("method", ["suthakorn", "two-by-two", "iteration", "ga"])
def test_a_colliding_answer_never_reads_as_success(method):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 12, 31)
    seen = set()
    for k, t in enumerate(frames):
        sol = dahm.solve(m, t, grid, method=method, seed=k)
        assert sol.status == ("ok" if sol.collision_free else "collides")
        seen.add(sol.status)
    assert "collides" in seen or method == "ga"


def test_module_states_refuse_booleans():
    with pytest.raises(dahm.DahmError, match="booleans"):
        dahm.Module.vgt(ad=[True, 1.5 / 20])
    with pytest.raises(dahm.DahmError, match=r"legs\[1\]"):
        dahm.Module.rps(legs=[(0.05, 0.075), (np.True_, 0.075), (0.05, 0.075)])


def test_distance_errors_speak_of_frames():
    with pytest.raises(dahm.DahmError, match="g2 must have shape \\(3, 3\\) for a 2D frame pair") as e:
        dahm.distance(np.eye(3), np.eye(4))
    assert "manipulator" not in str(e.value)


def test_a_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    m = dahm.Manipulator.vgt(3)
    path = tmp_path / "arm.npz"
    m.save(path)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        dahm.Manipulator.vgt(5).save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.npz"], "no temporary file is left"
    monkeypatch.undo()
    assert dahm.Manipulator.load(path).n_modules == 3


def test_evaluate_takes_obstacles_in_either_place():
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.p_field(2, 32, m.l_max)
    configs = np.array([[0] * 6, [7] * 6, [1, 2, 3, 4, 5, 6]], dtype=np.int64)
    target = m.forward([1, 2, 3, 4, 5, 6])
    d1, c1 = dahm.evaluate(m, target, configs, grid)
    d2, c2 = dahm.evaluate(m, target, grid, configs)
    assert np.array_equal(d1, d2) and np.array_equal(c1, c2)
    assert c1.max() > 0, "the P-field at n = 32 covers the base: penalties are not all 0"
    d3, c3 = dahm.evaluate(m, target, None, configs)
    assert np.array_equal(d1, d3) and not c3.any()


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


HOPELESS_METHODS = ["suthakorn", "two-by-two", "iteration", "paper", "multi-module", "refine", "ga"]


@pytest.mark.parametrize("method", HOPELESS_METHODS)
@pytest.mark.parametrize("problem", ["blocked", "base-in-obstacle", "far-target"])
def test_hopeless_problems_get_an_honest_answer_quickly(method, problem):
    m = dahm.Manipulator.vgt(20)
    n = 80
    if problem == "blocked":
        grid = dahm.ObstacleGrid(np.ones((n, n), dtype=bool), m.l_max)
        target = m.forward([3] * 20)
    elif problem == "base-in-obstacle":
        occ = np.zeros((n, n), dtype=bool)
        occ[38:42, 38:42] = True
        grid = dahm.ObstacleGrid(occ, m.l_max)
        target = m.forward([3] * 20)
    else:
        grid = dahm.ObstacleGrid.p_field()
        target = np.eye(3)
        target[:2, 2] = [50.0, 0.0]
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        sol = dahm.solve(m, target, grid, method=method, seed=1)
    assert time.perf_counter() - start < 10  # the goal is well under a second; the machine may be loaded
    assert (sol.status == "ok") == sol.collision_free
    if problem != "far-target":
        assert not sol.collision_free and sol.status != "ok"
    else:
        assert sol.error > 10
