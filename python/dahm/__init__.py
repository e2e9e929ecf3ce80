"""dahm: pose a discretely actuated hyper-redundant manipulator at a target
frame without touching obstacles (Rust core, NumPy API).

    import dahm
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, count=1, seed=1)
    sol = dahm.solve(m, frames[0], grid)
"""

from . import reference
from .api import METHODS, distance, evaluate, real_targets, solve
from .batch import Batch, solve_batch
from .errors import DahmError, DahmWarning
from .model import Manipulator, Module
from .obstacles import ObstacleGrid
from .solution import Solution, TraceStep

__all__ = [
    "METHODS",
    "Batch",
    "DahmError",
    "DahmWarning",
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
    "solve_batch",
]
__version__ = "0.1.0"
