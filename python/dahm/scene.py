"""Scene files (TOML, read with the standard library's `tomllib`): a
manipulator, its obstacles, a target and solver options in one file
(docs/howto/obstacles.md shows one of each kind).

    [manipulator]            kind = "vgt" | "rps", modules = 20
                             (or [[manipulator.module]] tables, or file = "arm.npz")
    [obstacles]              n, half_size, base, and one of: [[obstacles.shape]]
                             tables, image = "plan.png", occupancy = "grid.npy",
                             field = "p" | "s"
    [target]                 matrix = [[...]], or position = [...] with angle (2D)
                             or rotation_vector (3D), or real = true with seed;
                             optional (a scene without one is only drawn: dahm view)
    [solver]                 the keywords of dahm.solve (method, collision, ...)
    [plan]                   start = [...] or { real = true, seed = 0 }; goal = [...]
                             (or the [target]), or targets = [pose, ...] (a track);
                             parallel, limit, margin (dahm plan runs it)

Paths are relative to the scene file. `load_scene` checks everything before
it returns, so a malformed scene raises one `DahmError` naming the file, the
key and what was expected, and nothing is half-built.
"""

from __future__ import annotations

import codecs
import math
import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal, TypeVar, overload

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from . import shapes as sh
from .api import real_targets, solve
from .errors import DahmError, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, Module
from .obstacles import Obstacles, core_view
from .options import NAMES, Options, named_as
from .plan import DEFAULT_LIMIT, SEARCH_DEFAULTS, Plan, plan, search_options
from .solution import Solution, _same
from .track import Track, track

# A parsed TOML table: its values are whatever the file holds, checked by `_Reader`.
Table = dict[str, Any]
_T = TypeVar("_T")


def _equal(a: Any, b: Any) -> bool:
    """Value equality through dicts and lists (a scene's options), arrays as `Solution` compares them."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_equal, a, b))
    return _same(a, b)


def _fields_equal(a: Any, b: Any) -> bool:
    """A scene's or a plan table's ``==``: field by field, by value."""
    return all(_equal(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))


#: The [solver] keys a plan or track uses (to answer a target frame).
PLAN_SOLVER_KEYS = ("method", "seed", "tol", "budget", "collision", "self_collision")


@dataclass(frozen=True, eq=False)
class PlanSpec:
    """A scene's ``[plan]`` table: what `Scene.run_plan` plans.

    Attributes:
        start: (N,) int64: the configuration the manipulator is in (0-based
            states, as `dahm.Solution.config`; the CLI prints j + 1).
        goal: (N,) int64 goal configuration, or None (then the targets, or
            the scene's [target], are the goal).
        targets: (K, d+1, d+1) frames of a track, or None.
        parallel: Up to this many modules switch in one step.
        limit: The most tests of each plan's search.
        margin: δ of the swept test, or None for `dahm.plan`'s default.
    """

    start: npt.NDArray[np.int64]
    goal: npt.NDArray[np.int64] | None = None
    targets: npt.NDArray[np.float64] | None = None
    parallel: int = SEARCH_DEFAULTS["parallel"]
    limit: int = DEFAULT_LIMIT
    margin: float | None = SEARCH_DEFAULTS["margin"]

    def __eq__(self, other: object) -> bool:
        return _fields_equal(self, other) if isinstance(other, PlanSpec) else NotImplemented

    __hash__ = None  # type: ignore[assignment]  # it holds arrays


@dataclass(frozen=True, eq=False)
class Scene:
    """What a scene file holds (`dahm.load_scene` reads one).

    Attributes:
        manipulator: The `dahm.Manipulator`.
        obstacles: A `dahm.Obstacles` (shapes), a `dahm.ObstacleGrid`, or None.
        target: The (d+1, d+1) target frame, or None when the file has no
            ``[target]`` table (the scene can be drawn, not solved).
        options: The keywords of `dahm.solve` from the ``[solver]`` table, as
            given (checked with `dahm.Options` by `load_scene`).
        path: The scene file.
        plan: The ``[plan]`` table, or None.
    """

    manipulator: Manipulator
    obstacles: Obstacles | ObstacleGrid | None
    target: npt.NDArray[np.float64] | None
    options: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None
    plan: PlanSpec | None = None

    def __eq__(self, other: object) -> bool:
        return _fields_equal(self, other) if isinstance(other, Scene) else NotImplemented

    __hash__ = None  # type: ignore[assignment]  # it holds arrays and a dict

    def solve(self) -> Solution:
        """`dahm.solve` of the scene's problem with its options.

        Returns:
            The answer.

        Raises:
            InvalidInputError: when the scene has no target.
        """
        if self.target is None:
            raise InvalidInputError(f"scene {self.path}: no [target] table, so nothing to solve")
        with named_as(self._keys()):
            return solve(self.manipulator, self.target, self.obstacles, **self.options)

    def _keys(self) -> dict[str, str]:
        """How the option warnings of a run of the scene name its options:
        by file and key, as its errors do ("scene s.toml: solver.budget")."""
        return {name: f"scene {self.path}: solver.{name}" for name in NAMES}

    def run_plan(self) -> Plan | Track:
        """The scene's ``[plan]``: `dahm.track` of its targets, else
        `dahm.plan` to its goal configuration, else to the scene's
        [target] frame, with the [solver] options.

        Returns:
            The plan, or the track.

        Raises:
            InvalidInputError: when the scene has no [plan] table, or neither
                a goal nor targets nor a [target]; for a start or goal that
                collides (naming the scene and plan.start or plan.goal).
        """
        spec = self.plan
        if spec is None:
            raise InvalidInputError(f"scene {self.path}: no [plan] table, so nothing to plan")
        if spec.targets is None and spec.goal is None and self.target is None:
            raise InvalidInputError(f"scene {self.path}: [plan] has no goal or targets and the scene no [target]")
        try:
            with named_as(self._keys()):
                return self._run_plan(spec)
        except DahmError as e:
            # "the goal configuration collides: ..." names the scene's key: plan.goal (or plan.start).
            text = str(e)
            key = next((k for k in ("start", "goal") if text.startswith(f"the {k} configuration ")), None)
            raise type(e)(f"scene {self.path}: {'plan.' + key if key else '[plan]'}: {text}") from None

    def _run_plan(self, spec: PlanSpec) -> Plan | Track:
        m, o, opts = self.manipulator, self.obstacles, self.options
        search: dict[str, Any] = {"parallel": spec.parallel, "limit": spec.limit, "margin": spec.margin}
        if spec.targets is not None:
            return track(m, spec.targets, o, start=spec.start, **search, **opts)
        goal = spec.goal if spec.goal is not None else self.target
        assert goal is not None  # run_plan checked
        # All the options, so that plan warns of those a configuration goal ignores (method, seed, tol, budget).
        return plan(m, spec.start, goal, o, **search, **opts)


class _Reader:
    """Reads values out of the parsed file, naming file and key in every error."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, expected: str, got: object = None) -> InvalidInputError:
        found = "" if got is None else f", got {cv.shown(got)}"
        # The key's path as shown values are (without their quotes): a file's own key may be of any length.
        path = cv.shown(key)[1:-1]
        return InvalidInputError(f"scene {self.path}: {path}: expected {expected}{found}")

    def keys(self, table: Table, where: str, allowed: tuple[str, ...]) -> None:
        unknown = sorted(set(table) - set(allowed))
        if unknown:
            raise self.fail(f"{where}.{unknown[0]}", f"one of the keys {', '.join(allowed)}", None)

    @overload
    def sub(self, data: Table, key: str, where: str, required: Literal[True]) -> Table: ...
    @overload
    def sub(self, data: Table, key: str, where: str, required: bool = False) -> Table | None: ...
    def sub(self, data: Table, key: str, where: str, required: bool = False) -> Table | None:
        value = data.get(key)
        if value is None:
            if required:
                raise self.fail(f"{where}{key}", "a table")
            return None
        if not isinstance(value, dict):
            raise self.fail(f"{where}{key}", "a table", value)
        return value

    def number(self, table: Table, key: str, where: str, default: float | None = None, positive: bool = False) -> Any:
        value = table.get(key, default)
        if value is None:
            return None
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or (positive and value <= 0)
        ):
            raise self.fail(f"{where}.{key}", "a positive number" if positive else "a number", value)
        return value

    def integer(self, table: Table, key: str, where: str, default: int | None = None, lo: int = 0) -> Any:
        value = table.get(key, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise self.fail(f"{where}.{key}", f"an integer >= {lo}", value)
        return value

    def string(
        self, table: Table, key: str, where: str, choices: tuple[str, ...] | None = None, default: str | None = None
    ) -> Any:
        value = table.get(key, default)
        if value is None:
            return None
        if not isinstance(value, str) or (choices and value not in choices):
            raise self.fail(
                f"{where}.{key}", f"one of {', '.join(map(repr, choices))}" if choices else "a string", value
            )
        return value

    @overload
    def array(
        self, table: Table, key: str, where: str, shape: tuple[int | None, ...], required: Literal[True] = True
    ) -> npt.NDArray[np.float64]: ...
    @overload
    def array(
        self, table: Table, key: str, where: str, shape: tuple[int | None, ...], required: bool
    ) -> npt.NDArray[np.float64] | None: ...
    def array(
        self, table: Table, key: str, where: str, shape: tuple[int | None, ...], required: bool = True
    ) -> npt.NDArray[np.float64] | None:
        """A float array whose shape matches `shape` (None entries free)."""
        value = table.get(key)
        if value is None:
            if required:
                raise self.fail(f"{where}.{key}", f"an array of shape {_shape_text(shape)}")
            return None
        if not _all_numbers(value):
            raise self.fail(f"{where}.{key}", f"an array of numbers of shape {_shape_text(shape)}", value)
        try:
            a = np.array(value, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise self.fail(f"{where}.{key}", f"an array of numbers of shape {_shape_text(shape)}", value) from None
        if not np.all(np.isfinite(a)):
            raise self.fail(f"{where}.{key}", f"an array of finite numbers of shape {_shape_text(shape)}", value)
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            raise self.fail(f"{where}.{key}", f"an array of shape {_shape_text(shape)}", value)
        return a

    def file(self, table: Table, key: str, where: str) -> Path | None:
        value = self.string(table, key, where)
        if value is None:
            return None
        p = Path(value) if os.path.isabs(value) else self.path.parent / value
        if p.exists() and not p.is_file():
            raise self.fail(f"{where}.{key}", "a regular file, not a folder, FIFO or device", value)
        if not p.is_file():
            raise self.fail(f"{where}.{key}", "an existing file (relative to the scene file)", value)
        return p

    def pose(self, table: Any, where: str, dim: int) -> npt.NDArray[np.float64] | None:
        """A pose table: matrix = [[...]], or position with angle (2D) or
        rotation_vector (3D), either alone (the other the identity's: the
        origin, no turn); not empty."""
        if table is None:
            return None
        turn = "angle" if dim == 2 else "rotation_vector"
        # An empty table says nothing: a forgotten key, not the identity.
        if not isinstance(table, dict) or not table:
            raise self.fail(where, f"a table with matrix, or position and/or {turn}", table)
        self.keys(table, where, ("matrix", "position", turn))
        if "matrix" in table:
            if len(table) > 1:
                raise self.fail(where, "either matrix or position and rotation, not both")
            return self.array(table, "matrix", where, (dim + 1, dim + 1))
        g = np.eye(dim + 1)
        position = self.array(table, "position", where, (dim,), required=False)
        if position is not None:
            g[:dim, dim] = position
        if dim == 2:
            t = self.number(table, "angle", where, 0.0)
            g[:2, :2] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
        else:
            w = self.array(table, "rotation_vector", where, (3,), required=False)
            if w is not None:
                g[:3, :3] = _rotation(w)
        return g


def _all_numbers(value: Any) -> bool:
    """Whether a TOML value is a number or nested lists of numbers (ints
    and floats; not booleans or strings, which NumPy would convert)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, list):
            stack.extend(v)
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
    return True


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("K" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _rotation(w: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The rotation of a rotation vector (Rodrigues)."""
    t = float(np.linalg.norm(w))
    if t == 0.0:
        return np.eye(3)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]], dtype=np.float64) / t
    return np.eye(3) + math.sin(t) * k + (1 - math.cos(t)) * k @ k


def _rigid(g: Any, dim: int) -> npt.NDArray[np.float64]:
    """A pose, checked by the core to be a rigid transform (finite, its
    translation within the core's lengths), as given."""
    matrix = cv.as_matrix(g, "the pose", dim)
    _core.rigid_frame(dim, matrix, "the pose")
    return matrix


def _guard(r: _Reader, where: str, make: Callable[[], _T]) -> _T:
    """Runs a constructor, naming the scene key in its error (of the same class)."""
    try:
        return make()
    except DahmError as e:
        raise type(e)(f"scene {r.path}: {where}: {e}") from None


def _manipulator(r: _Reader, data: Table) -> Manipulator:
    where = "manipulator"
    t = r.sub(data, "manipulator", "", required=True)
    r.keys(t, where, ("kind", "modules", "module", "file"))
    given = [k for k in ("kind", "module", "file") if k in t]
    if len(given) != 1:
        raise r.fail(where, "exactly one of kind (with modules), module (a list of module tables) or file")
    if "file" in t:
        path = r.file(t, "file", where)
        assert path is not None  # the key is there
        return _guard(r, f"{where}.file", lambda: Manipulator.load(path))
    if "kind" in t:
        kind = r.string(t, "kind", where, ("vgt", "rps"))
        count = r.integer(t, "modules", where, 20, lo=1)
        return _guard(r, where, lambda: Manipulator.vgt(count) if kind == "vgt" else Manipulator.rps(count))
    specs = t["module"]
    if not isinstance(specs, list) or not specs:
        raise r.fail(f"{where}.module", "a non-empty list of module tables ([[manipulator.module]])", specs)
    modules: list[Module] = []
    for i, spec in enumerate(specs):
        w = f"{where}.module[{i}]"
        if not isinstance(spec, dict):
            raise r.fail(w, "a table", spec)
        kind = r.string(spec, "kind", w, ("vgt", "rps"))
        if kind is None:
            raise r.fail(f"{w}.kind", "'vgt' or 'rps'")
        count = r.integer(spec, "count", w, 1, lo=1)
        if len(modules) + count > _core.MAX_MODULES:
            raise r.fail(f"{w}.count", f"at most {_core.MAX_MODULES} modules in all (the manipulator's limit)", count)
        if kind == "vgt":
            r.keys(spec, w, ("kind", "count", "link", "ad", "ac", "bc"))
            kw = {k: spec[k] for k in ("link", "ad", "ac", "bc") if k in spec}
            mod = _guard(r, w, lambda: Module.vgt(**kw))
        else:
            r.keys(spec, w, ("kind", "count", "a", "b", "legs"))
            kw = {k: spec[k] for k in ("a", "b", "legs") if k in spec}
            mod = _guard(r, w, lambda: Module.rps(**kw))
        modules.extend([mod] * count)
    return _guard(r, where, lambda: Manipulator(modules))


_SHAPE_KEYS = {
    "box": ("half_extents",),
    "ball": ("radius", "center"),
    "capsule": ("a", "b", "radius"),
    "convex-hull": ("points",),
    "polygon": ("points",),
    "mesh": ("file", "vertices", "triangles"),
}


def _shape(r: _Reader, spec: Any, where: str, dim: int) -> sh.Shape:
    if not isinstance(spec, dict):
        raise r.fail(where, "a table", spec)
    kind = r.string(spec, "type", where, tuple(_SHAPE_KEYS))
    if kind is None:
        raise r.fail(f"{where}.type", f"one of {', '.join(map(repr, _SHAPE_KEYS))}")
    if (kind == "mesh" and dim != 3) or (kind == "polygon" and dim != 2):
        raise r.fail(
            f"{where}.type",
            "a 2D shape (a mesh is 3D; use a polygon)"
            if dim == 2
            else "a 3D shape (a polygon is 2D; use a mesh or convex-hull)",
            kind,
        )
    r.keys(spec, where, ("type", "pose", *_SHAPE_KEYS[kind]))
    pose = r.pose(spec.get("pose"), f"{where}.pose", dim)
    if kind == "box":
        half = r.array(spec, "half_extents", where, (dim,))
        return _guard(r, where, lambda: sh.Box(half, pose))
    if kind == "ball":
        radius = r.number(spec, "radius", where, positive=True)
        if radius is None:
            raise r.fail(f"{where}.radius", "a positive number")
        center = r.array(spec, "center", where, (dim,))
        return _guard(r, where, lambda: sh.Ball(radius, center, pose))
    if kind == "capsule":
        a, b = r.array(spec, "a", where, (dim,)), r.array(spec, "b", where, (dim,))
        radius = r.number(spec, "radius", where, positive=True)
        if radius is None:
            raise r.fail(f"{where}.radius", "a positive number")
        return _guard(r, where, lambda: sh.Capsule(a, b, radius, pose))
    if kind in ("convex-hull", "polygon"):
        points = r.array(spec, "points", where, (None, dim))
        make = sh.ConvexHull if kind == "convex-hull" else sh.Polygon
        return _guard(r, where, lambda: make(points, pose))
    if "file" in spec:
        if "vertices" in spec or "triangles" in spec:
            raise r.fail(where, "either file or vertices and triangles, not both")
        path = r.file(spec, "file", where)
        assert path is not None  # the key is there
        return _guard(r, f"{where}.file", lambda: sh.Mesh.load(path, pose))
    vertices = r.array(spec, "vertices", where, (None, 3))
    triangles = r.array(spec, "triangles", where, (None, 3))
    if not np.array_equal(triangles, np.round(triangles)):
        raise r.fail(f"{where}.triangles", "integer vertex indices")
    return _guard(r, where, lambda: sh.Mesh(vertices, triangles.astype(np.int64), pose))


def _reach(m: Manipulator) -> float:
    """The default half size of a scene's grid: the reach bound (for the
    paper's modules L_max, which the bound equals up to rounding, is kept)."""
    return max(m.reach, m.l_max)


def _obstacles(r: _Reader, data: Table, m: Manipulator) -> Obstacles | ObstacleGrid | None:
    where = "obstacles"
    t = r.sub(data, "obstacles", "")
    if t is None:
        return None
    r.keys(t, where, ("n", "half_size", "base", "shape", "image", "threshold", "occupancy", "field"))
    given = [k for k in ("shape", "image", "occupancy", "field") if k in t]
    if len(given) != 1:
        raise r.fail(where, "exactly one of shape (a list of shape tables), image, occupancy or field")
    dim = m.dim
    h = r.number(t, "half_size", where, None, positive=True)
    if "image" in t or "occupancy" in t:
        for key in ("n", "base"):
            if key in t:
                raise r.fail(f"{where}.{key}", f"nothing: the grid of an {given[0]} file is given cell by cell")
        if "image" in t:
            if dim != 2:
                raise r.fail(f"{where}.image", "a 3D obstacle source (images are 2D)")
            image = r.file(t, "image", where)
            assert image is not None  # the key is there
            threshold = r.number(t, "threshold", where, 0.5)
            return _guard(r, f"{where}.image", lambda: ObstacleGrid.from_image(image, h if h else _reach(m), threshold))
        path = r.file(t, "occupancy", where)
        assert path is not None  # the key is there
        try:
            occ = _saved.read_npy(path)
        except (InvalidInputError, OSError) as e:
            why = str(e).replace(repr(str(path)), "it").replace(str(path), "it")  # the key names the file
            raise r.fail(f"{where}.occupancy", "a .npy file of a bool array", why) from None
        if occ.ndim != dim:
            raise r.fail(f"{where}.occupancy", f"a {dim}D bool array for a {dim}D manipulator", f"{occ.ndim}D")
        return _guard(r, f"{where}.occupancy", lambda: ObstacleGrid(occ, h if h else _reach(m)))
    n = r.integer(t, "n", where, 4 * m.n_modules, lo=2)
    if "field" in t:
        name = r.string(t, "field", where, ("p", "s"))
        make = ObstacleGrid.p_field if name == "p" else ObstacleGrid.s_field
        return _guard(r, where, lambda: make(dim=dim, n=n, half_size=h if h else _reach(m)))
    specs = t["shape"]
    if not isinstance(specs, list) or not specs:
        raise r.fail(f"{where}.shape", "a non-empty list of shape tables ([[obstacles.shape]])", specs)
    items = [_shape(r, spec, f"{where}.shape[{i}]", dim) for i, spec in enumerate(specs)]
    base = r.pose(t.get("base"), f"{where}.base", dim)
    # Shapes: by default a grid that holds every body (the extent bound), so
    # that grid mode misses no shape a body can meet (and no warning of the
    # parts of shapes beyond it, which no body reaches).
    return _guard(r, where, lambda: Obstacles(items, n, h if h else None, base, manipulator=m))


def _target(
    r: _Reader, data: Table, m: Manipulator, obstacles: Obstacles | ObstacleGrid | None, collision: str
) -> npt.NDArray[np.float64] | None:
    where = "target"
    t = r.sub(data, "target", "")
    if t is None:
        return None
    if not t:
        turn = "angle" if m.dim == 2 else "rotation_vector"
        raise r.fail(where, f"matrix, position and/or {turn}, or real = true (an empty [target] says nothing)")
    if "real" in t:
        r.keys(t, where, ("real", "seed"))
        if t["real"] is not True:
            raise r.fail(
                f"{where}.real",
                "true (a real target: the end frame of a random collision-free configuration)",
                t["real"],
            )
        seed = r.integer(t, "seed", where, 0)
        frames, _ = _guard(r, where, lambda: real_targets(m, obstacles, 1, seed, collision=collision))
        target: npt.NDArray[np.float64] = frames[0]
        return target
    g = r.pose(t, where, m.dim)
    return _guard(r, where, lambda: _rigid(g, m.dim))


def _configuration(
    r: _Reader,
    value: Any,
    where: str,
    m: Manipulator,
    obstacles: Obstacles | ObstacleGrid | None,
    collision: str,
    itself: bool,
) -> npt.NDArray[np.int64]:
    """A configuration: a list of 0-based states, or { real = true, seed = k }
    (the collision-free configuration `dahm.real_targets` draws with seed k,
    missing itself too when the plan avoids that)."""
    if isinstance(value, dict):
        r.keys(value, where, ("real", "seed"))
        if value.get("real") is not True:
            raise r.fail(f"{where}.real", "true (a random collision-free configuration)", value.get("real"))
        seed = r.integer(value, "seed", where, 0)
        _, configs = _guard(
            r, where, lambda: real_targets(m, obstacles, 1, seed, collision=collision, self_collision=itself)
        )
        config: npt.NDArray[np.int64] = configs[0]
        return config
    counts = [mod.n_configs for mod in m.modules]
    if (
        not isinstance(value, list)
        or len(value) != m.n_modules
        or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < n for v, n in zip(value, counts))
    ):
        raise r.fail(
            where,
            f"a list of {m.n_modules} 0-based states (module i: 0 to its states - 1), or {{ real = true, seed = 0 }}",
            value,
        )
    return _guard(r, where, lambda: cv.as_config(value, where, m.n_modules))


def _plan(
    r: _Reader,
    data: Table,
    m: Manipulator,
    obstacles: Obstacles | ObstacleGrid | None,
    options: dict[str, Any],
    collision: str,
) -> PlanSpec | None:
    where = "plan"
    t = r.sub(data, "plan", "")
    if t is None:
        return None
    r.keys(t, where, ("start", "goal", "targets", "parallel", "limit", "margin"))
    unused = sorted(set(options) - set(PLAN_SOLVER_KEYS))
    if unused:
        raise r.fail(f"solver.{unused[0]}", f"with a [plan] table, only the keys {', '.join(PLAN_SOLVER_KEYS)}")
    if "start" not in t:
        raise r.fail(f"{where}.start", "a list of 0-based states, or { real = true, seed = 0 }")
    if "goal" in t and "targets" in t:
        raise r.fail(where, "either goal (a plan) or targets (a track), not both")
    # Plans avoid the chain itself unless the scene turns it off, so a drawn start or goal does too.
    itself = bool(options.get("self_collision", True))
    start = _configuration(r, t["start"], f"{where}.start", m, obstacles, collision, itself)
    goal = None if "goal" not in t else _configuration(r, t["goal"], f"{where}.goal", m, obstacles, collision, itself)
    targets = None
    if "targets" in t:
        items = t["targets"]
        if not isinstance(items, list) or not items:
            raise r.fail(f"{where}.targets", "a non-empty list of pose tables", items)
        poses = []
        for k, p in enumerate(items):
            w = f"{where}.targets[{k}]"
            g = r.pose(p, w, m.dim)
            poses.append(_guard(r, w, lambda: _rigid(g, m.dim)))
        targets = np.array(poses)
    # Numbers (not booleans, not text) with the reader's message, then each checked as a plan checks it (the
    # margin's least length the core's, for this manipulator), naming its key.
    given = {key: r.integer(t, key, where, default) for key, default in SEARCH_DEFAULTS.items() if key != "margin"}
    given["margin"] = r.number(t, "margin", where, None)
    for key, value in given.items():
        _guard(r, f"{where}.{key}", lambda: search_options(m, **{**SEARCH_DEFAULTS, key: value}))
    parallel, limit, margin = search_options(m, **given)
    return PlanSpec(start=start, goal=goal, targets=targets, parallel=parallel, limit=limit, margin=margin)


def _options(r: _Reader, data: Table) -> tuple[dict[str, Any], Options]:
    """The [solver] table as given, and checked as `dahm.Options` (each key
    alone first, so that the error names it)."""
    t = r.sub(data, "solver", "") or {}
    r.keys(t, "solver", NAMES)
    for key, value in t.items():
        _guard(r, f"solver.{key}", lambda: Options(**{key: value}))
    return dict(t), _guard(r, "solver", lambda: Options(**t))


#: The largest scene file read (a scene is a few tables; meshes and grids
#: go in files of their own): a larger one is refused before it is parsed.
MAX_SCENE_BYTES = 1 << 20


def _parse(path: Path) -> Table:
    """The TOML of a scene file, every way it can fail an `InvalidInputError`
    naming the file (a missing one a `FileNotFoundError`)."""
    _saved.check_regular(str(path), "a scene file")
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_SCENE_BYTES + 1)
    except FileNotFoundError:
        raise
    except OSError as e:
        raise InvalidInputError(f"scene {path}: cannot be read: {e.strerror or e}") from None
    if len(raw) > MAX_SCENE_BYTES:
        raise InvalidInputError(
            f"scene {path} is larger than {MAX_SCENE_BYTES} bytes, the most a scene file may be "
            "(put meshes, grids and manipulators in files of their own and name them in the scene)"
        )
    # A byte-order mark (which Windows editors write) is not part of the TOML; offsets stay the file's.
    bom = len(codecs.BOM_UTF8) if raw.startswith(codecs.BOM_UTF8) else 0
    try:
        text = raw[bom:].decode("utf-8")
    except UnicodeDecodeError as e:
        at = bom + e.start
        line = raw[:at].count(b"\n") + 1
        raise InvalidInputError(
            f"scene {path}: line {line}: not UTF-8 text (byte 0x{raw[at]:02x} at offset {at}); TOML files are UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InvalidInputError(f"scene {path}: not valid TOML: {e}") from None
    except RecursionError:
        raise InvalidInputError(f"scene {path}: its arrays or tables are nested too deeply") from None


def load_scene(path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> Scene:
    """Reads a TOML scene file (see the module docstring and
    docs/howto/obstacles.md).

    Everything is checked before it returns, so a malformed scene raises one
    error naming the file, the key and what was expected, and nothing is
    half-built.

    Args:
        path: The scene file; mesh, image, occupancy and manipulator files in
            it are relative to its folder.

    Returns:
        The scene (manipulator, obstacles, target — None without a
        ``[target]`` table —, options, path, plan); its ``solve()`` solves
        it and ``run_plan()`` plans its ``[plan]``.

    Raises:
        FileNotFoundError: for a missing scene file.
        InvalidInputError: naming the file and the key, for a malformed one
            (`GeometryError` for modules that cannot be made,
            `InfeasibleError` for a real target the obstacles leave no room for);
            naming the file for a folder, a file that is not UTF-8 text or
            not TOML, or one larger than `MAX_SCENE_BYTES`; for an empty name.
    """
    name = cv.as_path(path)
    if not name:  # not the current folder, as Path("") is
        raise InvalidInputError("an empty scene file name; give a TOML scene file such as scene.toml")
    path = Path(name)
    data = _parse(path)
    r = _Reader(path)
    unknown = sorted(set(data) - {"manipulator", "obstacles", "target", "solver", "plan"})
    if unknown:
        raise r.fail(unknown[0], "one of the tables manipulator, obstacles, target, solver, plan")
    options, checked = _options(r, data)
    m = _manipulator(r, data)
    if checked.method != "ga":  # what a solve checks against the manipulator (k, exhaustive's size), now
        _guard(r, "solver", lambda: checked.core().check(m._core))
    obstacles = _obstacles(r, data, m)
    _guard(r, "solver.collision", lambda: core_view(obstacles, checked.collision, m))
    target = _target(r, data, m, obstacles, checked.collision)
    spec = _plan(r, data, m, obstacles, options, checked.collision)
    return Scene(m, obstacles, target, options, path, spec)
