"""Adversarial run 7's findings that the lead fixed."""

from __future__ import annotations

import numpy as np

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
