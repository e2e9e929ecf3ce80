"""The extent bound (docs/algorithm.md §16.5): every body the chain can take
lies within it, so a grid of shapes that large misses no shape a body meets."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

import dahm


def _side_module() -> dahm.Module:
    # A table module whose body lies 0.5 beside its end offset of 0.1.
    step = np.eye(3)
    step[1, 2] = 0.1
    turn = np.array([[np.cos(0.3), -np.sin(0.3), 0], [np.sin(0.3), np.cos(0.3), 0], [0, 0, 1]])
    body = np.array([[-0.02, 0], [0.02, 0], [0.02, 0.1], [-0.02, 0.1]]) + [0.5, 0.0]
    return dahm.Module.from_table([step, step @ turn], [body, body])


def _farthest_corner(m: dahm.Manipulator, config: np.ndarray) -> float:
    frames = m.module_frames(config)
    far = 0.0
    for i, (module, j) in enumerate(zip(m.modules, config)):
        c = module.corners[j]
        placed = c @ frames[i][: m.dim, : m.dim].T + frames[i][: m.dim, m.dim]
        far = max(far, float(np.linalg.norm(placed, axis=1).max()))
    return far


@pytest.mark.parametrize(
    ("m", "tight"),
    [
        (dahm.Manipulator.vgt(20), True),
        (dahm.Manipulator.rps(8), True),
        (dahm.Manipulator([_side_module()] * 3), False),
    ],
    ids=["vgt", "rps", "table"],
)
def test_every_body_lies_within_the_extent_bound(m, tight) -> None:
    rng = np.random.default_rng(5)
    configs = [rng.integers(0, m.module_configs) for _ in range(300)]
    configs += [np.zeros(m.n_modules, int), np.array(m.module_configs) - 1]
    far = max(_farthest_corner(m, c) for c in configs)
    assert m.reach <= m.extent
    assert far <= m.extent * (1 + 1e-12)
    # For the paper's modules, which stretch straight, the bound is near.
    assert not tight or far >= 0.95 * m.extent


def test_a_grid_sized_by_a_manipulator_holds_a_shape_only_its_bodies_reach() -> None:
    # The end never gets farther than 0.3 from the base, the bodies 0.6: a
    # grid of half size m.reach dropped the ball, and grid mode called an
    # answer collision-free that the exact test sees colliding.
    m = dahm.Manipulator([_side_module()] * 3)
    obs = dahm.Obstacles([dahm.Ball(0.05, [0.5, 0.05])], manipulator=m)
    assert obs.half_size == m.extent > 0.5 > m.reach
    assert obs.first_collision(m, [0, 0, 0], "exact") == 0
    assert obs.first_collision(m, [0, 0, 0], "grid") == 0
    with pytest.warns(dahm.DahmWarning):
        s = dahm.solve(m, m.forward([0, 0, 0]), obs, method="exhaustive")
    assert s.collision_free == (obs.first_collision(m, s.config, "exact") is None)


def test_a_reordered_table_copy_has_the_extent_of_the_module_it_copies() -> None:
    vgt = dahm.Module.vgt()
    order = np.random.default_rng(1).permutation(vgt.n_configs)
    copy = dahm.Module.from_table(vgt.frames[order], [vgt.corners[j] for j in order])
    assert dahm.Manipulator([copy] * 12).extent == pytest.approx(dahm.Manipulator([vgt] * 12).extent, rel=1e-12)


def test_a_shape_wholly_outside_a_chosen_grid_is_named() -> None:
    # Grid mode answered ok through the ball, which the exact test sees.
    with pytest.warns(dahm.DahmWarning, match=r"shapes\[1\] lies wholly outside the grid's case space"):
        obs = dahm.Obstacles([dahm.Ball(0.1, [0.2, 0.2]), dahm.Ball(0.1, [0.0, 1.2])], half_size=0.5)
    # Copies do not warn again; a shape inside does not warn (one crossing the border does: test_adv3_trust.py).
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)
        pickle.loads(pickle.dumps(obs))
        dahm.Obstacles(
            [dahm.Ball(0.1, [0.0, 0.35]), dahm.Box([0.1, 0.1], [[1, 0, 0.35], [0, 1, 0], [0, 0, 1]])], half_size=0.5
        )
