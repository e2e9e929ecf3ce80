"""Stops asked for from outside during long core work (adversarial run 5):
Ctrl-C during a plan's search toward a target frame (E11), and the
exception of the caller's own signal handler (E9)."""

import signal

import numpy as np
import pytest

import dahm
from conftest import Deadline


def test_a_plan_to_a_frame_on_a_chain_of_too_many_switches_goes_to_the_chosen_goal():
    # Each configuration the search toward the frame reaches is offered every
    # switch of its prefix modules, one tail-table query each, which the limit
    # does not count: 64 modules of 8000 states took 12.9 s with limit=2 and
    # 121 s with limit=10 (and ignored Ctrl-C for minutes before the offers
    # polled for it). With more than 2^16 switches a configuration the search
    # toward the target is skipped, and the plan is the planner's own to the
    # goal chosen toward the start.
    s = np.linspace(0.05, 0.075, 20)
    m = dahm.Manipulator([dahm.Module.vgt(ad=s, ac=s, bc=s)] * 64)
    frames, configs = dahm.real_targets(m, None, 2, seed=1)
    # Refine's budget does not reach an answer on these modules, and the plan says so (adversarial run 7, G2).
    with pytest.warns(dahm.DahmWarning, match="refine's budget of 200000 evaluations ran out"):
        p = dahm.plan(m, configs[0], frames[1], None, limit=10)
    assert p.status == "ok" and p.strategy != "toward-target"
    assert dahm.check_plan(m, p, None) is None


@pytest.mark.parametrize("goal", ["configuration", "frame"])
def test_the_callers_own_signal_handler_exception_comes_out_of_plan(alarm_raises_deadline, goal):
    # It came out as KeyboardInterrupt("interrupted"): the core's poll kept
    # only that a handler raised, not what. With so small a margin the plan
    # takes far longer than the alarm's second (its tests grow as 1/margin).
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, count=2, seed=3)
    to = configs[1] if goal == "configuration" else frames[1]
    signal.alarm(1)
    with pytest.raises(Deadline, match="my deadline"):
        dahm.plan(m, configs[0], to, g, margin=1e-7)


def test_ctrl_c_after_a_handler_exception_is_a_keyboard_interrupt_again(alarm_raises_deadline):
    # The kept exception is raised once: a later stop is the later signal's.
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    _, configs = dahm.real_targets(m, g, count=2, seed=3)
    signal.alarm(1)
    with pytest.raises(Deadline):
        dahm.plan(m, configs[0], configs[1], g, margin=1e-7)
    previous = signal.signal(signal.SIGALRM, signal.default_int_handler)
    try:
        signal.alarm(1)
        with pytest.raises(KeyboardInterrupt):
            dahm.plan(m, configs[0], configs[1], g, margin=1e-7)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
