"""dahm: pose a discretely actuated hyper-redundant manipulator at a target
frame without touching obstacles (Rust core, NumPy API).

    import dahm
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, count=1, seed=1)
    sol = dahm.solve(m, frames[0], grid)
"""

from importlib.metadata import version as _version
from types import ModuleType as _ModuleType

from . import reference
from .api import METHODS, distance, evaluate, real_targets, solve
from .batch import Batch, solve_batch
from .errors import DahmError, DahmWarning
from .model import Manipulator, Module
from .obstacles import ObstacleGrid
from .scene import load_scene
from .shapes import Ball, Box, Capsule, ConvexHull, Mesh, Obstacles, Polygon
from .solution import Solution, TraceStep

__all__ = [
    "METHODS",
    "Batch",
    "Ball",
    "Box",
    "Capsule",
    "ConvexHull",
    "DahmError",
    "DahmWarning",
    "Manipulator",
    "Module",
    "Mesh",
    "ObstacleGrid",
    "Obstacles",
    "Polygon",
    "Solution",
    "TraceStep",
    "distance",
    "load_scene",
    "plot",
    "evaluate",
    "real_targets",
    "reference",
    "solve",
    "solve_batch",
]
# The installed distribution's version (pyproject.toml), one source of truth.
__version__ = _version("dahm")


def __getattr__(name: str) -> _ModuleType:
    """`dahm.plot` on first use, without importing matplotlib at `import dahm`."""
    if name == "plot":
        import importlib

        return importlib.import_module(".plot", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
