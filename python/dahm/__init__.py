"""dahm: pose a discretely actuated hyper-redundant manipulator at a target
frame without touching obstacles (Rust core, NumPy API).

    import dahm
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, count=1, seed=1)
    sol = dahm.solve(m, frames[0], grid)
"""

from importlib.metadata import version as _version

# dahm.plot imports matplotlib (optional) only when it draws, so it is imported here too.
from . import plot, reference
from .api import Contact, Evaluation, distance, evaluate, first_collision, real_targets, solve
from .batch import Batch, solve_batch
from .errors import DahmError, DahmWarning, GeometryError, InfeasibleError, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, Module
from .obstacles import Obstacles
from .options import METHODS, Options
from .plan import GOAL_SLACK, Plan, check_plan, plan
from .scene import Scene, load_scene
from .shapes import Ball, Box, Capsule, ConvexHull, Mesh, Polygon
from .solution import Solution, TraceStep
from .track import Track, track
from .viewer import view
from .workspace import Workspace, workspace

__all__ = [
    "METHODS",
    "Batch",
    "Ball",
    "Box",
    "Capsule",
    "Contact",
    "ConvexHull",
    "DahmError",
    "DahmWarning",
    "Evaluation",
    "GeometryError",
    "InfeasibleError",
    "InvalidInputError",
    "Manipulator",
    "Module",
    "Mesh",
    "ObstacleGrid",
    "Obstacles",
    "Options",
    "Plan",
    "Track",
    "Polygon",
    "Scene",
    "Solution",
    "TraceStep",
    "Workspace",
    "distance",
    "first_collision",
    "load_scene",
    "plan",
    "check_plan",
    "GOAL_SLACK",
    "track",
    "plot",
    "evaluate",
    "real_targets",
    "reference",
    "solve",
    "solve_batch",
    "view",
    "workspace",
]
# The installed distribution's version (pyproject.toml), one source of truth.
__version__ = _version("dahm")
