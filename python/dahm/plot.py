"""Pictures in the manner of the paper's Figures 4, 11 and 12: the obstacle
cells, the manipulator's modules and the end and target frames. 3D
manipulators are drawn projected on the yz-plane, as the paper does.
Needs matplotlib (`pip install 'dahm[plot]'`)."""

from __future__ import annotations

import numpy as np

from .errors import DahmError
from .model import Manipulator
from .obstacles import ObstacleGrid
from .solution import Solution


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        raise DahmError("plotting needs matplotlib: pip install 'dahm[plot]'") from None
    return plt


def _plane(m: Manipulator) -> list[int]:
    """The two coordinates drawn: x, y in 2D; y, z in 3D."""
    return [0, 1] if m.dim == 2 else [1, 2]


def draw(m: Manipulator, config, obstacles: ObstacleGrid | None = None, target=None, ax=None, title: str | None = None):
    """Draws one configuration on `ax` (a new figure's axes by default) and
    returns the axes."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    axes = _plane(m)
    if obstacles is not None:
        occ = obstacles.occupancy
        if obstacles.dim == 3:
            occ = np.asarray(occ.any(axis=0))  # the field is extruded along x: its yz section
        h = obstacles.half_size
        ax.imshow(occ.T, origin="lower", extent=(-h, h, -h, h), cmap="Greys", vmin=0, vmax=1.6, interpolation="nearest")
    frames = m.module_frames(config)
    for i, (mod, j) in enumerate(zip(m.modules, np.asarray(config))):
        corners = mod.corners[j] @ frames[i][:-1, :-1].T + frames[i][:-1, -1]
        ax.fill(*corners[:, axes].T, facecolor="tab:blue", edgecolor="navy", alpha=0.35, linewidth=0.6)
    spine = frames[:, :-1, -1]
    ax.plot(*spine[:, axes].T, color="navy", linewidth=0.8, marker=".", markersize=2)
    _draw_frame(ax, frames[-1], axes, "-", m.l_min)
    if target is not None:
        _draw_frame(ax, np.asarray(target, dtype=float), axes, "--", m.l_min)
    # Zoom on the manipulator and the target, within the case space.
    shown = [spine[:, axes]] + ([np.asarray(target, dtype=float)[:-1, -1][axes][None]] if target is not None else [])
    lim = min(np.abs(np.concatenate(shown)).max() + 0.15 * m.l_min, obstacles.half_size if obstacles is not None else m.l_max)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[axes[0]])
    ax.set_ylabel("xyz"[axes[1]])
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def _draw_frame(ax, g, axes, style, scale):
    """The frame's two in-plane axes, solid for the end frame, dashed for the target."""
    origin = g[:-1, -1][axes]
    for k, colour in zip(axes, ("tab:red", "tab:green")):
        tip = origin + 0.08 * scale * g[:-1, k][axes]
        ax.plot([origin[0], tip[0]], [origin[1], tip[1]], style, color=colour, linewidth=1.4)


def draw_steps(m: Manipulator, sol: Solution, obstacles: ObstacleGrid | None, target, path=None, max_panels: int = 6):
    """The configurations after inverse kinematics, after each reconfiguration
    (at most `max_panels` in all, the last one the answer), side by side like
    the paper's Figure 4. Saves to `path` when given; returns the figure."""
    plt = _pyplot()
    steps = [s for s in sol.trace if s.step in ("inverse-kinematics", "reconfiguration")]
    if len(steps) > max_panels:
        steps = steps[: max_panels - 1] + steps[-1:]
    fig, axs = plt.subplots(1, len(steps), figsize=(3.2 * len(steps), 3.6), squeeze=False)
    for k, (ax, s) in enumerate(zip(axs[0], steps)):
        label = s.step if s.m_col is None else f"{s.step} (m_col {s.m_col + 1})"
        draw(m, s.config, obstacles, target, ax=ax, title=f"{k + 1}. {label}")
    fig.suptitle(f"status {sol.status}, error {sol.error:.4f}, loops {sol.loops}", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig
