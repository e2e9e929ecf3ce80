"""Obstacles as shapes (docs/algorithm.md §13): boxes, balls, capsules,
convex hulls, 2D polygons and 3D meshes, and `Obstacles`, a set of them
placed around a manipulator's base with the grid rasterised from them.

Shapes are given in world coordinates; every shape takes an optional `pose`
(a (d+1, d+1) homogeneous matrix, or an object holding one in `.A` such as
spatialmath's SE2 / SE3) that places its own coordinates in the world.
Geometry is checked when a shape is made (parry, in the Rust core); a bad
shape raises `dahm.DahmError` naming the argument.
"""

from __future__ import annotations

import os
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from .errors import DahmError
from .model import Manipulator
from .obstacles import ObstacleGrid

COLLISIONS = ("grid", "exact")


class Shape:
    """An obstacle shape; see the subclasses. Shapes are immutable and
    picklable (by their defining arrays)."""

    __slots__ = ("_points", "_radius", "_triangles", "_pose")
    kind = ""

    _points: npt.NDArray[np.float64]
    _radius: float
    _triangles: npt.NDArray[np.int64]
    _pose: npt.NDArray[np.float64]

    def _init(
        self, points: npt.NDArray[np.float64], radius: float, triangles: npt.NDArray[np.int64] | None, pose: Any
    ) -> None:
        self._points = points
        self._radius = float(radius)
        self._triangles = np.zeros((0, 3), dtype=np.int64) if triangles is None else triangles
        self._pose = cv.as_pose(pose, "pose", points.shape[1])
        for a in (self._points, self._triangles, self._pose):
            a.flags.writeable = False
        # The core checks the geometry (a tiny scene of this shape alone).
        try:
            _core.Scene(self.dim, [self._flat()], np.eye(self.dim + 1), 2, 1.0)
        except DahmError as e:
            raise DahmError(f"{type(self).__name__}: {str(e).split(': ', 1)[-1]}") from None

    def _flat(self) -> _core.ShapeArgs:
        """(kind, points, radius, triangles, pose) as the core takes them."""
        return (self.kind, self._points, self._radius, [int(i) for i in self._triangles.ravel()], self._pose)

    @property
    def dim(self) -> int:
        """2 or 3."""
        return int(self._points.shape[1])

    @property
    def pose(self) -> np.ndarray:
        """The (d+1, d+1) pose of the shape's coordinates in the world (read-only)."""
        return self._pose

    def _args(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def __reduce__(self) -> tuple[type[Shape], tuple[Any, ...]]:
        return (type(self), self._args())

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and all(np.array_equal(a, b) for a, b in zip(self._state(), other._state()))

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._points.tobytes()))

    def _state(self) -> tuple[np.ndarray, ...]:
        return (self._points, np.array(self._radius), self._triangles, self._pose)

    def __repr__(self) -> str:
        return f"dahm.{type(self).__name__}(dim={self.dim})"


class Box(Shape):
    """The box `[-half_extents, half_extents]` in its own coordinates, placed by `pose`.

    half_extents: d positive half side lengths (d = 2 or 3).
    pose: where the box's centre and axes stand in the world (default: the origin, axis-aligned).
    """

    __slots__ = ()
    kind = "box"

    def __init__(self, half_extents: npt.ArrayLike, pose: Any = None) -> None:
        half = cv.as_real(half_extents, "half_extents")
        if half.shape not in ((2,), (3,)):
            raise DahmError(f"half_extents must hold 2 or 3 numbers, got shape {half.shape}")
        self._init(half[None, :], 0.0, None, pose)

    @property
    def half_extents(self) -> np.ndarray:
        """The d half side lengths."""
        return cast("npt.NDArray[np.float64]", self._points[0])

    def _args(self) -> tuple[Any, ...]:
        return (self._points[0], self._pose)


class Ball(Shape):
    """A disc (2D) or ball (3D) of `radius` around `center` (d numbers)."""

    __slots__ = ()
    kind = "ball"

    def __init__(self, radius: float, center: npt.ArrayLike, pose: Any = None) -> None:
        c = cv.as_real(center, "center")
        if c.shape not in ((2,), (3,)):
            raise DahmError(f"center must hold 2 or 3 numbers, got shape {c.shape}")
        self._init(c[None, :], cv.as_float(radius, "radius"), None, pose)

    @property
    def radius(self) -> float:
        """The radius."""
        return self._radius

    @property
    def center(self) -> np.ndarray:
        """The centre (d,)."""
        return cast("npt.NDArray[np.float64]", self._points[0])

    def _args(self) -> tuple[Any, ...]:
        return (self._radius, self._points[0], self._pose)


class Capsule(Shape):
    """The points within `radius` of the segment from `a` to `b` (d numbers each)."""

    __slots__ = ()
    kind = "capsule"

    def __init__(self, a: npt.ArrayLike, b: npt.ArrayLike, radius: float, pose: Any = None) -> None:
        a, b = cv.as_real(a, "a"), cv.as_real(b, "b")
        if a.shape not in ((2,), (3,)) or b.shape != a.shape:
            raise DahmError(f"a and b must be two points of 2 or 3 numbers each, got shapes {a.shape} and {b.shape}")
        self._init(np.stack([a, b]), cv.as_float(radius, "radius"), None, pose)

    @property
    def radius(self) -> float:
        """The radius."""
        return self._radius

    def _args(self) -> tuple[Any, ...]:
        return (self._points[0], self._points[1], self._radius, self._pose)


class ConvexHull(Shape):
    """The convex hull of `points` (K, d): at least d + 1 points not all on one line (plane)."""

    __slots__ = ()
    kind = "convex-hull"

    def __init__(self, points: npt.ArrayLike, pose: Any = None) -> None:
        self._init(cv.as_points(points, "points"), 0.0, None, pose)

    @property
    def points(self) -> np.ndarray:
        """The (K, d) points as given."""
        return self._points

    def _args(self) -> tuple[Any, ...]:
        return (self._points, self._pose)


class Polygon(Shape):
    """A simple polygon in 2D (its edges do not cross), possibly non-convex:
    `points` (K, 2) in order around it, either direction."""

    __slots__ = ()
    kind = "polygon"

    def __init__(self, points: npt.ArrayLike, pose: Any = None) -> None:
        self._init(cv.as_points(points, "points", (2,)), 0.0, None, pose)

    @property
    def points(self) -> np.ndarray:
        """The (K, d) points as given."""
        return self._points

    def _args(self) -> tuple[Any, ...]:
        return (self._points, self._pose)


class Mesh(Shape):
    """The solid enclosed by a closed triangle mesh in 3D.

    vertices: (V, 3) points; triangles: (T, 3) vertex indices. The mesh must
    be closed and consistently oriented (every edge shared by two triangles
    in opposite directions); inward-facing meshes are turned outwards.
    """

    __slots__ = ()
    kind = "mesh"

    def __init__(self, vertices: npt.ArrayLike, triangles: npt.ArrayLike, pose: Any = None) -> None:
        v = cv.as_points(vertices, "vertices", (3,))
        t = cv.as_array(triangles, "triangles")
        if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] == 0 or not np.issubdtype(t.dtype, np.integer):
            raise DahmError(f"triangles must be a (T, 3) array of vertex indices, got shape {t.shape}, dtype {t.dtype}")
        if t.min() < 0 or t.max() >= len(v):
            raise DahmError(f"triangles must index the {len(v)} vertices (0 … {len(v) - 1})")
        self._init(v, 0.0, np.array(t, dtype=np.int64), pose)

    @classmethod
    def load(cls, path: str | os.PathLike[str], pose: Any = None) -> Mesh:
        """A mesh from an STL (ASCII or binary) or OBJ file (chosen by the
        extension); OBJ polygon faces are triangulated and all objects merged.
        Raises FileNotFoundError for a missing file, DahmError for a bad one."""
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileNotFoundError(f"mesh file {path} does not exist")
        vertices, triangles = _core.load_mesh_file(path)
        return cls(vertices, triangles, pose)

    @property
    def vertices(self) -> np.ndarray:
        """The (V, 3) vertices, in the mesh's own coordinates."""
        return self._points

    @property
    def triangles(self) -> np.ndarray:
        """The (T, 3) vertex indices as given."""
        return self._triangles

    def _args(self) -> tuple[Any, ...]:
        return (self._points, self._triangles, self._pose)


def as_collision(value: Any) -> str:
    """A collision mode: "grid" (the paper's module-area test) or "exact"."""
    name = cv.as_name(value, "collision")
    if name not in COLLISIONS:
        raise DahmError(f"unknown collision {name!r}: expected one of {', '.join(COLLISIONS)}")
    return name


class Obstacles:
    """A set of shapes around a manipulator, with its conservative grid.

    shapes: a sequence of `Shape`s of one dimension, in world coordinates.
    n: grid divisions per axis (even; docs/algorithm.md §4).
    half_size: h of the case space `[-h, h]^d` around the base; default the
        largest coordinate of the shapes' bounds in the base frame (so that the
        grid holds every shape); use the manipulator's `l_max` for the paper's.
    base: the pose of the manipulator's base in the world (default the
        identity); the grid is built in the base frame.

    `grid` is an `ObstacleGrid` whose cell is occupied exactly when its closed
    box meets a shape. Solvers use it with `collision="grid"`; with
    `collision="exact"` a module collides when its body (the convex hull of its
    corners) meets a shape. Picklable; `save` / `load` keep it in a .npz file.
    """

    __slots__ = ("_shapes", "_base", "_core", "_grid")

    def __init__(self, shapes: Any, n: int = 80, half_size: float | None = None, base: Any = None) -> None:
        shapes = tuple(cv.as_sequence(shapes, "shapes"))
        if not shapes:
            raise DahmError("shapes must hold at least one shape")
        for i, s in enumerate(shapes):
            if not isinstance(s, Shape):
                raise DahmError(f"shapes[{i}] must be a dahm shape (Box, Ball, ...), got {type(s).__name__}")
            if s.dim != shapes[0].dim:
                raise DahmError(
                    f"shapes must share one dimension: shapes[0] is {shapes[0].dim}D, shapes[{i}] is {s.dim}D"
                )
        dim = shapes[0].dim
        self._shapes: tuple[Shape, ...] = shapes
        self._base = cv.as_pose(base, "base", dim)
        self._base.flags.writeable = False
        h = None if half_size is None else cv.as_float(half_size, "half_size")
        self._core = _core.Scene(dim, [s._flat() for s in shapes], self._base, cv.as_int(n, "n"), h)
        self._grid = ObstacleGrid._from_core(self._core.grid())

    @property
    def shapes(self) -> tuple[Shape, ...]:
        """The shapes, in world coordinates."""
        return self._shapes

    @property
    def grid(self) -> ObstacleGrid:
        """The conservative grid (a cell is occupied when its closed box meets a shape)."""
        return self._grid

    @property
    def occupancy(self) -> np.ndarray:
        """`grid.occupancy` (read-only), so that code reading a grid's cells
        (such as `dahm.reference`) takes an Obstacles as its grid."""
        return self._grid.occupancy

    @property
    def base(self) -> np.ndarray:
        """The pose of the manipulator's base in the world (read-only)."""
        return self._base

    @property
    def dim(self) -> int:
        """2 or 3."""
        return self._core.dim

    @property
    def n(self) -> int:
        """Grid divisions per axis."""
        return self._core.n

    @property
    def half_size(self) -> float:
        """h of the case space `[-h, h]^d` around the base."""
        return self._core.half_size

    def _view(self, collision: str) -> _core.SceneIn:
        """The core obstacles for one collision mode."""
        return self._core.within(as_collision(collision))

    def first_collision(self, m: Manipulator, config: npt.ArrayLike, collision: str = "grid") -> int | None:
        """The first module from the base that collides, or None.

        collision: "grid" (its module area covers an occupied cell of `grid`)
        or "exact" (its body meets a shape)."""
        m = self.grid._check(m)
        return m._core.first_collision(self._view(collision), cv.as_config(config, "config", m.n_modules))

    def penalty(self, m: Manipulator, config: npt.ArrayLike, collision: str = "grid") -> float:
        """What escaping and the GA minimise: C* on the grid, or in exact mode
        the occupied grid cells met by colliding bodies (0 exactly when no body
        meets a shape; docs/algorithm.md §13)."""
        m = self.grid._check(m)
        return float(m._core.penalty(self._view(collision), cv.as_config(config, "config", m.n_modules)))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the shapes, base and grid size to a .npz file (versioned)."""
        from . import _saved

        _saved.save_obstacles(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Obstacles:
        """Reads a file written by `save`; raises DahmError for a file of
        another kind or version, OSError for a missing one."""
        from . import _saved

        return _saved.load_obstacles(path)

    def __reduce__(self) -> tuple[type[Obstacles], tuple[Any, ...]]:
        return (Obstacles, (self._shapes, self.n, self.half_size, self._base))

    def __repr__(self) -> str:
        return f"dahm.Obstacles({len(self._shapes)} shapes, dim={self.dim}, n={self.n}, half_size={self.half_size:.6g})"
