"""Edge cases of adversarial run 5 (E2, E14, E6, E5): refused with a message
naming the argument, before any work or numpy error."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

import dahm


@pytest.fixture(scope="module")
def case():
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, 4, seed=3)
    start = next(c for c in configs if dahm.first_collision(m, c, g) is None)
    return m, g, start, frames


def test_a_track_needs_a_target(case):
    # E2: zero targets made Track(status='ok', targets=0/0), whose view raised a bare IndexError.
    m, g, start, frames = case
    with pytest.raises(dahm.InvalidInputError, match="targets must hold one target frame at least"):
        dahm.track(m, np.zeros((0, 3, 3)), g, start=start)
    with pytest.raises(dahm.InvalidInputError, match="targets must hold one target frame at least"):
        dahm.track(m, [], g, start=start)
    tr = dahm.track(m, frames[:1], g, start=start, limit=1)
    assert len(tr.plans) == 1
    with pytest.raises(dahm.InvalidInputError, match="plans must hold one plan at least"):
        dataclasses.replace(
            tr,
            configs=tr.configs[:0],
            targets=tr.targets[:0],
            errors=tr.errors[:0],
            plans=(),
            solutions=(),
            status="ok",
            n_targets=0,
        )


def test_the_viewer_refuses_a_track_without_configurations(case):
    pytest.importorskip("plotly")
    m, g, _, _ = case
    empty = SimpleNamespace(configs=np.zeros((0, 20), np.int64), targets=np.zeros((0, 3, 3)), plans=[])
    with pytest.raises(dahm.InvalidInputError, match="track.configs is empty"):
        dahm.view(m, empty, g)
