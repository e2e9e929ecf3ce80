"""Case space, obstacle matrix and collision checking [2.2.2], [3.2 B] (docs/algorithm.md §4).

The case space ``[-h, h]^d`` is cut into ``n`` cells per axis (n even), cell size
``Δ = 2h / n``; cell i along an axis covers ``(-h + iΔ, -h + (i+1)Δ]``. Occupancy is
indexed ``[ix, iy]`` / ``[ix, iy, iz]`` (x first: the transpose of the paper's
row = y, column = x). A module's area is the axis-aligned box ``[Cen - R, Cen + R]``
around its centre in the base frame (B.2.2, B.2.3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInputError
from .manipulator import Manipulator, as_manipulator
from .modules import Module


def _check_dim(dim) -> int:
    if dim not in (2, 3) or isinstance(dim, bool):
        raise InvalidInputError(f"dim must be 2 or 3, got {dim!r}")
    return int(dim)


def _check_field_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InvalidInputError(f"n must be an int, got {n!r}")
    if n < 32 or n % 2:
        raise InvalidInputError(f"a benchmark field needs an even n >= 32, got {n}")
    return int(n)


def p_field_2d(n: int) -> np.ndarray:
    """Plus shapes centred at (5 + 10a, 5 + 10b), 5 + 10a <= n - 2 [4.1.1 (1)].

    Args:
        n: Cells per axis.

    Returns:
        The (n, n) bool occupancy.
    """
    occ = np.zeros((n, n), dtype=bool)
    centres = range(5, n - 1, 10)  # 5 + 10a <= n - 2
    for cx in centres:
        for cy in centres:
            for dx, dy in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
                occ[cx + dx, cy + dy] = True
    return occ


def s_field_2d(n: int) -> np.ndarray:
    """A square fence around the base with four corner openings [4.1.1 (2)].

    Wall cells ``c+12 … c+14`` and ``c-15 … c-13`` (c = n/2); a fence cell has one index
    in the walls and the other in ``c-15 … c+14``; the openings clear every cell whose
    two indices both lie in ``c+11 … c+15`` or in ``c-16 … c-12``.

    Args:
        n: Cells per axis (even, >= 32).

    Returns:
        The (n, n) bool occupancy.
    """
    c = n // 2
    walls = set(range(c + 12, c + 15)) | set(range(c - 15, c - 12))
    span = set(range(c - 15, c + 15))
    openings = (set(range(c + 11, c + 16)), set(range(c - 16, c - 11)))
    occ = np.zeros((n, n), dtype=bool)
    for ix in range(n):
        for iy in range(n):
            if (ix in walls and iy in span) or (iy in walls and ix in span):
                occ[ix, iy] = True
            if any(ix in o1 and iy in o2 for o1 in openings for o2 in openings):
                occ[ix, iy] = False
    return occ


def extrude(occ2: np.ndarray) -> np.ndarray:
    """3D fields [4.1.2]: ``occ3[ix, iy, iz] = occ2[iy, iz]`` (yz-plane, extruded along x).

    Args:
        occ2: A 2D occupancy (n, n).

    Returns:
        The 3D occupancy (n, n, n).
    """
    n = occ2.shape[0]
    return np.broadcast_to(occ2[np.newaxis, :, :], (n, n, n)).copy()


class ObstacleGrid:
    """The obstacle matrix A_obs of a case space ``[-h, h]^d`` [2.2.2.1].

    Args:
        occupancy: A bool array (n, n) or (n, n, n), n even.
        half_size: h > 0.

    Attributes:
        occupancy: The bool occupancy, indexed [ix, iy(, iz)].
        half_size: h.
        dim: 2 or 3.
        n: Cells per axis.
        cell_size: Δ = 2h / n.
    """

    def __init__(self, occupancy: npt.ArrayLike, half_size: float) -> None:
        occ = np.asarray(occupancy)
        if occ.dtype != bool:
            if occ.dtype.kind in "iu" and np.all((occ == 0) | (occ == 1)):
                occ = occ.astype(bool)
            else:
                raise InvalidInputError(f"occupancy must be a bool array, got dtype {occ.dtype}")
        if occ.ndim not in (2, 3):
            raise InvalidInputError(f"occupancy must be (n, n) or (n, n, n), got shape {occ.shape}")
        n = occ.shape[0]
        if any(size != n for size in occ.shape):
            raise InvalidInputError(f"occupancy must have equal axes, got shape {occ.shape}")
        if n < 2 or n % 2:
            raise InvalidInputError(f"the number of divisions n must be even and positive, got {n}")
        try:
            h = float(half_size)
        except (TypeError, ValueError):
            raise InvalidInputError(f"half_size must be a number, got {half_size!r}") from None
        if not (math.isfinite(h) and h > 0.0):
            raise InvalidInputError(f"half_size must be positive and finite, got {half_size!r}")
        self.occupancy = np.array(occ, dtype=bool)  # a copy
        self.dim = occ.ndim
        self.n = n
        self.half_size = h

    def __repr__(self) -> str:
        return f"ObstacleGrid(dim={self.dim}, n={self.n}, half_size={self.half_size})"

    @property
    def cell_size(self) -> float:
        """``Δ = (2h) / n``."""
        return (2.0 * self.half_size) / self.n

    # --- the benchmark fields [4.1] -------------------------------------------------
    @classmethod
    def p_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """The easy-to-pass plus field [4.1.1 (1)], [4.1.2].

        Args:
            dim: 2 or 3.
            n: Cells per axis.
            half_size: h.

        Returns:
            The grid.
        """
        occ = p_field_2d(_check_field_n(n))
        return cls(occ if _check_dim(dim) == 2 else extrude(occ), half_size)

    @classmethod
    def s_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """The difficult-to-pass square fence [4.1.1 (2)], [4.1.2].

        Args:
            dim: 2 or 3.
            n: Cells per axis.
            half_size: h.

        Returns:
            The grid.
        """
        occ = s_field_2d(_check_field_n(n))
        return cls(occ if _check_dim(dim) == 2 else extrude(occ), half_size)

    @classmethod
    def empty(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """A case space with no obstacle.

        Args:
            dim: 2 or 3.
            n: Cells per axis.
            half_size: h.

        Returns:
            The grid.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise InvalidInputError(f"n must be an int, got {n!r}")
        return cls(np.zeros((int(n),) * _check_dim(dim), dtype=bool), half_size)

    # --- module areas (B.2.2 - B.2.4) ------------------------------------------------
    def cell_ranges(self, center: np.ndarray, radius: float) -> list[tuple[int, int]] | None:
        """Per axis the inclusive range (first, last) of cells the box [Cen-R, Cen+R] covers.

        ``ceil(lo / Δ) + n/2 - 1 … ceil(hi / Δ) + n/2 - 1``, intersected with [0, n-1];
        None when the range is empty on some axis (the box covers nothing).

        Args:
            center: The box's centre (d,).
            radius: Its half side.

        Returns:
            A list of (first, last) per axis, or None.
        """
        delta = (2.0 * self.half_size) / self.n
        offset = self.n // 2 - 1
        ranges = []
        for c in center:
            lo = float(c) - radius
            hi = float(c) + radius
            first = max(math.ceil(lo / delta) + offset, 0)
            last = min(math.ceil(hi / delta) + offset, self.n - 1)
            if first > last:
                return None
            ranges.append((first, last))
        return ranges

    def module_area(self, m: Manipulator, config: Sequence[int], i: int) -> tuple[np.ndarray, float]:
        """(Cen_i, R_i): module i's centre in the base frame and its radius (B.2.2).

        Args:
            m: The manipulator.
            config: A full configuration.
            i: The module (0-based).

        Returns:
            (centre (d,), radius).
        """
        values = m.check_config(config)
        base = np.eye(m.dim + 1)
        for module, j in zip(m.modules[:i], values[:i]):
            base = base @ module.frames[j]
        return self._area(base, m.modules[i], values[i])

    def module_area_ranges(self, m: Manipulator, config: Sequence[int], i: int) -> list[tuple[int, int]] | None:
        """The covered cell ranges of module i's area (see ``cell_ranges``).

        Args:
            m: The manipulator.
            config: A full configuration.
            i: The module (0-based).

        Returns:
            A list of (first, last) per axis, or None.
        """
        self._check_manipulator(m)
        if not 0 <= i < m.n_modules:
            raise InvalidInputError(f"module index {i} is not in 0 … {m.n_modules - 1}")
        center, radius = self.module_area(m, config, i)
        return self.cell_ranges(center, radius)

    def _area(self, base: np.ndarray, module, j: int):
        d = module.dim
        center = base @ np.append(module.centers[j], 1.0)
        return center[:d], float(module.radii[j])

    def _ranges_collide(self, ranges) -> bool:
        """Is any covered cell occupied (B.2.6)?"""
        if ranges is None:
            return False
        box = tuple(slice(first, last + 1) for first, last in ranges)
        return bool(self.occupancy[box].any())

    def area_collides(self, base: np.ndarray, module: Module, j: int) -> bool:
        """Does a module in configuration j, sitting on frame ``base``, cover an occupied cell?

        Args:
            base: The frame the module sits on.
            module: The module.
            j: Its configuration.

        Returns:
            Whether its area covers an occupied cell.
        """
        center, radius = self._area(base, module, j)
        return self._ranges_collide(self.cell_ranges(center, radius))

    def _check_manipulator(self, m) -> None:
        if m.dim != self.dim:
            raise InvalidInputError(f"a {m.dim}D manipulator in a {self.dim}D obstacle grid")

    # --- collision queries ------------------------------------------------------------
    def module_collides(self, m: Manipulator, config: Sequence[int], i: int) -> bool:
        """Does module i's area cover an occupied cell?

        Args:
            m: The manipulator.
            config: A full configuration.
            i: The module (0-based).

        Returns:
            Whether its area covers an occupied cell.
        """
        return self._ranges_collide(self.module_area_ranges(m, config, i))

    def first_collision(self, m: Any, config: npt.ArrayLike) -> int | None:
        """The first colliding module from the base (0-based), or None [2.2.2.2], B.

        Args:
            m: The manipulator.
            config: A full configuration.

        Returns:
            The module's index, or None.
        """
        m = as_manipulator(m)
        self._check_manipulator(m)
        values = m.check_config(config)
        base = np.eye(m.dim + 1)
        for i, (module, j) in enumerate(zip(m.modules, values)):
            if self.area_collides(base, module, j):
                return i
            base = base @ module.frames[j]
        return None

    def collision_cells(self, m: Any, config: npt.ArrayLike) -> int:
        """C*: occupied cells covered by the union of all module areas [2.3].

        Args:
            m: The manipulator.
            config: A full configuration.

        Returns:
            The number of cells.
        """
        m = as_manipulator(m)
        self._check_manipulator(m)
        values = m.check_config(config)
        covered = np.zeros(self.occupancy.shape, dtype=bool)  # the manipulator matrix A_man
        base = np.eye(m.dim + 1)
        for module, j in zip(m.modules, values):
            ranges = self.cell_ranges(*self._area(base, module, j))
            if ranges is not None:
                covered[tuple(slice(first, last + 1) for first, last in ranges)] = True
            base = base @ module.frames[j]
        return int(np.count_nonzero(covered & self.occupancy))


def as_grid(m, obstacles):
    """The obstacles of a solve: None, or a grid of the manipulator's dimension.

    Any object with ``occupancy`` and ``half_size`` (e.g. the compiled core's grid) is
    copied into a reference ObstacleGrid.

    Args:
        m: The manipulator (its dimension).
        obstacles: None, a reference ObstacleGrid, or anything with ``occupancy`` and ``half_size``.

    Returns:
        A reference ObstacleGrid, or None.

    Raises:
        InvalidInputError: for obstacles of another kind or dimension.
    """
    if obstacles is None:
        return None
    if not isinstance(obstacles, ObstacleGrid):
        if not (hasattr(obstacles, "occupancy") and hasattr(obstacles, "half_size")):
            raise InvalidInputError("obstacles must be an ObstacleGrid or None")
        obstacles = ObstacleGrid(np.asarray(obstacles.occupancy), obstacles.half_size)
    obstacles._check_manipulator(m)
    return obstacles
