"""Findings of the third adversarial run (issue 20) that are not the
viewer's own (tests/test_view.py has those): the CLI's page of a track that
stopped, and messages that say what is wrong in the user's terms."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_dahm_plan_writes_the_page_of_a_track_that_stopped(tmp_path, capsys):
    """A track whose plan search ran out at a target (limit = 3) is a result:
    the page is written and the exit status is 1, as with --plot; the
    verdict counts only the targets planned."""
    pytest.importorskip("plotly")
    text = (EXAMPLES / "plan_2d.toml").read_text().replace("[plan]\n", "[plan]\nlimit = 3\n")
    scene = tmp_path / "stops.toml"
    scene.write_text(text)
    page = tmp_path / "stops.html"
    assert main(["plan", str(scene), "--html", str(page), "--cdn"]) == 1
    out, err = capsys.readouterr()
    assert err == "" and f"wrote {page}" in out and page.stat().st_size > 0
    track = dahm.load_scene(scene).run_plan()
    planned = sum(p.status == "ok" for p in track.plans)
    assert track.status == "no-plan" and planned < len(track.plans)
    assert f"status no-plan; {planned} of {track.n_targets} targets planned" in out
    assert "NOT REACHED" in page.read_text()


@pytest.mark.parametrize(
    ("corners", "says"),
    [
        ([[[0, 0], [1, 0], [0]]], r"^corners\[0\]\[2\] has 1 coordinate, expected 2$"),
        ([[[0, 0], [1, 0], []]], r"^corners\[0\]\[2\] has 0 coordinates, expected 2$"),
        ([[[0, 0], [1, 0, 2], [0, 1]]], r"^corners\[0\]\[1\] has 3 coordinates, expected 2$"),
        ([[[0, 0], [1, 0], 5]], r"^corners\[0\]\[2\] must be a point of 2 coordinates, got 5$"),
    ],
)
def test_ragged_corners_name_the_point(corners, says):
    """from_table's ragged corner lists name the first point of another
    length, not NumPy's "inhomogeneous shape" text."""
    with pytest.raises(dahm.InvalidInputError, match=says):
        dahm.Module.from_table([np.eye(3)], corners)


def test_ragged_corners_in_3d_name_the_point():
    with pytest.raises(dahm.InvalidInputError, match=r"^corners\[1\]\[0\] has 2 coordinates, expected 3$"):
        dahm.Module.from_table([np.eye(4)] * 2, [np.zeros((4, 3)), [[0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0]]])


def test_multi_module_on_modules_of_many_configurations_does_not_advise_a_smaller_k():
    """k = 2 is the least k; on modules of 64000 configurations no k runs,
    and the message says so and names the methods that do."""
    wide = np.linspace(0.05, 0.075, 40)
    m = dahm.Manipulator([dahm.Module.vgt(ad=wide, ac=wide, bc=wide)] * 4)
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.solve(m, m.forward([1, 2, 3, 4]), method="multi-module", k=2)
    assert str(e.value) == (
        'method "multi-module" cannot run on modules of this many configurations: the two of fewest (64000 and '
        '64000) make more than 67108864 combinations for one search; use method "paper" or "refine"'
    )


def test_a_shape_partly_outside_a_chosen_grid_is_named():
    """Grid mode does not see the part of a shape beyond an explicit
    half_size (exact mode does): a real configuration meets the box in exact
    mode, and grid mode refuses the manipulator that reaches it. Shapes
    that cross the border warn, one at the border or inside does not, nor
    shapes beyond the default grid of a manipulator's extent (no body
    reaches them)."""
    m = dahm.Manipulator.vgt(20)
    pose = [[1, 0, 0], [0, 1, 0.45], [0, 0, 1]]
    with pytest.warns(dahm.DahmWarning, match=r"^shapes\[0\] lies partly outside .*\(h = 0\.5; the shape reaches 0\.6"):
        obs = dahm.Obstacles([dahm.Box([0.6, 0.05], pose)], half_size=0.5)
    frames, configs = dahm.real_targets(m, None, count=200, seed=1)
    assert any(obs.first_collision(m, c, "exact") is not None for c in configs)
    with pytest.raises(dahm.InvalidInputError, match=r"leaves out part of shapes\[0\]"):
        obs.first_collision(m, configs[0])  # grid mode would count the part outside free (tests/test_adv6_py.py)
    with pytest.warns(dahm.DahmWarning) as caught:
        dahm.Obstacles(
            [dahm.Ball(0.1, [0.0, 0.45]), dahm.Box([0.1, 0.1], [[1, 0, -0.55], [0, 1, 0], [0, 0, 1]])], half_size=0.5
        )
    assert sorted(str(w.message).split(" lies")[0] for w in caught) == ["shapes[0]", "shapes[1]"]
    assert all("partly outside" in str(w.message) for w in caught)
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)
        dahm.Obstacles([dahm.Box([0.5, 0.05], pose)], half_size=0.5)  # its sides at x = ±h exactly
        dahm.Obstacles([dahm.Box([3.0, 0.05], pose)], manipulator=m)
        pickle.loads(pickle.dumps(obs))


def test_a_scene_with_no_half_size_does_not_warn_of_shapes_beyond_the_reach(tmp_path):
    scene = tmp_path / "far.toml"
    scene.write_text(
        '[manipulator]\nkind = "vgt"\nmodules = 4\n\n[obstacles]\n\n[[obstacles.shape]]\ntype = "box"\n'
        "half_extents = [5.0, 0.05]\npose = { position = [0.0, 0.5] }\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)
        s = dahm.load_scene(scene)
    assert s.obstacles.half_size == pytest.approx(s.manipulator.extent)
    scene.write_text(scene.read_text().replace("[obstacles]\n", "[obstacles]\nhalf_size = 1.0\n"))
    with pytest.warns(dahm.DahmWarning, match=r"shapes\[0\] lies partly outside"):
        dahm.load_scene(scene)


@pytest.mark.parametrize(
    ("start", "goal", "key"), [([0] * 10, [1] * 10, "plan.goal"), ([1] * 10, [0] * 10, "plan.start")]
)
def test_a_scene_plan_from_or_to_a_colliding_configuration_names_the_scene_and_key(tmp_path, capsys, start, goal, key):
    """The core's "the goal configuration collides: ..." named neither the
    scene nor its key; dahm plan and dahm view say both (exit 2)."""
    scene = tmp_path / "meets.toml"
    scene.write_text(f'[manipulator]\nkind = "vgt"\nmodules = 10\n\n[plan]\nstart = {start}\ngoal = {goal}\n')
    which = key.split(".")[1]
    says = f"scene {scene}: {key}: the {which} configuration collides: its module 9 meets module 0"
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.load_scene(scene).run_plan()
    assert str(e.value) == says
    assert main(["plan", str(scene)]) == 2
    assert capsys.readouterr().err == f"dahm plan: error: {says}\n"
    if key == "plan.goal":
        pytest.importorskip("plotly")
        assert main(["view", str(scene), "--html", str(tmp_path / "v.html")]) == 2
        assert capsys.readouterr().err == f"dahm view: error: {says}\n"
