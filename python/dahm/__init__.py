"""dahm: pose a discretely actuated hyper-redundant manipulator at a target
frame without touching obstacles (Rust core, NumPy API).

    import dahm
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, count=1, seed=1)
    sol = dahm.solve(m, frames[0], grid)
"""

from importlib.metadata import version as _version

from . import reference
from .api import distance, evaluate, real_targets, solve
from .errors import DahmError
from .model import Manipulator, Module
from .obstacles import ObstacleGrid
from .solution import Solution, TraceStep

__all__ = [
    "DahmError",
    "Manipulator",
    "Module",
    "ObstacleGrid",
    "Solution",
    "TraceStep",
    "distance",
    "evaluate",
    "real_targets",
    "reference",
    "solve",
]
# The installed distribution's version (pyproject.toml), one source of truth.
__version__ = _version("dahm")
