"""Edge cases of adversarial run 6 in the Python layer (F16, F10, F6, F4,
F8's viewer part): no grid that misses a shape within a manipulator's reach,
no wrapped total, no picture or page beyond what it can hold, no count too
big to print."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import dahm


@pytest.fixture(scope="module")
def sized_for_a_short_chain():
    """F16: obstacles sized for vgt(4) (grid h = 0.32), a ball at 0.9 that
    vgt(20) reaches, and a configuration of vgt(20) inside the ball."""
    m4, m20 = dahm.Manipulator.vgt(4), dahm.Manipulator.vgt(20)
    with warnings.catch_warnings():
        warnings.simplefilter("error", dahm.DahmWarning)  # no body of vgt(4) reaches the ball: nothing to say
        obs = dahm.Obstacles([dahm.Ball(0.15, [0.0, 0.9])], manipulator=m4)
    frames, configs = dahm.real_targets(m20, None, 200, seed=1)
    hits = [dahm.first_collision(m20, c, obs, collision="exact", self_collision=False) for c in configs]
    inside = next(c for c, hit in zip(configs, hits) if hit is not None)
    free = next(c for c, hit in zip(configs, hits) if hit is None)
    return m4, m20, obs, frames, inside, free


def test_grid_mode_refuses_a_grid_that_leaves_out_a_shape_the_chain_reaches(sized_for_a_short_chain):
    # The grid counted the ball free: plan was ok and collision-free from inside it, check_plan, workspace,
    # first_collision, evaluate and real_targets said free; only solve warned.
    m4, m20, obs, frames, inside, free = sized_for_a_short_chain
    match = r"^obstacles: their grid's case space \[-h, h\]\^2 \(h = 0\.3211\) leaves out part of shapes\[0\], .*1\.521"
    ok_plan = dahm.plan(m20, free, free, obs, collision="exact", self_collision=False, limit=10)
    calls = {
        "first_collision": lambda: dahm.first_collision(m20, inside, obs, self_collision=False),
        "Obstacles.first_collision": lambda: obs.first_collision(m20, inside),
        "Obstacles.penalty": lambda: obs.penalty(m20, inside),
        "evaluate": lambda: dahm.evaluate(m20, frames[0], inside[None], obs),
        "real_targets": lambda: dahm.real_targets(m20, obs, 2, seed=2),
        "solve": lambda: dahm.solve(m20, frames[0], obs, method="suthakorn"),
        "solve start=": lambda: dahm.solve(m20, frames[0], obs, start=inside),
        "solve_batch": lambda: dahm.solve_batch(m20, frames[:2], obs, method="suthakorn"),
        "plan": lambda: dahm.plan(m20, inside, inside, obs, self_collision=False, limit=10),
        "check_plan": lambda: dahm.check_plan(m20, ok_plan, obs, self_collision=False),
        "track": lambda: dahm.track(m20, frames[:1], obs, start=inside, self_collision=False, limit=10),
        "workspace": lambda: dahm.workspace(m20, obs, n=8, samples=100, self_collision=False),
        "view": lambda: dahm.view(m20, inside, obs),
    }
    missed = {}
    for name, call in calls.items():
        try:
            call()
            missed[name] = "no error"
        except dahm.InvalidInputError as e:
            if not re.match(match, str(e)):
                missed[name] = str(e)
    assert not missed
    # Exact mode sees the ball; the chain the grid was made for, and a grid that holds the ball, are accepted.
    assert dahm.first_collision(m20, inside, obs, collision="exact", self_collision=False) is not None
    assert dahm.workspace(m4, obs, n=8, samples=100).free_fraction > 0
    refit = dahm.Obstacles(obs.shapes, manipulator=m20)
    assert dahm.first_collision(m20, inside, refit, self_collision=False) is not None


def test_grid_mode_accepts_a_small_grid_that_holds_every_shape():
    # Outside a grid that holds every shape nothing is there: a longer chain may reach past it.
    m4, m20 = dahm.Manipulator.vgt(4), dahm.Manipulator.vgt(20)
    rotated = np.array([[np.cos(0.7), -np.sin(0.7), 0.1], [np.sin(0.7), np.cos(0.7), 0.15], [0, 0, 1]])
    shapes = [dahm.Ball(0.05, [0.0, 0.25]), dahm.Box([0.05, 0.02], rotated)]
    for obs in (dahm.Obstacles(shapes, manipulator=m4), dahm.Obstacles(shapes)):  # h from m4, or from the shapes
        assert obs.half_size < m20.extent
        assert dahm.first_collision(m20, [0] * 20, obs) is None
    # A box whose corner (not its centre or sides' midpoints) leaves the grid is refused: its bounds are exact.
    corner = dahm.Box(
        [0.2, 0.2],
        [[np.cos(np.pi / 4), -np.sin(np.pi / 4), 0.0], [np.sin(np.pi / 4), np.cos(np.pi / 4), 0.0], [0, 0, 1]],
    )
    with pytest.warns(dahm.DahmWarning, match=r"shapes\[0\] lies partly outside .*refuses a manipulator"):
        obs = dahm.Obstacles([corner], half_size=0.25)
    with pytest.raises(dahm.InvalidInputError, match=r"leaves out part of shapes\[0\]"):
        dahm.first_collision(m20, [0] * 20, obs)


def test_a_map_s_totals_are_checked_without_wrapping():
    # F10: counts summed in uint64 wrapped: two cells of 2^63 with total 0 constructed (density 9e18).
    huge = np.zeros((4, 4), np.uint64)
    huge[0, :2] = 2**63
    with pytest.raises(dahm.InvalidInputError, match=r"total must be .* 18446744073709551616 \+ 0, got 0"):
        dahm.Workspace(huge, np.zeros_like(huge), 0, 0, 0, True, 1.0)
    signed = np.zeros((4, 4), np.int64)
    signed[0, :] = 2**62
    with pytest.raises(dahm.InvalidInputError, match=r"total must be .* 18446744073709551616 \+ 0, got 0"):
        dahm.Workspace(signed, np.zeros_like(signed), 0, 0, 0, True, 1.0)
    big = huge // 4  # 2^61 a cell: summed 2^62, below the totals' bound of 2^63
    with pytest.raises(dahm.InvalidInputError, match=r"free_total must be the 4611686018427387904 free"):
        dahm.Workspace(big, big, 2**62, 0, 0, True, 1.0)
    ws = dahm.Workspace(big, big, 2**62, 2**62, 0, True, 1.0)
    assert ws.density.max() == 0.5 and ws.free_fraction == 1.0


@pytest.fixture(scope="module")
def fine_map():
    """A 2D map of 1030 cells a side: drawn in blocks of 3 x 3 (344 a side)."""
    return dahm.workspace(dahm.Manipulator.vgt(4), None, n=1030, samples=20_000)


def test_a_fine_2d_map_is_viewed_in_blocks_and_says_so(fine_map):
    # F4: dahm.view drew a 4096² map cell by cell, a 235 MB page using 1.6 GB.
    pytest.importorskip("plotly")
    fig = dahm.view(dahm.Manipulator.vgt(4), fine_map)
    heat = fig.data[0]
    assert len(heat.x) == len(heat.y) == 344 and np.shape(heat.z) == (344, 344)
    assert "drawn in blocks of 3×3 cells (344 a side of the map's 1030)" in fig.layout.title.text
    shares = 10.0 ** np.asarray(heat.z, dtype=np.float64)
    assert np.nansum(shares) == pytest.approx(1.0, rel=1e-5)  # every sample in some block, none lost
    assert heat.x[0] == pytest.approx(-fine_map.half_size + 1.5 * fine_map.cell_size, rel=1e-6)
    small = dahm.workspace(dahm.Manipulator.vgt(4), None, n=512, samples=1000)
    fig = dahm.view(dahm.Manipulator.vgt(4), small)
    assert len(fig.data[0].x) == 512 and "blocks" not in fig.layout.title.text


def test_a_fine_2d_map_is_drawn_in_blocks_and_says_so(fine_map):
    # The same for dahm.plot.workspace: a 4096² map took 18 s and 2.2 GB cell by cell.
    plt = pytest.importorskip("matplotlib.pyplot")
    fig = dahm.plot.workspace(fine_map)
    try:
        drawn = fig.axes[0].images[0]
        assert drawn.get_array().shape == (344, 344)
        assert np.nansum(10.0 ** drawn.get_array().filled(np.nan)) == pytest.approx(1.0, rel=1e-9)
        h = fine_map.half_size
        assert drawn.get_extent()[:2] == pytest.approx([-h, -h + 344 * 3 * fine_map.cell_size])
        assert "drawn in blocks of 3×3 cells" in fig._suptitle.get_text()
    finally:
        plt.close(fig)


def test_configuration_counts_of_any_size_are_written_exactly_enough():
    # F8 (viewer): view(vgt(342), ws) raised OverflowError (8^342 > 1.8e308 as a float), and the made-for
    # message of vgt(5000) ValueError (Python's 4300-digit limit on str of an int).
    from dahm.model import count_text

    assert [count_text(n) for n in (0, 4096, 10**15 - 1)] == ["0", "4096", "999999999999999"]
    assert count_text(8**342) == "7.19e+308" and count_text(8**65536) == "8.04e+59184"
    assert count_text(9995 * 10**400) == "1.00e+404" and count_text(10**15) == "1.00e+15"
    pytest.importorskip("plotly")
    m = dahm.Manipulator.vgt(342)
    fig = dahm.view(m, dahm.workspace(m, None, n=16, samples=100))
    assert fig.layout.title.text.startswith("workspace of 342 modules (7.19e+308 configurations)")
    exact = dahm.workspace(dahm.Manipulator.vgt(4), None, n=16)
    with pytest.raises(dahm.InvalidInputError, match=r"enumerates 4096 configurations, m has 2\.82e\+4515: a map"):
        dahm.view(dahm.Manipulator.vgt(5000), exact)
