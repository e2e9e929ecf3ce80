"""The pictures' fixed colours, labels and view, so that pictures can be checked."""

from __future__ import annotations

MODULE_COLOUR = "tab:blue"
SHAPE_COLOUR = "tab:red"
CELL_COLOUR = "0.55"
#: Modules that meet another module of the chain.
SELF_COLOUR = "tab:pink"
SELF_LABEL = "meets another module"
#: The first module that collides with an obstacle.
COLLIDE_COLOUR = "tab:orange"
COLLIDE_LABEL = "colliding module"
#: The module that escaping re-chose (the trace's m_pos).
ESCAPE_COLOUR = "gold"
ESCAPE_LABEL = "escaping module"
#: A frame's x, y and z axes.
AXIS_COLOURS = ("tab:red", "tab:green", "tab:purple")
BASE_COLOUR = "black"
#: Cells of a workspace map that some configuration reaches but none collision-free.
UNFREE_COLOUR = "0.8"
#: The 3D panels' view: elevation and azimuth in degrees (matplotlib's).
VIEW = (24.0, -58.0)

_TRUSS_COLOUR = "navy"
_CELL_EDGE = "0.25"
_CUT_EDGE = (0.25, 0.25, 0.25, 0.8)
