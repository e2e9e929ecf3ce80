"""Obstacle shapes (docs/algorithm.md §13): boxes, balls, capsules, convex
hulls, 2D polygons and 3D meshes. `dahm.Obstacles` (python/dahm/obstacles.py)
places a set of them around a manipulator's base.

Shapes are given in world coordinates; every shape takes an optional `pose`
(a (d+1, d+1) homogeneous matrix, or an object holding one in `.A` such as
spatialmath's SE2 / SE3) that places its own coordinates in the world.
Geometry is checked when a shape is made (parry, in the Rust core); a bad
shape raises `dahm.DahmError` naming the argument.
"""

from __future__ import annotations

import errno
import os
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from .errors import DahmError, InvalidInputError


class Shape:
    """An obstacle shape; see the subclasses. Shapes are immutable, compare
    equal when their defining arrays are, and pickle as them.

    Attributes:
        kind: The shape's name in scene files ("box", "ball", ...).
        dim: 2 or 3.
        pose: The (d+1, d+1) pose of the shape's coordinates in the world.
    """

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
        self._pose = cv.as_pose(pose, "pose", points.shape[1], f"shape (its points are {points.shape[1]}D)")
        for a in (self._points, self._triangles, self._pose):
            a.flags.writeable = False
        # The core checks the geometry as a scene of it would.
        try:
            _core.check_shape(self.dim, self._flat())
        except DahmError as e:
            raise type(e)(f"{type(self).__name__}: {str(e).split(': ', 1)[-1]}") from None

    def _span(self) -> npt.NDArray[np.float64]:
        """Points of the shape's own coordinates whose convex hull, grown by
        the radius, holds the shape (a box: its corners)."""
        return self._points

    def _bounds(self, to_frame: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The shape's axis-aligned bounds (lo, hi) in the frame the pose
        `to_frame` maps world coordinates into."""
        d = self.dim
        place = to_frame @ self._pose
        points = self._span() @ place[:d, :d].T + place[:d, d]
        return points.min(axis=0) - self._radius, points.max(axis=0) + self._radius

    def _flat(self) -> _core._ShapeArgs:
        """(kind, points, radius, triangles, pose) as the core takes them."""
        return (self.kind, self._points, self._radius, self._triangles.ravel().tolist(), self._pose)

    @property
    def dim(self) -> int:
        """2 or 3."""
        return int(self._points.shape[1])

    @property
    def pose(self) -> np.ndarray:
        """The (d+1, d+1) pose of the shape's coordinates in the world (read-only)."""
        return self._pose

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Shape:
        """The shape of the class from its defining arrays (as `_state` holds them)."""
        raise NotImplementedError

    def _state(self) -> dict[str, Any]:
        """The shape as arrays: its class name, defining points, radius,
        triangles and pose (what pickles and .npz files hold)."""
        return {
            "class": type(self).__name__,
            "points": self._points,
            "radius": self._radius,
            "triangles": self._triangles,
            "pose": self._pose,
        }

    @staticmethod
    def _from_state(state: dict[str, Any]) -> Shape:
        """The shape of a `_state`.

        Raises:
            InvalidInputError: for a class name that is not a dahm shape.
        """
        s = _saved.State.of(state)
        kind = _SHAPES[s.text("class", tuple(_SHAPES))]
        triangles = s.integers("triangles", 2, 0, 2**63)
        return kind._make(s.numbers("points", 2), s.number("radius"), triangles, s.numbers("pose", 2))

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickles as `_state`."""
        return Shape._from_state, (self._state(),)

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return False
        mine, theirs = self._state(), other._state()
        return all(np.array_equal(mine[k], theirs[k]) for k in mine)

    def __hash__(self) -> int:
        # + 0.0 makes -0.0 0.0: equal points (array_equal) hash alike.
        return hash((type(self).__name__, (self._points + 0.0).tobytes()))

    def __repr__(self) -> str:
        return f"dahm.{type(self).__name__}(dim={self.dim})"


class Box(Shape):
    """The box `[-half_extents, half_extents]` in its own coordinates, placed by `pose`.

    Args:
        half_extents: d positive half side lengths (d = 2 or 3).
        pose: Where the box's centre and axes stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        half_extents: The d half side lengths.
    """

    __slots__ = ()
    kind = "box"

    def __init__(self, half_extents: npt.ArrayLike, pose: Any = None) -> None:
        half = cv.as_real(half_extents, "half_extents")
        if half.shape not in ((2,), (3,)):
            raise InvalidInputError(f"half_extents must hold 2 or 3 numbers, got shape {half.shape}")
        self._init(half[None, :], 0.0, None, pose)

    @property
    def half_extents(self) -> np.ndarray:
        """The d half side lengths."""
        return cast("npt.NDArray[np.float64]", self._points[0])

    def _span(self) -> npt.NDArray[np.float64]:
        """The box's 2^d corners."""
        half = self._points[0]
        signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * len(half))).reshape(len(half), -1).T
        return cast("npt.NDArray[np.float64]", signs * half)

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Box:
        return cls(points[0], pose)


class Ball(Shape):
    """A disc (2D) or ball (3D) of `radius` around `center`.

    Args:
        radius: The radius, > 0.
        center: The centre, d numbers.
        pose: Where the shape's own coordinates stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        radius: The radius.
        center: The centre (d,).
    """

    __slots__ = ()
    kind = "ball"

    def __init__(self, radius: float, center: npt.ArrayLike, pose: Any = None) -> None:
        c = cv.as_real(center, "center")
        if c.shape not in ((2,), (3,)):
            raise InvalidInputError(f"center must hold 2 or 3 numbers, got shape {c.shape}")
        self._init(c[None, :], cv.as_float(radius, "radius"), None, pose)

    @property
    def radius(self) -> float:
        """The radius."""
        return self._radius

    @property
    def center(self) -> np.ndarray:
        """The centre (d,)."""
        return cast("npt.NDArray[np.float64]", self._points[0])

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Ball:
        return cls(radius, points[0], pose)


class Capsule(Shape):
    """The points within `radius` of the segment from `a` to `b`.

    Args:
        a: One end of the segment, d numbers.
        b: The other end.
        radius: The radius, > 0.
        pose: Where the shape's own coordinates stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        radius: The radius.
    """

    __slots__ = ()
    kind = "capsule"

    def __init__(self, a: npt.ArrayLike, b: npt.ArrayLike, radius: float, pose: Any = None) -> None:
        a, b = cv.as_real(a, "a"), cv.as_real(b, "b")
        if a.shape not in ((2,), (3,)) or b.shape != a.shape:
            raise InvalidInputError(
                f"a and b must be two points of 2 or 3 numbers each, got shapes {a.shape} and {b.shape}"
            )
        self._init(np.stack([a, b]), cv.as_float(radius, "radius"), None, pose)

    @property
    def radius(self) -> float:
        """The radius."""
        return self._radius

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Capsule:
        return cls(points[0], points[1], radius, pose)


class ConvexHull(Shape):
    """The convex hull of `points`.

    Args:
        points: (K, d): at least d + 1 points, not all on one line (plane).
        pose: Where the shape's own coordinates stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        points: The (K, d) points as given.
    """

    __slots__ = ()
    kind = "convex-hull"

    def __init__(self, points: npt.ArrayLike, pose: Any = None) -> None:
        self._init(cv.as_points(points, "points"), 0.0, None, pose)

    @property
    def points(self) -> np.ndarray:
        """The (K, d) points as given."""
        return self._points

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> ConvexHull:
        return cls(points, pose)


class Polygon(Shape):
    """A simple polygon in 2D (its edges do not cross), possibly non-convex.

    Args:
        points: (K, 2), in order around it, either direction; 3 <= K <= 4096
            (its triangulation is quadratic in K, docs/algorithm.md §15.2).
        pose: Where the shape's own coordinates stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        points: The (K, 2) points as given.
    """

    __slots__ = ()
    kind = "polygon"

    def __init__(self, points: npt.ArrayLike, pose: Any = None) -> None:
        self._init(cv.as_points(points, "points", (2,)), 0.0, None, pose)

    @property
    def points(self) -> np.ndarray:
        """The (K, d) points as given."""
        return self._points

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Polygon:
        return cls(points, pose)


class Mesh(Shape):
    """The solid enclosed by a closed triangle mesh in 3D.

    The mesh must be closed and consistently oriented (every edge shared by
    two triangles in opposite directions); inward-facing meshes are turned
    outwards.

    Args:
        vertices: (V, 3) points.
        triangles: (T, 3) vertex indices.
        pose: Where the shape's own coordinates stand in the world: a (d+1, d+1)
            homogeneous matrix or an object holding one in ``.A`` (default: the
            identity).

    Raises:
        InvalidInputError: for bad arguments or geometry the core refuses.

    Attributes:
        vertices: The (V, 3) vertices, in the mesh's own coordinates.
        triangles: The (T, 3) vertex indices as given.
    """

    __slots__ = ()
    kind = "mesh"

    def __init__(self, vertices: npt.ArrayLike, triangles: npt.ArrayLike, pose: Any = None) -> None:
        v = cv.as_points(vertices, "vertices", (3,))
        t = cv.as_array(triangles, "triangles")
        if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] == 0 or t.dtype.kind not in "iu":
            raise InvalidInputError(
                f"triangles must be a (T, 3) array of vertex indices, got shape {t.shape}, dtype {t.dtype}"
            )
        if t.min() < 0 or t.max() >= len(v):
            raise InvalidInputError(f"triangles must index the {len(v)} vertices (0 … {len(v) - 1})")
        self._init(v, 0.0, np.array(t, dtype=np.int64), pose)

    @classmethod
    def load(cls, path: str | bytes | os.PathLike[str] | os.PathLike[bytes], pose: Any = None) -> Mesh:
        """A mesh from an STL (ASCII or binary) or OBJ file (chosen by the
        extension); OBJ polygon faces are triangulated and all objects merged.
        A file may hold at most 2^20 (1 048 576) triangles.

        Args:
            path: The file.
            pose: As for `Mesh`.

        Returns:
            The mesh.

        Raises:
            FileNotFoundError: for a missing file (or a link's missing target).
            InvalidInputError: for a path that is not a str, bytes or
                os.PathLike, is empty or holds a NUL, a loop of symbolic links,
                or a file that is not a closed mesh of at most 2^20 triangles.
        """
        path = cv.as_load_path(path, "part.stl")
        if not os.path.exists(path):
            _check_link(path)
            raise FileNotFoundError(f"mesh file {path} does not exist")
        _saved.check_regular(path, "a mesh file")
        vertices, triangles = _core.load_mesh_file(path)
        try:
            # The reader's arrays are new and well formed (float64 (V, 3),
            # int64 (T, 3)): kept as they are, not copied again, so that a
            # file of a million triangles is refused or taken within a second.
            mesh = cls.__new__(cls)
            mesh._init(vertices, 0.0, triangles, pose)
            return mesh
        except DahmError as e:  # the file's mesh, not the caller's arrays
            raise type(e)(f"mesh file {path}: {e}") from None

    @property
    def vertices(self) -> np.ndarray:
        """The (V, 3) vertices, in the mesh's own coordinates."""
        return self._points

    @property
    def triangles(self) -> np.ndarray:
        """The (T, 3) vertex indices as given."""
        return self._triangles

    @classmethod
    def _make(cls, points: np.ndarray, radius: float, triangles: np.ndarray, pose: np.ndarray) -> Mesh:
        return cls(points, triangles, pose)


def _check_link(path: str) -> None:
    """Says why a path that is a symbolic link leads to no file: a loop of
    links, or a target that is missing (nothing for any other path)."""
    try:
        os.stat(path)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise InvalidInputError(f"mesh file {path} is a loop of symbolic links; it cannot be resolved") from None
        if os.path.islink(path):
            raise FileNotFoundError(
                f"mesh file {path} is a symbolic link to {os.readlink(path)}, which does not exist"
            ) from None


# The shapes by class name, for `Shape._from_state`.
_SHAPES: dict[str, type[Shape]] = {kind.__name__: kind for kind in (Box, Ball, Capsule, ConvexHull, Polygon, Mesh)}
