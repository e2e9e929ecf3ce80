"""Findings of adversarial run 6 in the Python API (F2, F12, F8, F11, F7,
F17): a Solution owns and checks its fields, plans issue their goal's
warnings, counts of any size become text, the CLI's advice names its own
flags, a goal's method says what chose it, models compare by value."""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
import pytest

import dahm
from dahm import TraceStep

replace = dataclasses.replace


@pytest.fixture(scope="module")
def paper(vgt_s_targets):
    m, g, frames, _ = vgt_s_targets(3, 1)
    return m, g, frames, dahm.solve(m, frames[0], g)


def test_a_solution_owns_a_checked_copy_of_its_trace(paper):
    # F2: the caller's list was held as given (its later edits showed) and its items never checked.
    _, _, _, s = paper
    steps = list(s.trace)
    assert len(steps) > 2
    q = replace(s, trace=steps)
    steps.append("junk")
    steps[0] = steps[1]
    assert len(q.trace) == len(s.trace) and q == s and isinstance(q.trace, tuple)
    with pytest.raises(dahm.DahmError, match=r"trace\[1\] must be a dahm.TraceStep, got str"):
        replace(s, trace=[s.trace[0], "b"])
    with pytest.raises(dahm.DahmError, match="trace must be a sequence, got int"):
        replace(s, trace=5)
    short = TraceStep("escaping", 1, 2, s.config[:3])
    with pytest.raises(dahm.DahmError, match=r"trace\[0\].config has 3 modules, config has 20"):
        replace(s, trace=[short])


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"step": "bogus"}, "step must be one of inverse-kinematics"),
        ({"step": 5}, "step must be one of"),
        ({"m_col": "a"}, "m_col must be an integer, got 'a'"),
        ({"m_col": 20}, "m_col must be a non-negative integer at most 19, got 20"),
        ({"m_pos": -1}, "m_pos must be a non-negative integer at most 19, got -1"),
        ({"m_pos": 2.5}, "m_pos must be an integer, got 2.5"),
    ],
)
def test_a_trace_step_checks_its_fields(paper, fields, message):
    _, _, _, s = paper
    step = s.trace[-1]
    with pytest.raises(dahm.DahmError, match=message):
        replace(step, **fields)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"error": "x"}, "error must be a number, got 'x'"),
        ({"error": math.nan}, "error must be >= 0"),
        ({"error": -1.0}, "error must be >= 0"),
        ({"position_error": "a"}, "position_error must be a number"),
        ({"angle_error": -0.5}, "angle_error must be >= 0"),
        ({"online_seconds": "a"}, "online_seconds must be a number"),
        ({"loops": -3}, "loops must be a non-negative integer, got -3"),
        ({"loops": "a"}, "loops must be an integer, got 'a'"),
        ({"evaluations": -1}, "evaluations must be a non-negative integer"),
        ({"switches_from_start": "a"}, "switches_from_start must be an integer"),
        ({"switches_from_start": 21}, "switches_from_start must be a non-negative integer at most 20"),
        ({"method": 5}, "method must be one of suthakorn, .*, ga, toward-target, start, .*, short-tail, got 5"),
        ({"method": "bogus"}, "method must be one of"),
        ({"warnings": 5}, "warnings must be a tuple of str, got 5"),
        ({"warnings": ("a", 5)}, "warnings must be a tuple of str"),
        ({"end_frame": np.zeros((2, 5))}, r"end_frame must be a 3x3 \(2D\) or 4x4 \(3D\) frame, got shape \(2, 5\)"),
        ({"end_frame": np.full((3, 3), np.nan)}, "end_frame has non-finite entries"),
        ({"target": np.eye(2)}, r"target must have the end frame's shape \(3, 3\), got \(2, 2\)"),
        ({"config": np.zeros(0, np.int64), "trace": ()}, "config must hold one configuration per module"),
    ],
)
def test_a_solution_checks_its_scalar_fields(paper, fields, message):
    # F2: these constructed, and error="x" then broke repr, dahm.view and draw_steps.
    _, _, _, s = paper
    with pytest.raises(dahm.DahmError, match=message):
        replace(s, **fields)


def test_a_solution_takes_what_solves_give(paper):
    _, _, _, s = paper
    far = replace(s, error=math.inf, position_error=math.inf, warnings=["w"], loops=np.int64(3))
    assert far.warnings == ("w",) and far.loops == 3 and type(far.loops) is int
    assert "error=inf" in repr(far)
    made = dahm.Solution(np.zeros(2, np.int64), np.eye(3), 0.5, True, "ok", 1, 0.1)
    assert math.isnan(made.position_error) and made.trace == ()


@pytest.fixture(scope="module")
def beyond(paper):
    m, g, _, _ = paper
    start = dahm.real_targets(m, g, 1, seed=3, self_collision=True)[1][0]
    far = np.eye(3)
    far[0, 2] = 100.0
    return m, g, start, far


def test_a_plan_to_a_frame_issues_its_goals_warnings(beyond):
    # F12: a target beyond reach gave an ok plan with no DahmWarning; the sentence sat in solution.warnings.
    m, g, start, far = beyond
    with pytest.warns(dahm.DahmWarning, match="beyond the manipulator's reach") as seen:
        p = dahm.plan(m, start, far, g, limit=200)
    # The sentences solve issues (through Solution.from_core's named_in, so named_as names their options).
    assert p.solution.warnings and [str(w.message) for w in seen] == list(p.solution.warnings)


def test_a_track_issues_each_goals_warnings_naming_the_target(beyond):
    m, g, start, far = beyond
    with pytest.warns(dahm.DahmWarning) as seen:
        tr = dahm.track(m, np.stack([far, far]), g, start=start, limit=200)
    said = [str(w.message) for w in seen]
    assert said == [f"targets[{k}]: {w}" for k in (0, 1) for w in tr.solutions[k].warnings]
    assert said[-1].startswith("targets[1]: the target is 100.0000 from the base, beyond")


def test_dahm_info_writes_counts_past_pythons_digit_limit(capsys):
    # F8: `dahm info --modules 5000` printed a traceback (str of 8^5000 passes Python's 4300-digit limit).
    from dahm.cli import main

    assert main(["info", "--modules", "5000"]) == 0
    out = capsys.readouterr().out
    assert "5000-module VGT (2D) manipulator: L_min = 250, L_max = 375, 2.82e+4515 configurations" in out
    assert "3-RPS (3D) manipulator" in out
    assert main(["info", "--modules", "4"]) == 0
    assert ", 4096 configurations" in capsys.readouterr().out  # exact below 10^15


def test_dahm_plan_html_of_a_plan_too_long_to_animate_writes_a_list_page(tmp_path, capsys):
    # F11: the plan was found, then exit 2 with advice ('view a part of its configurations as a list')
    # for which the CLI has no flag.
    from dahm.cli import main

    n = 320  # one frame a switch: (1 + 320 + 1) frames of 320 modules > the viewer's 100000 module drawings
    scene = tmp_path / "long.toml"
    scene.write_text(
        f'[manipulator]\nkind = "vgt"\nmodules = {n}\n[solver]\nself_collision = false\n'
        f"[plan]\nstart = {[0] * n}\ngoal = {[1] * n}\n"
    )
    page = tmp_path / "plan.html"
    with warnings.catch_warnings():
        warnings.simplefilter(
            "always", dahm.DahmWarning
        )  # the command writes it as a line (the suite makes warnings errors)
        assert main(["plan", str(scene), "--html", str(page), "--cdn", "--steps", "6"]) == 0
    err = capsys.readouterr().err
    assert "the plan's 321 configurations of 320 modules" in err and "the page shows 6 of them as a list" in err
    assert "--steps sets how many" in err and page.stat().st_size > 0
    frames = re.findall(r'"name":"(\d+)"', page.read_text())  # the list's frames, one a kept configuration
    assert sorted(set(frames), key=int) == [str(k) for k in range(6)]


def test_a_goal_the_search_toward_the_target_chose_says_so():
    # F7: the tail table's goal was labelled with the caller's method (suthakorn, paper, ... all gave it).
    m, g = dahm.Manipulator.vgt(8), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, 6, seed=4, self_collision=True)
    for method in ("suthakorn", "paper"):
        p = dahm.plan(m, configs[0], frames[1], g, method=method, limit=3000)
        assert p.strategy == "toward-target" and p.solution.method == "toward-target"
    tr = dahm.track(m, frames[1:3], g, start=configs[0], limit=3000)
    for p, s in zip(tr.plans, tr.solutions):
        assert (s.method == "toward-target") == (p.strategy == "toward-target")
    # The method's own answer keeps the method's name.
    assert dahm.solve(m, frames[1], g, method="paper", start=configs[0]).method == "paper"


def test_a_goal_chosen_toward_the_start_says_where_it_came_from():
    # F7's remainder: when the search toward the target finds no plan, the goal may be the start, the answer with
    # modules put back, the base-held answer or a short tail; these were labelled with the method's name.
    m, g = dahm.Manipulator.vgt(8), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, 6, seed=4, self_collision=True)
    assert dahm.solution.GOAL_ORIGINS == ("method", "toward-target", "start", "put-back", "held-base", "short-tail")
    own = dahm.solve(m, frames[5], g, method="suthakorn")
    p = dahm.plan(m, configs[0], frames[5], g, method="suthakorn", limit=20)  # too few tests for the toward search
    assert p.status == "ok" and p.strategy == "tip-first" and not np.array_equal(p.goal, own.config)
    assert p.solution.method == "held-base"
    p = dahm.plan(m, configs[0], frames[2], g, method="paper", limit=2)
    assert p.status == "no-plan" and p.solution.method == "put-back"
    # dahm.solve with start= labels its goals the same way: the method's name exactly for its own answer.
    seen = set()
    for k, method in [(1, "paper"), (1, "suthakorn"), (3, "paper"), (4, "paper"), (4, "refine")]:
        own = dahm.solve(m, frames[k], g, method=method)
        s = dahm.solve(m, frames[k], g, method=method, start=configs[0])
        assert (s.method == method) == np.array_equal(s.config, own.config), (k, method, s.method)
        seen.add(s.method)
    assert seen == {"paper", "put-back", "held-base", "short-tail"}
    # The start's own end frame: the start is comparable, so it is the goal.
    s = dahm.solve(m, frames[0], g, method="suthakorn", start=configs[0])
    own = dahm.solve(m, frames[0], g, method="suthakorn")
    assert np.array_equal(s.config, configs[0]) and not np.array_equal(own.config, configs[0])
    assert s.method == "start"
    # A track labels each leg's goal the same way.
    tr = dahm.track(m, frames[[5]], g, start=configs[0], method="suthakorn", limit=20)
    assert tr.plans[0].strategy == "tip-first" and tr.solutions[0].method == "held-base"


def test_models_compare_by_value(tmp_path):
    # F17: grids, manipulators, modules and obstacles were unequal to their pickled copies (Ball, Plan were equal).
    import copy
    import pickle

    grid = dahm.ObstacleGrid.s_field()
    shapes = dahm.Obstacles([dahm.Ball(0.15, [0.0, 0.9])])
    made = [grid, dahm.Manipulator.vgt(20), dahm.Manipulator.rps(3), dahm.Module.vgt(), shapes]
    for x in made:
        for y in (pickle.loads(pickle.dumps(x)), copy.deepcopy(x)):
            assert x == y and hash(x) == hash(y) and {x: 1}[y] == 1
    grid.save(tmp_path / "g.npz")
    assert dahm.ObstacleGrid.load(tmp_path / "g.npz") == grid
    # Unequal where any part differs.
    assert dahm.Manipulator.vgt(20) != dahm.Manipulator.vgt(19)
    assert dahm.Manipulator.vgt(20) != dahm.Manipulator.vgt(20, self_gap=3)
    assert dahm.ObstacleGrid(grid.occupancy, grid.half_size * 2) != grid
    flipped = grid.occupancy.copy()
    flipped[0, 0] = not flipped[0, 0]
    assert dahm.ObstacleGrid(flipped, grid.half_size) != grid
    assert dahm.Obstacles([dahm.Ball(0.15, [0.0, 0.8])]) != shapes
    assert dahm.Module.vgt() != dahm.Manipulator.vgt(1) and grid != shapes and grid != "grid"


def test_a_scene_of_a_long_chain_refuses_exhaustive_in_one_short_sentence(tmp_path):
    # F8: load_scene of a 5000-module exhaustive scene raised a bare ValueError (str of 8^5000), then
    # a DahmError of 14 701 characters listing every module's count and the exact product.
    scene = tmp_path / "exh.toml"
    scene.write_text('[manipulator]\nkind = "vgt"\nmodules = 5000\n[solver]\nmethod = "exhaustive"\n')
    with pytest.raises(dahm.DahmError) as e:
        dahm.load_scene(scene)
    assert "this manipulator's 5000 modules have at least 10^4515" in str(e.value) and len(str(e.value)) < 300


def test_a_plan_checks_its_time():
    # adv6 F3's leftover: Plan(online_seconds="a") or -1 constructed (checks, margin, strategy were checked).
    m4 = dahm.Manipulator.vgt(4)
    _, c = dahm.real_targets(m4, None, 2, seed=1, self_collision=True)
    p = dahm.plan(m4, c[0], c[1], None)
    for bad, message in (("a", "online_seconds must be a number, got 'a'"), (-1.0, "online_seconds must be >= 0")):
        with pytest.raises(dahm.DahmError, match=message):
            replace(p, online_seconds=bad)
    assert replace(p, online_seconds=2) == p  # the time is not part of a plan's value


def test_a_plan_to_a_frame_that_stays_at_the_start_is_empty_and_its_goal_the_start():
    # The search toward the target took the start itself (a target far beyond reach, every answer as far):
    # the plan of no step said strategy 'toward-target', and its goal was labelled as the search's own.
    m, g = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    _, configs = dahm.real_targets(m, g, 2, seed=3, self_collision=True)
    far = np.eye(3)
    far[0, 2] = 100.0
    with pytest.warns(dahm.DahmWarning, match="beyond the manipulator's reach"):
        p = dahm.plan(m, configs[0], far, g, limit=200)
    assert p.status == "ok" and p.n_steps == 0 and p.strategy == "empty"
    assert np.array_equal(p.goal, configs[0]) and p.solution.method == "start"
