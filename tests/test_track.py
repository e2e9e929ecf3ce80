"""Goals chosen toward a start (docs/algorithm.md §17.6): `solve(start=)`,
plans to a target frame, and tracks of targets (§17.7)."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.cli import main
from dahm.plan import check_plan

TOL = (0.01, 0.05)


@pytest.fixture(scope="module")
def case():
    """The paper's VGT in the S-field, a free start and a short line of targets."""
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, 12, seed=3)
    start = next(c for c in configs if dahm.first_collision(m, c, g) is None)
    f0, f1 = frames[2], frames[3]
    line = np.repeat(f0[None], 8, axis=0)
    for k, s in enumerate(np.linspace(0.0, 1.0, 8)):
        line[k, :2, 2] = (1 - s) * f0[:2, 2] + s * f1[:2, 2]
    return m, g, start, frames, line


def differing(a, b):
    return int(np.count_nonzero(np.asarray(a) != np.asarray(b)))


def test_solve_from_a_start_keeps_modules(case):
    m, g, start, frames, _ = case
    for t in frames[:4]:
        plain = dahm.solve(m, t, g, method="refine", tol=TOL)
        kept = dahm.solve(m, t, g, method="refine", tol=TOL, start=start)
        assert kept.switches_from_start == differing(kept.config, start)
        # The method's own answer is the first candidate: never more switches.
        assert kept.switches_from_start <= differing(plain.config, start)
        assert plain.switches_from_start is None
        if plain.reached:
            assert kept.reached and kept.collision_free and kept.self_collision_free
        assert dahm.solve(m, t, g, method="refine", tol=TOL, start=start) == kept


def test_a_goal_without_tol_stays_comparable(case):
    m, g, start, frames, _ = case
    for method in ("paper", "refine"):
        plain = dahm.solve(m, frames[1], g, method=method)
        kept = dahm.solve(m, frames[1], g, method=method, start=start)
        assert kept.collision_free == plain.collision_free
        assert kept.error <= 1.5 * plain.error + 1e-12
        assert kept.switches_from_start <= differing(plain.config, start)


def test_start_is_checked(case):
    m, g, start, frames, _ = case
    with pytest.raises(dahm.InvalidInputError, match="ga"):
        dahm.solve(m, frames[0], g, method="ga", start=start)
    with pytest.raises(dahm.InvalidInputError, match="start"):
        dahm.solve(m, frames[0], g, start=start[:-1])
    with pytest.raises(dahm.InvalidInputError, match="start"):
        dahm.solve(m, frames[0], g, start=np.full(m.n_modules, 8))


def test_a_plan_to_a_target_frame(case):
    m, g, start, _, line = case
    p = dahm.plan(m, start, line[1], g, tol=TOL)
    assert p.solution is not None and np.array_equal(p.goal, p.solution.config)
    assert p.solution.collision_free
    if p.status == "ok":
        assert np.array_equal(p.configs[0], start) and np.array_equal(p.configs[-1], p.goal)
        assert check_plan(m, p, g) is None
    assert dahm.plan(m, start, line[1], g, tol=TOL) == p
    assert pickle.loads(pickle.dumps(p)) == p
    with pytest.raises(dahm.InvalidInputError, match="ga"):
        dahm.plan(m, start, line[1], g, method="ga")


def test_plans_to_target_frames_found_by_the_search_toward_them(case):
    m, g, start, frames, _ = case
    found = []
    for t in frames[4:11:3]:
        plain = dahm.solve(m, t, g, method="refine")
        p = dahm.plan(m, start, t, g)
        assert p.solution is not None and np.array_equal(p.goal, p.solution.config)
        if p.status == "ok":
            # Comparable without a tolerance: within GOAL_SLACK = 1.5 of the method's own distance.
            assert p.solution.error <= 1.5 * plain.error + 1e-12 and p.solution.collision_free
            assert np.array_equal(p.configs[0], start) and np.array_equal(p.configs[-1], p.goal)
            assert check_plan(m, p, g) is None
            found.append(p.strategy)
    assert "toward-target" in found, found


def test_check_plan_wants_a_plan(case):
    m, g, start, _, _ = case
    with pytest.raises(dahm.InvalidInputError, match="dahm.Plan"):
        check_plan(m, start, g)


def test_a_track_joins_its_legs(case):
    m, g, start, _, line = case
    tr = dahm.track(m, line, g, start=start, tol=TOL)
    assert tr.status == "ok" and tr.n_targets == len(line) == len(tr.plans)
    before = start
    for k, (p, sol) in enumerate(zip(tr.plans, tr.solutions)):
        assert p.status == "ok" and np.array_equal(p.configs[0], before)
        assert np.array_equal(p.configs[-1], tr.configs[k]) and np.array_equal(sol.config, tr.configs[k])
        assert sol.error == tr.errors[k]
        assert check_plan(m, p, g) is None
        before = tr.configs[k]
    assert tr.reached is not None and tr.reached.all()
    assert tr.switches_per_target.sum() >= sum(
        differing(a, b) for a, b in zip(np.vstack([start[None], tr.configs])[:-1], tr.configs)
    )
    assert dahm.track(m, line, g, start=start, tol=TOL) == tr
    assert pickle.loads(pickle.dumps(tr)) == tr


def test_a_track_switches_less_than_independent_answers(case):
    m, g, start, _, line = case
    tr = dahm.track(m, line, g, start=start, tol=TOL)
    before, independent = start, 0
    for t in line:
        sol = dahm.solve(m, t, g, method="refine", tol=TOL)
        independent += differing(sol.config, before)
        before = sol.config
    kept = sum(differing(a, b) for a, b in zip(np.vstack([start[None], tr.configs])[:-1], tr.configs))
    assert kept < independent


def test_a_track_stops_at_its_first_unplanned_target(case):
    m, g, start, _, line = case
    tr = dahm.track(m, line, g, start=start, tol=TOL, limit=1)
    assert tr.status == "no-plan" and 1 <= len(tr.plans) < len(line)
    assert tr.plans[-1].status != "ok" and all(p.status == "ok" for p in tr.plans[:-1])


def test_a_track_refuses_parts_that_contradict_each_other(case):
    # adversarial run 4, N7: these constructed, pickled and drew.
    m, g, start, _, line = case
    # Targets far apart, so that consecutive goals differ (near ones may share one).
    tr = dahm.track(m, line[[0, -1, len(line) // 2]], g, start=start, tol=TOL)
    stuck = dahm.track(m, line, g, start=start, tol=TOL, limit=1)
    for made in (tr, stuck):  # dahm.track's own, ok and no-plan
        assert pickle.loads(pickle.dumps(made)) == made == dataclasses.replace(made)
    assert not np.array_equal(tr.configs[0], tr.configs[1])
    with pytest.raises(dahm.InvalidInputError, match=r"plans\[0\] must end at configs\[0\]"):
        dataclasses.replace(tr, plans=(tr.plans[1], tr.plans[0], tr.plans[2]))
    with pytest.raises(dahm.InvalidInputError, match="status must be one of ok, no-plan, got 'bogus'"):
        dataclasses.replace(tr, status="bogus")
    with pytest.raises(dahm.InvalidInputError, match="status must be ok: 3 of 3 targets taken"):
        dataclasses.replace(tr, status="no-plan")
    with pytest.raises(dahm.InvalidInputError, match="configs holds 3 and plans 1: one of each per target taken"):
        dataclasses.replace(tr, plans=tr.plans[:1])
    with pytest.raises(dahm.InvalidInputError, match=r"plans\[0\] must be a dahm.Plan, got int"):
        dataclasses.replace(tr, plans=(1, 2, 3))
    first = tr.plans[0]
    unplanned = dataclasses.replace(
        first,
        configs=first.configs[:1],
        switches=(),
        status="no-plan",
        proven=False,
        collision_free=False,
        clearances=(),
        strategy=None,
    )
    with pytest.raises(dahm.InvalidInputError, match=r"plans\[0\] has status no-plan but is not the last"):
        dataclasses.replace(tr, plans=(unplanned, *tr.plans[1:]))
    with pytest.raises(dahm.InvalidInputError, match="status must be no-plan: .* not every plan ok"):
        dataclasses.replace(stuck, status="ok")


def test_track_checks_its_arguments(case):
    m, g, start, _, line = case
    with pytest.raises(dahm.InvalidInputError, match="targets"):
        dahm.track(m, line[:, :2], g, start=start)
    with pytest.raises(dahm.InvalidInputError, match="ga"):
        dahm.track(m, line, g, start=start, method="ga")
    with pytest.raises(dahm.InvalidInputError, match="parallel"):
        dahm.track(m, line, g, start=start, parallel=0)


EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("name", ["plan_2d.toml", "plan_3d.toml"])
def test_the_plan_examples_plan(name):
    scene = dahm.load_scene(EXAMPLES / name)
    done = scene.run_plan()
    assert done.status == "ok"
    plans = done.plans if isinstance(done, dahm.Track) else (done,)
    for p in plans:
        assert check_plan(scene.manipulator, p, scene.obstacles, collision="exact") is None


def test_dahm_plan_prints_the_steps(capsys, tmp_path):
    png = tmp_path / "plan.png"
    assert main(["plan", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    p = dahm.plan(*default_problem(), method="refine")
    assert f"status ok; {p.n_steps} steps, {p.n_switches} switches" in out
    first = p.switches[0][0]
    assert "    1  " in out and f"{first[0] + 1}: {first[1] + 1}->{first[2] + 1}" in out
    assert png.stat().st_size > 0


def default_problem():
    m = dahm.Manipulator.vgt(20)
    g = dahm.cli._grid("s", m, None)
    frames, configs = dahm.real_targets(m, g, 2, 8, self_collision=True)  # as the CLI draws its start
    return m, configs[0], frames[1], g


def test_dahm_plan_prints_a_track(capsys):
    assert main(["plan", str(EXAMPLES / "plan_2d.toml")]) == 0
    out = capsys.readouterr().out
    assert "status ok; 5 of 5 targets planned" in out
    assert len([line for line in out.splitlines() if line.strip().split()[1:2] == ["ok"]]) == 5


def write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text('[manipulator]\nkind = "vgt"\nmodules = 6\n' + text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[plan]\ngoal = [0, 0, 0, 0, 0, 0]\n", "plan.start"),
        ("[plan]\nstart = [0, 0, 0]\n", "plan.start"),
        ("[plan]\nstart = [0, 0, 0, 0, 0, 9]\n", "plan.start"),
        ("[plan]\nstart = { real = false }\n", "plan.start.real"),
        ("[plan]\nstart = [0, 0, 0, 0, 0, 0]\ngoal = [0, 0, 0, 0, 0, 1]\ntargets = []\n", "plan"),
        ("[plan]\nstart = [0, 0, 0, 0, 0, 0]\nlimit = 0\n", "plan.limit"),
        ("[plan]\nstart = [0, 0, 0, 0, 0, 0]\nspeed = 1\n", "plan.speed"),
        ("[solver]\niterations = 3\n[plan]\nstart = [0, 0, 0, 0, 0, 0]\n", "solver.iterations"),
    ],
)
def test_plan_tables_are_checked(tmp_path, text, key):
    with pytest.raises(dahm.InvalidInputError, match=key.replace(".", r"\.")):
        dahm.load_scene(write(tmp_path, text))


def test_dahm_plan_user_errors_are_one_line(tmp_path, capsys):
    assert main(["plan", str(write(tmp_path, ""))]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dahm plan: error:") and "[plan]" in err and len(err.strip().splitlines()) == 1
    path = write(tmp_path, "[plan]\nstart = [0, 0, 0, 0, 0, 0]\n")
    assert main(["plan", str(path)]) == 2
    assert "no goal or targets" in capsys.readouterr().err


def test_a_plan_scene_with_a_goal_configuration(tmp_path, capsys):
    path = write(tmp_path, "[plan]\nstart = [0, 0, 0, 0, 0, 0]\ngoal = [1, 0, 0, 0, 0, 2]\n")
    p = dahm.load_scene(path).run_plan()
    assert isinstance(p, dahm.Plan) and p.status == "ok" and p.solution is None
    assert np.array_equal(p.configs[-1], [1, 0, 0, 0, 0, 2])
    assert main(["plan", str(path)]) == 0
    assert f"status ok; {p.n_steps} steps" in capsys.readouterr().out


def test_tracks_and_plans_are_viewed(case, tmp_path, capsys):
    pytest.importorskip("plotly")
    m, g, start, _, line = case
    tr = dahm.track(m, line[:3], g, start=start, tol=TOL)
    assert np.array_equal(tr.targets, line[:3])
    fig = dahm.view(m, tr, g)
    assert len(fig.frames) > len(tr.plans)
    page = tmp_path / "track.html"
    assert main(["plan", str(EXAMPLES / "plan_2d.toml"), "--html", str(page), "--cdn"]) == 0
    assert page.stat().st_size > 0 and f"wrote {page}" in capsys.readouterr().out


def test_a_plan_checks_the_goal_options_whatever_the_goal(case):
    m, g, start, _, _ = case
    for bad in ({"method": "nope"}, {"tol": (-1.0, -1.0)}, {"budget": 0}):
        with pytest.raises(dahm.InvalidInputError):
            dahm.plan(m, start, start, g, **bad)


def test_dahm_plan_refuses_a_plot_it_cannot_write(capsys, tmp_path):
    assert main(["plan", "--plot", str(tmp_path / "plan.txt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dahm plan: error: --plot:") and len(err.strip().splitlines()) == 1
