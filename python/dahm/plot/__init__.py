"""Pictures in the manner of the paper's Figures 4, 11 and 12: obstacle cells
and shapes, the manipulator's modules and the end and target frames.

2D answers are drawn in the plane (Figure 11), each module as the hull of
its corners, a VGT also as its truss. 3D answers are drawn on real 3D axes
and projected on the yz-plane (Figure 12): `draw` with no `ax` makes both
panels; with an `ax` it draws in 3D on a 3D axes (projection="3d") and the
yz projection on a 2D one. Obstacles given as a `dahm.Obstacles` are drawn
as their shapes (over their grid's cells in 2D). Needs matplotlib
(`pip install 'dahm[plot]'`).

A 3D panel is meant to judge a collision: an orthographic view with equal
scales, obstacle cells as solid shaded voxels (coplanar faces merged, cut
at the axes' box), shapes and modules as opaque shaded faces (a hull's
coplanar triangles merged; curved surfaces and meshes without edge lines,
so no triangle diagonals), every other module a shade darker, all faces
sorted back to front together (tiled to the modules' size, so that a large
face cannot be drawn over a module in front of it). The view is the one of
a few in which the obstacles hide the least of the chain; obstacle faces
that still would hide a module are cut away, drawn as their outline only,
so that the chain is seen through them.

Every picture shows the whole scene: the chain, the target, the base and
the obstacles (as far as the grid reaches; a 3D panel the cells up to a
quarter of the chain's size beyond it, far ones would shrink the chain to
a speck); panels of one figure (`draw_steps`, `draw_plan`) share their
limits.

Colours (fixed, so that pictures can be checked): occupied cells grey
(`CELL_COLOUR`), shapes red (`SHAPE_COLOUR`), modules blue
(`MODULE_COLOUR`); the first colliding module orange (`COLLIDE_COLOUR`), the
module that escaping re-chose gold (`ESCAPE_COLOUR`), modules that meet
another module of the chain (docs/algorithm.md §16) pink (`SELF_COLOUR`);
the base a black triangle; a frame's x, y and z axes red, green and purple
(`AXIS_COLOURS`), the end frame's solid, the target's dashed. The legend
says all of it and stays off the obstacles: outside the axes in the
figures made here, beside axes given by the caller when their figure has
room there, else in their emptiest corner.

`workspace` draws a workspace map (`dahm.workspace`): a heat map in 2D,
three projections in 3D.
"""

# One name a line, in the order of the reference page (docs/api/plot.md lists them in import order).
from .style import MODULE_COLOUR  # noqa: I001
from .style import SHAPE_COLOUR
from .style import CELL_COLOUR
from .style import SELF_COLOUR
from .style import SELF_LABEL
from .style import COLLIDE_COLOUR
from .style import COLLIDE_LABEL
from .style import ESCAPE_COLOUR
from .style import ESCAPE_LABEL
from .style import AXIS_COLOURS
from .style import BASE_COLOUR
from .style import UNFREE_COLOUR
from .style import VIEW
from .inputs import MAX_PIXELS
from .inputs import MAX_SIDE
from .inputs import MAX_PANELS
from .inputs import picture_path
from .picture import draw
from .picture import save
from .steps import draw_steps
from .plans import draw_plan
from .maps import workspace

__all__ = [
    "MODULE_COLOUR",
    "SHAPE_COLOUR",
    "CELL_COLOUR",
    "SELF_COLOUR",
    "SELF_LABEL",
    "COLLIDE_COLOUR",
    "COLLIDE_LABEL",
    "ESCAPE_COLOUR",
    "ESCAPE_LABEL",
    "AXIS_COLOURS",
    "BASE_COLOUR",
    "UNFREE_COLOUR",
    "VIEW",
    "MAX_PIXELS",
    "MAX_SIDE",
    "MAX_PANELS",
    "picture_path",
    "draw",
    "save",
    "draw_steps",
    "draw_plan",
    "workspace",
]
