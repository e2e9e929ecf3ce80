"""The obstacle grid of [2.2.2] and the paper's benchmark fields (SPEC 4)."""

from __future__ import annotations

import numpy as np

from . import _convert as cv
from . import _core
from .errors import DahmError
from .model import Manipulator


class ObstacleGrid:
    """Occupancy of the case space `[-h, h]^d`, indexed `[ix, iy(, iz)]`."""

    __slots__ = ("_core",)

    def __init__(self, occupancy, half_size):
        self._core = _core.ObstacleGrid(cv.as_occupancy(occupancy), cv.as_float(half_size, "half_size"))

    @classmethod
    def _field(cls, name: str, dim, n, half_size) -> ObstacleGrid:
        grid = cls.__new__(cls)
        grid._core = _core.ObstacleGrid.field(
            name, cv.as_int(dim, "dim"), cv.as_int(n, "n"), cv.as_float(half_size, "half_size")
        )
        return grid

    @classmethod
    def p_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """Plus-shaped obstacles every 10 cells, an easy field [4.1]."""
        return cls._field("p", dim, n, half_size)

    @classmethod
    def s_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """A square fence around the base, open at its corners, a hard field [4.1]."""
        return cls._field("s", dim, n, half_size)

    @classmethod
    def empty(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        return cls._field("empty", dim, n, half_size)

    @property
    def occupancy(self) -> np.ndarray:
        return self._core.occupancy

    @property
    def dim(self) -> int:
        return self._core.dim

    @property
    def n(self) -> int:
        return self._core.n

    @property
    def half_size(self) -> float:
        return self._core.half_size

    def _check(self, m) -> Manipulator:
        if not isinstance(m, Manipulator):
            raise DahmError(f"m must be a dahm.Manipulator, got {type(m).__name__}")
        return m

    def first_collision(self, m: Manipulator, config) -> int | None:
        """The first module from the base whose area covers an occupied cell."""
        m = self._check(m)
        return m._core.first_collision(self._core, cv.as_config(config, "config", m.n_modules))

    def collision_cells(self, m: Manipulator, config) -> int:
        """C*: occupied cells covered by the union of all module areas [2.3]."""
        m = self._check(m)
        return int(m._core.penalty(self._core, cv.as_config(config, "config", m.n_modules)))

    def __reduce__(self):
        """Pickles as its occupancy packed 8 cells a byte, n and half_size."""
        return _grid_from_bits, (self.dim, self.n, self.half_size, np.packbits(self.occupancy, axis=None))

    def __repr__(self) -> str:
        return f"ObstacleGrid(dim={self.dim}, n={self.n}, half_size={self.half_size:.6g}, occupied={int(self.occupancy.sum())})"


def _grid_from_bits(dim: int, n: int, half_size: float, bits: np.ndarray) -> ObstacleGrid:
    """The grid `ObstacleGrid.__reduce__` packed (docs/algorithm.md §14)."""
    occupancy = np.unpackbits(bits, count=n**dim).astype(bool).reshape((n,) * dim)
    return ObstacleGrid(occupancy, half_size)
