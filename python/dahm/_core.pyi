"""Type stubs of the compiled extension `dahm._core` (crates/dahm-py).

Arguments are already checked and converted by the Python layer; these
classes are not the public API (see dahm.Module, dahm.Manipulator, ...).
`python -m mypy.stubtest dahm._core` (scripts/lint.sh) checks this file
against the extension.
"""

from collections.abc import Callable
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Module",
    "Manipulator",
    "ObstacleGrid",
    "Scene",
    "SceneIn",
    "load_mesh_file",
    "check_shape",
    "Options",
    "Solution",
    "distance",
    "rigid_frame",
    "METHODS",
    "MEANS",
    "COLLISIONS",
    "SELF_COLLISION_METHODS",
    "METHOD_OPTIONS",
    "OPTIONS_READ_BY_ALL",
    "STEP_KINDS",
    "STATUSES",
    "DEFAULT_BUDGET",
    "MAX_MODULES",
    "DEFAULT_SELF_GAP",
    "MAX_CELLS",
    "MAX_CONFIGURATIONS",
    "GOAL_SLACK",
    "MIN_MARGIN",
    "PLAN_STATUSES",
    "PLAN_STRATEGIES",
    "GOAL_ORIGINS",
    "PLAN_DEFAULTS",
    "DEFAULT_RESTARTS",
    "BatchColumns",
    "Plan",
    "check_targets",
    "solve_batch",
]

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_Bool = npt.NDArray[np.bool_]
# A trace as its four columns: kind codes (into STEP_KINDS), m_col and m_pos (-1: none), configurations (steps, N).
_TraceColumns = tuple[npt.NDArray[np.uint8], _I64, _I64, _I64]
# One shape: (kind, points (K, d), radius, triangles (flat), pose).
_ShapeArgs = tuple[str, _F64, float, list[int], _F64]

@final
class Module:
    @staticmethod
    def vgt(link: float, ad: list[float], ac: list[float], bc: list[float]) -> Module: ...
    @staticmethod
    def rps(a: float, b: float, legs: list[list[float]]) -> Module: ...
    @staticmethod
    def from_table(dim: int, frames: _F64, corners: list[_F64]) -> Module: ...
    @property
    def dim(self) -> int: ...
    @property
    def n_configs(self) -> int: ...
    @property
    def frames(self) -> _F64: ...
    @property
    def corners(self) -> list[_F64]: ...
    @property
    def centers(self) -> _F64: ...
    @property
    def radii(self) -> _F64: ...
    @property
    def mean_frame(self) -> _F64: ...
    @property
    def build(self) -> tuple[str, list[float], list[list[float]]]: ...
    def transition(self, a: int, b: int, s: float) -> tuple[_F64, _F64]: ...

@final
class ObstacleGrid:
    def __new__(cls, occupancy: _Bool, half_size: float) -> ObstacleGrid: ...
    @staticmethod
    def field(name: str, dim: int, n: int, half_size: float) -> ObstacleGrid: ...
    @property
    def dim(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def half_size(self) -> float: ...
    @property
    def occupancy(self) -> _Bool: ...
    @property
    def n_occupied(self) -> int: ...
    def same_cells(self, other: ObstacleGrid) -> bool: ...
    def packed(self) -> npt.NDArray[np.uint8]: ...
    @staticmethod
    def from_packed(dim: int, n: int, half_size: float, packed: npt.NDArray[np.uint8]) -> ObstacleGrid: ...
    def surface(self) -> _F64: ...
    def seen_faces(
        self, lo: list[float], hi: list[float], cap: int, direction: list[float], samples: _F64
    ) -> tuple[_F64, _F64]: ...

@final
class Scene:
    def __new__(
        cls, dim: int, shapes: list[_ShapeArgs], base: _F64, n: int, half_size: float | None = None
    ) -> Scene: ...
    @property
    def dim(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def half_size(self) -> float: ...
    def grid(self) -> ObstacleGrid: ...
    def within(self, collision: str) -> SceneIn: ...
    def drawings(self) -> list[tuple[_F64, npt.NDArray[np.uint32]]]: ...

@final
class SceneIn: ...

def load_mesh_file(path: str) -> tuple[_F64, _I64]: ...
def check_shape(dim: int, shape: _ShapeArgs) -> None: ...

# What the solvers accept as obstacles (a Scene alone is tested on its grid).
_Obstacles = ObstacleGrid | Scene | SceneIn

# The core's names, in the order of its lists (status codes and step kind codes index them).
METHODS: list[str]
MEANS: list[str]
COLLISIONS: list[str]
# The methods that avoid the chain's collision with itself unless told otherwise.
SELF_COLLISION_METHODS: list[str]
# The options each method reads (by the core's field names), and those every method reads.
METHOD_OPTIONS: dict[str, list[str]]
OPTIONS_READ_BY_ALL: list[str]
STATUSES: list[str]
STEP_KINDS: list[str]
# refine's defaults for budget=None and restarts=None.
DEFAULT_BUDGET: int
# The most modules a manipulator may have.
MAX_MODULES: int
# The least distance, in modules, between two modules tested for self-collision unless told otherwise.
DEFAULT_SELF_GAP: int
# The most cells a grid may have.
MAX_CELLS: int
# The most configurations method "exhaustive" scans.
MAX_CONFIGURATIONS: int
GOAL_SLACK: float
# The least margin of a swept test, as a fraction of the reach bound.
MIN_MARGIN: float
# A plan's statuses and strategies, as Plan.status and Plan.strategy name them.
PLAN_STATUSES: list[str]
PLAN_STRATEGIES: list[str]
# Where a goal chosen toward a start came from ("method": the method's own answer).
GOAL_ORIGINS: list[str]
# The plan search's defaults: parallel, limit, margin (None: the sweeper's).
PLAN_DEFAULTS: dict[str, Any]
DEFAULT_RESTARTS: int

@final
class Options:
    def __new__(
        cls,
        *,
        method: str,
        iterations: int,
        weight: float,
        seed: int,
        mean: str,
        max_loops: int,
        l: float,
        k: int,
        trace: bool,
        tol: tuple[float, float] | None,
        budget: int | None,
        restarts: int | None,
        self_collision: bool | None,
    ) -> Options: ...
    def with_threads(self, threads: int) -> Options: ...
    def check(self, m: Manipulator) -> None: ...
    def check_values(self) -> None: ...
    @staticmethod
    def defaults() -> dict[str, Any]: ...

@final
class Solution:
    @property
    def config(self) -> _I64: ...
    @property
    def end_frame(self) -> _F64: ...
    @property
    def target(self) -> _F64: ...
    @property
    def error(self) -> float: ...
    @property
    def position_error(self) -> float: ...
    @property
    def angle_error(self) -> float: ...
    @property
    def collision_free(self) -> bool: ...
    @property
    def self_collision_free(self) -> bool: ...
    @property
    def reached(self) -> bool | None: ...
    @property
    def status(self) -> str: ...
    @property
    def loops(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def online_seconds(self) -> float: ...
    @property
    def trace_columns(self) -> _TraceColumns: ...
    @property
    def warnings(self) -> list[str]: ...

@final
class Manipulator:
    def __new__(cls, modules: list[Module], self_gap: int | None = None) -> Manipulator: ...
    @property
    def dim(self) -> int: ...
    @property
    def n_modules(self) -> int: ...
    @property
    def module_configs(self) -> list[int]: ...
    @property
    def l_min(self) -> float: ...
    @property
    def l_max(self) -> float: ...
    @property
    def reach(self) -> float: ...
    @property
    def extent(self) -> float: ...
    @property
    def self_gap(self) -> int: ...
    @property
    def modules(self) -> list[Module]: ...
    def forward(self, config: _I64) -> _F64: ...
    def check_configs(self, configs: _I64, name: str) -> None: ...
    def check_margin(self, margin: float) -> None: ...
    def module_frames(self, config: _I64) -> _F64: ...
    def first_contact(
        self, obstacles: _Obstacles | None, config: _I64, itself: bool
    ) -> tuple[int, int | None] | None: ...
    def obstacle_contacts(self, obstacles: _Obstacles | None, config: _I64) -> list[bool]: ...
    def self_collisions(self, config: _I64) -> _I64: ...
    def penalty(self, obstacles: _Obstacles | None, config: _I64, itself: bool) -> float: ...
    def measure(
        self,
        target: _F64,
        obstacles: _Obstacles | None,
        config: _I64,
        options: Options,
        evaluations: int,
        seconds: float,
    ) -> Solution: ...
    def solve(self, target: _F64, obstacles: _Obstacles | None, options: Options) -> Solution: ...
    def evaluate(
        self, target: _F64, obstacles: _Obstacles | None, configs: _I64, l: float, itself: bool
    ) -> tuple[_F64, _F64, _Bool]: ...
    def real_targets(self, obstacles: _Obstacles | None, itself: bool, count: int, seed: int) -> tuple[_F64, _I64]: ...
    def components(self, obstacles: _Obstacles | None, itself: bool, margin: float | None = None) -> _I64: ...
    def dense_collision(
        self, obstacles: _Obstacles | None, itself: bool, config: _I64, switches: list[tuple[int, int]], n: int
    ) -> tuple[float, int, int | None] | None: ...
    def instant(
        self, obstacles: _Obstacles | None, itself: bool, config: _I64, switches: list[tuple[int, int]], s: float
    ) -> tuple[_F64, list[_F64], list[bool], list[tuple[int, int]]]: ...
    def plan(
        self,
        obstacles: _Obstacles | None,
        itself: bool,
        start: _I64,
        goal: _I64,
        parallel: int,
        limit: int,
        margin: float | None = None,
    ) -> Plan: ...
    # The goal and its origin, one of GOAL_ORIGINS.
    def choose_goal(
        self, target: _F64, obstacles: _Obstacles | None, start: _I64, options: Options
    ) -> tuple[Solution, str]: ...
    def plan_to_target(
        self,
        obstacles: _Obstacles | None,
        target: _F64,
        start: _I64,
        options: Options,
        parallel: int,
        limit: int,
        margin: float | None = None,
    ) -> tuple[Solution, Plan, str]: ...
    def track(
        self,
        obstacles: _Obstacles | None,
        targets: _F64,
        start: _I64,
        options: Options,
        parallel: int,
        limit: int,
        margin: float | None = None,
    ) -> list[tuple[Solution, Plan, str]]: ...
    def workspace(
        self,
        obstacles: _Obstacles | None,
        itself: bool,
        n: int,
        half_size: float | None,
        samples: int | None,
        seed: int,
        threads: int,
        progress: Callable[[int], object] | None = None,
    ) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.uint64], int, int, int, bool, float]: ...

def distance(dim: int, g1: _F64, g2: _F64, l: float) -> float: ...
def rigid_frame(dim: int, g: _F64, what: str) -> _F64: ...

# Batches (crates/dahm-py/src/batch.rs).
@final
class BatchColumns:
    def __len__(self) -> int: ...
    @property
    def configs(self) -> _I64: ...
    @property
    def targets(self) -> _F64: ...
    @property
    def errors(self) -> _F64: ...
    @property
    def position_errors(self) -> _F64: ...
    @property
    def angle_errors(self) -> _F64: ...
    @property
    def collision_free(self) -> _Bool: ...
    @property
    def self_collision_free(self) -> _Bool: ...
    @property
    def reached(self) -> _Bool | None: ...
    @property
    def status_codes(self) -> npt.NDArray[np.uint8]: ...
    @property
    def loops(self) -> _I64: ...
    @property
    def evaluations(self) -> npt.NDArray[np.uint64]: ...
    @property
    def online_seconds(self) -> _F64: ...
    @property
    def traces(self) -> list[_TraceColumns] | None: ...
    @property
    def warnings(self) -> list[list[str]]: ...

def check_targets(m: Manipulator, targets: _F64) -> int: ...
def solve_batch(
    m: Manipulator,
    targets: _F64,
    obstacles: _Obstacles | None,
    options: Options,
    seeds: npt.NDArray[np.uint64],
    threads: int,
    first: int = 0,
    progress: Callable[[int], object] | None = None,
) -> BatchColumns: ...

@final
class Plan:
    @property
    def configs(self) -> _I64: ...
    @property
    def steps(self) -> list[list[tuple[int, int, int]]]: ...
    @property
    def clearances(self) -> _F64: ...
    @property
    def status(self) -> str: ...
    @property
    def proven(self) -> bool | None: ...
    @property
    def strategy(self) -> str | None: ...
    @property
    def checks(self) -> int: ...
    @property
    def online_seconds(self) -> float: ...
    @property
    def margin(self) -> float: ...
