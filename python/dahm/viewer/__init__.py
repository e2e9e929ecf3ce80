"""The interactive viewer: `dahm.view` draws a manipulator, its obstacles and
what it does as a plotly figure (pip install 'dahm[view]'), which shows in
Jupyter and writes one self-contained HTML page.

The package imports without plotly; the modules that draw (`build`,
`draw`, `figure`, `workspace_map`) import it and are imported when a
picture is drawn. `style` holds the colours, `poses` the chain at one
instant and what its modules meet (asked of the Rust core).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import DahmError
from ..grid import ObstacleGrid
from ..model import Manipulator
from ..obstacles import Obstacles
from ..options import Options
from .style import COLOURS, LABELS, ROLES

if TYPE_CHECKING:
    from .figure import Figure

__all__ = ["COLOURS", "LABELS", "ROLES", "view"]


def _require_plotly() -> None:
    """Raises a `DahmError` saying what to install when plotly is missing."""
    try:
        import plotly.graph_objects  # noqa: F401
    except ImportError:
        raise DahmError("dahm.view needs plotly: pip install 'dahm[view]' (or pip install plotly)") from None


def view(
    m: Manipulator,
    what: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    target: Any = None,
    collision: str = Options.collision,
    self_collision: bool = True,
    samples: int = 8,
    max_frames: int = 400,
    title: str | None = None,
) -> Figure:
    """An interactive picture of a manipulator and what it does, as a plotly
    figure: it shows in Jupyter, and ``.write_html(path)`` writes one page
    that opens with no network (plotly.js embedded, 4.8 MB;
    ``include_plotlyjs="cdn"`` for a page 4.8 MB smaller that loads it from
    its CDN: the frames are the rest).

    What is drawn (colours in `dahm.viewer.COLOURS`): the modules — in 2D the
    trusses as the paper draws them (a VGT's links AB, BC, CD, DA and AC as
    lines over its lightly filled body), in 3D each 3-RPS module's two plates
    as meshes and its legs as lines, a table module as the hull of its
    corners; the obstacles — a grid's occupied cells merged into rectangles
    (2D) or its outer faces merged into one mesh (3D), shapes as parry
    triangulates them (with shapes, the grid's cells are drawn light in 2D
    and hidden behind their legend entry in 3D); the end frame (solid) and
    the target (dashed) as their axes (x red, y green, z purple, named in
    the legend); the base (a black marker). Axes have equal scales and fixed
    ranges. Hovering a module names it (0-based, as in the API), its state
    (configuration index; ``a→b`` during a switch) and what it collides
    with. A module meeting an obstacle, a module meeting another module, a
    trace step's first collision module (m_col) and escaping module (m_pos),
    and a plan's switching modules each have their own colour.

    `what` decides the picture:

    - a configuration (N indices): that configuration;
    - a list of configurations ((K, N)): an animation, one frame each;
    - a `dahm.Solution`: with a trace, an animation of the loop, a frame per
      step (its configuration, the first collision and escaping modules
      marked, its error D to the target in the title), shown on the answer;
      without, the answer;
    - a plan (an object with ``configs`` (S+1, N) and ``switches``, S steps
      of (module, from, to) triples; ``status`` and ``collision_free`` are
      shown when it has them): an animation from its start, each switch in
      `samples` instants with the switching modules moving through
      `Module.transition`;
    - a track (``configs`` (K, N), ``targets`` (K, d+1, d+1), ``errors``
      (K,), ``plans``: K plans, plan k ending at ``configs[k]``): its plans
      one after another, each shown with its target; a ``no-plan`` track's
      last plan (status "no-plan", which need not end at its configuration)
      is played up to where the manipulator stays, its target marked not
      reached;
    - a `dahm.Workspace`: the map — a heat map (2D) or isosurfaces (3D) of
      the log share of configurations ending in each cell, collision-free
      ones (with buttons to switch to all), cells reached but never
      collision-free in grey; a map finer than 512 cells a side (2D) or 32
      (3D) is drawn in blocks of cells summed, and the title says so.

    Animations have a slider and buttons: play (from the frame shown),
    pause, and from the start; a page opens on the frame shown (pass ``auto_play=True``
    to `write_html` to play on opening).

    Args:
        m: The manipulator.
        what: What to show (above).
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        target: The target frame to draw ((d+1, d+1)); default a solution's
            target, none otherwise (a track has its own).
        collision: How a module is tested against the obstacles for its
            colour: "grid" (its module area covers an occupied cell, the
            default of `dahm.solve`) or "exact" (its body meets a shape);
            pass what the solve was given.
        self_collision: Whether to mark modules that meet each other
            (docs/algorithm.md §16), whatever the solve avoided.
        samples: Instants drawn of each switch of a plan or track (at least 1).
        max_frames: The most frames of an animation, at most 5000 (about six
            minutes of a plan's switches): a longer trace or list keeps its
            first three quarters and its last quarter of them (the title says
            which steps are left out), a plan fewer instants per switch (at
            least one). An animation of more than 100 000 module drawings
            (5000 frames of 20 modules, a page of about 70 MB; each takes
            about 0.7 kB of the page and 10 kB of memory while built) is
            refused before it is built.
        title: A title put before what the figure shows, as plain text
            (``<``, ``>`` and ``&`` are shown, not read as markup).

    Returns:
        A `plotly.graph_objects.Figure` (`dahm.viewer.figure.Figure`, whose
        ``write_html`` and ``to_html`` default to ``auto_play=False`` and
        the animation's own pace).

    Raises:
        DahmError: when plotly is not installed (it says what to install).
        InvalidInputError: naming the argument, for what cannot be shown
            (another type, a configuration of the wrong length or range, a
            plan whose switches do not join its configurations, a track
            whose plans do not join, a `dahm.Plan` (or a track's) made for
            another manipulator (as `dahm.check_plan` refuses it), a map or
            obstacles of another dimension, an exact map of another number
            of configurations, collision="exact" without shapes, an
            animation of more module drawings than a page holds).
    """
    _require_plotly()
    from .build import figure

    return figure(
        m,
        what,
        obstacles,
        target=target,
        collision=collision,
        self_collision=self_collision,
        samples=samples,
        max_frames=max_frames,
        title=title,
    )
