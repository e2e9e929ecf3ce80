"""Pictures: obstacles (cells and shapes) and modules are drawn where they are
(pixel colours at known places), 3D on real 3D axes, the lazy `dahm.plot`."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import dahm

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")


def pixel(ax, xy):
    """The RGB colour (0-255) drawn at data point `xy` of 2D axes."""
    fig = ax.figure
    fig.canvas.draw()
    buf = np.asarray(fig.canvas.buffer_rgba())
    x, y = ax.transData.transform(xy)
    return buf[int(round(buf.shape[0] - y)), int(round(x)), :3].astype(int)


def is_red(c):
    return c[0] > c[1] + 60 and c[0] > c[2] + 60


def is_blue(c):
    return c[2] > c[0] + 40 and c[2] > c[1]


def is_grey(c):
    return max(c) - min(c) < 25 and 60 < c[0] < 235


def is_white(c):
    return min(c) > 240


def test_2d_picture_shows_shapes_cells_and_modules_where_they_are():
    m = dahm.Manipulator.vgt(20)
    config = np.zeros(20, dtype=np.int64)
    g = m.module_frames(config)[8]
    module_centre = (m.modules[8].corners[0] @ g[:2, :2].T + g[:2, 2]).mean(axis=0)
    ball = dahm.Ball(0.15, [0.6, 0.5])
    obs = dahm.Obstacles([ball], n=80, half_size=m.l_max)
    ax = dahm.plot.draw(m, config, obs, m.forward(config))
    assert is_red(pixel(ax, (0.6, 0.5)))  # the ball, drawn as a shape over its cells
    assert is_blue(pixel(ax, module_centre))  # a module
    assert is_white(pixel(ax, (-0.6, 0.5)))  # nothing
    # A cell that the conservative grid occupies outside the disc is grey.
    idx = np.argwhere(obs.grid.occupancy)
    centres = obs.grid.cell_center(idx)
    far = centres[np.argmax(np.linalg.norm(centres - ball.center, axis=1))]
    assert np.linalg.norm(far - ball.center) > ball.radius + 0.3 * obs.grid.cell_size
    assert is_grey(pixel(ax, far))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["end frame", "target frame"]


def test_grid_only_picture_shows_cells():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    config = np.zeros(20, dtype=np.int64)
    ax = dahm.plot.draw(m, config, grid)
    idx = np.argwhere(grid.occupancy)
    far = idx[np.argmax(np.abs(grid.cell_center(idx)[:, 0]))]  # a wall cell far from the arm
    assert is_grey(pixel(ax, grid.cell_center(far)))


def test_3d_answers_draw_on_3d_axes_and_in_projection(tmp_path):
    plt = mpl.pyplot
    m = dahm.Manipulator.rps(10)
    config = np.zeros(10, dtype=np.int64)  # straight up z
    obs = dahm.Obstacles(
        [dahm.Box([0.2, 0.1, 0.1], np.array([[1, 0, 0, 0], [0, 1, 0, 0.4], [0, 0, 1, 0.3], [0, 0, 0, 1]]))],
        n=32,
        half_size=m.l_max,
    )
    fig = plt.figure()
    ax3 = fig.add_subplot(projection="3d")
    assert dahm.plot.draw(m, config, obs, m.forward(config), ax=ax3) is ax3
    fig.savefig(tmp_path / "3d.png")
    assert len(ax3.collections) >= 10  # the box and one body per module
    # The default figure: the 3D panel and the yz projection.
    ax = dahm.plot.draw(m, config, obs, m.forward(config), title="t")
    assert ax.name == "3d" and len(ax.figure.axes) == 2
    yz = ax.figure.axes[1]
    assert is_red(pixel(yz, (0.4, 0.3)))  # the box, seen along x
    assert is_blue(pixel(yz, (0.0, 0.3)))  # a module
    assert is_white(pixel(yz, (-0.4, 0.3)))


def test_2d_manipulators_refuse_3d_axes():
    plt = mpl.pyplot
    ax = plt.figure().add_subplot(projection="3d")
    with pytest.raises(dahm.DahmError, match="2D axes"):
        dahm.plot.draw(dahm.Manipulator.vgt(3), [0, 0, 0], ax=ax)


def test_plot_draws_the_steps(tmp_path):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 3, seed=21)
    sol = dahm.solve(m, frames[2], grid, seed=2)
    path = tmp_path / "steps.png"
    fig = dahm.plot.draw_steps(m, sol, grid, frames[2], path=path)
    assert path.stat().st_size > 10_000
    assert len(fig.axes) == min(6, sum(s.step in ("inverse-kinematics", "reconfiguration") for s in sol.trace))


def test_dahm_plot_is_a_lazy_attribute():
    code = "import sys, dahm; assert 'matplotlib' not in sys.modules; dahm.plot.draw; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


# ----------------------------------------------------------------- modules that meet each other (issue 16)
def is_pink(c):
    return c[0] > c[1] + 40 and c[2] > c[1] + 20


def self_colliding(m, seed=0, tries=20000):
    rng = np.random.default_rng(seed)
    for _ in range(tries):
        c = rng.integers(0, np.array(m.module_configs))
        if m.self_collisions(c):
            return c
    raise AssertionError("no self-colliding configuration")


def inside_module(m, config, i):
    """A point of a VGT module's body away from its links: from the centre of ABC towards B."""
    g = m.module_frames(config)[i]
    a, b, c, _ = m.modules[i].corners[config[i]] @ g[:-1, :-1].T + g[:-1, -1]
    centre = (a + b + c) / 3
    return centre + 0.4 * (b - centre)


def test_modules_that_meet_each_other_are_pink_with_a_legend_entry():
    m = dahm.Manipulator.vgt(20)
    config = self_colliding(m)
    meeting = {i for pair in m.self_collisions(config) for i in pair}
    ax = dahm.plot.draw(m, config)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [dahm.plot.SELF_LABEL, "end frame"]
    # A module that meets another and one that meets none, far from both (their centres).
    hit = min(meeting)
    free = next(i for i in range(20) if i not in meeting and all(abs(i - k) > 2 for k in meeting))
    assert is_pink(pixel(ax, inside_module(m, config, hit)))
    assert is_blue(pixel(ax, inside_module(m, config, free)))
    # Without a meeting, no entry (the other tests' legends stay the frames').
    straight = np.zeros(20, dtype=np.int64)
    assert [t.get_text() for t in dahm.plot.draw(m, straight).get_legend().get_texts()] == ["end frame"]


def test_3d_modules_that_meet_each_other_are_pink_in_3d_and_in_projection():
    m = dahm.Manipulator.rps(12, legs=((1 / 20, 2 / 20),) * 3)
    config = np.array([4, 7, 2, 3, 3, 3, 1, 3, 3, 2, 6, 7])
    meeting = {i for pair in m.self_collisions(config) for i in pair}
    assert meeting
    ax = dahm.plot.draw(m, config)
    pink = mpl.colors.to_rgba(dahm.plot.SELF_COLOUR)[:3]
    bodies = [c for c in ax.collections if hasattr(c, "get_facecolor") and len(c.get_facecolor())]
    colours = [tuple(np.round(c.get_facecolor()[0][:3], 3)) for c in bodies]
    assert colours.count(tuple(np.round(pink, 3))) == len(meeting)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert dahm.plot.SELF_LABEL in labels
    yz = ax.figure.axes[1]
    assert dahm.plot.SELF_LABEL in [t.get_text() for t in yz.get_legend().get_texts()]


# ----------------------------------------------------------------- workspace maps
@pytest.fixture(scope="module")
def small_map():
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.s_field(n=32, half_size=m.reach)
    return m, grid, dahm.workspace(m, grid, n=48)


def test_a_2d_map_is_a_heat_map_with_reached_but_never_free_cells_grey(small_map):
    m, grid, ws = small_map
    fig = dahm.plot.workspace(ws, title="six modules")
    ax, bar = fig.axes
    assert "log₁₀ share" in bar.get_ylabel()
    assert "six modules" in fig._suptitle.get_text() and "collision-free" in fig._suptitle.get_text()
    c = ws.centers
    densest = np.unravel_index(np.argmax(ws.free), ws.free.shape)
    top = pixel(ax, (c[densest[0]], c[densest[1]]))
    assert top[0] > 200 and top[1] > 180 and top[2] < 120  # viridis' yellow
    unfree = np.argwhere((ws.counts > 0) & (ws.free == 0))
    i, j = unfree[len(unfree) // 2]
    assert is_grey(pixel(ax, (c[i], c[j]))) or min(pixel(ax, (c[i], c[j]))) > 190
    never = np.argwhere(ws.counts == 0)
    i, j = never[0]
    assert is_white(pixel(ax, (c[i], c[j])))
    # "all" shows every configuration: the cell of the most configurations is yellow.
    every = dahm.plot.workspace(ws, which="all").axes[0]
    densest = np.unravel_index(np.argmax(ws.counts), ws.counts.shape)
    top = pixel(every, (c[densest[0]], c[densest[1]]))
    assert top[0] > 200 and top[2] < 120


def test_a_3d_map_is_three_projections(tmp_path):
    ws = dahm.workspace(dahm.Manipulator.rps(4), n=24)
    path = tmp_path / "map.png"
    fig = dahm.plot.workspace(ws, dahm.ObstacleGrid.s_field(dim=3, n=32, half_size=0.3), path=path)
    assert path.stat().st_size > 10_000
    titles = [a.get_title() for a in fig.axes[:3]]
    assert titles == ["xy: summed along z", "xz: summed along y", "yz: summed along x"]
    assert len(fig.axes) == 4  # and one colour bar


def test_map_picture_errors(small_map):
    m, grid, ws = small_map
    plt = mpl.pyplot
    with pytest.raises(dahm.InvalidInputError, match="Workspace"):
        dahm.plot.workspace(grid)
    with pytest.raises(dahm.InvalidInputError, match="which"):
        dahm.plot.workspace(ws, which="some")
    with pytest.raises(dahm.InvalidInputError, match="1 axes"):
        dahm.plot.workspace(ws, axes=plt.subplots(1, 2)[1])
    with pytest.raises(dahm.InvalidInputError, match="3D"):
        dahm.plot.workspace(ws, dahm.ObstacleGrid.s_field(dim=3, n=32))
