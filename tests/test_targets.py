"""`dahm.real_targets` when the obstacles leave nothing free: the reason given is the true one."""

import numpy as np
import pytest

import dahm


def test_a_blocked_base_module_is_named():
    m = dahm.Manipulator.vgt(4)
    wall = dahm.Ball(0.05, [0.0, 0.0])
    obstacles = dahm.Obstacles([wall], n=32, manipulator=m)
    with pytest.raises(dahm.DahmError, match="module 0 collides in every configuration"):
        dahm.real_targets(m, obstacles, count=1)


def test_a_chain_blocked_further_up_is_searched_whole_not_blamed_on_module_0():
    m = dahm.Manipulator.rps(4)
    pose = np.eye(4)
    pose[:3, 3] = [-0.1, 0.0, 0.2]
    obstacles = dahm.Obstacles([dahm.Box([0.05, 0.05, 0.05], pose=pose)], n=32, manipulator=m)
    zeros = np.zeros(4, dtype=int)
    contact = dahm.first_collision(m, zeros, obstacles, self_collision=False)
    assert contact is not None and contact.module > 0  # module 0 itself is free here
    with pytest.raises(dahm.DahmError) as caught:
        dahm.real_targets(m, obstacles, count=1)
    assert "every configuration of the 4 modules was tried" in str(caught.value)
    assert "module 0 collides" not in str(caught.value)
