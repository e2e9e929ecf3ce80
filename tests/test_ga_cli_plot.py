"""The GA baseline, batch evaluation, the command line and the pictures."""

from __future__ import annotations

import numpy as np
import pytest

import dahm
from dahm import reference as ref
from dahm.cli import main


@pytest.fixture(scope="module")
def vgt_s():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 5, seed=21)
    return m, grid, frames, configs


def test_evaluate_agrees_with_the_reference(vgt_s):
    m, grid, frames, _ = vgt_s
    rm, rg = ref.Manipulator.vgt(20), ref.ObstacleGrid.s_field()
    batch = np.random.default_rng(3).integers(0, 8, size=(12, 20))
    d, cells = dahm.evaluate(m, frames[0], batch, grid)
    for row, di, ci in zip(batch, d, cells):
        g = rm.forward(row)
        b = (g[:2, 2] - frames[0][:2, 2]) / rm.l_min
        want = np.hypot(np.linalg.norm(b), 0.1 * ref.rotation_angle(g[:2, :2].T @ frames[0][:2, :2]))
        assert di == pytest.approx(want, abs=1e-12)
        assert ci == rg.collision_cells(rm, row)
    d0, c0 = dahm.evaluate(m, frames[0], batch)
    assert np.array_equal(d0, d) and not c0.any()


def test_ga_is_deterministic_and_consistent(vgt_s):
    m, grid, frames, _ = vgt_s
    a = dahm.solve(m, frames[1], grid, method="ga", seed=4)
    b = dahm.solve(m, frames[1], grid, method="ga", seed=4)
    assert np.array_equal(a.config, b.config) and a.error == b.error
    assert a.method == "ga" and a.status == ("ok" if a.collision_free else "collides") and a.loops == 0
    assert a.collision_free == (grid.first_collision(m, a.config) is None)
    assert np.allclose(a.end_frame, m.forward(a.config))
    assert a.error == pytest.approx(dahm.evaluate(m, frames[1], a.config[None])[0][0], abs=1e-15)


def test_ga_beats_random_configurations_without_obstacles():
    m = dahm.Manipulator.rps(10)
    frames, _ = dahm.real_targets(m, None, 6, seed=5)
    random = np.random.default_rng(0).integers(0, 8, size=(200, 10))
    for k, target in enumerate(frames):
        sol = dahm.solve(m, target, method="ga", seed=k)
        d, _ = dahm.evaluate(m, target, random)
        assert sol.error < np.quantile(d, 0.01)


def test_cli_solves_the_default_problem(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "1- inverse-kinematics" in out and "first-collision" in out
    assert "status ok; collision-free" in out


def test_cli_options_and_errors(capsys, tmp_path):
    assert (
        main(
            [
                "solve",
                "--manipulator",
                "rps",
                "--modules",
                "6",
                "--field",
                "none",
                "--target",
                "0",
                "0",
                "0.3",
                "0",
                "0",
                "0",
            ]
        )
        == 0
    )
    assert "status ok" in capsys.readouterr().out
    assert main(["--target", "1", "2"]) == 2
    assert "--target takes 3 numbers" in capsys.readouterr().err
    assert main(["info", "--modules", "20"]) == 0
    out = capsys.readouterr().out
    assert "L_min = 1, L_max = 1.5" in out


def test_reference_accepts_the_same_objects(vgt_s):
    """dahm.reference.solve has dahm.solve's signature: it takes the very same
    manipulator and grid objects (rebuilt from their tables)."""
    m, grid, frames, configs = vgt_s
    rf, rc = ref.real_targets(m, grid, 5, seed=21)
    assert np.array_equal(rc, configs)
    for k, target in enumerate(frames[:3]):
        a = dahm.solve(m, target, grid, seed=k, max_loops=40)
        b = ref.solve(m, target, grid, seed=k, max_loops=40)
        assert np.array_equal(a.config, b.config) and a.status == b.status
        assert a.error == pytest.approx(b.error, abs=1e-12)
    assert ref.ObstacleGrid.s_field().first_collision(m, configs[0]) is None
