"""Hand-built results (Plan, Track, Solution): their array fields are
converted and owned (a caller's list or array is never kept), and input that
is no array of the field's kind is a DahmError naming the field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dahm
from dahm.plan import check_plan


@pytest.fixture(scope="module")
def made():
    """A small free plan and track of dahm's own (no obstacles)."""
    m = dahm.Manipulator.vgt(3)
    p = dahm.plan(m, np.zeros(3, dtype=np.int64), np.array([0, 0, 1]))
    targets = np.stack([m.forward(np.array(c)) for c in ([0, 0, 1], [0, 1, 1])])
    tr = dahm.track(m, targets, start=np.zeros(3, dtype=np.int64))
    assert p.status == tr.status == "ok" and p.n_steps >= 1
    return m, p, tr


def of_lists(result, names):
    """`result` rebuilt from its array fields as nested lists, and the lists;
    the rebuilt one holds read-only arrays of the original's dtypes."""
    lists = {name: getattr(result, name).tolist() for name in names}
    rebuilt = dataclasses.replace(result, **lists)
    for name in names:
        a = getattr(rebuilt, name)
        assert isinstance(a, np.ndarray) and not a.flags.writeable and a.dtype == getattr(result, name).dtype
    return rebuilt, lists


def test_a_plan_of_lists_holds_arrays_of_its_own(made):
    # review 5, finding 1: the lists were kept, and check_plan raised AttributeError on them.
    m, p, _ = made
    q, lists = of_lists(p, ("configs", "goal", "clearances"))
    assert q.configs.dtype == np.int64 and q.clearances.dtype == np.float64
    lists["configs"][0][0] = 7  # the caller's list changes; the plan does not
    assert q == p and check_plan(m, q) is None


def test_a_plan_refuses_arrays_of_the_wrong_kind(made):
    _, p, _ = made
    rows = p.configs.tolist()
    cases = {
        "configs": [rows[0], rows[1][:-1]],  # ragged
        "goal": p.goal.astype(float),
        "clearances": ["far"] * p.n_steps,
    }
    for name, value in cases.items():
        with pytest.raises(dahm.InvalidInputError, match=f"^{name} (is not a rectangular array|must be a 1-D)"):
            dataclasses.replace(p, **{name: value})
    with pytest.raises(dahm.InvalidInputError, match="^configs must be a 2-D array of integers, got shape .* of bool"):
        dataclasses.replace(p, configs=p.configs.astype(bool))
    with pytest.raises(dahm.InvalidInputError, match=r"^goal must be a 1-D array of integers, got shape \(1, 3\)"):
        dataclasses.replace(p, goal=p.goal[None])


def test_a_plan_copies_a_callers_writable_array(made):
    _, p, _ = made
    configs = np.array(p.configs)
    q = dataclasses.replace(p, configs=configs)
    configs[-1, 0] += 1
    assert np.array_equal(q.configs, p.configs) and configs.flags.writeable


def test_a_track_of_lists_holds_arrays_of_its_own(made):
    _, _, tr = made
    t, lists = of_lists(tr, ("configs", "targets", "errors"))
    configs, errors = lists["configs"], lists["errors"]
    lists["targets"][0][0][0] = 9.0
    assert t == tr
    with pytest.raises(dahm.InvalidInputError, match="^configs is not a rectangular array"):
        dataclasses.replace(tr, configs=[configs[0], configs[1][:1]])
    with pytest.raises(
        dahm.InvalidInputError, match=r"^targets must be a 3-D array of real numbers, got shape \(2, 3\)"
    ):
        dataclasses.replace(tr, targets=np.zeros((2, 3)))
    with pytest.raises(dahm.InvalidInputError, match="^errors must be a 1-D array of real numbers, got .* of <U"):
        dataclasses.replace(tr, errors=["small"] * len(errors))


@pytest.fixture(scope="module")
def answers():
    """A free answer of a VGT (no obstacles) and a colliding one (inverse kinematics in the S-field)."""
    m, g = dahm.Manipulator.vgt(8), dahm.ObstacleGrid.s_field()
    free = dahm.solve(m, m.forward(np.zeros(8, dtype=np.int64)), method="paper", tol=(1.0, 1.0))
    frames, _ = dahm.real_targets(m, g, 20, seed=1)
    hit = next(s for s in (dahm.solve(m, t, g, method="iteration") for t in frames) if not s.collision_free)
    assert free.status == "ok" and free.reached and hit.status == "collides"
    return free, hit


def test_a_solution_refuses_contradicting_parts(answers):
    # review 5, finding 19: these were accepted, and dahm.view printed them as given.
    free, hit = answers
    for sol in answers:
        assert dataclasses.replace(sol) == sol
    with pytest.raises(dahm.InvalidInputError, match="^status must be one of ok, collides, .* got 'bogus'"):
        dataclasses.replace(free, status="bogus")
    with pytest.raises(dahm.InvalidInputError, match="^status 'ok' is for a collision-free answer"):
        dataclasses.replace(hit, status="ok")
    with pytest.raises(dahm.InvalidInputError, match="^status 'loop-limit' is for an answer that collides"):
        dataclasses.replace(free, status="loop-limit", reached=None)
    with pytest.raises(dahm.InvalidInputError, match="^reached is True only for an 'ok' answer"):
        dataclasses.replace(hit, reached=True)
    with pytest.raises(dahm.InvalidInputError, match="^collision_free must be True or False, got 'yes'"):
        dataclasses.replace(free, collision_free="yes")
    with pytest.raises(dahm.InvalidInputError, match="^reached must be True, False or None, got 1"):
        dataclasses.replace(free, reached=1)
    with pytest.raises(dahm.InvalidInputError, match="^config must be a 1-D array of integers"):
        dataclasses.replace(free, config=free.config.astype(float))
    with pytest.raises(dahm.InvalidInputError, match="^end_frame is not a rectangular array"):
        dataclasses.replace(free, end_frame=[[1.0, 0.0], [0.0]])
    # An answer that meets itself is "collides" when the solve avoided that, "ok" when it did not.
    assert dataclasses.replace(free, status="collides", self_collision_free=False, reached=None).status == "collides"
    assert dataclasses.replace(free, self_collision_free=False).status == "ok"
    listed = dataclasses.replace(free, config=free.config.tolist(), end_frame=free.end_frame.tolist())
    assert listed == free and not listed.config.flags.writeable


def test_the_cli_reads_its_defaults_from_the_library(monkeypatch):
    # review 5, finding 3: dahm solve/plan wrote Options' defaults again ("paper", 10, 0.5, ...).
    import dahm.cli as cli
    import dahm.options as options

    changed = {"method": "refine", "mean": "workspace-mean", "iterations": 3, "weight": 0.25, "max_loops": 7}
    for name, value in changed.items():
        monkeypatch.setattr(options.Options, name, value)
    monkeypatch.setattr(cli, "GOAL_METHOD", "paper")
    solve_args = cli.parser().parse_args(["solve"])
    assert {name: getattr(solve_args, name) for name in changed} == changed
    help_text = cli.parser()._subparsers._group_actions[0].choices["solve"].format_help()
    assert "(default 3)" in help_text and "(default 0.25)" in help_text and "default 7" in help_text
    plan_args = cli.parser().parse_args(["plan"])
    assert plan_args.method == "paper"
    with pytest.raises(SystemExit):
        cli.parser().parse_args(["plan", "--method", "ga"])
    assert dahm.plan.__kwdefaults__["method"] == dahm.track.__kwdefaults__["method"] == options.GOAL_METHOD


def test_self_gap_default_and_least_are_the_cores():
    # review 5, finding 9: Python wrote the default 2 again and refused a gap below 2 itself.
    from dahm import _core

    m = dahm.Manipulator.vgt(4)
    assert m.self_gap == _core.DEFAULT_SELF_GAP == dahm.Manipulator(m.modules).self_gap
    for gap in (0, 1):
        with pytest.raises(
            dahm.InvalidInputError, match=rf"^self_gap must be at least 2 \(modules next to .*got {gap}$"
        ):
            dahm.Manipulator(m.modules, self_gap=gap)
    for bad in (-1, 2.5, "2"):
        with pytest.raises(dahm.InvalidInputError, match="^self_gap must be"):
            dahm.Manipulator.vgt(4, self_gap=bad)
    assert dahm.Manipulator.rps(4, self_gap=3).self_gap == 3


def test_a_trace_step_reads_its_fields_from_one_list():
    # review 5, finding 10: the four names were written in __reduce__, __getitem__ and to_dict.
    import pickle

    step = dahm.TraceStep("escaping", 2, 0, [1, 0, 3])
    names = [f.name for f in dataclasses.fields(dahm.TraceStep)]
    assert list(step.to_dict()) == names and [step[n] for n in names] == [getattr(step, n) for n in names]
    assert pickle.loads(pickle.dumps(step)) == step == dahm.TraceStep(**step.to_dict())
    with pytest.raises(KeyError):
        step["__class__"]
    assert isinstance(step.config, np.ndarray) and not step.config.flags.writeable  # the list converted
    with pytest.raises(dahm.InvalidInputError, match="^config must be a 1-D array of integers"):
        dahm.TraceStep("escaping", 2, 0, [0.5])


def test_the_benches_read_the_cores_budget_and_write_one_status_cell():
    # review 5, findings 11 and 22: beyond.py wrote refine's default budget again; three tables wrote the cell.
    from dahm import _core
    from dahm.bench import beyond, exact, paper
    from dahm.bench.common import status_cell

    assert beyond.DEFAULT_BUDGET == _core.DEFAULT_BUDGET
    assert status_cell({"loop-limit": 2, "ok": 5, "collides": 9}) == "5 / 0 / 2"
    assert paper.status_cell is exact.status_cell is status_cell


def test_the_first_collision_queries_are_one_with_their_documented_defaults():
    # review 5, finding 18: three bodies; the obstacles' methods default to their own test (self_collision off).
    m = dahm.Manipulator.vgt(20)
    rng = np.random.default_rng(0)
    folded = next(c for c in (rng.integers(0, m.module_configs) for _ in range(5000)) if dahm.first_collision(m, c))
    contact = dahm.first_collision(m, folded)
    assert contact.other is not None  # no obstacles: the chain meets itself
    corner = np.eye(3)
    corner[:2, 2] = 0.95 * m.reach  # beyond the reach: nothing meets it
    far = dahm.Obstacles([dahm.Box([0.01, 0.01], corner)], 40, m.reach)
    for obstacles in (dahm.ObstacleGrid.empty(2, 40, m.reach), far):
        assert obstacles.first_collision(m, folded) is None
        assert obstacles.first_collision(m, folded, self_collision=True) == contact.module
        assert dahm.first_collision(m, folded, obstacles) == contact
        with pytest.raises(dahm.InvalidInputError, match="^config must have shape"):
            obstacles.first_collision(m, folded[:-1])
    assert far.first_collision(m, folded, "exact", self_collision=True) == contact.module
    g = dahm.ObstacleGrid.s_field()
    assert g.first_collision(m, folded) == dahm.first_collision(m, folded, g, self_collision=False).module
