"""Pictures: obstacles (cells and shapes) and modules are drawn where they are
(pixel colours at known places), 3D on real 3D axes, the lazy `dahm.plot`."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import dahm
import dahm._hull

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")
import matplotlib.path  # noqa: E402
import matplotlib.pyplot  # noqa: E402, F401
from mpl_toolkits.mplot3d import proj3d  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    mpl.pyplot.close("all")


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
    assert {"module", "occupied cells", "obstacle shapes", "end frame (solid)", "target frame (dashed)"} <= set(
        labels_of(ax)
    )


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
    assert len(ax3.collections) == 1  # the box and the modules' faces, sorted together
    # The default figure: the 3D panel and the yz projection.
    ax = dahm.plot.draw(m, config, obs, m.forward(config), title="t")
    assert ax.name == "3d" and len(ax.figure.axes) == 2
    yz = ax.figure.axes[1]
    assert is_red(pixel(yz, (0.4, 0.3)))  # the box, seen along x
    assert is_blue(pixel(yz, (0.0, 0.3)))  # a module
    assert is_white(pixel(yz, (0.18, 0.1)))  # between the chain and the box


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
    assert fig.legends and not any(a.get_legend() for a in fig.axes)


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
    assert dahm.plot.SELF_LABEL in labels_of(ax)
    # A module that meets another and one that meets none, far from both (their centres).
    hit = min(meeting)
    free = next(i for i in range(20) if i not in meeting and all(abs(i - k) > 2 for k in meeting))
    assert is_pink(pixel(ax, inside_module(m, config, hit)))
    assert is_blue(pixel(ax, inside_module(m, config, free)))
    # Without a meeting, no entry (the other tests' legends stay the frames').
    straight = np.zeros(20, dtype=np.int64)
    assert dahm.plot.SELF_LABEL not in labels_of(dahm.plot.draw(m, straight))


def test_3d_modules_that_meet_each_other_are_pink_in_3d_and_in_projection():
    m = dahm.Manipulator.rps(12, legs=((1 / 20, 2 / 20),) * 3)
    config = np.array([4, 7, 2, 3, 3, 3, 1, 3, 3, 2, 6, 7])
    meeting = {i for pair in m.self_collisions(config) for i in pair}
    assert meeting
    ax = dahm.plot.draw(m, config)
    pink = np.array(mpl.colors.to_rgb(dahm.plot.SELF_COLOUR))
    (bodies,) = [c for c in ax.collections if len(c.get_facecolor())]
    tints = bodies.get_facecolor()[:, :3] / pink  # shading scales the colour
    pinks = int(np.sum(np.ptp(tints, axis=1) < 1e-6))
    frames = m.module_frames(config)
    faces = [
        len(dahm.plot.geometry._hull_faces(m.modules[i].corners[config[i]] @ frames[i][:3, :3].T + frames[i][:3, 3]))
        for i in meeting
    ]
    assert pinks == sum(faces)
    assert dahm.plot.SELF_LABEL in labels_of(ax)
    yz = ax.figure.axes[1]
    buf, _ = render(yz.figure)
    i = min(meeting)
    ring = dahm._hull.hull2((m.modules[i].corners[config[i]] @ frames[i][:3, :3].T + frames[i][:3, 3])[:, 1:])
    assert share(buf, yz, ring, is_pink) > 0.3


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


def test_draw_save_and_the_strips_check_their_arguments_like_view(tmp_path):
    # Each came from matplotlib (a ValueError, a MemoryError for dpi=10**6), was accepted, or blocked on a FIFO.
    m = dahm.Manipulator.vgt(6)
    config = [1, 2, 3, 4, 5, 6]
    sol = dahm.solve(m, m.forward(config))
    ax = dahm.plot.draw(m, config)
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    cases = [
        (lambda: dahm.plot.draw(m, config, target=np.full((3, 3), np.nan)), "target has non-finite entries"),
        (lambda: dahm.plot.draw(m, config, target=np.diag([2.0, 2.0, 1.0])), "target is not a rigid transform"),
        (lambda: dahm.plot.draw_steps(m, sol, None, np.ones((3, 3))), "target must have last row"),
        (lambda: dahm.plot.draw(m, sol), r"got a dahm.Solution \(pass sol.config, or use draw_steps\)"),
        (lambda: dahm.plot.draw(m, config, legend="no"), "legend must be True or False"),
        (lambda: dahm.plot.draw(m, config, title=5), "title must be a string or None"),
        (lambda: dahm.plot.save(ax, tmp_path / "a.png", dpi=10**6), r"would be \d+x\d+ pixels \(at 1000000 dpi\)"),
        (lambda: dahm.plot.save(ax, tmp_path / "a.png", dpi=0), "dpi must be a positive integer, got 0"),
        (lambda: dahm.plot.save(ax, tmp_path / "a.png", dpi=float("nan")), "dpi must be an integer, got nan"),
        (lambda: dahm.plot.save(ax, fifo), r"is not a regular file \(a FIFO\)"),
        (lambda: dahm.plot.draw_steps(m, sol, None, None, path=fifo), r"is not a regular file \(a FIFO\)"),
        (lambda: dahm.plot.draw_steps(m, sol, None, None, path=os.devnull), r"a character device"),
    ]
    for call, says in cases:
        with pytest.raises(dahm.InvalidInputError, match=says):
            call()
    assert not (tmp_path / "a.png").exists()
    dahm.plot.save(ax, tmp_path / "a.png", dpi=60)
    assert (tmp_path / "a.png").stat().st_size > 1000


def test_more_panels_than_a_strip_holds_are_refused_before_any_is_drawn(tmp_path, monkeypatch):
    # max_panels took any integer below 2**63: 200 panels drew for 88 s and 469 MB (adversarial run 6, F6).
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 2, seed=1)
    sol = dahm.solve(m, frames[0], grid)
    panels = sum(s.step in ("inverse-kinematics", "reconfiguration") for s in sol.trace)
    assert panels > dahm.plot.MAX_PANELS, "the case needs a trace of more panels than the cap"
    plan = dahm.plan(m, configs[0], configs[1], grid)

    def no_drawing(*args, **kwargs):
        raise AssertionError("drew before checking max_panels")

    monkeypatch.setattr(dahm.plot.steps, "_panel", no_drawing)
    monkeypatch.setattr(dahm.plot.plans, "_panel", no_drawing)
    says = r"^max_panels must be at most 24 \(MAX_PANELS: panels side by side in one figure\), got 25"
    with pytest.raises(dahm.InvalidInputError, match=says):
        dahm.plot.draw_steps(m, sol, grid, frames[0], path=tmp_path / "steps.png", max_panels=25)
    with pytest.raises(dahm.InvalidInputError, match=says.replace("25", "1000000000")):
        dahm.plot.draw_plan(m, plan, grid, path=tmp_path / "plan.png", max_panels=10**9)
    assert not (tmp_path / "steps.png").exists() and not (tmp_path / "plan.png").exists()


def test_the_widest_strip_is_saved_within_the_pixel_limits():
    # With at most MAX_PANELS panels a strip needs no pixel check of its own: its 130 dpi picture fits.
    plt = pytest.importorskip("matplotlib.pyplot")
    for m in (dahm.Manipulator.vgt(2), dahm.Manipulator.rps(2)):
        fig, columns = dahm.plot.panels._strip(plt, m, dahm.plot.MAX_PANELS)
        try:
            width, height = fig.get_size_inches() * 130
            assert len(columns) == dahm.plot.MAX_PANELS
            assert max(width, height) <= dahm.plot.MAX_SIDE and width * height <= dahm.plot.MAX_PIXELS
        finally:
            plt.close(fig)


# ----------------------------------------------------------------- pictures that show (issue 20)
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def legend_of(ax):
    """The legend of a picture: the axes' own, else one of its figure's panels, else its figure's."""
    found = [a.get_legend() for a in [ax, *ax.figure.axes] if a.get_legend()]
    return found[0] if found else ax.figure.legends[0]


def labels_of(ax):
    return [t.get_text() for t in legend_of(ax).get_texts()]


def render(fig):
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int), fig.canvas.get_renderer()


def at(buf, xy):
    """The colour of a buffer at display point xy (origin bottom left)."""
    return buf[int(round(buf.shape[0] - xy[1])), int(round(xy[0]))]


def display3(ax, p):
    """The display point of a data point on 3D axes."""
    x, y, _ = proj3d.proj_transform(*p, ax.get_proj())
    return ax.transData.transform((x, y))


def is_orange(c):
    return c[0] > 150 and c[0] > c[1] + 40 and c[1] > c[2] + 30


def is_gold(c):
    return c[0] > 150 and c[1] > 130 and abs(c[0] - c[1]) < 60 and c[2] < c[1] - 80


def is_module(c):
    return is_blue(c) or is_orange(c) or is_gold(c) or is_pink(c)


def overlap(a, b, tol=0.5):
    return a.x0 < b.x1 - tol and b.x0 < a.x1 - tol and a.y0 < b.y1 - tol and b.y0 < a.y1 - tol


def texts(fig):
    """Every text a figure draws: titles, axis labels, the tick labels in view, legends."""
    out = [t for t in (fig._suptitle,) if t is not None and t.get_text()]
    for ax in fig.axes:
        out += [t for t in (ax.title, ax._left_title, ax._right_title) if t.get_text()]
        for axis in (ax.xaxis, ax.yaxis, *((ax.zaxis,) if ax.name == "3d" else ())):
            lo, hi = sorted(axis.get_view_interval())
            span = hi - lo
            out += [axis.label] if axis.label.get_text() else []
            out += [
                t
                for tick, t in zip(axis.get_majorticklocs(), axis.get_ticklabels())
                if t.get_visible() and t.get_text() and lo - 1e-9 * span <= tick <= hi + 1e-9 * span
            ]
        if ax.get_legend():
            out += list(ax.get_legend().get_texts())
    for legend in fig.legends:
        out += list(legend.get_texts())
    return out


def extents(fig):
    """(text, display box) of every text a figure draws. (Reading an axis'
    tick labels moves them back to their 2D places, so they are read first
    and the figure drawn after.)"""
    render(fig)
    found = texts(fig)
    _, r = render(fig)
    return [(t, t.get_window_extent(r)) for t in found], r


def assert_all_in_figure(fig):
    found, r = extents(fig)
    box = fig.bbox
    for t, e in found:
        assert e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1 and e.y0 >= box.y0 - 1 and e.y1 <= box.y1 + 1, t.get_text()
    for legend in [*fig.legends, *(a.get_legend() for a in fig.axes if a.get_legend())]:
        e = legend.get_window_extent(r)
        assert e.x0 >= -1 and e.x1 <= box.x1 + 1 and e.y0 >= -1 and e.y1 <= box.y1 + 1


def tick_labels(fig, axis):
    """The display boxes of an axis' tick labels in view (the figure drawn)."""
    lo, hi = sorted(axis.get_view_interval())
    span = hi - lo
    shown = [
        t
        for tick, t in zip(axis.get_majorticklocs(), axis.get_ticklabels())
        if t.get_visible() and t.get_text() and lo - 1e-9 * span <= tick <= hi + 1e-9 * span
    ]
    _, r = render(fig)
    return [t.get_window_extent(r) for t in shown], r


def share(buf, ax, polygon, test):
    """The share of the pixels inside a polygon (data coordinates of 2D axes) that pass `test`."""
    path = mpl.path.Path(ax.transData.transform(polygon))
    e = path.get_extents()
    xs, ys = np.meshgrid(np.arange(int(e.x0), int(e.x1) + 1), np.arange(int(e.y0), int(e.y1) + 1))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    pts = pts[path.contains_points(pts + 0.5, radius=-1.5)]
    if not len(pts):
        return 0.0
    colours = buf[buf.shape[0] - 1 - pts[:, 1], pts[:, 0]]
    return float(np.mean([test(c) for c in colours]))


def module_ring(m, config, i):
    g = m.module_frames(config)[i]
    return dahm._hull.hull2(m.modules[i].corners[config[i]] @ g[:-1, :-1].T + g[:-1, -1])


def rps_steps():
    """The default `dahm solve --manipulator rps` problem (its --plot picture)."""
    from dahm.cli import field_size

    m = dahm.Manipulator.rps(20)
    n, h = field_size(m)
    grid = dahm.ObstacleGrid.s_field(dim=3, n=n, half_size=h)
    frames, _ = dahm.real_targets(m, grid, 1, 7)
    return m, grid, frames[0], dahm.solve(m, frames[0], grid, seed=7, trace=True)


def vgt_steps():
    """The default `dahm solve` problem (2D)."""
    from dahm.cli import field_size

    m = dahm.Manipulator.vgt(20)
    n, h = field_size(m)
    grid = dahm.ObstacleGrid.s_field(n=n, half_size=h)
    frames, _ = dahm.real_targets(m, grid, 1, 7)
    return m, grid, frames[0], dahm.solve(m, frames[0], grid, seed=7, trace=True)


def block_grid(m, lo, hi, n=40):
    """An empty grid with the cells whose centres lie in the box [lo, hi] occupied."""
    grid = dahm.ObstacleGrid.empty(dim=3, n=n, half_size=m.reach)
    occ = np.zeros((n,) * 3, dtype=bool)
    c = grid.cell_center(np.argwhere(~occ)).reshape(n, n, n, 3)
    occ[np.all((c >= lo) & (c <= hi), axis=-1)] = True
    return dahm.ObstacleGrid(occ, half_size=m.reach)


def test_3d_steps_are_3d_panels_over_projections_on_shared_limits():
    m, grid, target, sol = rps_steps()
    fig = dahm.plot.draw_steps(m, sol, grid, target)
    space = [a for a in fig.axes if a.name == "3d"]
    plane = [a for a in fig.axes if a.name != "3d"]
    assert len(space) == len(plane) >= 3
    assert len({(a.get_xlim(), a.get_ylim(), a.get_zlim()) for a in space}) == 1
    assert len({(a.get_xlim(), a.get_ylim()) for a in plane}) == 1
    assert_all_in_figure(fig)


def test_2d_steps_share_their_limits_including_the_last():
    m, grid, target, sol = vgt_steps()
    fig = dahm.plot.draw_steps(m, sol, grid, target)
    assert len(fig.axes) == 6
    assert len({(a.get_xlim(), a.get_ylim()) for a in fig.axes}) == 1
    assert_all_in_figure(fig)


def test_steps_colour_the_colliding_and_the_escaping_module():
    m, grid, target, sol = vgt_steps()
    fig = dahm.plot.draw_steps(m, sol, grid, target)
    trace = sol.trace
    panels = [k for k, s in enumerate(trace) if s.step in ("inverse-kinematics", "reconfiguration")][:5]
    buf, _ = render(fig)
    checked = 0
    for ax, k in zip(fig.axes, panels):
        config = trace[k].config
        after = trace[k + 1] if k + 1 < len(trace) else None
        before = trace[k - 1] if k else None
        if after is not None and after.step == "first-collision" and after.m_col is not None:
            assert f"collides at {after.m_col + 1}" in ax.get_title()
            assert share(buf, ax, module_ring(m, config, after.m_col), is_orange) > 0.3
            checked += 1
        if before is not None and before.step == "escaping":
            assert f"escaped at {before.m_pos + 1}" in ax.get_title()
            assert share(buf, ax, module_ring(m, config, before.m_pos), is_gold) > 0.3
            checked += 1
    assert checked >= 6
    assert {dahm.plot.COLLIDE_LABEL, dahm.plot.ESCAPE_LABEL} <= set(t.get_text() for t in fig.legends[0].get_texts())
    last = fig.axes[-1]
    assert "collision-free" in last.get_title()


def test_draw_colours_the_first_colliding_module():
    m, grid, target, sol = vgt_steps()
    config = sol.trace[0].config  # inverse kinematics: collides
    hit = grid.first_collision(m, config)
    assert hit is not None
    ax = dahm.plot.draw(m, config, grid, target)
    buf, _ = render(ax.figure)
    assert share(buf, ax, module_ring(m, config, hit), is_orange) > 0.3
    assert dahm.plot.COLLIDE_LABEL in labels_of(ax)
    ax = dahm.plot.draw(m, config, grid, target, colliding=None)
    buf, _ = render(ax.figure)
    assert share(buf, ax, module_ring(m, config, hit), is_orange) == 0
    assert dahm.plot.COLLIDE_LABEL not in labels_of(ax)
    with pytest.raises(dahm.InvalidInputError, match="colliding"):
        dahm.plot.draw(m, config, grid, colliding=20)
    with pytest.raises(dahm.InvalidInputError, match="escaping"):
        dahm.plot.draw(m, config, grid, escaping=-1)


def test_the_legend_names_each_axis_colour_the_frames_and_the_base():
    m, grid, target, sol = vgt_steps()
    ax = dahm.plot.draw(m, sol.config, grid, target)
    legend = legend_of(ax)
    colours = {t.get_text(): h for t, h in zip(legend.get_texts(), legend.legend_handles)}
    to_rgb = mpl.colors.to_rgb
    assert to_rgb(colours["x axis"].get_color()) == to_rgb("tab:red")
    assert to_rgb(colours["y axis"].get_color()) == to_rgb("tab:green")
    assert "z axis" not in colours  # 2D
    assert {"base", "end frame (solid)", "target frame (dashed)", "occupied cells", "module"} <= set(colours)
    m3, grid3, target3, sol3 = rps_steps()
    labels = labels_of(dahm.plot.draw(m3, sol3.config, grid3, target3))
    assert {"x axis", "y axis", "z axis"} <= set(labels)


def test_the_base_is_marked():
    m = dahm.Manipulator.vgt(20)
    config = np.full(20, 3, dtype=np.int64)
    ax = dahm.plot.draw(m, config)
    assert max(pixel(ax, (0.0, 0.0))) < 60  # the black triangle over the first module
    bases = [line for line in ax.lines if line.get_marker() == "^"]
    assert len(bases) == 1 and list(bases[0].get_xdata()) == [0] and list(bases[0].get_ydata()) == [0]


def test_the_floor_plan_shows_the_rooms_outer_walls():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.from_image(EXAMPLES / "floor_plan.png", half_size=m.l_max)
    ax = dahm.plot.draw(m, np.zeros(20, dtype=np.int64), grid)
    idx = np.argwhere(grid.occupancy)
    lo = idx.min(axis=0) * grid.cell_size - grid.half_size
    hi = (idx.max(axis=0) + 1) * grid.cell_size - grid.half_size
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= lo[0] and x1 >= hi[0] and y0 <= lo[1] and y1 >= hi[1]
    for k in (0, 1):  # the outermost wall cells on each side are drawn grey
        for cell in (idx[np.argmin(idx[:, k])], idx[np.argmax(idx[:, k])]):
            assert is_grey(pixel(ax, grid.cell_center(cell)))


def test_the_floor_plan_example_draws(tmp_path):
    out = tmp_path / "floor.png"
    r = subprocess.run([sys.executable, str(EXAMPLES / "floor_plan.py"), str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000


def test_labels_and_legends_stay_in_the_figure():
    scene = dahm.load_scene(EXAMPLES / "boxes_and_balls_2d.toml")
    sol = scene.solve()
    ax = dahm.plot.draw(scene.manipulator, sol.config, scene.obstacles, scene.target, title="boxes and balls")
    assert_all_in_figure(ax.figure)
    mesh = dahm.load_scene(EXAMPLES / "mesh_3d.toml")
    ax = dahm.plot.draw(mesh.manipulator, mesh.solve().config, mesh.obstacles, mesh.target, title="mesh")
    assert_all_in_figure(ax.figure)


def test_a_legend_of_a_new_figure_is_outside_the_axes():
    m, grid, target, sol = vgt_steps()
    m3, grid3, target3, sol3 = rps_steps()
    for ax in (dahm.plot.draw(m, sol.config, grid, target), dahm.plot.draw(m3, sol3.config, grid3, target3)):
        fig = ax.figure
        _, r = render(fig)
        legend = legend_of(ax).get_window_extent(r)
        assert not any(overlap(legend, a.get_window_extent(r)) for a in fig.axes)


def cell_boxes(ax, grid, r):
    """The display boxes of a 2D grid's occupied cells."""
    idx = np.argwhere(grid.occupancy)
    lo = idx * grid.cell_size - grid.half_size
    a = ax.transData.transform(lo)
    b = ax.transData.transform(lo + grid.cell_size)
    return np.minimum(a, b), np.maximum(a, b)


def obstacle_boxes(ax, obstacles, r):
    """The display boxes of the cells and shapes drawn on 2D axes."""
    grid = obstacles.grid if isinstance(obstacles, dahm.Obstacles) else obstacles
    lo, hi = cell_boxes(ax, grid, r)
    boxes = [mpl.transforms.Bbox([a, b]) for a, b in zip(lo, hi)]
    return boxes + [p.get_window_extent(r) for p in ax.patches] + [c.get_window_extent(r) for c in ax.collections]


def test_a_legend_on_given_axes_keeps_off_the_obstacles():
    # `dahm solve`'s problem: the upper right corner, where the legend used to be, holds the top wall;
    # the figure has room beside the axes.
    m, grid, target, sol = vgt_steps()
    fig = mpl.pyplot.figure(figsize=(7, 5))
    ax = fig.add_axes((0.08, 0.1, 0.6, 0.84))
    dahm.plot.draw(m, sol.trace[0].config, grid, target, ax=ax)
    _, r = render(fig)
    e = ax.get_legend().get_window_extent(r)
    assert not any(overlap(e, b) for b in obstacle_boxes(ax, grid, r))
    assert_all_in_figure(fig)
    # No room beside: the emptiest corner (here the lower right: a capsule lies in the upper right).
    scene = dahm.load_scene(EXAMPLES / "boxes_and_balls_2d.toml")
    fig, ax = mpl.pyplot.subplots(figsize=(5, 5))
    dahm.plot.draw(scene.manipulator, scene.solve().config, scene.obstacles, scene.target, ax=ax)
    _, r = render(fig)
    e = ax.get_legend().get_window_extent(r)
    assert e.x0 > ax.bbox.x0 and e.x1 < ax.bbox.x1  # inside
    assert not any(overlap(e, b) for b in obstacle_boxes(ax, scene.obstacles, r))


def test_3d_cells_are_solid_shaded_voxels():
    m = dahm.Manipulator.rps(12)
    config = np.zeros(12, dtype=np.int64)  # straight up z
    top = m.forward(config)[2, 3]
    grid = block_grid(m, [0.1, -0.06, 0.1 * top], [0.2, 0.06, 0.6 * top], n=48)
    fig = mpl.pyplot.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    dahm.plot.draw(m, config, grid, legend=False, ax=ax)
    buf, _ = render(fig)
    c = at(buf, display3(ax, (0.15, 0.0, 0.35 * top)))  # inside the block: its near face, solid grey
    assert is_grey(c) and c[0] < 200
    faces = [col for col in ax.collections if len(col.get_facecolor())]
    alphas = np.concatenate([col.get_facecolor()[:, 3] for col in faces])
    assert set(np.round(alphas, 6)) <= {0.0, 1.0}  # opaque faces (and cut-away outlines)
    # Merged faces: far fewer polygons than the block's cells.
    colours = np.concatenate([col.get_facecolor() for col in faces])
    greys = int(np.sum((colours[:, 3] == 1) & (np.ptp(colours[:, :3], axis=1) < 1e-9)))
    assert 3 <= greys < int(grid.occupancy.sum()) / 3


def test_3d_obstacles_stay_inside_the_axes():
    # A floor across the whole grid, far wider than the chain.
    m = dahm.Manipulator.rps(6)
    config = np.zeros(6, dtype=np.int64)
    h = m.reach
    grid = block_grid(m, [-h, -h, -0.2], [h, h, -0.05])
    fig = mpl.pyplot.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    dahm.plot.draw(m, config, grid, legend=False, ax=ax)
    ax.set_axis_off()
    buf, _ = render(fig)
    corners = np.array(list(itertools.product(ax.get_xlim(), ax.get_ylim(), ax.get_zlim())))
    hull = mpl.path.Path(dahm._hull.hull2(np.array([display3(ax, p) for p in corners])))
    ys, xs = np.nonzero(buf.min(axis=-1) < 240)
    ink = np.stack([xs, buf.shape[0] - ys], axis=1)
    assert len(ink) > 1000
    assert hull.contains_points(ink, radius=3).all()  # (radius: the polygons' antialiased edges)


def test_3d_cut_away_shows_every_module_inside_a_closed_room():
    # The 3D S-field is a tube of walls around the chain: every view passes through a wall.
    m, grid, target, sol = rps_steps()
    fig = mpl.pyplot.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    dahm.plot.draw(m, sol.config, grid, target, ax=ax, legend=False)
    buf, _ = render(fig)
    frames = m.module_frames(sol.config)
    seen = 0
    for i, (mod, j) in enumerate(zip(m.modules, sol.config)):
        corners = mod.corners[j] @ frames[i][:3, :3].T + frames[i][:3, 3]
        seen += is_module(at(buf, display3(ax, corners.mean(axis=0))))
    assert seen >= 0.8 * m.n_modules


def red_faces(ax):
    """(paths, face colours, edge colours) of the shaded shape faces of a 3D panel."""
    red = np.array(mpl.colors.to_rgb(dahm.plot.SHAPE_COLOUR))
    (col,) = [c for c in ax.collections if len(c.get_facecolor())]
    faces, edges = col.get_facecolor(), col.get_edgecolor()
    tinted = (faces[:, 3] > 0) & (np.ptp(faces[:, :3] / red, axis=1) < 1e-6)
    paths = col.get_paths()
    return [paths[i] for i in np.flatnonzero(tinted)], faces[tinted], edges[tinted]


def test_3d_shapes_are_shaded_faces_without_diagonals():
    m = dahm.Manipulator.rps(6)
    config = np.zeros(6, dtype=np.int64)
    box = dahm.Box([0.1, 0.1, 0.1], np.array([[1, 0, 0, 0.35], [0, 1, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1.0]]))
    obs = dahm.Obstacles([box], n=32, half_size=m.reach)
    fig = mpl.pyplot.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    dahm.plot.draw(m, config, obs, legend=False, ax=ax)
    render(fig)
    paths, faces, edges = red_faces(ax)
    assert len(paths) >= 3
    # A box's faces are quadrilaterals (tiles of them), with no line across a face:
    # the tiles' edges are their faces' colour.
    assert all(len(np.unique(np.round(p.vertices, 6), axis=0)) == 4 for p in paths)
    assert np.allclose(faces, edges)
    assert len({tuple(np.round(f, 4)) for f in faces}) >= 2  # shaded: faces turned differently differ
    # A mesh (the example's bracket): its triangles without their edges.
    scene = dahm.load_scene(EXAMPLES / "mesh_3d.toml")
    fig = mpl.pyplot.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    dahm.plot.draw(scene.manipulator, scene.solve().config, scene.obstacles, scene.target, legend=False, ax=ax)
    render(fig)
    paths, faces, edges = red_faces(ax)
    assert len(paths) > 12 and np.allclose(faces, edges)


def test_3d_a_chain_in_front_of_a_large_plate_is_drawn_in_front():
    # The mesh example's box is a plate larger than the chain, behind it in the chosen view:
    # sorting whole faces by their centres drew the plate over the chain.
    scene = dahm.load_scene(EXAMPLES / "mesh_3d.toml")
    m, config = scene.manipulator, scene.solve().config
    ax = dahm.plot.draw(m, config, scene.obstacles, scene.target)
    buf, _ = render(ax.figure)
    frames = m.module_frames(config)
    seen = 0
    for i, (mod, j) in enumerate(zip(m.modules, config)):
        corners = mod.corners[j] @ frames[i][:3, :3].T + frames[i][:3, 3]
        seen += is_module(at(buf, display3(ax, corners.mean(axis=0))))
    assert seen >= 0.9 * m.n_modules


def test_3d_balls_capsules_and_hulls_are_drawn_quickly_as_solids():
    m = dahm.Manipulator.rps(12)
    config = np.zeros(12, dtype=np.int64)
    hull_pose = np.eye(4)
    hull_pose[:3, 3] = (0.0, 0.25, 0.4)
    shapes = [
        dahm.Ball(0.08, [0.2, 0.0, 0.3]),
        dahm.Capsule([-0.2, -0.2, 0.1], [-0.2, 0.2, 0.5], 0.05),
        dahm.ConvexHull(np.random.default_rng(0).normal(size=(200, 3)) * 0.06, hull_pose),
    ]
    obs = dahm.Obstacles(shapes, n=48, half_size=m.reach)
    fig = mpl.pyplot.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    start = time.perf_counter()
    dahm.plot.draw(m, config, obs, legend=False, ax=ax)
    buf, _ = render(fig)
    assert time.perf_counter() - start < 10
    for centre in ((0.2, 0.0, 0.3), (-0.2, -0.2, 0.1), (-0.2, 0.2, 0.5)):  # the ball, the capsule's ends
        assert is_red(at(buf, display3(ax, centre)))


def test_convex_shapes_are_drawn_as_the_cores_triangles_merged_into_faces():
    # The core's drawing of a hull of a cube's corners and points inside it: 12 triangles, 6 square faces.
    rng = np.random.default_rng(3)
    cube = np.array(list(itertools.product((-0.1, 0.1), repeat=3)))
    hull = dahm.ConvexHull(np.concatenate([cube, rng.uniform(-0.09, 0.09, size=(30, 3))]))
    ball = dahm.Ball(0.1, [0.3, 0.0, 0.0])
    (vertices, triangles), (bv, bt) = dahm.Obstacles([hull, ball], n=16, half_size=1.0)._core.drawings()
    faces = dahm.plot.geometry._faces(vertices, triangles)
    assert len(triangles) == 12 and len(faces) == 6 and all(len(f) == 4 for f in faces)
    for f in faces:  # corners in order around the face: its polygon has the face's area
        p = vertices[f]
        area = 0.5 * np.linalg.norm(np.sum(np.cross(p, np.roll(p, -1, axis=0)), axis=0))
        assert area == pytest.approx(0.04)
    # A ball's quadrilaterals are two coplanar triangles each: merged, triangles only at the poles.
    faces = dahm.plot.geometry._faces(bv, bt)
    assert len(bt) / 2 < len(faces) < len(bt)
    assert {len(f) for f in faces} == {3, 4}


def test_3d_ticks_do_not_overlap_and_labels_sit_off_them():
    m, grid, target, sol = rps_steps()
    for fig in (dahm.plot.draw(m, sol.config, grid, target).figure, dahm.plot.draw_steps(m, sol, grid, target)):
        for ax in (a for a in fig.axes if a.name == "3d"):
            for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
                boxes, r = tick_labels(fig, axis)
                assert 2 <= len(boxes) <= 5
                assert not any(overlap(a, b) for a, b in itertools.combinations(boxes, 2))
                label = axis.label.get_window_extent(r)
                assert not any(overlap(label, b) for b in boxes), axis.label.get_text()
        # and no text of one panel runs into another's
        found, _ = extents(fig)
        owned = [(t.axes, e) for t, e in found if t.axes is not None]
        for (a, ea), (b, eb) in itertools.combinations(owned, 2):
            assert a is b or not overlap(ea, eb)


def test_pictures_are_deterministic():
    m, grid, target, sol = rps_steps()
    one = render(dahm.plot.draw(m, sol.config, grid, target).figure)[0]
    two = render(dahm.plot.draw(m, sol.config, grid, target).figure)[0]
    assert np.array_equal(one, two)


def test_draw_plan_shares_limits_and_draws_3d(tmp_path):
    scene = dahm.load_scene(EXAMPLES / "plan_3d.toml")
    done = scene.run_plan()
    fig = dahm.plot.draw_plan(scene.manipulator, done, scene.obstacles, scene.target, path=tmp_path / "p.png")
    space = [a for a in fig.axes if a.name == "3d"]
    assert len(space) >= 2 and len(space) == len(fig.axes) // 2
    assert len({(a.get_xlim(), a.get_ylim(), a.get_zlim()) for a in space}) == 1
    assert (tmp_path / "p.png").stat().st_size > 10_000
    assert_all_in_figure(fig)


@pytest.mark.parametrize("dim", [2, 3])
def test_a_single_panel_strip_keeps_its_labels_and_legend_in_the_figure(dim):
    m, grid, target, sol = vgt_steps() if dim == 2 else rps_steps()
    for obstacles in (None, grid):
        fig = dahm.plot.draw_steps(m, sol, obstacles, target, max_panels=1)
        assert len(fig.axes) == (1 if dim == 2 else 2)
        assert "collision-free" in fig.axes[0].get_title()  # the answer
        assert_all_in_figure(fig)


def sphere_mesh(radius, centre, k=70):
    """A closed triangle mesh of a sphere, about 4·k² triangles."""
    th, ph = np.meshgrid(np.linspace(0, np.pi, k), np.linspace(0, 2 * np.pi, 2 * k, endpoint=False), indexing="ij")
    v = radius * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    tris = []
    for i in range(k - 1):
        for j in range(2 * k):
            a, b = i * 2 * k + j, i * 2 * k + (j + 1) % (2 * k)
            c, d = a + 2 * k, b + 2 * k
            tris += [(a, c, b), (b, c, d)]
    v, inv = np.unique(np.round(v, 9), axis=0, return_inverse=True)
    tris = inv.ravel()[np.array(tris)]
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])]
    pose = np.eye(4)
    pose[:3, 3] = centre
    return dahm.Mesh(v, tris, pose)


def test_3d_a_fine_mesh_draws_in_seconds(recwarn):
    m = dahm.Manipulator.rps(12)
    config = np.zeros(12, dtype=np.int64)
    mesh = sphere_mesh(0.15, (0.2, 0.0, 0.35))
    assert len(mesh.triangles) > 15_000
    obs = dahm.Obstacles([mesh], n=48, half_size=m.reach)
    start = time.perf_counter()
    ax = dahm.plot.draw(m, config, obs, m.forward(config))
    buf, _ = render(ax.figure)
    assert time.perf_counter() - start < 30
    assert is_red(at(buf, display3(ax, (0.2, 0.0, 0.35))))
    numeric = [str(w.message) for w in recwarn if issubclass(w.category, RuntimeWarning)]
    assert not numeric, numeric


def test_3d_no_uninitialised_memory_is_projected(monkeypatch):
    # matplotlib pads a ragged list of polygons into np.empty and projects the
    # padding too: whatever the memory held made np.dot warn of an overflow
    # now and then. Here every np.empty holds huge values, so a projected
    # padding warns on every draw; the picture hands matplotlib no padding to make.
    real_empty = np.empty

    def garbage(shape, dtype=float, order="C", **kw):
        out = real_empty(shape, dtype, order, **kw)
        if out.dtype.kind == "f":
            out.fill(1e308)
        return out

    monkeypatch.setattr(np, "empty", garbage)
    m = dahm.Manipulator.rps(6)
    config = np.zeros(6, dtype=np.int64)
    box = dahm.Box([0.1, 0.1, 0.1], np.array([[1, 0, 0, 0.3], [0, 1, 0, 0], [0, 0, 1, 0.3], [0, 0, 0, 1.0]]))
    # A sphere's triangles and a box's quads: polygons of two sizes in one collection.
    obs = dahm.Obstacles([box, sphere_mesh(0.1, (-0.3, 0.0, 0.3), k=12)], n=16, half_size=m.reach)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        ax = dahm.plot.draw(m, config, obs, m.forward(config))
        render(ax.figure)
