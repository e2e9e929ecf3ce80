"""dahm.reference: a plain-Python transcription of docs/algorithm.md §1–§6 and §8.

Written to be read next to the paper ("A new obstacle avoidance method for discretely
actuated hyper-redundant manipulators"); clarity over speed, NumPy only for arrays.
It is the independent oracle the Rust core is tested against, configuration for
configuration, and it never calls the compiled core: only the option names and
defaults (`dahm.Options`) are shared with the rest of the package.

    frames.py       frames, distance D [App. A], rotation angle, polar [App. B]
    rng.py          SplitMix64, below, shuffle, random_pair (docs/algorithm.md §5)
    modules.py      Module: VGT, 3-RPS, tables; offline tables [3.1]
    manipulator.py  Manipulator, forward kinematics, L_min / L_max, estimates (docs/algorithm.md §3)
    grid.py         ObstacleGrid, P-field, S-field, module areas, collisions [2.2.2]
    ik.py           Suthakorn, two-by-two, iteration [2.2.1], [3.2 A]
    solver.py       solve: steps A - D of the paper method [3.2]
    targets.py      real_targets [2.4]
"""

from .frames import compose, distance, polar, rotation_angle, scaled_distance
from .grid import ObstacleGrid
from .manipulator import MEAN_MODES, Manipulator
from .modules import Module
from .rng import SplitMix64
from .solver import METHODS, solve
from .targets import real_targets

__all__ = [
    "METHODS",
    "MEAN_MODES",
    "Manipulator",
    "Module",
    "ObstacleGrid",
    "SplitMix64",
    "compose",
    "distance",
    "polar",
    "real_targets",
    "rotation_angle",
    "scaled_distance",
    "solve",
]
