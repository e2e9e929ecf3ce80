"""Adversarial run 7's findings that the lead fixed."""

from __future__ import annotations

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
