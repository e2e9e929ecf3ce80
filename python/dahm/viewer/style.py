"""The viewer's colours and names, fixed so that pictures can be checked
(the browser tests read these colours back from screenshots).

A module is drawn in the colour of its *role*; when it has several, the first
of `ROLES` wins (the hover text names them all).
"""

from __future__ import annotations

#: The roles a module can have in a picture, in order of precedence.
ROLES = ("first-collision", "escaping", "switching", "obstacle", "self", "free")

#: The colour of each role (CSS hex).
COLOURS = {
    "free": "#1f77b4",  # blue: a module that meets nothing
    "obstacle": "#ff7f0e",  # orange: it meets an obstacle
    "self": "#e377c2",  # pink: it meets another module of the chain
    "first-collision": "#d62728",  # red: the trace step's first collision module m_col
    "escaping": "#17becf",  # cyan: the trace step's posterior module m_pos (escaping)
    "switching": "#e6b800",  # gold: a module moving through a switch of a plan
}

#: The legend's name of each role.
LABELS = {
    "free": "module",
    "obstacle": "module meeting an obstacle",
    "self": "module meeting another module",
    "first-collision": "first collision module (m_col)",
    "escaping": "escaping module (m_pos)",
    "switching": "switching module",
}

#: Occupied cells of a grid (grey) and obstacle shapes (brown).
CELL_COLOUR = "#8c8c8c"
SHAPE_COLOUR = "#8c564b"

#: The axes of the end and target frames: x, y, z.
AXIS_COLOURS = ("#e41a1c", "#4daf4a", "#984ea3")

#: The base of the manipulator.
BASE_COLOUR = "#000000"

#: The opacity of a module's body in 2D (its links are drawn opaque over it).
BODY_OPACITY = 0.35


def rgba(colour: str, alpha: float) -> str:
    """A CSS rgba() colour of a hex colour.

    Args:
        colour: ``#rrggbb``.
        alpha: The opacity, 0 to 1.

    Returns:
        ``rgba(r, g, b, alpha)``.
    """
    r, g, b = (int(colour[k : k + 2], 16) for k in (1, 3, 5))
    return f"rgba({r}, {g}, {b}, {alpha:g})"
