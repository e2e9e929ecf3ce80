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
