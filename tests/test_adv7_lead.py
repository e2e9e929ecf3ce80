"""Adversarial run 7's findings that the lead fixed."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import dahm


def test_equal_shapes_hash_alike_whatever_the_sign_of_their_zeros():
    # G1: -0.0 and 0.0 compare equal, but their bytes differed, so sets kept "equal" shapes twice.
    pairs = [
        (dahm.Ball(0.1, [0.0, 0.5]), dahm.Ball(0.1, [-0.0, 0.5])),
        (dahm.Polygon([[0.0, 0.0], [1, 0], [0, 1]]), dahm.Polygon([[-0.0, -0.0], [1, 0], [0, 1]])),
        (dahm.Box([0.1, 0.2, 0.3]), dahm.Box([0.1, 0.2, 0.3], pose=np.where(np.eye(4) == 0, -0.0, 1.0))),
    ]
    for a, b in pairs:
        assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert len({dahm.Ball(0.1, [0.0, 0.5]), dahm.Ball(0.1, [0.0, 0.6])}) == 2


def test_junk_goal_method_and_which_are_named():
    # G5: a ragged goal, an array as plan's method and as the map's `which` raised NumPy's bare ValueError.
    m = dahm.Manipulator.vgt(6)
    g = dahm.ObstacleGrid.s_field(half_size=m.extent, n=32)
    start = np.zeros(6, dtype=int)
    with pytest.raises(dahm.DahmError, match="goal is not a rectangular array"):
        dahm.plan(m, start, [[1, 2], [3]], g)
    with pytest.raises(dahm.DahmError, match="method must be a string"):
        dahm.plan(m, start, m.forward(start), g, method=np.zeros((2, 2)))
    ws = dahm.workspace(m, None, n=8)
    with pytest.raises(dahm.DahmError, match="which must be 'free' or 'all'"):
        dahm.plot.workspace(ws, which=np.zeros((2, 2)))


def test_a_shape_pose_error_names_the_shape_not_a_manipulator():
    # G8: Box([0.1, 0.05], [0.2, 0.3]) said "pose must have shape (3, 3) for a 2D manipulator".
    with pytest.raises(dahm.DahmError, match=r"for a 2D shape \(its points are 2D\), got \(2,\) \(a position alone"):
        dahm.Box([0.1, 0.05], [0.2, 0.3])
    with pytest.raises(dahm.DahmError, match=r"pose must have shape \(4, 4\) for a 3D shape .*got \(3, 3\)$"):
        dahm.Capsule([0, 0, 0], [1, 1, 1], 0.1, np.eye(3))
    with pytest.raises(dahm.DahmError, match=r"base must have shape \(3, 3\) for a 2D scene"):
        dahm.Obstacles([dahm.Ball(0.1, [0, 0])], base=np.eye(4))


def test_a_track_counts_the_targets_it_planned():
    # G9: a track that stopped at its second target printed targets=2/2 (plans tried, the failed one too).
    m, grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 2, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)  # the refine answers' own notes
        track = dahm.track(m, frames, grid, start=configs[0])
    assert [p.status for p in track.plans] == ["ok", "no-plan"]
    assert repr(track).startswith("Track(status='no-plan', planned=1/2, ")
