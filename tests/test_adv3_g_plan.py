"""check_plan and Plan do not trust a plan's structure (issue 20, adversarial run 3, finding 4)."""

from __future__ import annotations

import dataclasses
import pickle
import warnings

import numpy as np
import pytest

import dahm
from dahm.plan import Hit


@pytest.fixture(scope="module")
def case(vgt_s_targets):
    m, g, _, c = vgt_s_targets(10, 3)
    p1 = next(p for p in (dahm.plan(m, c[0], c[j], g) for j in range(1, 10)) if p.status == "ok" and p.n_steps > 1)
    return m, g, c, p1


def test_a_plan_of_no_steps_is_tested(case):
    m, g, c, _ = case
    empty = dahm.plan(m, c[0], c[0], g)
    assert empty.n_steps == 0 and dahm.check_plan(m, empty, g) is None
    bad = np.zeros(20, np.int64)
    contact = dahm.first_collision(m, bad, g)
    assert contact is not None
    hit = dahm.check_plan(m, dataclasses.replace(empty, configs=bad[None], goal=bad), g)
    assert hit == Hit(0, 0.0, contact.module, contact.other)


def test_a_start_that_meets_itself_is_found_when_asked():
    m = dahm.Manipulator.vgt(10)
    folded = np.ones(10, np.int64)
    contact = dahm.first_collision(m, folded, None)
    assert contact is not None and contact.other is not None
    p = dahm.Plan(folded[None], (), "ok", None, True, np.zeros(0), "empty", 0, 0.0, 0.1, folded)
    assert dahm.check_plan(m, p, None) == Hit(0, 0.0, contact.module, contact.other)
    assert dahm.check_plan(m, p, None, self_collision=False) is None


def test_switches_that_contradict_the_configurations_are_refused(case):
    m, g, _, p1 = case
    ((i, a, b),) = p1.switches[1]
    other = next(s for s in range(8) if s not in (a, b))
    for wrong in (((i, a, other),), ((i, other, b),), ((i + 1 if i < 19 else i - 1, a, b),), ()):
        sw = list(p1.switches)
        sw[1] = wrong
        with pytest.raises(dahm.InvalidInputError, match=r"switches\[1\] \(step 1\)"):
            dataclasses.replace(p1, switches=tuple(sw))
    with pytest.raises(dahm.InvalidInputError, match="steps"):
        dataclasses.replace(p1, switches=p1.switches[:-1])
    with pytest.raises(dahm.InvalidInputError, match="goal"):
        dataclasses.replace(p1, goal=p1.configs[0])
    # A no-plan plan keeps the goal it did not reach (as a track's last leg does).
    alone = dict(configs=p1.configs[:1], switches=(), clearances=(), strategy=None)
    stuck = dataclasses.replace(p1, **alone, status="no-plan", proven=False, collision_free=False)
    assert dahm.check_plan(m, stuck, g) is None


def test_a_plan_keeps_the_switches_it_checked(case):
    # adversarial run 4, N1: the caller's list was kept, and an edit after
    # the check described a step the configurations do not make.
    m, g, _, p1 = case
    steps = [list(step) for step in p1.switches]
    q = dataclasses.replace(p1, switches=steps)
    ((i, a, b),) = steps[0]
    steps[0][0] = (i, a, next(s for s in range(8) if s not in (a, b)))
    assert q.switches == p1.switches and all(type(step) is tuple for step in q.switches)
    assert dahm.check_plan(m, q, g) is None
    # Module numbers and states are integers (a float was truncated), and
    # the switches a sequence.
    floats = [((i + 0.5, a, b),), *p1.switches[1:]]
    with pytest.raises(dahm.InvalidInputError, match=r"switches\[0\] \(step 0\) must be"):
        dataclasses.replace(p1, switches=floats)
    with pytest.raises(dahm.InvalidInputError, match="switches must be a sequence of steps, got 5"):
        dataclasses.replace(p1, switches=5)


def test_a_plan_for_another_dimension_is_refused(case):
    m, g, c, p1 = case
    rps = dahm.Manipulator.rps(20)
    with pytest.raises(dahm.InvalidInputError, match="another manipulator"):
        dahm.check_plan(rps, p1, None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        to_frame = dahm.plan(m, c[0], m.forward(c[1]), g)
    with pytest.raises(dahm.InvalidInputError, match="2D chain, m is 3D"):
        dahm.check_plan(rps, dataclasses.replace(to_frame, made_for=None), None)


def test_the_planners_own_plans_and_their_pickles_pass(case):
    m, g, _, p1 = case
    assert dahm.check_plan(m, p1, g) is None
    assert pickle.loads(pickle.dumps(p1)) == p1
    tr = dahm.track(m, [m.forward(p1.goal)], g, start=p1.configs[0])
    for leg in tr.plans:
        assert pickle.loads(pickle.dumps(leg)) == leg


def test_options_a_configuration_goal_ignores_warn(case):
    m, g, c, _ = case
    with pytest.warns(dahm.DahmWarning) as record:
        p = dahm.plan(m, c[0], c[1], g, tol=(0.1, 0.1), budget=5, method="paper", seed=7)
    assert [str(w.message) for w in record] == [
        f"{name} is ignored with a configuration as the goal (read with a target frame)"
        for name in ("method", "seed", "tol", "budget")
    ]
    assert record[0].filename == __file__  # at the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)
        assert dahm.plan(m, c[0], c[1], g, method="refine", tol=None) == p  # the defaults, and the same plan


def test_states_a_module_does_not_have_are_named():
    m = dahm.Manipulator.vgt(3)
    c = np.array([[0, 0, 0], [0, 0, 9]])
    p = dahm.Plan(c, (((2, 0, 9),),), "ok", None, True, np.zeros(1), "tip-first", 0, 0.0, 0.1, c[-1])
    with pytest.raises(dahm.InvalidInputError, match=r"p\.configs\[1\]\[2\] = 9 is out of range: module 2 has 8"):
        dahm.check_plan(m, p, None)


def test_the_planners_no_plan_plans_pass(case):
    m, g, c, _ = case
    stuck = dahm.plan(m, c[0], c[1], g, limit=3)
    assert (stuck.status, stuck.n_steps, stuck.proven, stuck.collision_free) == ("no-plan", 0, False, False)
    assert pickle.loads(pickle.dumps(stuck)) == stuck
    tr = dahm.track(m, [m.forward(k) for k in c[:4]], g, start=c[0], limit=3)
    assert tr.status == "no-plan" and tr.plans[-1].status == "no-plan"
    for leg in tr.plans:
        assert pickle.loads(pickle.dumps(leg)) == leg


def test_a_plans_status_flags_and_clearances_must_agree(case):
    # adversarial run 4, N2: the planner never gives these.
    _, _, _, p1 = case
    # A no-plan plan is its start alone: 19 steps with it were accepted.
    with pytest.raises(dahm.InvalidInputError, match="a no-plan plan is its start alone, no step"):
        dataclasses.replace(p1, status="no-plan", proven=False, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match="collision_free must be True with status 'ok'"):
        dataclasses.replace(p1, proven=True, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match="proven must be None with status 'ok', got True"):
        dataclasses.replace(p1, proven=True)
    start = dict(configs=p1.configs[:1], switches=(), status="no-plan", clearances=np.zeros(0), strategy=None)
    stuck = dataclasses.replace(p1, **start, proven=False, collision_free=False)
    assert stuck.status == "no-plan"
    with pytest.raises(dahm.InvalidInputError, match="collision_free must be False with status 'no-plan'"):
        dataclasses.replace(p1, **start, proven=False)
    with pytest.raises(dahm.InvalidInputError, match="proven must be True or False with status 'no-plan'"):
        dataclasses.replace(p1, **start, proven=None, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match=r"clearances must hold one clearance per step, shape \(19,\)"):
        dataclasses.replace(p1, clearances=np.zeros(1))
    with pytest.raises(
        dahm.InvalidInputError, match=r"configs must be a 2-D array of integers, got shape \(20, 20\) of float64"
    ):
        dataclasses.replace(p1, configs=p1.configs.astype(float))
    # A bool is not a state (True passed as 1).
    c = np.array([[0, 0, 0], [0, 0, 1]])
    with pytest.raises(dahm.InvalidInputError, match=r"switches\[0\] \(step 0\) must be"):
        dahm.Plan(c, (((2, 0, True),),), "ok", None, True, np.zeros(1), "tip-first", 0, 0.0, 0.1, c[-1])
    assert dahm.Plan(c, (((2, 0, 1),),), "ok", None, True, np.zeros(1), "tip-first", 0, 0.0, 0.1, c[-1]).n_steps == 1
