"""Stops asked for from outside during long core work (adversarial run 5):
Ctrl-C during a plan's search toward a target frame (E11)."""

import dahm
from conftest import interrupted_within


def test_a_plan_toward_a_frame_on_a_long_chain_of_large_modules_stops_on_ctrl_c():
    # Each configuration the search toward the frame reaches is offered
    # every switch of its 63 prefix modules of 8000 states, one tail-table
    # query each: SIGINT at 3 s was honoured at 171 s before the offers
    # checked for a stop.
    setup = """
    import sys
    import numpy as np
    import dahm
    s = np.linspace(0.05, 0.075, 20)
    m = dahm.Manipulator([dahm.Module.vgt(ad=s, ac=s, bc=s)] * 64)
    frames, configs = dahm.real_targets(m, None, 2, seed=1)
    """
    call = "dahm.plan(m, configs[0], frames[1], None, limit=100)"
    assert interrupted_within(setup, call) < 5
