"""Modules and manipulators (docs/algorithm.md §2, §3): thin wrappers of the Rust core."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from .errors import DahmError, InvalidInputError

PAPER_LINK = 1 / 20
PAPER_STATES = (1 / 20, 1.5 / 20)


def _states(value: Any, name: str) -> list[float]:
    if isinstance(value, np.ndarray) and value.ndim == 1 and value.dtype.kind in "iuf":
        # At once: too many states is refused by the core's count, not after an item-by-item check.
        return list(value.astype(float).tolist())
    items = cv.as_sequence(value, name)
    if any(isinstance(v, (bool, np.bool_)) for v in items):
        raise InvalidInputError(f"{name} must be a sequence of lengths, got booleans in {cv.shown(value)}")
    try:
        states = [float(v) for v in items]
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name} must be a sequence of lengths, got {cv.shown(value)}") from None
    return states


def _corner_points(value: Any, name: str, dim: int) -> npt.NDArray[np.float64]:
    """One configuration's corners as a (K, d) array; a ragged list names its
    first point of another length (NumPy's own text says "inhomogeneous shape")."""
    try:
        return cv.as_float_array(value, name, 2)
    except InvalidInputError:
        for k, point in enumerate(value if isinstance(value, (list, tuple)) else ()):
            if not (isinstance(point, (list, tuple)) or (isinstance(point, np.ndarray) and point.ndim)):
                raise InvalidInputError(
                    f"{name}[{k}] must be a point of {dim} coordinates, got {cv.shown(point)}"
                ) from None
            if len(point) != dim:
                raise InvalidInputError(
                    f"{name}[{k}] has {len(point)} coordinate{'' if len(point) == 1 else 's'}, expected {dim}"
                ) from None
        raise


class Module(_saved.ByState):
    """One module: per configuration its end frame and corner points, and the
    offline tables of [3.1] (centres, radii, mean frame).

    Build one with `vgt`, `rps` or `from_table`; the constructor takes the
    core's module and is not for direct use. Modules are immutable, compare
    (and hash) by value, as their saved state, and pickle as their tables.

    Attributes:
        dim: 2 or 3.
        n_configs: J, the number of configurations.
        frames: (J, d+1, d+1) float64, the end frame of each configuration in
            the module's base frame.
        corners: J arrays (K_j, d), the corner points of each configuration.
        centers: (J, d), the centre of each configuration's module area (§3.3).
        radii: (J,), the radius of each configuration's module area (§3.3).
        mean_frame: (d+1, d+1), the module's mean frame g_mean (§3.4).
    """

    __slots__ = ("_core",)

    def __init__(self, core: _core.Module) -> None:
        if not isinstance(core, _core.Module):
            raise InvalidInputError("build modules with Module.vgt, Module.rps or Module.from_table")
        self._core = core

    @classmethod
    def vgt(
        cls,
        link: float = PAPER_LINK,
        ad: Sequence[float] = PAPER_STATES,
        ac: Sequence[float] = PAPER_STATES,
        bc: Sequence[float] = PAPER_STATES,
    ) -> Module:
        """The planar variable-geometry-truss module [1] (docs/algorithm.md §2).

        Two fixed links AB (the base) and CD (the top) of length `link`, and
        three actuated links AD, AC and BC. The base frame has its origin at
        the midpoint of AB and x along A→B; C lies on the left of A→B, D on
        the side of AC away from B; the end frame has its origin at the
        midpoint of CD and x along D→C.

        Configurations number the states in mixed radix, AD most significant:
        the paper's two states each give 8 configurations. Lengths are in the
        manipulator's units.

        Args:
            link: The length of AB and CD.
            ad: The discrete lengths (states) of actuator AD, any number
                (sorted; positive and distinct).
            ac: The states of actuator AC.
            bc: The states of actuator BC.

        Returns:
            The module.

        Raises:
            InvalidInputError: for bad lengths.
            GeometryError: for states that cannot close a triangle.
        """
        return cls(_core.Module.vgt(cv.as_float(link, "link"), _states(ad, "ad"), _states(ac, "ac"), _states(bc, "bc")))

    @classmethod
    def rps(
        cls, a: float = PAPER_LINK, b: float = PAPER_LINK, legs: Sequence[Sequence[float]] = (PAPER_STATES,) * 3
    ) -> Module:
        """The spatial 3-RPS parallel module (Fig. 8, docs/algorithm.md §2).

        The base corners A1, A2, A3 lie on a circle of radius `a` (the base
        circumradius) at 0°, 120° and 240° about z, A1 on the x axis; the
        moving plate is an equilateral triangle B1 B2 B3 of circumradius `b`.
        Leg i joins A_i to B_i through a revolute joint at A_i whose axis is
        parallel to the opposite side of the base triangle, so the leg stays
        in the vertical plane through z and A_i; a spherical joint sits at B_i.
        The plate is assembled above the base. The end frame has its origin at
        the plate's centroid, z normal to the plate ((B2 - B1) × (B3 - B1)) and
        x from the centroid towards B1. With a = b and equal legs of length l
        the module is a pure translation by l along z.

        Configurations number the states in mixed radix, leg 1 most
        significant: the paper's two states each give 8.

        Args:
            a: The base circumradius (manipulator's units).
            b: The plate circumradius.
            legs: The discrete lengths (states) of legs 1, 2 and 3, any number
                each (sorted; positive and distinct).

        Returns:
            The module.

        Raises:
            InvalidInputError: for bad lengths.
            GeometryError: for a plate that cannot be assembled.
        """
        items = cv.as_sequence(legs, "legs")
        if len(items) != 3:
            raise InvalidInputError(f"legs must give the states of 3 legs, got {len(items)}")
        states = [_states(leg, f"legs[{i}]") for i, leg in enumerate(items)]
        return cls(_core.Module.rps(cv.as_float(a, "a"), cv.as_float(b, "b"), states))

    @classmethod
    def from_table(cls, frames: npt.ArrayLike, corners: Sequence[npt.ArrayLike]) -> Module:
        """A module given by its table (docs/algorithm.md §2.4).

        Args:
            frames: (J, d+1, d+1) rigid end frames, one per configuration, in
                the module's base frame.
            corners: J arrays (K_j, d), each configuration's corner points in
                the module's base frame (its body is their convex hull).

        Returns:
            The module.

        Raises:
            InvalidInputError: for frames that are not rigid, or corners of the
                wrong shape or count.
        """
        table = cv.as_float_array(frames, "frames", 3)
        if table.shape[1] not in (3, 4) or table.shape[1] != table.shape[2]:
            raise InvalidInputError(f"frames must have shape (J, 3, 3) or (J, 4, 4), got {table.shape}")
        dim = table.shape[1] - 1
        items = cv.as_sequence(corners, "corners")
        points = [_corner_points(c, f"corners[{j}]", dim) for j, c in enumerate(items)]
        for j, c in enumerate(points):
            if c.shape[1] != dim:
                raise InvalidInputError(f"corners[{j}] must have shape (K, {dim}), got {c.shape}")
        return cls(_core.Module.from_table(dim, table, points))

    @property
    def dim(self) -> int:
        """2 or 3."""
        return self._core.dim

    @property
    def n_configs(self) -> int:
        """J, the number of configurations."""
        return self._core.n_configs

    @property
    def frames(self) -> np.ndarray:
        """(J, d+1, d+1): the end frame of each configuration (a new array)."""
        return self._core.frames

    @property
    def corners(self) -> list[np.ndarray]:
        """J arrays (K_j, d): the corner points of each configuration."""
        return self._core.corners

    @property
    def centers(self) -> np.ndarray:
        """(J, d): the centre of each configuration's module area."""
        return self._core.centers

    @property
    def radii(self) -> np.ndarray:
        """(J,): the radius of each configuration's module area."""
        return self._core.radii

    @property
    def mean_frame(self) -> np.ndarray:
        """(d+1, d+1): the mean frame g_mean of [3.1 (2)]."""
        return self._core.mean_frame

    def transition(self, a: int, b: int, s: float) -> tuple[np.ndarray, np.ndarray]:
        """The module during the switch from configuration `a` to `b`
        (docs/algorithm.md §17.1): a module built from actuators moves them
        all at once, each linearly in length, assembled at each instant by
        the geometry that builds its states; a table module's end frame
        follows the constant-twist path (the geodesic of SE(2)/SE(3)) and its
        corners move linearly in its base frame.

        Args:
            a: The configuration it starts in.
            b: The configuration it ends in.
            s: The instant, in [0, 1] (0 is `a`, 1 is `b`, exactly).

        Returns:
            ``(frame, corners)``: its end frame (d+1, d+1) and its corner
            points (K, d), both in its base frame.

        Raises:
            InvalidInputError: for configurations out of range or s outside [0, 1].
            GeometryError: when the module cannot be assembled at s.
        """
        return self._core.transition(cv.as_int(a, "a"), cv.as_int(b, "b"), cv.as_float(s, "s"))

    @property
    def kind(self) -> str:
        """How the module was built: "vgt", "rps" (from actuators, which also
        move it through its switches, docs/algorithm.md §17) or "table"."""
        return self._core.build[0]

    def _state(self) -> dict[str, np.ndarray]:
        """The module as arrays. A module built from actuators is its kind,
        its lengths and its actuators' states (``states_0`` … ``states_2``),
        from which `_from_state` assembles it again (the same tables, bit for
        bit, and the actuators that move it); a table module is its end
        frames, its corner points end to end and the number of corners of
        each configuration."""
        kind, lengths, states = self._core.build
        if kind != "table":
            arrays = {f"states_{i}": np.array(s) for i, s in enumerate(states)}
            return {"kind": np.array(kind), "lengths": np.array(lengths), **arrays}
        corners = self.corners
        return {
            "kind": np.array(kind),
            "frames": self.frames,
            "corners": np.concatenate(corners),
            "counts": np.array([len(c) for c in corners], dtype=np.int64),
        }

    @classmethod
    def _from_state(cls, state: dict[str, np.ndarray]) -> Module:
        """The module of a `_state` (a state without a kind is a table, as
        files of format version 1 hold every module); every field checked,
        the error naming it."""
        s = _saved.State.of(state)
        kind = s.text("kind", ("vgt", "rps", "table")) if "kind" in s else "table"
        if kind in ("vgt", "rps"):
            lengths = s.numbers("lengths", 1)
            want = 1 if kind == "vgt" else 2
            if len(lengths) != want:
                raise InvalidInputError(
                    f"field {s._field('lengths')} of a {kind} module must hold {want} numbers, got {len(lengths)}"
                )
            states = [s.numbers(f"states_{i}", 1).tolist() for i in range(3)]
            if kind == "vgt":
                return cls.vgt(float(lengths[0]), *states)
            return cls.rps(float(lengths[0]), float(lengths[1]), states)
        frames = s.numbers("frames", 3)
        points = s.numbers("corners", 2)
        counts = s.integers("counts", 1, 1, len(points) + 1)
        if len(counts) != len(frames) or int(counts.sum()) != len(points):
            raise InvalidInputError(
                f"fields {s._field('counts')} ({len(counts)} configurations, {int(counts.sum())} corners), "
                f"{s._field('frames')} ({len(frames)}) and {s._field('corners')} ({len(points)}) do not agree"
            )
        return cls.from_table(frames, np.split(points, np.cumsum(counts)[:-1]))

    def __reduce__(self) -> tuple[Any, tuple[dict[str, np.ndarray]]]:
        """Pickles as `_state`."""
        return type(self)._from_state, (self._state(),)

    def __repr__(self) -> str:
        return f"Module(kind={self.kind!r}, dim={self.dim}, n_configs={self.n_configs})"


class Manipulator(_saved.ByState):
    """A chain of modules of one dimension on a fixed base (docs/algorithm.md §3).

    The base frame is the identity; the end frame of a configuration is
    g(1) ∘ … ∘ g(N). Manipulators are immutable, compare (and hash) by value,
    as their saved state, and pickle as their distinct
    modules' tables; `save` / `load` keep them in a .npz file.

    Args:
        modules: The modules, base first, all of one dimension (at least one).
        self_gap: Pairs of modules at least this far apart are tested for
            self-collision (docs/algorithm.md §16): 2, the default, tests
            every pair of modules that are not neighbours; a larger gap suits
            modules whose neighbours-but-one cannot meet.

    Raises:
        InvalidInputError: for no modules, something that is not a `Module`,
            a gap below 2, or a chain whose bodies or end can get farther
            than 1e9 from the base (`extent`; targets and grids accept no
            longer lengths).

    Attributes:
        dim: 2 or 3.
        n_modules: N.
        modules: The modules, base first.
        module_configs: The number of configurations of each module.
        n_configs: The number of configurations of the chain (exact).
        l_min: L_min, the length that normalises D (docs/algorithm.md §3.2,
            §16.5).
        l_max: L_max, the chain's longest reach by the same rule.
        reach: The reach bound: how far the end origin can be from the base,
            at most (§16.5); size a grid's case space from it.
        extent: The extent bound: how far any point of a module's body can
            be from the base, at most (§16.5); a grid of shapes this large
            holds every shape a body can meet.
        self_gap: The least distance between two modules tested for
            self-collision.
    """

    __slots__ = ("_core", "_modules", "_pickled")

    def __init__(self, modules: Sequence[Module], self_gap: int = _core.DEFAULT_SELF_GAP) -> None:
        modules = tuple(cv.as_sequence(modules, "modules"))
        if not modules:
            raise InvalidInputError("a manipulator needs at least one module")
        if len(modules) > _core.MAX_MODULES:
            raise InvalidInputError(f"a manipulator may have at most {_core.MAX_MODULES} modules, got {len(modules)}")
        for i, mod in enumerate(modules):
            if not isinstance(mod, Module):
                raise InvalidInputError(f"modules[{i}] must be a dahm.Module, got {type(mod).__name__}")
        self._modules = modules
        self._pickled: dict[str, np.ndarray] | None = None
        # The type checked here, the value by the core (it refuses a gap below 2).
        self._core = _core.Manipulator([mod._core for mod in modules], cv.as_int(self_gap, "self_gap"))

    @classmethod
    def vgt(cls, n_modules: int = 20, *, self_gap: int = _core.DEFAULT_SELF_GAP, **vgt_kw: Any) -> Manipulator:
        """The paper's 2D case study: `n_modules` equal VGT modules.

        Args:
            n_modules: N >= 1.
            self_gap: As for `Manipulator`.
            **vgt_kw: The arguments of `Module.vgt` (default the paper's module).

        Returns:
            The manipulator.
        """
        n = cv.as_int(n_modules, "n_modules", 1, _core.MAX_MODULES + 1)
        return cls([Module.vgt(**vgt_kw)] * n, self_gap)

    @classmethod
    def rps(cls, n_modules: int = 20, *, self_gap: int = _core.DEFAULT_SELF_GAP, **rps_kw: Any) -> Manipulator:
        """The paper's 3D case study: `n_modules` equal 3-RPS modules.

        Args:
            n_modules: N >= 1.
            self_gap: As for `Manipulator`.
            **rps_kw: The arguments of `Module.rps` (default the paper's module).

        Returns:
            The manipulator.
        """
        n = cv.as_int(n_modules, "n_modules", 1, _core.MAX_MODULES + 1)
        return cls([Module.rps(**rps_kw)] * n, self_gap)

    def save(self, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> None:
        """Writes the modules' offline tables to a .npz file (versioned).

        The file holds what a pickle holds: each distinct module's frames
        and corners once and the index of the module at each position, so a
        large manipulator is built once.

        Args:
            path: The file; `.npz` is added to a name without it.

        Raises:
            FileNotFoundError: when the folder does not exist.
            OSError: when the file cannot be written (an old file stays).
        """
        _saved.save(path, _KIND, self._state())

    @classmethod
    def load(cls, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> Manipulator:
        """Reads a file written by `save`.

        Args:
            path: The file.

        Returns:
            The manipulator, with the same tables as the one saved.

        Raises:
            FileNotFoundError: for a missing file.
            InvalidInputError: for a file of another kind or version.
        """
        return _saved.load(path, _KIND, cls._from_state)

    @property
    def dim(self) -> int:
        """2 or 3."""
        return self._core.dim

    @property
    def n_modules(self) -> int:
        """N, the number of modules."""
        return self._core.n_modules

    @property
    def modules(self) -> tuple[Module, ...]:
        """The modules, base first."""
        return self._modules

    @property
    def module_configs(self) -> tuple[int, ...]:
        """The number of configurations of each module."""
        return tuple(self._core.module_configs)

    @property
    def n_configs(self) -> int:
        """The number of configurations of the manipulator (exact)."""
        return math.prod(self._core.module_configs)

    @property
    def l_min(self) -> float:
        """L_min, the length that normalises D (docs/algorithm.md §3.2)."""
        return self._core.l_min

    @property
    def l_max(self) -> float:
        """L_max, the chain's longest reach by the rule of L_min (docs/algorithm.md §3.2)."""
        return self._core.l_max

    @property
    def reach(self) -> float:
        """The reach bound (docs/algorithm.md §16.5): the sum of the modules'
        longest end offsets, how far the end origin can be from the base at
        most; exact for the paper's modules. Size a case space from it."""
        return self._core.reach

    @property
    def extent(self) -> float:
        """The extent bound (docs/algorithm.md §16.5): how far any point of
        the chain (a module's body or the end origin) can be from the base,
        at most. A grid of shapes with this half size holds every shape a
        body can meet (`dahm.Obstacles` sizes its grid so)."""
        return self._core.extent

    @property
    def self_gap(self) -> int:
        """The least distance between two modules tested for self-collision."""
        return self._core.self_gap

    def forward(self, config: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The end frame `g(1) ∘ … ∘ g(N)` of a configuration.

        Args:
            config: One 0-based configuration index per module.

        Returns:
            The (d+1, d+1) end frame.

        Raises:
            InvalidInputError: for a configuration of the wrong shape or range.
        """
        return self._core.forward(cv.as_config(config, "config", self.n_modules))

    def module_frames(self, config: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Every module's end frame in the base frame.

        Args:
            config: One 0-based configuration index per module.

        Returns:
            (N+1, d+1, d+1): the base frame, then each module's end frame.

        Raises:
            InvalidInputError: for a configuration of the wrong shape or range.
        """
        return self._core.module_frames(cv.as_config(config, "config", self.n_modules))

    def self_collisions(self, config: npt.ArrayLike) -> list[tuple[int, int]]:
        """The pairs of modules that meet each other in a configuration
        (docs/algorithm.md §16.1): bodies (the convex hulls of their corners)
        that intersect, of modules at least `self_gap` apart.

        Args:
            config: One 0-based configuration index per module.

        Returns:
            The pairs ``(k, i)``, ``k < i``, in ascending order; empty when
            the chain misses itself. A long chain folded onto itself may
            have millions (each module meeting the hundreds beside it) and
            take minutes; Ctrl-C stops the test.

        Raises:
            InvalidInputError: for a configuration of the wrong shape or range,
                or when the pairs do not fit in memory.
            KeyboardInterrupt: on Ctrl-C.
        """
        pairs = self._core.self_collisions(cv.as_config(config, "config", self.n_modules))
        try:
            k, i = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].T
            return list(zip(k.tolist(), i.tolist()))
        except MemoryError:
            raise InvalidInputError(
                f"the {len(pairs)} pairs of modules that meet need more memory than could be had as a list of "
                "Python tuples"
            ) from None

    def _state(self) -> dict[str, np.ndarray]:
        """The manipulator as arrays: each distinct module's state once (equal
        states count as one, found by their bytes, so the cost is linear in
        the modules), its keys prefixed ``m{k}_``; ``module_index``, the
        distinct module at each position; and ``self_gap``."""
        states: list[dict[str, np.ndarray]] = []
        seen: dict[int, int] = {}
        by_bytes: dict[tuple[tuple[str, str, bytes], ...], int] = {}
        index: list[int] = []
        for mod in self._modules:
            k = seen.get(id(mod))
            if k is None:
                s = mod._state()
                key = tuple((name, str(a.dtype), a.tobytes()) for name, a in s.items())
                k = by_bytes.setdefault(key, len(states))
                if k == len(states):
                    states.append(s)
                seen[id(mod)] = k
            index.append(k)
        state = {"module_index": np.array(index, dtype=np.int64), "self_gap": np.array(self.self_gap)}
        for k, s in enumerate(states):
            state.update({f"m{k}_{name}": value for name, value in s.items()})
        return state

    @classmethod
    def _from_state(cls, state: dict[str, np.ndarray]) -> Manipulator:
        """The manipulator of a `_state` (positions holding one distinct
        module share one `Module`); a version-1 state (keys suffixed ``_k``,
        every module a table, the default gap) too."""
        s = _saved.State.of(state)
        # At most one distinct module per position: the index is checked
        # before anything is built, so no count in a file allocates more.
        positions = s.integers("module_index", 1, 0, _core.MAX_MODULES)
        if not 1 <= len(positions) <= _core.MAX_MODULES:
            raise InvalidInputError(
                f"field 'module_index' must give 1 to {_core.MAX_MODULES} modules, got {len(positions)}"
            )
        count = int(positions.max()) + 1
        if count > len(positions) or len(np.unique(positions)) != count:
            raise InvalidInputError(
                f"field 'module_index' must number its {count} distinct modules 0 to {count - 1}, each used"
            )
        if s.version >= 2:
            grouped = s.parts("m", count)
        else:
            grouped = [
                _saved.State({name: s[f"{name}_{k}"] for name in ("frames", "corners", "counts")}) for k in range(count)
            ]
        distinct = []
        for k, g in enumerate(grouped):
            try:
                distinct.append(Module._from_state(g))
            except DahmError as e:  # a field's error names it (m3_...); the module's own names the module
                raise (e if str(e).startswith("field ") else type(e)(f"module {k}: {e}")) from None
        gap = s.integer("self_gap", 0, _core.MAX_MODULES + 1) if "self_gap" in s else _core.DEFAULT_SELF_GAP
        return cls([distinct[i] for i in positions], gap)

    def __reduce__(self) -> tuple[Any, tuple[dict[str, np.ndarray]]]:
        """Pickles as `_state`: 20 equal modules pickle as one. The state is
        made once (a manipulator does not change), so a manipulator sent with
        every chunk of a batch costs its arrays' bytes, not their making."""
        if self._pickled is None:
            self._pickled = self._state()
        return type(self)._from_state, (self._pickled,)

    def __repr__(self) -> str:
        return (
            f"Manipulator(dim={self.dim}, n_modules={self.n_modules}, l_min={self.l_min:.6g}, l_max={self.l_max:.6g})"
        )


def as_manipulator(m: object, name: str = "m") -> Manipulator:
    """``m``, checked to be a manipulator.

    Args:
        m: Anything.
        name: The argument's name, for the message.

    Returns:
        ``m``.

    Raises:
        InvalidInputError: when it is not a `dahm.Manipulator`.
    """
    if not isinstance(m, Manipulator):
        raise InvalidInputError(f"{name} must be a dahm.Manipulator, got {type(m).__name__}")
    return m


def first_contact(m: object, config: Any, view: Any, self_collision: Any) -> tuple[int, int | None] | None:
    """The one first-collision query behind `dahm.first_collision` and the
    obstacles' ``first_collision``: the first module from the base of
    ``config`` that collides with ``view`` (core obstacles, or None) or, with
    ``self_collision``, meets an earlier module, and that module (None for an
    obstacle); None when none collides. Checks every argument but ``view``."""
    m = as_manipulator(m)
    rows = cv.as_config(config, "config", m.n_modules)
    contact: tuple[int, int | None] | None = m._core.first_contact(
        view, rows, cv.as_bool(self_collision, "self_collision")
    )
    return contact


# Pickling and .npz files (docs/algorithm.md §14): a table module travels as
# its tables, a module built from actuators as its actuators (assembled again
# by the same code, so the same tables bit for bit, and the motion of its
# switches kept); both come back to identical answers.
_KIND = "dahm.Manipulator"


def count_text(n: int) -> str:
    """A count of configurations as text, at any size: exact below 10^15,
    else three significant digits and a power of ten from integer
    arithmetic ("7.19e+308" for 8^342). Neither a float (which overflows
    past 1.8e308) nor ``str`` (which Python refuses past 4300 digits) is
    asked for the whole count; `dahm info` and scene messages can share it.

    Args:
        n: A count, >= 0.

    Returns:
        The text.
    """
    if n < 10**15:
        return str(n)
    e = int(math.log10(n))  # math.log10 takes an int of any size; the float may be one off
    while 10**e > n:
        e -= 1
    while 10 ** (e + 1) <= n:
        e += 1
    unit = 10 ** (e - 2)
    lead, rest = divmod(n, unit)  # the three leading digits, rounded half up
    if 2 * rest >= unit:
        lead += 1
    if lead == 1000:
        lead, e = 100, e + 1
    return f"{lead // 100}.{lead % 100:02d}e+{e}"
