"""A Plan and a Track refuse parts that contradict each other, and the
pictures refuse a plan made for another manipulator (issue 20, adversarial
run 4, findings N2, N7, N9)."""

from __future__ import annotations

import dataclasses
import pickle
import warnings

import numpy as np
import pytest

import dahm


@pytest.fixture(scope="module")
def case():
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        f, c = dahm.real_targets(m, g, count=10, seed=3)
    p1 = next(p for p in (dahm.plan(m, c[0], c[j], g) for j in range(1, 10)) if p.status == "ok" and p.n_steps > 1)
    return m, g, f, c, p1


def test_the_planners_no_plan_plans_pass(case):
    m, g, f, c, _ = case
    stuck = dahm.plan(m, c[0], c[1], g, limit=3)
    assert (stuck.status, stuck.n_steps, stuck.proven, stuck.collision_free) == ("no-plan", 0, False, False)
    assert pickle.loads(pickle.dumps(stuck)) == stuck
    tr = dahm.track(m, f[:4], g, start=c[0], limit=3)
    assert tr.status == "no-plan" and tr.plans[-1].status == "no-plan"
    for leg in tr.plans:
        assert pickle.loads(pickle.dumps(leg)) == leg


def test_a_plans_status_flags_and_clearances_must_agree(case):
    _, _, _, _, p1 = case
    # A no-plan plan is its start alone: 19 steps with it were accepted.
    with pytest.raises(dahm.InvalidInputError, match="a no-plan plan is its start alone, no step"):
        dataclasses.replace(p1, status="no-plan", proven=False, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match="collision_free must be True with status 'ok'"):
        dataclasses.replace(p1, proven=True, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match="proven must be None with status 'ok', got True"):
        dataclasses.replace(p1, proven=True)
    start = dict(configs=p1.configs[:1], switches=(), status="no-plan", clearances=np.zeros(0))
    stuck = dataclasses.replace(p1, **start, proven=False, collision_free=False)
    assert stuck.status == "no-plan"
    with pytest.raises(dahm.InvalidInputError, match="collision_free must be False with status 'no-plan'"):
        dataclasses.replace(p1, **start, proven=False)
    with pytest.raises(dahm.InvalidInputError, match="proven must be True or False with status 'no-plan'"):
        dataclasses.replace(p1, **start, proven=None, collision_free=False)
    with pytest.raises(dahm.InvalidInputError, match=r"clearances must hold one clearance per step, shape \(19,\)"):
        dataclasses.replace(p1, clearances=np.zeros(1))
    with pytest.raises(
        dahm.InvalidInputError, match=r"configs must be .* integer array, got shape \(20, 20\) of float64"
    ):
        dataclasses.replace(p1, configs=p1.configs.astype(float))
    # A bool is not a state (True passed as 1).
    c = np.array([[0, 0, 0], [0, 0, 1]])
    with pytest.raises(dahm.InvalidInputError, match=r"switches\[0\] \(step 0\) must be"):
        dahm.Plan(c, (((2, 0, True),),), "ok", None, True, np.zeros(1), "tip-first", 0, 0.0, 0.1, c[-1])
    assert dahm.Plan(c, (((2, 0, 1),),), "ok", None, True, np.zeros(1), "tip-first", 0, 0.0, 0.1, c[-1]).n_steps == 1
