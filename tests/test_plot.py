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
