"""The viewer (`dahm.view`): the figure holds what it should — traces, frames,
hover text, the colours of modules that collide, meet each other, collide
first or escape, switching modules moving through their transitions — for
2D and 3D, configurations, solutions with a trace, plans, tracks and
workspace maps; pages are self-contained; bad input is a clear error. The
same pages in a real browser: tests/test_view_browser.py."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import dahm
from conftest import manipulator
from dahm.viewer import COLOURS, LABELS

go = pytest.importorskip("plotly.graph_objects")


# ----------------------------------------------------------------- objects with a plan's and a track's interface
@dataclass(frozen=True)
class FakePlan:
    """What the viewer reads of a plan (issue 17's `dahm.Plan`)."""

    configs: np.ndarray
    switches: tuple
    status: str = "ok"
    collision_free: bool = True


@dataclass(frozen=True)
class FakeTrack:
    """What the viewer reads of a track."""

    configs: np.ndarray
    targets: np.ndarray
    errors: np.ndarray
    plans: tuple


def make_plan(start, goal, together: int = 1) -> FakePlan:
    """The differing modules switched from the tip down, `together` at a time."""
    cfg = np.array(start, dtype=np.int64)
    configs, switches = [cfg.copy()], []
    diff = [i for i in range(len(cfg)) if cfg[i] != goal[i]][::-1]
    for k in range(0, len(diff), together):
        step = []
        for i in sorted(diff[k : k + together]):
            step.append((i, int(cfg[i]), int(goal[i])))
            cfg[i] = goal[i]
        configs.append(cfg.copy())
        switches.append(tuple(step))
    return FakePlan(np.array(configs), tuple(switches))


def make_track(m, configs) -> FakeTrack:
    plans = tuple(make_plan(a, b) for a, b in zip(configs[:-1], configs[1:]))
    reached = np.array([p.configs[-1] for p in plans])
    targets = np.array([m.forward(c) for c in reached])
    return FakeTrack(reached, targets, np.zeros(len(plans)), plans)


# ----------------------------------------------------------------- reading a figure
def modules_in(trace) -> set[int]:
    """The modules a role trace draws (named by its hover text)."""
    text = trace.hovertext
    if text is None:
        return set()
    return {int(t.split("</b>")[0].split()[-1]) for t in np.atleast_1d(text) if t}


def role_traces(traces, role):
    return [t for t in traces if t.name == LABELS[role]]


def role_modules(traces, role) -> set[int]:
    return set().union(*(modules_in(t) for t in role_traces(traces, role)))


def frame_traces(fig, k):
    """Frame k's traces: the figure's, with the frame's replacements."""
    data = list(fig.data)
    for i, t in zip(fig.frames[k].traces, fig.frames[k].data):
        data[i] = t
    return data


def colour_of(trace) -> str:
    return trace.color if trace.type == "mesh3d" else trace.line.color


def grid_hits(m, config, grid) -> set[int]:
    """The modules whose module area covers an occupied cell (docs/algorithm.md §4.2), written out here."""
    occ, n, delta = grid.occupancy, grid.n, 2 * grid.half_size / grid.n
    frames = m.module_frames(config)
    out = set()
    for i, (mod, j) in enumerate(zip(m.modules, config)):
        g = frames[i]
        d = m.dim
        c = g[:d, :d] @ mod.centers[j] + g[:d, d]
        r = mod.radii[j]
        lo = [max(0, math.ceil((c[k] - r) / delta) + n // 2 - 1) for k in range(d)]
        hi = [min(n - 1, math.ceil((c[k] + r) / delta) + n // 2 - 1) for k in range(d)]
        if all(a <= b for a, b in zip(lo, hi)) and occ[tuple(slice(a, b + 1) for a, b in zip(lo, hi))].any():
            out.add(i)
    return out


def validated(fig):
    """The figure rebuilt by plotly with every property (frames too) validated."""
    return go.Figure(fig.to_dict())


# ----------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def vgt():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 3, seed=7)
    sol = dahm.solve(m, frames[0], grid, seed=7)
    return m, grid, frames, configs, sol


@pytest.fixture(scope="module")
def rps():
    m = dahm.Manipulator.rps(10)
    grid = dahm.ObstacleGrid.s_field(dim=3, n=32, half_size=m.reach)
    frames, configs = dahm.real_targets(m, grid, 3, seed=3)
    sol = dahm.solve(m, frames[0], grid, seed=3)
    return m, grid, frames, configs, sol


def colliding_config(m, grid, seed=0):
    """A configuration whose modules meet the grid, found by its hits (more than one)."""
    rng = np.random.default_rng(seed)
    for _ in range(2000):
        c = rng.integers(0, np.array(m.module_configs))
        if len(grid_hits(m, c, grid)) >= 2:
            return c
    raise AssertionError("no colliding configuration found")


def self_colliding_config(m, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(20000):
        c = rng.integers(0, np.array(m.module_configs))
        if m.self_collisions(c):
            return c
    raise AssertionError("no self-colliding configuration found")


# ----------------------------------------------------------------- one configuration
def test_a_2d_configuration_draws_cells_base_modules_and_the_end_frame(vgt):
    m, grid, frames, configs, _ = vgt
    fig = dahm.view(m, configs[0], grid, target=frames[0])
    assert isinstance(fig, go.Figure) and not fig.frames
    names = [t.name for t in fig.data]
    assert names[:2] == ["obstacle cells (grid)", "base"]
    assert names.count("x axis") == 2 and names.count("y axis") == 2  # end and target frames
    groups = {t.legendgroup: t.legendgrouptitle.text for t in fig.data if t.name in ("x axis", "y axis")}
    assert groups == {"end": "end frame", "target": "target frame (dashed)"}
    target_x = next(t for t in fig.data if t.legendgroup == "target" and t.name == "x axis")
    assert target_x.line.dash == "dash" and target_x.line.color == dahm.viewer.style.AXIS_COLOURS[0]
    # A real target's configuration is collision-free: every module is drawn as a free module.
    (mods,) = role_traces(fig.data, "free")
    assert modules_in(mods) == set(range(20)) and mods.line.color == COLOURS["free"]
    assert mods.fill == "toself"  # the body lightly filled under the links
    # The cells are the core's merged rectangles: 4 corners and the first again per rectangle.
    cells = fig.data[0]
    quads = grid._core.surface()
    assert len(cells.x) == 6 * len(quads) - 1
    # Equal scales on fixed ranges that hold the cells and the chain.
    assert fig.layout.yaxis.scaleanchor == "x" and fig.layout.yaxis.scaleratio == 1
    lo, hi = fig.layout.xaxis.range
    assert lo <= quads[..., 0].min() and hi >= quads[..., 0].max()
    validated(fig)


def test_the_vgt_truss_is_its_links_through_a_b_c_d_a_c(vgt):
    m, _, _, configs, _ = vgt
    fig = dahm.view(m, configs[0])
    (mods,) = role_traces(fig.data, "free")
    g = m.module_frames(configs[0])[4]
    corners = m.modules[4].corners[configs[0][4]] @ g[:2, :2].T + g[:2, 2]
    path = np.stack([mods.x, mods.y], axis=1)[4 * 7 : 4 * 7 + 6]  # 6 points and a gap per module
    np.testing.assert_allclose(path, corners[[0, 1, 2, 3, 0, 2]], atol=1e-6)


def test_hover_names_the_module_its_state_and_what_it_meets(vgt):
    m, grid, _, _, _ = vgt
    config = colliding_config(m, grid)
    hits = grid_hits(m, config, grid)
    fig = dahm.view(m, config, grid)
    texts = {}
    for t in fig.data:
        if t.name in LABELS.values():
            for s in t.hovertext:
                if s:
                    texts[int(s.split("</b>")[0].split()[-1])] = s
    assert sorted(texts) == list(range(20))
    for i, s in texts.items():
        assert f"<b>module {i}</b>" in s and f"state {config[i]}" in s
        assert ("collides: an obstacle (grid test)" in s) == (i in hits), s
        if i not in hits and not any(i in p for p in m.self_collisions(config)):
            assert "collides: no" in s


def test_colliding_modules_are_all_marked_as_the_grid_test_finds_them(vgt):
    m, grid, _, _, _ = vgt
    for seed in range(3):
        config = colliding_config(m, grid, seed)
        fig = dahm.view(m, config, grid, self_collision=False)
        assert role_modules(fig.data, "obstacle") == grid_hits(m, config, grid)
        (t,) = role_traces(fig.data, "obstacle")
        assert colour_of(t) == COLOURS["obstacle"]
        first = dahm.first_collision(m, config, grid, self_collision=False)
        assert first.module == min(grid_hits(m, config, grid))


def test_modules_that_meet_each_other_have_their_own_colour(vgt):
    m = vgt[0]
    config = self_colliding_config(m)
    pairs = m.self_collisions(config)
    fig = dahm.view(m, config)
    assert role_modules(fig.data, "self") == {i for p in pairs for i in p}
    (t,) = role_traces(fig.data, "self")
    assert colour_of(t) == COLOURS["self"]
    k, i = pairs[0]
    text = next(s for s in t.hovertext if s.startswith(f"<b>module {i}</b>"))
    assert str(k) in re.findall(r"\d+", text.split("collides:")[1])
    # Not asked for: no pink.
    assert not role_traces(dahm.view(m, config, self_collision=False).data, "self")


def test_self_collisions_are_the_pairs_that_meet():
    m = dahm.Manipulator.rps(12, legs=((1 / 20, 2 / 20),) * 3)
    config = np.array([4, 7, 2, 3, 3, 3, 1, 3, 3, 2, 6, 7])
    pairs = m.self_collisions(config)
    assert pairs == sorted(pairs) and all(i - k >= m.self_gap for k, i in pairs)
    contact = dahm.first_collision(m, config)
    assert contact.other is not None and (contact.other, contact.module) in pairs
    assert dahm.Manipulator(m.modules, self_gap=12).self_collisions(config) == []
    with pytest.raises(dahm.InvalidInputError, match="config"):
        m.self_collisions(config[:3])
    # In 3D the meeting modules are pink too.
    fig = dahm.view(m, config)
    assert role_modules(fig.data, "self") == {i for p in pairs for i in p}
    assert {colour_of(t) for t in role_traces(fig.data, "self")} == {COLOURS["self"]}


def test_a_3d_configuration_draws_plates_legs_shapes_and_equal_scales(rps):
    m = rps[0]
    config = np.zeros(m.n_modules, dtype=np.int64)  # straight up z
    box = dahm.Box([0.1, 0.1, 0.1], np.array([[1, 0, 0, 0.3], [0, 1, 0, 0.0], [0, 0, 1, 0.2], [0, 0, 0, 1.0]]))
    obs = dahm.Obstacles([box, dahm.Ball(0.08, [-0.3, 0.1, 0.4])], n=32, half_size=m.reach)
    fig = dahm.view(m, config, obs, collision="exact")
    kinds = {t.name: t.type for t in fig.data}
    assert kinds["obstacle cells (grid)"] == "mesh3d" and kinds["obstacle shapes"] == "mesh3d"
    cells = next(t for t in fig.data if t.name == "obstacle cells (grid)")
    assert cells.visible == "legendonly"  # with shapes, the conservative cells are one click away
    shapes = next(t for t in fig.data if t.name == "obstacle shapes")
    drawings = obs._core.drawings()
    assert len(shapes.i) == sum(len(t) for _, t in drawings)
    mesh, legs = role_traces(fig.data, "free")
    assert mesh.type == "mesh3d" and legs.type == "scatter3d"
    assert len(mesh.i) == 2 * m.n_modules  # two plates per module
    assert len(mesh.x) == 6 * m.n_modules
    # 3 axes per frame, no target given: just the end frame's.
    assert [t.name for t in fig.data if t.legendgroup == "end"] == ["x axis", "y axis", "z axis"]
    scene = fig.layout.scene
    spans = [scene[a].range[1] - scene[a].range[0] for a in ("xaxis", "yaxis", "zaxis")]
    ratios = [scene.aspectratio[a] for a in "xyz"]
    assert scene.aspectmode == "manual"
    np.testing.assert_allclose(np.array(ratios) / np.array(spans), ratios[0] / spans[0])  # equal scales
    validated(fig)


def test_exact_collision_marks_what_meets_a_shape(rps):
    m = rps[0]
    config = np.zeros(m.n_modules, dtype=np.int64)
    box = dahm.Box([0.1, 0.1, 0.05], np.array([[1, 0, 0, 0.0], [0, 1, 0, 0.0], [0, 0, 1, 0.3], [0, 0, 0, 1.0]]))
    obs = dahm.Obstacles([box], n=32, half_size=m.reach)
    first = obs.first_collision(m, config, collision="exact")
    fig = dahm.view(m, config, obs, collision="exact")
    hit = role_modules(fig.data, "obstacle")
    assert first is not None and min(hit) == first
    (mesh, _) = role_traces(fig.data, "obstacle")
    assert all("exact test" in s for s in mesh.hovertext)
    # The grid test is conservative: it marks at least these.
    assert hit <= role_modules(dahm.view(m, config, obs).data, "obstacle")


def test_table_modules_are_drawn_as_the_hull_of_their_corners():
    for name in ("vgt-table", "rps-table"):
        m = manipulator(name).rust
        config = np.zeros(m.n_modules, dtype=np.int64)
        fig = dahm.view(m, config)
        traces = role_traces(fig.data, "free")
        assert modules_in(traces[0]) == set(range(m.n_modules))
        validated(fig)


# ----------------------------------------------------------------- a solution and its loop
def test_a_solution_with_a_trace_steps_through_the_loop(vgt):
    m, grid, frames, _, sol = vgt
    fig = dahm.view(m, sol, grid)
    trace = sol.trace
    assert len(fig.frames) == len(trace) > 4
    assert fig.layout.sliders[0].active == len(trace) - 1  # shown on the answer
    assert len(fig.layout.sliders[0].steps) == len(trace)
    buttons = [b.label for b in fig.layout.updatemenus[0].buttons]
    assert buttons == ["▶ play", "pause", "from the start"]
    errors = dahm.evaluate(m, sol.target, np.array([s.config for s in trace])).distance
    for k, step in enumerate(trace):
        title = fig.frames[k].layout.title.text
        assert f"step {k + 1}/{len(trace)}: {step.step}" in title and f"error {errors[k]:.4f}" in title
        data = frame_traces(fig, k)
        if step.step in ("first-collision", "escaping", "reconfiguration") and step.m_col is not None:
            assert role_modules(data, "first-collision") == {step.m_col}
            assert colour_of(role_traces(data, "first-collision")[0]) == COLOURS["first-collision"]
        else:
            assert not role_modules(data, "first-collision")
        if step.step == "escaping":
            assert role_modules(data, "escaping") == {step.m_pos}
            assert colour_of(role_traces(data, "escaping")[0]) == COLOURS["escaping"]
        else:
            assert not role_modules(data, "escaping")
        # Every module once, in some role.
        shown = [modules_in(t) for t in data if t.name in LABELS.values()]
        assert sorted(i for s in shown for i in s) == list(range(20))
    assert f"error {sol.error:.4f}" in fig.layout.title.text and "status ok" in fig.layout.title.text
    # The frames replace the modules and the end frame only: the cells are drawn once.
    assert fig.frames[0].traces[0] > 1 and all(not t.name.startswith("obstacle") for t in fig.frames[0].data)
    validated(fig)


def test_a_solution_without_a_trace_is_its_answer(vgt):
    m, grid, frames, _, _ = vgt
    sol = dahm.solve(m, frames[1], grid, method="refine", seed=1, trace=False)
    fig = dahm.view(m, sol, grid)
    assert not fig.frames and "the answer" in fig.layout.title.text
    assert sum(1 for t in fig.data if t.legendgroup == "target") == 2  # its target is drawn


def test_a_3d_solution_with_a_trace(rps):
    m, grid, _, _, sol = rps
    fig = dahm.view(m, sol, grid)
    assert len(fig.frames) == len(sol.trace)
    types = {t.type for t in fig.frames[0].data}
    assert types == {"mesh3d", "scatter3d"}
    validated(fig)


def test_a_long_trace_keeps_its_first_and_last_steps(vgt):
    m, grid, _, _, sol = vgt
    long = dahm.Solution(**{**sol.to_dict(), "trace": [dahm.TraceStep(**s.to_dict()) for s in sol.trace * 10]})
    fig = dahm.view(m, long, grid, max_frames=40)
    assert len(fig.frames) == 40
    titles = [f.layout.title.text for f in fig.frames]
    assert f"step 1/{len(long.trace)}" in titles[0] and f"step {len(long.trace)}/{len(long.trace)}" in titles[-1]
    assert any("not shown" in t for t in titles)


def test_a_list_of_configurations_is_one_frame_each(vgt):
    m, grid, frames, configs, _ = vgt
    fig = dahm.view(m, configs, grid, target=frames[0])
    assert len(fig.frames) == len(configs)
    assert "error 0.0000" in fig.frames[0].layout.title.text  # configs[0] reaches frames[0]


# ----------------------------------------------------------------- plans and tracks
def test_a_plan_plays_its_switches_through_their_transitions(vgt):
    m, grid, _, configs, _ = vgt
    plan = make_plan(configs[0], configs[1])
    samples = 4
    fig = dahm.view(m, plan, grid, samples=samples)
    assert len(fig.frames) == 1 + samples * len(plan.switches)
    assert fig.layout.sliders[0].active == 0 and "start" in fig.layout.title.text
    assert f"plan: status ok, collision-free, {len(plan.switches)} switch steps" in fig.layout.title.text
    for s, step in enumerate(plan.switches):
        (i, a, b) = step[0]
        g = m.module_frames(plan.configs[s])[i]  # modules below i do not move
        for q in range(1, samples + 1):
            k = 1 + s * samples + q - 1
            data = frame_traces(fig, k)
            assert role_modules(data, "switching") == {i}
            (moving,) = role_traces(data, "switching")
            assert moving.line.color == COLOURS["switching"]
            _, corners = m.modules[i].transition(a, b, q / samples)
            world = corners @ g[:2, :2].T + g[:2, 2]
            np.testing.assert_allclose(np.stack([moving.x, moving.y], 1)[:6], world[[0, 1, 2, 3, 0, 2]], atol=1e-6)
            assert f"switch {s + 1}/{len(plan.switches)}: module {i} {a}→{b}" in fig.frames[k].layout.title.text
            text = next(t for t in moving.hovertext if t)
            assert f"state {a}→{b}" in text and "switching" in text
    # The end: the goal.
    last = frame_traces(fig, len(fig.frames) - 1)
    end = next(t for t in last if t.legendgroup == "end" and t.name == "x axis")
    np.testing.assert_allclose([end.x[0], end.y[0]], m.forward(configs[1])[:2, 2], atol=1e-6)
    validated(fig)


def test_a_plan_of_the_planner(vgt):
    if not callable(getattr(dahm, "plan", None)):
        pytest.skip("the planner (issue 17) is not in this build")
    m, grid, _, _, _ = vgt
    frames, configs = dahm.real_targets(m, grid, 3, seed=7)
    plan = dahm.plan(m, configs[0], configs[2], grid)
    assert plan.status == "ok"
    fig = dahm.view(m, plan, grid, samples=2)
    assert len(fig.frames) == 1 + 2 * plan.n_steps
    for s, step in enumerate(plan.switches):
        assert role_modules(frame_traces(fig, 1 + 2 * s), "switching") == {i for i, _, _ in step}
    # The planner's plans are collision-free at every instant: no module drawn meets anything.
    for k in range(len(fig.frames)):
        data = frame_traces(fig, k)
        assert not role_modules(data, "obstacle") and not role_modules(data, "self"), k
    nothing = dahm.plan(m, configs[0], configs[1], grid)
    if nothing.status != "ok":
        assert "no switch (its start alone)" in dahm.view(m, nothing, grid).layout.title.text


def test_modules_switching_together_move_together(vgt):
    m, grid, _, configs, _ = vgt
    plan = make_plan(configs[0], configs[1], together=3)
    fig = dahm.view(m, plan, grid, samples=2)
    step = plan.switches[0]
    assert role_modules(frame_traces(fig, 1), "switching") == {i for i, _, _ in step}


def test_a_3d_plan_and_its_collisions_mid_switch(rps):
    m, grid, _, configs, _ = rps
    plan = make_plan(configs[0], configs[1])
    fig = dahm.view(m, plan, grid, samples=3)
    assert len(fig.frames) == 1 + 3 * len(plan.switches)
    # Mid-switch the chain is tested as it stands: a pose's marks agree with the table chain of that instant.
    from dahm.viewer import poses

    (i, a, b), *_ = plan.switches[0]
    pose = poses.in_switch(m, plan.configs[0], {i: (a, b)}, 0.5, poses.Tables(m))
    g, local = m.modules[i].transition(a, b, 0.5)
    modules = list(m.modules)
    modules[i] = dahm.Module.from_table(g[None], [local])
    chain = dahm.Manipulator(modules)
    cfg = plan.configs[0].copy()
    cfg[i] = 0
    np.testing.assert_allclose(pose.frames, chain.module_frames(cfg), atol=1e-12)
    found = poses.contacts(m, pose, grid._core, True)
    assert set(np.flatnonzero(found.obstacle)) == grid_hits(chain, cfg, grid)
    validated(fig)


def test_a_table_module_switches_along_its_transition():
    m = manipulator("vgt-table").rust
    start = np.zeros(m.n_modules, dtype=np.int64)
    goal = start.copy()
    goal[1] = 5  # a table module (planar arm)
    fig = dahm.view(m, make_plan(start, goal), samples=2)
    assert role_modules(frame_traces(fig, 1), "switching") == {1}
    validated(fig)


def test_a_plan_with_a_long_list_of_switches_takes_fewer_samples(vgt):
    m, grid, _, configs, _ = vgt
    plan = make_plan(configs[0], configs[1])
    fig = dahm.view(m, plan, grid, samples=8, max_frames=len(plan.switches) + 1)
    assert len(fig.frames) == len(plan.switches) + 1  # one instant per switch: its end


def test_a_track_plays_its_plans_each_with_its_target(vgt):
    m, grid, _, configs, _ = vgt
    track = make_track(m, configs)
    samples = 2
    fig = dahm.view(m, track, grid, samples=samples)
    total = sum(len(p.switches) for p in track.plans)
    assert len(fig.frames) == 1 + samples * total
    first_plan = 1 + samples * len(track.plans[0].switches)
    titles = [f.layout.title.text for f in fig.frames]
    assert "target 1/2" in titles[1] and "target 2/2" in titles[first_plan]

    def target_origin(k):
        x = next(t for t in frame_traces(fig, k) if t.legendgroup == "target" and t.name == "x axis")
        return np.array([x.x[0], x.y[0]])

    np.testing.assert_allclose(target_origin(1), track.targets[0][:2, 2], atol=1e-6)
    np.testing.assert_allclose(target_origin(len(fig.frames) - 1), track.targets[1][:2, 2], atol=1e-6)
    validated(fig)


# ----------------------------------------------------------------- workspace maps
def test_a_2d_workspace_map_is_a_heat_map_with_its_numbers():
    m = dahm.Manipulator.vgt(6)
    grid = dahm.ObstacleGrid.s_field(n=32, half_size=m.reach)
    ws = dahm.workspace(m, grid, n=48)
    fig = dahm.view(m, ws, grid)
    heat, unfree, every = fig.data[:3]
    assert heat.type == unfree.type == every.type == "heatmap"
    share = ws.free / ws.total
    with np.errstate(divide="ignore"):
        want = np.where(ws.free > 0, np.log10(share), np.nan).T
    np.testing.assert_allclose(np.asarray(heat.z, dtype=float), want, rtol=1e-5)
    assert every.visible is False
    labels = [b.label for b in fig.layout.updatemenus[0].buttons]
    assert labels == ["collision-free", "all configurations"]
    title = fig.layout.title.text
    assert "exact" in title and f"collision-free {ws.free_fraction:.4g}" in title and "reachable area" in title
    validated(fig)


def test_a_3d_workspace_map_is_isosurfaces_summed_to_a_small_grid():
    m = dahm.Manipulator.rps(4)
    ws = dahm.workspace(m, n=40)
    fig = dahm.view(m, ws)
    density, reach = fig.data[:2]
    assert density.type == reach.type == "isosurface"
    assert len(density.x) == 20**3  # 40 cells summed in blocks of 2
    assert not fig.layout.updatemenus  # nothing avoided: no map of all configurations to switch to
    validated(fig)


def test_a_map_of_another_dimension_is_an_error():
    ws = dahm.workspace(dahm.Manipulator.rps(2), n=8)
    with pytest.raises(dahm.InvalidInputError, match="3D"):
        dahm.view(dahm.Manipulator.vgt(2), ws)


# ----------------------------------------------------------------- pages
def test_a_page_is_self_contained_and_opens_on_the_frame_shown(vgt, tmp_path):
    m, grid, _, _, sol = vgt
    fig = dahm.view(m, sol, grid)
    page = tmp_path / "answer.html"
    fig.write_html(page)
    html = page.read_text()
    assert '<script src="http' not in html and "<script src='http" not in html
    assert len(html) > 3_000_000  # plotly.js is in it
    assert "Plotly.addFrames" in html and "Plotly.animate('" not in html  # no auto play
    played = tmp_path / "played.html"
    fig.write_html(played, auto_play=True)
    assert "Plotly.animate('" in played.read_text()
    assert '"duration": 700' in played.read_text()  # the play button's pace, no tweening
    small = tmp_path / "cdn.html"
    fig.write_html(small, include_plotlyjs="cdn")
    assert "https://cdn.plot.ly/" in small.read_text() and small.stat().st_size < 1_000_000
    assert fig.to_html().count("Plotly.animate('") == 0


def test_figures_pickle(vgt):
    import pickle

    m, grid, _, _, sol = vgt
    fig = dahm.view(m, sol, grid)
    again = pickle.loads(pickle.dumps(fig))
    assert type(again) is type(fig) and len(again.frames) == len(fig.frames)


# ----------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "call, says",
    [
        (lambda m, g, c: dahm.view("m", c), "m must be a dahm.Manipulator"),
        (lambda m, g, c: dahm.view(m, "0 1 2"), "what must be a configuration"),
        (lambda m, g, c: dahm.view(m, {"config": c}), "what must be a configuration"),
        (lambda m, g, c: dahm.view(m, np.zeros((2, 2, 20), dtype=int)), "what must be a configuration"),
        (lambda m, g, c: dahm.view(m, c[:5]), r"shape \(20,\)"),
        (lambda m, g, c: dahm.view(m, c + 100), "config"),
        (lambda m, g, c: dahm.view(m, c.astype(float)), "integer"),
        (lambda m, g, c: dahm.view(m, c, "grid"), "obstacles must be"),
        (lambda m, g, c: dahm.view(m, c, dahm.ObstacleGrid.s_field(dim=3, n=32)), "3D"),
        (lambda m, g, c: dahm.view(m, c, g, collision="exact"), "exact"),
        (lambda m, g, c: dahm.view(m, c, g, collision="maybe"), "collision"),
        (lambda m, g, c: dahm.view(m, c, target=np.eye(4)), "target"),
        (lambda m, g, c: dahm.view(m, c, samples=0), "samples"),
        (lambda m, g, c: dahm.view(m, c, max_frames=1), "max_frames"),
        (lambda m, g, c: dahm.view(m, c, self_collision=1), "self_collision"),
        (lambda m, g, c: dahm.view(m, c, title=3), "title"),
    ],
)
def test_bad_input_is_an_error_naming_it(vgt, call, says):
    m, grid, _, configs, _ = vgt
    with pytest.raises(dahm.InvalidInputError, match=says):
        call(m, grid, configs[0])


def test_plans_and_tracks_that_do_not_join_are_errors(vgt):
    m, _, _, configs, _ = vgt
    plan = make_plan(configs[0], configs[1])
    (i, a, b), *_ = plan.switches[0]
    wrong = FakePlan(plan.configs, ((((i, b, a),),) + plan.switches[1:]))
    with pytest.raises(
        dahm.InvalidInputError,
        match=r"plan\.switches\[0\] \(step 0\) is .*, but plan\.configs\[0\] and plan\.configs\[1\] differ",
    ):
        dahm.view(m, wrong)
    with pytest.raises(dahm.InvalidInputError, match=r"plan of \d+ configurations has \d+ steps, plan\.switches has"):
        dahm.view(m, FakePlan(plan.configs, plan.switches[:-1]))
    silent = plan.configs.copy()
    silent[1, (i + 5) % 20] = (silent[1, (i + 5) % 20] + 1) % 8
    with pytest.raises(dahm.InvalidInputError, match=r"plan\.switches\[0\] \(step 0\) is .*, modules ascending"):
        dahm.view(m, FakePlan(silent, plan.switches))
    with pytest.raises(dahm.InvalidInputError, match="triples"):
        dahm.view(m, FakePlan(plan.configs, (((1, 2),),) + plan.switches[1:]))
    track = make_track(m, configs)
    with pytest.raises(dahm.InvalidInputError, match="own targets"):
        dahm.view(m, track, target=track.targets[0])
    with pytest.raises(dahm.InvalidInputError, match="one plan each"):
        dahm.view(m, FakeTrack(track.configs, track.targets, track.errors, track.plans[:1]))
    swapped = FakeTrack(track.configs[::-1], track.targets[::-1], track.errors, track.plans)
    with pytest.raises(dahm.InvalidInputError, match="must end at"):
        dahm.view(m, swapped)
    # A plan that found none may only end a track (dahm.track stops there).
    stuck = FakePlan(track.plans[0].configs[:1], (), status="no-plan", collision_free=False)
    with pytest.raises(
        dahm.InvalidInputError, match=r"track.plans\[0\] has status no-plan but is not the track's last"
    ):
        dahm.view(m, FakeTrack(track.configs, track.targets, track.errors, (stuck, *track.plans[1:])))


def test_a_plan_or_track_for_another_manipulator_is_refused(vgt, tmp_path):
    """As check_plan refuses it (adversarial run 4, N9): view and draw_plan drew
    a plan's motion on a chain it was never tested on."""
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import dahm.plot

    m, grid, frames, configs, _ = vgt
    p = dahm.plan(m, configs[0], configs[1], grid)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)  # the refine answers' own notes
        tr = dahm.track(m, frames[1:2], grid, start=configs[0])
    other = dahm.Manipulator([dahm.Module.vgt(ad=np.linspace(0.05, 0.075, 3))] * 20)  # every state of p in range
    with pytest.raises(dahm.InvalidInputError, match="p is a plan for another manipulator"):
        dahm.check_plan(other, p, grid)
    for what, name in ((p, "plan"), (tr, "track.plans[0]")):
        with pytest.raises(
            dahm.InvalidInputError, match=rf"^{re.escape(name)} is a plan for another manipulator .*: view"
        ):
            dahm.view(other, what, grid)
    for what, name in ((p, "plan"), (tr, "plan.plans[0]")):
        with pytest.raises(
            dahm.InvalidInputError, match=rf"^{re.escape(name)} is a plan for another manipulator .*: draw"
        ):
            dahm.plot.draw_plan(other, what, grid, path=tmp_path / "other.png")
    assert not (tmp_path / "other.png").exists()
    same = dahm.Manipulator.vgt(20, self_gap=3)  # self_gap is not in the fingerprint
    for what in (p, tr):
        assert isinstance(dahm.view(same, what, grid), go.Figure)
        dahm.plot.draw_plan(same, what, grid)
    mpl.pyplot.close("all")


def test_a_no_plan_track_plays_up_to_the_target_it_did_not_reach():
    """A track that stopped at a target no plan reached (a normal result of
    dahm.track: its last plan has no step and does not end at its
    configuration) is played up to where the manipulator stays, that target
    marked not reached; the messages name the track, not `what`."""
    m, g = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, count=3, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)  # the refine answers' own notes
        tr = dahm.track(m, frames[1:], g, start=configs[0])
    # The first target reached by a plan of steps, the second by none.
    assert tr.status == "no-plan" and tr.plans[0].n_steps > 0 and tr.plans[-1].status == "no-plan"
    assert not np.array_equal(tr.plans[-1].configs[-1], tr.configs[-1])  # what the viewer refused
    fig = dahm.view(m, tr, g)
    titles = [f.layout.title.text for f in fig.frames]
    n = len(tr.plans)
    assert f"target {n} of {n} not reached" in fig.layout.title.text
    assert "NOT REACHED" in titles[-1] and not any("NOT REACHED" in t for t in titles[:-1])
    stays = tr.plans[-1].configs[-1]
    states = {}  # the last frame: the manipulator where it stays, not the configuration not reached
    for t in frame_traces(fig, -1):
        if t.name in LABELS.values():
            for s in filter(None, t.hovertext):
                states[int(s.split("</b>")[0].split()[-1])] = int(s.split("state ")[1].split("<")[0])
    assert states == {i: int(j) for i, j in enumerate(stays)}
    assert len(fig.frames) == 1 + 8 * sum(p.n_steps for p in tr.plans) + 1


# ----------------------------------------------------------------- the how-to pages
DOCS = Path(__file__).parent.parent / "docs" / "howto"


@pytest.mark.parametrize("page", ["view.md", "compare-designs.md"])
def test_the_howto_snippets_run(page, tmp_path, monkeypatch, capsys):
    """Every python block of the page, in order, in one namespace (in a temporary folder)."""
    pytest.importorskip("matplotlib")
    text = (DOCS / page).read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)
    assert blocks
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, block in enumerate(blocks):
        if "dahm.plan(" in block and not callable(getattr(dahm, "plan", None)):
            continue  # the planner (issue 17) is not in this build yet
        exec(compile(block, f"{page}, block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    if page == "compare-designs.md":
        # The table's numbers are the snippet's.
        for number in ("0.0096 ± 0.0001", "0.0016 ± 0.0000", "reachable area 4.39, collision-free 0.59"):
            assert number in out, out
        assert (tmp_path / "compare-designs.png").stat().st_size > 20_000
    else:
        assert (tmp_path / "answer.html").stat().st_size > 3_000_000
        if callable(getattr(dahm, "plan", None)):
            assert "ok 19" in out and (tmp_path / "plan.html").stat().st_size > 3_000_000


def test_without_plotly_view_says_what_to_install_and_dahm_imports():
    code = (
        "import sys; sys.modules['plotly'] = None\n"
        "import dahm\n"
        "assert 'plotly' not in [k for k, v in sys.modules.items() if v is not None and k.startswith('plotly')]\n"
        "try:\n"
        "    dahm.view(dahm.Manipulator.vgt(3), [0, 0, 0])\n"
        "except dahm.DahmError as e:\n"
        "    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "pip install 'dahm[view]'" in out.stdout, out.stderr


def test_dahm_imports_without_importing_plotly():
    code = "import sys, dahm; print(any(k.startswith('plotly') for k in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "False", out.stderr
