"""`dahm.real_targets` when the obstacles leave nothing free: the reason given is the true one."""

import numpy as np
import pytest

import dahm
from conftest import interrupted_within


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


def test_real_targets_that_miss_themselves_when_asked():
    m, grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 200, seed=1)
    meeting = ~dahm.evaluate(m, frames[0], configs, None).self_collision_free
    assert meeting.any()  # the paper's targets: the chain may pass through itself
    frames, configs = dahm.real_targets(m, grid, 200, seed=1, self_collision=True)
    evaluation = dahm.evaluate(m, frames[0], configs, grid, self_collision=True)
    assert evaluation.self_collision_free.all() and (evaluation.penalty == 0).all()
    ends = np.array([m.forward(c) for c in configs])
    np.testing.assert_allclose(frames, ends)


def test_a_long_chain_folded_by_the_s_field_still_gets_starts_that_miss_themselves():
    # 98 of 100 of its paper targets meet themselves; a growth stepping back one module at a time
    # out of a fold did not end within its budget.
    m = dahm.Manipulator.vgt(60)
    frames, configs = dahm.real_targets(m, dahm.ObstacleGrid.s_field(), 5, seed=0, self_collision=True)
    assert dahm.evaluate(m, frames[0], configs, None).self_collision_free.all()


def test_real_targets_reads_self_collision_as_a_bool():
    with pytest.raises(dahm.DahmError, match="self_collision"):
        dahm.real_targets(dahm.Manipulator.vgt(3), None, 1, self_collision="yes")


def test_a_long_chain_without_obstacles_gets_a_configuration_that_misses_itself():
    # Without obstacles free configurations abound, but a long 2D chain folds into itself: the
    # growth that started again from the base after a stall exhausted its budget at 800 modules.
    m = dahm.Manipulator.vgt(1000)
    frames, configs = dahm.real_targets(m, None, 2, seed=8, self_collision=True)
    assert dahm.evaluate(m, frames[0], configs, None).self_collision_free.all()


def test_five_thousand_modules_that_fold_again_and_again_get_a_configuration():
    # Issue 20: seed 7 ran out of 4e6 checks (10 s), each comparing thousands of placed modules;
    # on the grid of placed modules a check costs a third, and the growth may make 1e7 more.
    m = dahm.Manipulator.vgt(5000)
    frames, configs = dahm.real_targets(m, None, 1, seed=7, self_collision=True)
    assert dahm.evaluate(m, frames[0], configs, None).self_collision_free.all()


def test_the_growth_that_misses_itself_stops_on_ctrl_c():
    # 10 000 modules exhaust the growth's budget after seconds; every module check polls.
    setup = "import sys, dahm\nm = dahm.Manipulator.vgt(10000)\n"
    call = "dahm.real_targets(m, None, 1, seed=8, self_collision=True)"
    assert interrupted_within(setup, call) < 1.5


@pytest.mark.parametrize("seed", [4, 19, 32])
def test_one_ball_beside_modules_of_many_configurations_is_not_infeasible(seed):
    # Adversarial run 5, E12: the growth ran out of its 2e6 checks stepping back one module at a
    # time out of the ball's shadow (64 000 checks a step), so a nearly empty space read as
    # infeasible for 16 of 100 seeds. Past that budget it now steps back over stalls.
    s = np.linspace(0.05, 0.075, 40)
    m = dahm.Manipulator([dahm.Module.vgt(ad=s, ac=s, bc=s)] * 64)
    obstacles = dahm.Obstacles([dahm.Ball(0.3, [0.5, 1.0])], n=64, manipulator=m)
    frames, configs = dahm.real_targets(m, obstacles, 1, seed=seed)
    assert (dahm.evaluate(m, frames[0], configs, obstacles).penalty == 0).all()
    np.testing.assert_allclose(frames[0], m.forward(configs[0]))
