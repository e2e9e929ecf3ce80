"""Edge cases of adversarial run 5 (E2, E14, E6, E5, E4, E7), review 5
(findings 4, 5, 7, 8) and adversarial run 4 (N6): refused with a message
naming the argument, before any work or numpy error; the core's lists and
checks read, not restated."""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

import dahm
from conftest import write_scene


@pytest.fixture(scope="module")
def case(vgt_s_targets):
    m, g, frames, configs = vgt_s_targets(4, 3)
    start = next(c for c in configs if dahm.first_collision(m, c, g) is None)
    return m, g, start, frames


def test_a_track_needs_a_target(case):
    # E2: zero targets made Track(status='ok', targets=0/0), whose view raised a bare IndexError.
    m, g, start, frames = case
    with pytest.raises(dahm.InvalidInputError, match="targets must hold one target frame at least"):
        dahm.track(m, np.zeros((0, 3, 3)), g, start=start)
    with pytest.raises(dahm.InvalidInputError, match="targets must hold one target frame at least"):
        dahm.track(m, [], g, start=start)
    tr = dahm.track(m, frames[:1], g, start=start, limit=1)
    assert len(tr.plans) == 1
    with pytest.raises(dahm.InvalidInputError, match="plans must hold one plan at least"):
        dataclasses.replace(
            tr,
            configs=tr.configs[:0],
            targets=tr.targets[:0],
            errors=tr.errors[:0],
            plans=(),
            solutions=(),
            status="ok",
            n_targets=0,
        )


def test_the_viewer_refuses_a_track_without_configurations(case):
    pytest.importorskip("plotly")
    m, g, _, _ = case
    empty = SimpleNamespace(configs=np.zeros((0, 20), np.int64), targets=np.zeros((0, 3, 3)), plans=[])
    with pytest.raises(dahm.InvalidInputError, match="track.configs is empty"):
        dahm.view(m, empty, g)


def _duck_plan(n_modules, steps):
    """A plan of `steps` switches of module 0 between its configurations 0 and 1."""
    configs = np.zeros((steps + 1, n_modules), np.int64)
    configs[1::2, 0] = 1
    switches = [((0, int(configs[s, 0]), int(configs[s + 1, 0])),) for s in range(steps)]
    return SimpleNamespace(configs=configs, switches=switches)


def test_the_viewer_refuses_animations_a_page_cannot_hold():
    # E14: samples=10000, max_frames=10**6 on a 19-step plan ran 82 s to 2.3 GB, then MemoryError.
    pytest.importorskip("plotly")
    m20, m64 = dahm.Manipulator.vgt(20), dahm.Manipulator.vgt(64)
    with pytest.raises(dahm.InvalidInputError, match=r"max_frames must be .*5000.*got 1000000"):
        dahm.view(m20, _duck_plan(20, 19), samples=10_000, max_frames=10**6)
    # 49 instants of 100 switches: 4901 frames of 64 modules.
    with pytest.raises(
        dahm.InvalidInputError, match="the plan would take 4901 frames of 64 modules.*smaller max_frames or samples"
    ):
        dahm.view(m64, _duck_plan(64, 100), samples=50, max_frames=5000)
    # One instant a switch is the least: a plan of 6000 switches cannot be shown whole.
    with pytest.raises(
        dahm.InvalidInputError, match="6001 frames of 20 modules.*6000 switches, one frame each at least"
    ):
        dahm.view(m20, _duck_plan(20, 6000), max_frames=400)
    with pytest.raises(dahm.InvalidInputError, match="the list would take 3000 frames of 64 modules"):
        dahm.view(m64, np.zeros((3000, 64), np.int64), max_frames=3000)
    # Within the bounds it draws: 2 instants of 3 switches and the start.
    assert len(dahm.view(m64, _duck_plan(64, 3), samples=2).frames) == 7


def test_pictures_of_a_solution_refuse_another_chain(case):
    # E6: draw_steps drew a 2D answer on a 3D chain; view blamed a target never given.
    m, g, _, frames = case
    sol = dahm.solve(m, frames[0], g)
    for other, text in (
        (dahm.Manipulator.rps(20), r"a solution for a 2D manipulator \(its end frame has shape \(3, 3\)\), m is 3D"),
        (dahm.Manipulator.vgt(19), "a solution for 20 modules, m has 19"),
    ):
        with pytest.raises(dahm.InvalidInputError, match="sol is " + text):
            dahm.plot.draw_steps(other, sol, None, None)
        if importlib.util.find_spec("plotly"):
            with pytest.raises(dahm.InvalidInputError, match="what is " + text):
                dahm.view(other, sol)


def test_a_workspace_refuses_parts_that_contradict_each_other():
    # E5: these constructed, and view / plot.workspace then failed with numpy errors.
    ws = dahm.workspace(dahm.Manipulator.vgt(4), None, n=16, half_size=0.1)
    assert ws.outside > 0 and dataclasses.replace(ws).total == ws.total
    bad = {
        "free must have the shape of counts": dict(free=np.zeros((4, 4), np.uint64)),
        r"free must not exceed counts: cell \(\d+, \d+\)": dict(free=ws.counts + 5),
        "total must be the configurations in the cells and outside them": dict(total=ws.total + 1),
        "total must be a non-negative integer, got -5": dict(total=-5),
        "free_total must be the": dict(free_total=ws.free_total + ws.outside + 1),
        "counts must be counts of configurations": dict(counts=np.full((16, 16), -1), free=np.zeros((16, 16), int)),
        "counts must be a 2-D array of integers": dict(counts=ws.counts.astype(float)),
        "counts must have n cells along every axis": dict(counts=ws.counts[:8], free=ws.free[:8]),
        "counts must have one axis per dimension": dict(counts=ws.counts.ravel(), free=ws.free.ravel()),
        "half_size must be a finite number": dict(half_size=float("nan")),
        "half_size must be a positive number": dict(half_size=-1.0),
    }
    for text, change in bad.items():
        with pytest.raises(dahm.InvalidInputError, match=text):
            dataclasses.replace(ws, **change)


def test_the_viewer_refuses_an_exact_map_of_another_manipulator():
    # E5: view(vgt(20), <map of vgt(4)>) titled it 'workspace of 20 modules (1.15e+18 configurations)'.
    pytest.importorskip("plotly")
    ws = dahm.workspace(dahm.Manipulator.vgt(4), None, n=16)
    assert ws.exact
    with pytest.raises(dahm.InvalidInputError, match="enumerates 4096 configurations, m has 32768"):
        dahm.view(dahm.Manipulator.vgt(5), ws)
    assert "workspace of 4 modules (4096 configurations)" in dahm.view(dahm.Manipulator.vgt(4), ws).layout.title.text


def test_equal_workspace_maps_compare_equal():
    # E5: eq=False made a map unequal to its pickled copy and to the same map on 2 threads.
    m = dahm.Manipulator.vgt(4)
    ws = dahm.workspace(m, None, n=16, threads=1)
    assert ws == pickle.loads(pickle.dumps(ws)) == dahm.workspace(m, None, n=16, threads=2)
    assert ws != dahm.workspace(m, None, n=16, half_size=0.1) and ws != dahm.workspace(m, None, n=8)


def test_a_track_refuses_fields_that_contradict_each_other(vgt_s_targets):
    # E4: zeroed errors, reversed answers and another plan's goal constructed; the viewer printed the edited errors.
    m, g, frames, configs = vgt_s_targets(10, 3)
    tr = dahm.track(m, frames[3:6], g, start=configs[3], tol=(0.05, 0.2))
    # Three different goals, so a plan or an answer moved to another target's place contradicts it.
    assert len({tuple(c) for c in tr.configs}) == 3
    assert tr == pickle.loads(pickle.dumps(tr))
    other = dataclasses.replace(tr.plans[1], solution=None)
    edited = dataclasses.replace(tr.solutions[1], loops=tr.solutions[1].loops + 1)
    bad = {
        r"errors\[\d\] = 0.0 differs from solutions\[\d\].error": dict(errors=np.zeros(3)),
        r"configs\[0\] differs from solutions\[0\].config": dict(solutions=tr.solutions[::-1]),
        r"targets must have shape \(K, 3, 3\), as solutions\[0\].end_frame, got \(3, 4, 4\)": dict(
            targets=np.tile(np.eye(4), (3, 1, 1))
        ),
        "targets has non-finite entries": dict(targets=np.where(np.eye(3, dtype=bool), np.nan, tr.targets)),
        r"plans\[1\].solution differs from solutions\[1\]": dict(
            plans=(tr.plans[0], dataclasses.replace(tr.plans[1], solution=edited), tr.plans[2])
        ),
        # An ok plan elsewhere is refused for its end, one that found none for its goal.
        r"plans\[2\] must end at configs\[2\]|plans\[2\].goal differs from configs\[2\]": dict(
            plans=(*tr.plans[:2], dahm.plan(m, tr.configs[1], tr.configs[0], g))
        ),
    }
    for text, change in bad.items():
        with pytest.raises(dahm.InvalidInputError, match=text):
            dataclasses.replace(tr, **change)
    # A plan built by hand (no solution) is accepted where it goes.
    assert dataclasses.replace(tr, plans=(tr.plans[0], other, tr.plans[2])).plans[1].solution is None


def test_a_plan_refuses_a_solution_of_another_goal(vgt_s_targets):
    # E4 and E3: a plan's solution could be another goal's answer, or 5; NaN margins and negative checks constructed.
    m, g, frames, configs = vgt_s_targets(10, 3)
    p = dahm.plan(m, configs[3], frames[4], g, tol=(0.05, 0.2))
    assert p.status == "ok" and p.n_steps > 0
    other = dahm.solve(m, frames[5], g)
    assert not np.array_equal(other.config, p.goal)
    bad = {
        "solution.config differs from goal": dict(solution=other),
        "solution must be a dahm.Solution or None, got int": dict(solution=5),
        "margin must be a finite number": dict(margin=float("nan")),
        r"margin must be a finite number >= 0.0, got -1.0": dict(margin=-1.0),
        "checks must be": dict(checks=-5),
        r"clearances must be finite and >= 0": dict(clearances=np.full(p.n_steps, -1.0)),
    }
    for text, change in bad.items():
        with pytest.raises(dahm.InvalidInputError, match=text):
            dataclasses.replace(p, **change)
    assert dataclasses.replace(p, solution=None).solution is None
    with pytest.raises(
        dahm.InvalidInputError, match=r"configs must be an \(S \+ 1, N\) integer array, got shape \(1, 0\)"
    ):
        dataclasses.replace(p, configs=np.zeros((1, 0), np.int64), switches=(), goal=np.zeros(0, np.int64))


def test_messages_name_the_argument_and_row(case):
    # E7: a bad row of a list was 'config[7] = 9', a plan's goal frame 'target ...', a duck plan's state 8 a
    # switch's complaint, and a 2D track on a 3D chain 'track.targets must have shape (2, 4, 4)'.
    m, g, start, frames = case
    bad = np.array([start, start, start])
    bad[2, 7] = 9
    p = dahm.plan(m, start, start, g)  # no step: its one configuration may be edited alone
    with pytest.raises(dahm.InvalidInputError, match=r"^p.configs\[0\]\[7\] = 9 is out of range: module 7 has 8"):
        dahm.check_plan(m, dataclasses.replace(p, configs=bad[2:], goal=bad[2]), g)
    with pytest.raises(dahm.InvalidInputError, match=r"^goal must have last row"):
        dahm.plan(m, start, 2 * np.eye(3), g)
    with pytest.raises(dahm.InvalidInputError, match=r"^goal has non-finite entries"):
        dahm.plan(m, start, np.full((3, 3), np.nan), g)
    if importlib.util.find_spec("plotly") is None:
        return
    with pytest.raises(dahm.InvalidInputError, match=r"^what\[2\]\[7\] = 9 is out of range: module 7 has 8"):
        dahm.view(m, bad, g)
    duck = np.array([start, start])
    duck[1, 19] = 8
    with pytest.raises(dahm.InvalidInputError, match=r"^plan.configs\[1\]\[19\] = 8 is out of range"):
        dahm.view(m, SimpleNamespace(configs=duck, switches=[[(19, int(start[19]), 8)]]), g)
    tr = dahm.track(m, frames[:1], g, start=start, limit=1)
    with pytest.raises(dahm.InvalidInputError, match=r"^track is a track for a 2D manipulator .*, m is 3D"):
        dahm.view(dahm.Manipulator.rps(20), tr)


def test_plan_statuses_and_strategies_are_the_cores(vgt_s_targets):
    # Review finding 5: the names were restated in plan.py, track.py and the bindings; strategy was never checked.
    from dahm import _core

    plan_module, track_module = (importlib.import_module(f"dahm.{name}") for name in ("plan", "track"))

    assert plan_module.PLAN_STATUSES == tuple(_core.PLAN_STATUSES) == ("ok", "no-plan")
    assert track_module.TRACK_STATUSES == plan_module.PLAN_STATUSES
    assert plan_module.PLAN_STRATEGIES == tuple(_core.PLAN_STRATEGIES)
    assert set(plan_module.PLAN_STRATEGIES) == {"empty", "tip-first", "base-first", "search", "toward-target"}
    m, g, frames, configs = vgt_s_targets(10, 3)
    p = dahm.plan(m, configs[3], frames[4], g, tol=(0.05, 0.2))
    assert p.status == "ok" and p.strategy in plan_module.PLAN_STRATEGIES
    with pytest.raises(
        dahm.InvalidInputError, match=r"strategy must be one of empty, .* with status 'ok', got 'bogus'"
    ):
        dataclasses.replace(p, strategy="bogus")
    with pytest.raises(dahm.InvalidInputError, match=r"strategy must be one of .*, got None"):
        dataclasses.replace(p, strategy=None)
    none = dahm.plan(m, configs[3], configs[3], g, limit=1)
    with pytest.raises(dahm.InvalidInputError, match="strategy must be None with status 'no-plan', got 'search'"):
        dataclasses.replace(
            none, status="no-plan", proven=False, collision_free=False, strategy="search", solution=None
        )


def test_the_plan_search_options_and_the_solver_values_are_the_cores(tmp_path):
    # Review findings 4, 7, 8: DEFAULT_LIMIT restated the core's, Options re-checked the core's bounds in other
    # words (which Python callers never saw), the scene restated exhaustive's size check.
    from dahm import _core

    plan_module = importlib.import_module("dahm.plan")
    assert plan_module.SEARCH_DEFAULTS == _core.PLAN_DEFAULTS == {"parallel": 1, "limit": 20_000, "margin": None}
    assert plan_module.DEFAULT_LIMIT == _core.PLAN_DEFAULTS["limit"]
    for kw, text in (
        (dict(max_loops=0), "max_loops must be at least 1, got 0"),
        (dict(weight=-1.0), "weight must be a finite number >= 0, got -1.0"),
        (dict(method="ga", weight=-1.0), "weight must be a finite number >= 0, got -1.0"),
        (dict(tol=(-1.0, 0.1)), r"tol must be two finite numbers >= 0 \(position, angle\), got \(-1.0, 0.1\)"),
        (dict(budget=0), "budget must be at least 1 evaluation, got 0"),
        (dict(restarts=0), "restarts must be at least 1, got 0"),
        (dict(L=1e10), "L must be a length from 0 to 1e9"),
    ):
        with pytest.raises(dahm.InvalidInputError, match=f"^{text}"):
            dahm.Options(**kw)
    path = write_scene(tmp_path, '[manipulator]\nkind = "vgt"\nmodules = 20\n[solver]\nmethod = "exhaustive"\n')
    with pytest.raises(dahm.InvalidInputError, match=r"solver: method \"exhaustive\" is limited to MAX_CONFIG"):
        dahm.load_scene(path)
    for key, value, text in (("limit", 0, "limit must be a positive integer"), ("parallel", 1.5, "an integer")):
        path = write_scene(
            tmp_path, f'[manipulator]\nkind = "vgt"\nmodules = 4\n[plan]\nstart = [0, 0, 0, 0]\n{key} = {value}\n'
        )
        with pytest.raises(dahm.InvalidInputError, match=f"plan.{key}: .*{text}"):
            dahm.load_scene(path)


def test_warnings_made_in_rust_name_the_callers_options(vgt_s_targets):
    # adv4 N6: "pass a larger budget" and "(self_collision was off ...)" named Python's options under the CLI
    # and a scene, whose own warnings say --k or 'scene s.toml: solver.k'.
    from dahm.options import named_as

    m = dahm.Manipulator.vgt(4)
    target = m.forward([1, 2, 3, 4])
    with named_as({"budget": "--budget"}), pytest.warns(dahm.DahmWarning, match="pass a larger --budget$"):
        s = dahm.solve(m, target, None, method="refine", budget=1)
    assert s.warnings[0].endswith("pass a larger --budget")
    with pytest.warns(dahm.DahmWarning, match="not refined; pass a larger budget$"):
        assert dahm.solve(m, target, None, method="refine", budget=1).warnings[0].endswith("a larger budget")
    batch = dahm.solve_batch(m, [target], None, method="refine", budget=1)
    assert batch.warnings[0][0].endswith("pass a larger budget") and "`" not in batch[0].warnings[0]
    m20, g, frames, _ = vgt_s_targets(60, 1)
    with named_as({"self_collision": "solver.self_collision"}):
        with pytest.warns(dahm.DahmWarning, match=r"\(solver.self_collision was off; a built manipulator"):
            dahm.solve(m20, frames[3], g, method="paper")


def test_cli_range_errors_name_the_flag_as_typed(capsys):
    # adv4 N6: 'dahm plan --limit 2**64' said 'dahm: error: limit must be ...', and a grid too large for the
    # core named no flag at all.
    from dahm.cli import main

    for argv, said in (
        (["plan", "--limit", str(2**64)], "dahm plan: error: --limit must be a positive integer below 2**64"),
        (["plan", "--seed", str(2**64)], "dahm plan: error: --seed must be a non-negative integer below 2**64"),
        (["plan", "--parallel", "0"], "dahm plan: error: --parallel must be a positive integer, got 0"),
        (["solve", "--seed", "-1"], "dahm solve: error: --seed must be a non-negative integer"),
        (["plan", "--divisions", "1000000"], "dahm plan: error: --divisions 1000000: a grid of n = 1000000 divisions"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(said) and err.count("\n") == 1, (argv, err)


def test_a_margin_is_checked_by_the_core_before_any_test(tmp_path):
    # Review 5 finding 4: the scene restated the core's margin rule in its own words, and a plan or track that
    # tested nothing (start == goal) took margin=1e-300 without a word.
    m = dahm.Manipulator.vgt(6)
    start = np.zeros(6, np.int64)
    for call in (
        lambda: dahm.plan(m, start, start, margin=1e-300),
        lambda: dahm.track(m, m.forward(start)[None], start=start, margin=-1.0),
    ):
        with pytest.raises(dahm.InvalidInputError, match="^margin must be a finite length of at least 1e-9 of the"):
            call()
    assert dahm.plan(m, start, start, margin=0.01).status == "ok"
    scene = '[manipulator]\nkind = "vgt"\nmodules = 6\n[plan]\nstart = [0, 0, 0, 0, 0, 0]\ngoal = [0, 0, 0, 0, 0, 1]\n'
    path = write_scene(tmp_path, scene + "margin = 0.0\n")
    with pytest.raises(dahm.InvalidInputError, match=r"plan.margin: margin must be a finite length of at least 1e-9"):
        dahm.load_scene(path)
    assert dahm.load_scene(write_scene(tmp_path, scene + "margin = 0.01\n")).plan.margin == 0.01
