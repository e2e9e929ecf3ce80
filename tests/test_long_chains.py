"""Chains of tens of thousands of modules: every method stops on Ctrl-C."""

import pytest

from conftest import interrupted_within

SETUP = """
import sys
import numpy as np
import dahm
m = dahm.Manipulator.vgt(65536)
target = np.eye(3)
target[:2, 2] = [0.3, 0.2]
"""


@pytest.mark.parametrize("method", ["suthakorn", "two-by-two", "paper"])
def test_a_long_chain_solve_stops_on_ctrl_c(method):
    call = f"dahm.solve(m, target, None, method={method!r}, trace=False)"
    assert interrupted_within(SETUP, call) < 5


def test_refine_with_huge_restarts_and_budget_holds_little_memory_and_stops_on_ctrl_c():
    # Every affordable start was made up front: restarts=10**8 with a budget
    # of 2**62 grew 6.4 GB of starts (no Ctrl-C polled), then aborted.
    setup = """
    import resource, sys
    import dahm
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    f, _ = dahm.real_targets(m, g, count=1, seed=7)
    with open("/proc/self/statm") as fh:
        held = int(fh.read().split()[0]) * resource.getpagesize()
    resource.setrlimit(resource.RLIMIT_AS, (held + 2**31, resource.RLIM_INFINITY))
    """
    call = 'dahm.solve(m, f[0], g, method="refine", restarts=10**8, budget=2**62)'
    assert interrupted_within(setup, call) < 5


# A 65536-module chain folded onto itself: its whole-chain self-collision
# tests compare millions of close pairs (self_collisions ran > 90 s, and
# these calls answered Ctrl-C 9-16 s late or not at all).
FOLDED = """
import sys
import numpy as np
import dahm
m = dahm.Manipulator.vgt(65536)
c = np.zeros(65536, int)
c[::7] = 3
c2 = c.copy()
c2[5] = 1
"""


@pytest.mark.parametrize(
    "call",
    [
        "m.self_collisions(c)",
        "dahm.first_collision(m, c, None, self_collision=True)",
        "dahm.plan(m, c, c2, None)",
        "dahm.view(m, c)",
    ],
)
def test_a_folded_long_chain_self_collision_test_stops_on_ctrl_c(call):
    assert interrupted_within(FOLDED, call) < 5


def test_refine_on_a_folded_long_chain_stops_on_ctrl_c():
    # Refine's whole-chain tests of a folded chain each take a second or more
    # against itself; they answered Ctrl-C 2-4 s late before they checked.
    call = "dahm.solve(m, m.forward(c), None, method='refine', self_collision=True)"
    assert interrupted_within(FOLDED, call) < 1.5
