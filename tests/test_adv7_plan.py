"""Adversarial run 7 on plans (issue 20): a goal's method notices on every
path of plan and track (G2), and what a proof of no plan claims with a
caller's margin (G7)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import dahm
from dahm.plan import check_plan, components


@pytest.fixture(scope="module")
def fenced():
    """The paper's 8-module VGT in a 32-cell S-field and three real targets."""
    m = dahm.Manipulator.vgt(8)
    g = dahm.ObstacleGrid.s_field(half_size=m.extent, n=32)
    frames, configs = dahm.real_targets(m, g, 3, seed=5, self_collision=True)
    return m, g, frames, configs


def issued(call):
    """What `call` returns and the DahmWarnings it issued."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = call()
    return out, [str(w.message) for w in caught if issubclass(w.category, dahm.DahmWarning)]


def test_a_goal_to_a_frame_says_the_method_s_notices_as_solve_from_a_start_does(fenced):
    # G2: with refine's budget of 1 the goal is the start (D 0.63): plan and track said nothing, solve(start=) warned.
    m, g, f, c = fenced
    s, said = issued(lambda: dahm.solve(m, f[1], g, method="refine", budget=1, start=c[0]))
    assert any("budget of 1 evaluation ran out" in w for w in s.warnings), s.warnings
    assert said == list(s.warnings)
    p, plan_said = issued(lambda: dahm.plan(m, c[0], f[1], g, budget=1))
    assert p.status == "ok" and np.array_equal(p.goal, s.config)
    assert p.solution.warnings == s.warnings and plan_said == said
    t, track_said = issued(lambda: dahm.track(m, f[1:2], g, start=c[0], budget=1))
    assert t.solutions[0].warnings == s.warnings
    assert track_said == [f"targets[0]: {w}" for w in said]


def test_a_proof_at_a_given_margin_above_the_finest_is_not_believed(fenced):
    # G7: margins of 0.02 and 0.05 "proved" no plan between configurations the default margin joins in 8 steps.
    m, g, f, c = fenced
    joined = dahm.plan(m, c[0], c[1], g)
    assert joined.status == "ok" and check_plan(m, joined, g, samples=1000) is None
    for margin in (0.02, 0.05):
        p = dahm.plan(m, c[0], c[1], g, margin=margin)
        assert (p.status, p.proven, p.margin) == ("no-plan", False, margin)
    # G9's track: its plan to the first target was "proven" impossible.
    t = dahm.track(m, f[1:], g, start=c[0], margin=0.05)
    assert [(p.status, p.proven) for p in t.plans] == [("no-plan", False)]


def test_a_proof_at_a_given_margin_is_believed_at_the_finest_the_default_tries():
    """A given margin at most the default's sixteenth (the finest the default
    path tries, which `components` use) proves what the components say; the
    default margin given proves nothing."""
    m = dahm.Manipulator.vgt(4)
    g = dahm.ObstacleGrid.s_field(n=40, half_size=1.4 * m.reach)
    labels = components(m, g)
    free = np.flatnonzero(labels >= 0)
    a, b = next((a, b) for a in free[::7] for b in free[::11] if labels[a] != labels[b])
    ca, cb = (np.array(np.unravel_index(x, m.module_configs)) for x in (a, b))
    finest = dahm.plan(m, ca, cb, g, margin=g.cell_size / 64, limit=10**7)
    assert (finest.status, finest.proven) == ("no-plan", True)
    assert dahm.plan(m, ca, cb, g, limit=10**7).proven
    given = dahm.plan(m, ca, cb, g, margin=g.cell_size / 4, limit=10**7)
    assert (given.status, given.proven) == ("no-plan", False)
