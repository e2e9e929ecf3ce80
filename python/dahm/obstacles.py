"""`Obstacles`: a set of obstacle shapes placed around a manipulator's base,
with the conservative grid rasterised from them (docs/algorithm.md §13), and
`core_view`, the obstacles of any kind as the Rust core takes them."""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from .errors import DahmError, DahmWarning, InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator, first_contact
from .options import Options, as_collision
from .shapes import Shape


class Obstacles(_saved.ByState):
    """A set of shapes around a manipulator, with its conservative grid.

    `grid` is an `ObstacleGrid` whose cell is occupied exactly when its closed
    box meets a shape. Solvers use it with ``collision="grid"``; with
    ``collision="exact"`` a module collides when its body (the convex hull of
    its corners) meets a shape. Building the grid stops on Ctrl-C. Picklable;
    `save` / `load` keep it in a .npz file.

    The grid covers the case space `[-h, h]^d` only. Grid mode (every call
    that takes obstacles: solve, plan, check_plan, workspace, evaluate,
    first_collision, real_targets, view, ...) refuses, with an
    `InvalidInputError`, a manipulator whose bodies can reach a part of a
    shape outside it (as one longer than the chain given as `manipulator=`
    can): the grid would count that part free and answer "collision-free"
    through the shape. The grid is not made again behind the caller's back;
    build the obstacles for that manipulator, or use ``collision="exact"``.

    Obstacles compare (and hash) by value, as their shapes, grid size and
    base: one equals its pickled or loaded copy.

    Args:
        shapes: A sequence of shapes (`dahm.Box`, `dahm.Ball`, ...) of one dimension,
            in world coordinates.
        n: Grid divisions per axis (even; docs/algorithm.md §4).
        half_size: h of the case space `[-h, h]^d` around the base; default
            the extent bound of `manipulator` when one is given (the grid then
            holds every body the chain can take, so it misses no shape a
            body can meet), else the largest
            coordinate of the shapes' bounds in the base frame (so that the
            grid holds every shape).
        base: The pose of the manipulator's base in the world (default the
            identity); the grid is built in the base frame.
        manipulator: The manipulator the obstacles are for, or None: only
            its extent bound is read (``m.extent``), when `half_size` is None.

    Raises:
        InvalidInputError: for no shapes, shapes of two dimensions, or a bad
            grid size.
        KeyboardInterrupt: on Ctrl-C while the grid is built.

    Attributes:
        shapes: The shapes, in world coordinates.
        grid: The conservative `ObstacleGrid`.
        occupancy: ``grid.occupancy`` (read-only), so that code reading a
            grid's cells (such as `dahm.reference`) takes an Obstacles as its grid.
        base: The pose of the manipulator's base in the world (read-only).
        dim: 2 or 3.
        n: Grid divisions per axis.
        half_size: h of the case space.
    """

    __slots__ = ("_shapes", "_base", "_core", "_grid", "_lo", "_hi")

    def __init__(
        self, shapes: Any, n: int = 80, half_size: float | None = None, base: Any = None, *, manipulator: Any = None
    ) -> None:
        shapes = tuple(cv.as_sequence(shapes, "shapes"))
        if not shapes:
            raise InvalidInputError("shapes must hold at least one shape")
        for i, s in enumerate(shapes):
            if not isinstance(s, Shape):
                raise InvalidInputError(f"shapes[{i}] must be a dahm shape (Box, Ball, ...), got {type(s).__name__}")
            if s.dim != shapes[0].dim:
                raise InvalidInputError(
                    f"shapes must share one dimension: shapes[0] is {shapes[0].dim}D, shapes[{i}] is {s.dim}D"
                )
        dim = shapes[0].dim
        self._shapes: tuple[Shape, ...] = shapes
        self._base = cv.as_pose(base, "base", dim, f"scene (its shapes are {dim}D)")
        self._base.flags.writeable = False
        h = None if half_size is None else cv.as_float(half_size, "half_size")
        if manipulator is not None:
            chain = as_manipulator(manipulator, "manipulator")
            if chain.dim != dim:
                raise InvalidInputError(f"manipulator is {chain.dim}D, the shapes are {dim}D")
            if h is None:
                h = chain.extent
        try:
            self._core = _core.Scene(dim, [s._flat() for s in shapes], self._base, cv.as_int(n, "n"), h)
        except InvalidInputError as e:
            if h is not None or not str(e).startswith("half_size"):
                raise
            # The default was not the caller's number: say where it came from.
            raise InvalidInputError(
                f"half_size not given, and its default (the largest coordinate of the shapes' bounds in the base "
                f"frame) is refused: {e}; pass half_size= or manipulator="
            ) from None
        self._grid = ObstacleGrid._from_core(self._core.grid())
        # Each shape's bounds in the base frame, for the rule of `_view`.
        to_base = np.linalg.inv(self._base)
        bounds = [s._bounds(to_base) for s in shapes]
        self._lo = np.array([lo for lo, _ in bounds])
        self._hi = np.array([hi for _, hi in bounds])
        if half_size is not None:
            self._warn_outside()

    def _warn_outside(self) -> None:
        """Warns of each shape that leaves the case space the caller chose,
        wholly or partly: grid mode does not see what lies outside (and
        refuses a manipulator that reaches it, `_check_grid_holds`), exact
        mode does."""
        h = self._core.half_size
        rounding = 1e-9 * max(h, 1.0)  # a shape's side at h exactly is inside
        advice = "give a larger half_size, or none (the default holds every shape, or with manipulator= every body)"
        grid = "collision='grid' does not see {} and refuses a manipulator that reaches it, collision='exact' does"
        for i, (lo, hi) in enumerate(zip(self._lo, self._hi)):
            if np.any(lo > h) or np.any(hi < -h):
                warnings.warn(
                    f"shapes[{i}] lies wholly outside the grid's case space [-h, h]^{self.dim} (h = {h:.4g}): "
                    f"{grid.format('it')}; {advice}",
                    DahmWarning,
                    stacklevel=3,
                )
            elif np.any(hi > h + rounding) or np.any(lo < -h - rounding):
                reach = float(np.max(np.abs([lo, hi])))
                warnings.warn(
                    f"shapes[{i}] lies partly outside the grid's case space [-h, h]^{self.dim} (h = {h:.4g}; the "
                    f"shape reaches {reach:.4g} in the base frame): {grid.format('the part outside')}; {advice}",
                    DahmWarning,
                    stacklevel=3,
                )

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

    def _view(self, collision: str, m: Manipulator) -> _core.SceneIn:
        """The core obstacles for one collision mode, for `m`: the one place
        where shapes meet a manipulator, so every entry point keeps its rule
        (`_check_grid_holds`)."""
        mode = as_collision(collision)
        if mode == "grid":
            self._check_grid_holds(as_manipulator(m))
        return self._core.within(mode)

    def _check_grid_holds(self, m: Manipulator) -> None:
        """Refuses grid mode for a manipulator whose bodies can reach a part
        of a shape outside the grid's case space: the grid counts that part
        free, so an answer would be "collision-free" through a shape that
        collision="exact" sees. The grid stays the caller's (it is not made
        again for `m`): the error says how to make one that fits."""
        h, e = self.half_size, m.extent
        rounding = 1e-9 * max(h, 1.0)
        if e <= h + rounding:
            return  # every body m can take lies in the grid
        # The part of each shape's bounds that a body of m can reach.
        lo, hi = np.maximum(self._lo, -e), np.minimum(self._hi, e)
        reached = np.all(lo <= hi, axis=1)
        beyond = reached & (np.any(lo < -h - rounding, axis=1) | np.any(hi > h + rounding, axis=1))
        if beyond.any():
            i = int(np.argmax(beyond))
            raise InvalidInputError(
                f"obstacles: their grid's case space [-h, h]^{self.dim} (h = {h:.4g}) leaves out part of "
                f"shapes[{i}], which the manipulator's bodies can reach (its extent bound is {e:.4g}): "
                f"collision='grid' would count that part free. Build the obstacles for this manipulator "
                f"(dahm.Obstacles(shapes, manipulator=m), or half_size of at least {e:.4g}), or pass "
                f"collision='exact'"
            )

    def first_collision(
        self, m: Manipulator, config: npt.ArrayLike, collision: str = Options.collision, *, self_collision: bool = False
    ) -> int | None:
        """The first module from the base that collides (with
        ``self_collision``, or that meets an earlier module;
        `dahm.first_collision` also says which).

        Args:
            m: The manipulator.
            config: One configuration index per module.
            collision: "grid" (its module area covers an occupied cell of
                `grid`) or "exact" (its body meets a shape).
            self_collision: Whether a module that meets a module at least
                ``m.self_gap`` before it collides (docs/algorithm.md §16).
                Default False: the obstacles' own test (§4.3, §13);
                `dahm.first_collision` defaults to True (§16.3).

        Returns:
            The module's 0-based index, or None when no module collides.

        Raises:
            InvalidInputError: for a bad configuration or collision mode.
        """
        contact = first_contact(m, config, self._view(collision, m), self_collision)
        return None if contact is None else contact[0]

    def penalty(
        self, m: Manipulator, config: npt.ArrayLike, collision: str = "grid", *, self_collision: bool = False
    ) -> float:
        """What escaping and the GA minimise (docs/algorithm.md §13).

        Args:
            m: The manipulator.
            config: One configuration index per module.
            collision: "grid": C*, the occupied cells the module areas cover;
                "exact": the occupied grid cells met by colliding bodies (0
                exactly when no body meets a shape).
            self_collision: Whether each pair of modules that meet adds one.

        Returns:
            The penalty.

        Raises:
            InvalidInputError: for a bad configuration or collision mode.
        """
        m = as_manipulator(m)
        config = cv.as_config(config, "config", m.n_modules)
        itself = cv.as_bool(self_collision, "self_collision")
        return float(m._core.penalty(self._view(collision, m), config, itself))

    def save(self, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> None:
        """Writes the shapes, base and grid size to a .npz file (versioned):
        what a pickle holds. The grid is built again on `load`.

        Args:
            path: The file; `.npz` is added to a name without it.

        Raises:
            FileNotFoundError: when the folder does not exist.
            OSError: when the file cannot be written (an old file stays).
        """
        _saved.save(path, _KIND, self._state())

    @classmethod
    def load(cls, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> Obstacles:
        """Reads a file written by `save`.

        Args:
            path: The file.

        Returns:
            The obstacles, their grid rebuilt from the shapes.

        Raises:
            FileNotFoundError: for a missing file.
            InvalidInputError: for a file of another kind or version.
        """
        return _saved.load(path, _KIND, cls._from_state)

    def _state(self) -> dict[str, Any]:
        """The obstacles as arrays and numbers: dim, n, half_size, base, the
        number of shapes and each shape's state, its keys prefixed ``shape{i}_``."""
        state: dict[str, Any] = {
            "dim": self.dim,
            "n": self.n,
            "half_size": self.half_size,
            "base": self._base,
            "count": len(self._shapes),
        }
        for i, shape in enumerate(self._shapes):
            state.update({f"shape{i}_{name}": value for name, value in shape._state().items()})
        return state

    @classmethod
    def _from_state(cls, state: dict[str, Any]) -> Obstacles:
        """The obstacles of a `_state` (the grid rasterised again); every
        field checked, the error naming it."""
        s = _saved.State.of(state)
        # Every shape's fields are in the state: no more shapes than fields.
        count = s.integer("count", 1, len(s) + 1)
        shapes = []
        for i, g in enumerate(s.parts("shape", count)):
            try:
                shapes.append(Shape._from_state(g))
            except DahmError as e:  # a field's error names it (shape3_...); the shape's own names the shape
                raise (e if str(e).startswith("field ") else type(e)(f"shape {i}: {e}")) from None
        dim = s.integer("dim", 2, 4)
        with warnings.catch_warnings():  # a copy: the original warned of shapes outside its grid
            warnings.simplefilter("ignore", DahmWarning)
            obstacles = cls(shapes, s.integer("n", 2), s.number("half_size"), s.numbers("base", 2))
        if obstacles.dim != dim:
            raise InvalidInputError(f"field 'dim' is {dim}, but the shapes are {obstacles.dim}D")
        return obstacles

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickles as `_state`."""
        return type(self)._from_state, (self._state(),)

    def __repr__(self) -> str:
        return f"dahm.Obstacles({len(self._shapes)} shapes, dim={self.dim}, n={self.n}, half_size={self.half_size:.6g})"


_KIND = "dahm.Obstacles"


def core_view(obstacles: object, collision: str, m: Manipulator) -> _core._Obstacles | None:
    """The obstacles as the core's solvers take them, in a collision mode,
    for the manipulator `m`: every entry point that hands obstacles to the
    core calls this, so each keeps one rule. A `dahm.Obstacles` in grid mode
    is refused when `m`'s bodies can reach a part of a shape outside its
    grid's case space (the grid would count it free; an `ObstacleGrid`'s
    outside is free by definition).

    Args:
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None.
        collision: "grid" or "exact" (which needs a `dahm.Obstacles`).
        m: The manipulator the obstacles are used with.

    Returns:
        The core's grid, its scene in the collision mode, or None.

    Raises:
        InvalidInputError: for obstacles of another type, "exact" without
            shapes, or shapes in grid mode that the grid leaves out within
            `m`'s reach.
    """
    collision = as_collision(collision)
    if obstacles is None:
        if collision == "exact":
            raise InvalidInputError("collision='exact' needs obstacles: a dahm.Obstacles of shapes")
        return None
    if isinstance(obstacles, Obstacles):
        return obstacles._view(collision, m)
    if not isinstance(obstacles, ObstacleGrid):
        raise InvalidInputError(
            f"obstacles must be a dahm.ObstacleGrid, a dahm.Obstacles or None, got {type(obstacles).__name__}"
        )
    if collision == "exact":
        raise InvalidInputError(
            "collision='exact' needs a dahm.Obstacles (shapes); an ObstacleGrid only has collision='grid'"
        )
    return obstacles._core
