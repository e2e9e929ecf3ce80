"""Edge cases of adversarial run 4 (issue 20): file names, CLI warnings, scenes."""

from __future__ import annotations

import warnings

import pytest

import dahm
from conftest import write_scene
from dahm.cli import main


@pytest.mark.parametrize("name", ["a\0b.npz", b"a\0b.npz"])
def test_a_nul_in_a_file_name_is_a_dahm_error_naming_the_argument(tmp_path, monkeypatch, name):
    # open() raised a bare ValueError "embedded null byte" naming no argument.
    monkeypatch.chdir(tmp_path)
    m = dahm.Manipulator.vgt(3)
    calls = (
        lambda: m.save(name),
        lambda: dahm.Manipulator.load(name),
        lambda: dahm.ObstacleGrid.s_field().save(name),
        lambda: dahm.ObstacleGrid.load(name),
        lambda: dahm.Obstacles.load(name),
        lambda: dahm.load_scene(name),
        lambda: dahm.Mesh.load(name),
        lambda: dahm.ObstacleGrid.from_image(name, 1.0),
    )
    for call in calls:
        with pytest.raises(dahm.InvalidInputError, match=r"^path contains a NUL character"):
            call()
    assert list(tmp_path.iterdir()) == []


def test_an_empty_name_reads_as_for_the_other_loaders():
    # Mesh.load("") and from_image("") said "mesh file  does not exist".
    for call, example in (
        (lambda: dahm.Mesh.load(""), "part.stl"),
        (lambda: dahm.ObstacleGrid.from_image("", 1.0), "map.png"),
        (lambda: dahm.Obstacles.load(""), "arm.npz"),
    ):
        with pytest.raises(
            dahm.InvalidInputError, match=rf"^cannot load an empty file name; give one such as {example}$"
        ):
            call()


def test_cli_warnings_name_the_flags_not_the_python_options(capsys):
    # "max_loops is ignored by method 'ga'" named no option of the command.
    args = ["solve", "--method", "ga", "--max-loops", "3", "--iterations", "3", "--modules", "4", "--steps", "0"]
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(args) in (0, 1)
    err = capsys.readouterr().err.splitlines()
    assert [line.split(" is ignored")[0] for line in err] == [
        "dahm: warning: --iterations",
        "dahm: warning: --max-loops",
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)
        assert main(args) == 2
    assert capsys.readouterr().err.startswith("dahm solve: error: --iterations is ignored by method 'ga'")


CONFIGURATION_GOAL = """
[manipulator]
kind = "vgt"
modules = 10
[solver]
method = "paper"
tol = [0.1, 0.1]
budget = 7
seed = 4
[plan]
start = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
goal = [1, 2, 1, 2, 1, 2, 1, 2, 1, 2]
"""
KEYS = ("method", "seed", "tol", "budget")  # the [solver] keys a configuration goal ignores


def test_a_scene_warns_of_solver_options_a_configuration_goal_ignores(tmp_path, capsys):
    # The scene dropped [solver] method, tol, budget and seed without a word; dahm.plan warns of each.
    path = write_scene(tmp_path, CONFIGURATION_GOAL)
    with pytest.warns(dahm.DahmWarning) as record:
        done = dahm.load_scene(path).run_plan()
    said = [str(w.message) for w in record]
    assert said == [
        f"scene {path}: solver.{k} is ignored with a configuration as the goal (read with a target frame)" for k in KEYS
    ]
    assert done.status == "ok"
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["plan", str(path), "--steps", "0"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [f"dahm: warning: {message}" for message in said]
