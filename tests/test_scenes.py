"""TOML scene files: every kind of obstacle source, targets, options, the CLI,
and malformed scenes as DahmErrors naming the file and the key."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import dahm
from conftest import BASIC_SCENE, write_scene
from dahm.cli import main

EXAMPLES = Path(__file__).parent.parent / "examples"


def test_a_scene_builds_what_it_says(tmp_path):
    scene = dahm.load_scene(write_scene(tmp_path, BASIC_SCENE))
    m = scene.manipulator
    assert m.n_modules == 10 and m.dim == 2
    obs = scene.obstacles
    assert isinstance(obs, dahm.Obstacles) and obs.n == 40 and obs.half_size == m.extent
    c, s = np.cos(0.5), np.sin(0.5)
    want = dahm.Obstacles(
        [dahm.Box([0.2, 0.05], [[c, -s, 0.2], [s, c, 0.4], [0, 0, 1]]), dahm.Ball(0.1, [-0.2, 0.5])], 40, m.extent
    )
    assert np.array_equal(obs.grid.occupancy, want.grid.occupancy)
    assert np.allclose(scene.target[:2, 2], [0.1, 0.6]) and np.isclose(
        np.arctan2(scene.target[1, 0], scene.target[0, 0]), 0.2
    )
    sol = scene.solve()
    direct = dahm.solve(m, scene.target, obs, method="paper", collision="exact", seed=4)
    assert np.array_equal(sol.config, direct.config)


def test_modules_lists_real_targets_fields_and_npy_grids(tmp_path):
    occ = np.zeros((24, 24), bool)
    occ[3, 20] = True
    np.save(tmp_path / "grid.npy", occ)
    scene = dahm.load_scene(
        write_scene(
            tmp_path,
            """
[manipulator]
[[manipulator.module]]
kind = "vgt"
count = 3
[[manipulator.module]]
kind = "vgt"
ad = [0.05, 0.06, 0.075]
count = 2
[obstacles]
occupancy = "grid.npy"
half_size = 0.5
[target]
real = true
seed = 3
""",
        )
    )
    m = scene.manipulator
    assert list(m.module_configs) == [8, 8, 8, 12, 12]
    assert np.array_equal(scene.obstacles.occupancy, occ) and scene.obstacles.half_size == 0.5
    frames, _ = dahm.real_targets(m, scene.obstacles, 1, seed=3)
    assert np.array_equal(scene.target, frames[0])
    field = dahm.load_scene(
        write_scene(
            tmp_path,
            '[manipulator]\nkind = "rps"\nmodules = 4\n[obstacles]\nfield = "s"\nn = 32\n'
            "[target]\nmatrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0.3],[0,0,0,1]]\n",
            "f.toml",
        )
    )
    assert np.array_equal(
        field.obstacles.occupancy, dahm.ObstacleGrid.s_field(3, 32, field.manipulator.l_max).occupancy
    )


def test_the_example_scenes_load_and_mesh_paths_are_relative(tmp_path):
    for path in sorted(EXAMPLES.glob("*.toml")):
        scene = dahm.load_scene(path)
        if scene.plan is None or scene.target is not None:  # a track's scene has targets instead
            assert scene.target.shape == (scene.manipulator.dim + 1,) * 2
        else:
            assert scene.plan.targets.shape[1:] == (scene.manipulator.dim + 1,) * 2
    mesh_scene = dahm.load_scene(EXAMPLES / "mesh_3d.toml")
    assert any(s.kind == "mesh" for s in mesh_scene.obstacles.shapes)


@pytest.mark.parametrize(
    "change, key, expected",
    [
        (('kind = "vgt"', 'kind = "snake"'), "manipulator.kind", "'vgt', 'rps'"),
        (("modules = 10", "modules = 0"), "manipulator.modules", "an integer >= 1"),
        (("radius = 0.1", "radius = -0.1"), "obstacles.shape[1].radius", "a positive number"),
        (
            ("half_extents = [0.2, 0.05]", "half_extents = [0.2, 0.05, 0.1]"),
            "obstacles.shape[0].half_extents",
            "shape (2,)",
        ),
        (('type = "box"', 'type = "cone"'), "obstacles.shape[0].type", "one of"),
        (("angle = 0.5 }", "angle = 0.5, spin = 1 }"), "obstacles.shape[0].pose.spin", "one of the keys"),
        (("n = 40", "n = 41"), "obstacles", "even"),
        (('collision = "exact"', 'collision = "close"'), "solver.collision", "collision"),
        (('method = "paper"', 'method = "magic"'), "solver.method", "one of"),
        (("[target]", "[targets]"), "targets", "one of the tables"),
        (("position = [0.1, 0.6]", 'position = [0.1, "up"]'), "target.position", "numbers"),
    ],
)
def test_a_malformed_scene_names_the_file_the_key_and_the_expectation(tmp_path, change, key, expected):
    path = write_scene(tmp_path, BASIC_SCENE.replace(*change))
    with pytest.raises(dahm.DahmError) as e:
        dahm.load_scene(path)
    message = str(e.value)
    assert str(path) in message and key in message and expected in message, message


def test_missing_files_and_bad_toml(tmp_path):
    with pytest.raises(FileNotFoundError):
        dahm.load_scene(tmp_path / "none.toml")
    with pytest.raises(dahm.DahmError, match="not valid TOML"):
        dahm.load_scene(write_scene(tmp_path, "[manipulator\nkind="))
    text = (
        '[manipulator]\nkind = "rps"\nmodules = 3\n[obstacles]\n[[obstacles.shape]]\n'
        'type = "mesh"\nfile = "gone.stl"\n[target]\nreal = true\n'
    )
    with pytest.raises(dahm.DahmError, match=r"obstacles.shape\[0\].file: expected an existing file"):
        dahm.load_scene(write_scene(tmp_path, text))
    with pytest.raises(dahm.DahmError, match="polygon"):
        dahm.load_scene(write_scene(tmp_path, BASIC_SCENE.replace('type = "ball"', 'type = "mesh"')))


def test_an_unknown_key_of_any_length_is_named_in_one_short_line(tmp_path):
    # A key of 200 000 characters made a message of 200 000 characters.
    path = write_scene(tmp_path, '[manipulator]\nkind = "vgt"\nmodules = 5\n' + "x" * 200_000 + " = 1\n")
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.load_scene(path)
    message = str(e.value)
    assert len(message) < 300 and " characters)... " in message, message
    assert message.startswith(f"scene {path}: manipulator.xxx") and message.endswith(
        "one of the keys kind, modules, module, file"
    )


def test_an_empty_scene_name_is_named(tmp_path, monkeypatch):
    # It was read as the current folder: ". is a folder, not a scene file".
    monkeypatch.chdir(tmp_path)
    with pytest.raises(dahm.InvalidInputError, match=r"^an empty scene file name; give a TOML scene file"):
        dahm.load_scene("")


IGNORED_BUDGET = """
[manipulator]
kind = "vgt"
modules = 6
[target]
real = true
seed = 2
[solver]
method = "paper"
budget = 50
"""
CONFIGURATION_GOAL = """
[manipulator]
kind = "vgt"
modules = 4
[solver]
method = "paper"
budget = 7
[plan]
start = [0, 0, 0, 0]
goal = [1, 2, 1, 2]
"""


def test_a_scene_warns_of_an_option_by_its_file_and_key(tmp_path, capsys):
    # The warnings named the Python option ("budget is ignored ..."), the scene's errors file and key.
    path = write_scene(tmp_path, IGNORED_BUDGET)
    scene = dahm.load_scene(path)
    said = rf"^scene {re.escape(str(path))}: solver\.budget is ignored by method 'paper' \(read by refine\)$"
    with pytest.warns(dahm.DahmWarning, match=said):
        scene.solve()
    plan_path = write_scene(tmp_path, CONFIGURATION_GOAL, "plan.toml")
    with pytest.warns(dahm.DahmWarning) as record:
        dahm.load_scene(plan_path).run_plan()
    assert [str(w.message) for w in record] == [
        f"scene {plan_path}: solver.{key} is ignored with a configuration as the goal (read with a target frame)"
        for key in ("method", "budget")
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["solve", str(path), "--steps", "0"]) in (0, 1)
    assert f"dahm: warning: scene {path}: solver.budget is ignored by method 'paper'" in capsys.readouterr().err
    # Outside the scene's run the library names its own options.
    with pytest.warns(dahm.DahmWarning, match=r"^budget is ignored by method 'paper'"):
        dahm.solve(scene.manipulator, scene.target, method="paper", budget=50)
