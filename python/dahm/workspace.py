"""Workspace maps (docs/algorithm.md §18): where a manipulator's end origin
can be, as counts of configurations per cell of a grid over `[-h, h]^d`,
and, with obstacles (or the chain itself) to avoid, how many of them are
collision-free. Computed in the Rust core on every core; exact by
enumeration up to 2^24 configurations, sampled beyond.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from .errors import InvalidInputError
from .grid import ObstacleGrid
from .model import Manipulator, as_manipulator
from .obstacles import Obstacles, core_view
from .options import Options

#: Cells per axis of a map unless told otherwise.
DEFAULT_CELLS = {2: 128, 3: 48}


@dataclass(frozen=True, eq=False)
class Workspace:
    """A workspace map of `dahm.workspace`.

    Attributes:
        counts: ``(n,) * d`` uint64, indexed ``[ix, iy(, iz)]`` (x first, as
            grids are): the configurations (or samples) whose end origin lies
            in each cell of ``[-half_size, half_size]^d``. Read-only, as
            ``free`` is (``np.array(ws.counts)`` is a copy to change).
        free: The same, of those that are collision-free (equal to ``counts``
            when nothing was avoided).
        total: The configurations enumerated, or the samples drawn.
        free_total: Of them, collision-free.
        outside: End origins outside the mapped cube (in ``total``, in no cell).
        exact: Whether every configuration was enumerated (else sampled).
        half_size: h: the map covers ``[-h, h]^d``.

    Raises:
        InvalidInputError: naming the field, for a map whose parts contradict
            each other (a hand-built or edited one): counts and free not both
            ``(n,) * d`` of counts >= 0, a free count above its cell's count,
            totals other than the cells' sums (with ``outside``), a half size
            that is not a finite positive number.
    """

    counts: npt.NDArray[np.uint64]
    free: npt.NDArray[np.uint64]
    total: int
    free_total: int
    outside: int
    exact: bool
    half_size: float

    def __post_init__(self) -> None:
        # Read-only views: a changed cell would leave the totals describing another map.
        dim = np.ndim(self.counts)
        if dim not in (2, 3):
            raise InvalidInputError(
                f"counts must have one axis per dimension, 2 or 3, got shape {np.shape(self.counts)}"
            )
        for name in ("counts", "free"):
            a = cv.held(getattr(self, name), name, "i", dim)
            if a.dtype.kind == "i" and (a < 0).any():
                raise InvalidInputError(f"{name} must be counts of configurations (>= 0), got {a.min()}")
            object.__setattr__(self, name, a)
        counts, free = self.counts, self.free
        if len(set(counts.shape)) != 1 or not counts.size:
            raise InvalidInputError(f"counts must have n cells along every axis (n >= 1), got shape {counts.shape}")
        if free.shape != counts.shape:
            raise InvalidInputError(f"free must have the shape of counts, {counts.shape}, got {free.shape}")
        if (free > counts).any():
            cell = tuple(int(i) for i in np.argwhere(free > counts)[0])
            raise InvalidInputError(f"free must not exceed counts: cell {cell} has {free[cell]} free of {counts[cell]}")
        for name in ("total", "free_total", "outside"):
            object.__setattr__(self, name, cv.as_int(getattr(self, name), name))
        object.__setattr__(self, "exact", cv.as_bool(self.exact, "exact"))
        h = cv.as_float(self.half_size, "half_size")
        if h <= 0:
            raise InvalidInputError(f"half_size must be a positive number, got {h}")
        object.__setattr__(self, "half_size", h)
        in_cells, free_in_cells = _exact_sum(counts), _exact_sum(free)
        if self.total != in_cells + self.outside:
            raise InvalidInputError(
                f"total must be the configurations in the cells and outside them, {in_cells} + {self.outside}, "
                f"got {self.total}"
            )
        # The free ones outside the cube are in free_total and in no cell.
        if not free_in_cells <= self.free_total <= free_in_cells + self.outside:
            raise InvalidInputError(
                f"free_total must be the {free_in_cells} free configurations in the cells and up to the "
                f"{self.outside} outside them, got {self.free_total}"
            )

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickles as its fields, so that a copy is made read-only again."""
        return Workspace, tuple(getattr(self, f.name) for f in fields(self))

    def __eq__(self, other: object) -> bool:
        """Equal maps compare equal (a pickled copy, one made on another number of threads)."""
        if not isinstance(other, Workspace):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    @property
    def dim(self) -> int:
        """2 or 3."""
        return int(self.counts.ndim)

    @property
    def n(self) -> int:
        """Cells per axis."""
        return int(self.counts.shape[0])

    @property
    def cell_size(self) -> float:
        """The side of a cell."""
        return 2.0 * self.half_size / self.n

    @property
    def edges(self) -> npt.NDArray[np.float64]:
        """(n + 1,): the cell boundaries along each axis."""
        return np.linspace(-self.half_size, self.half_size, self.n + 1)

    @property
    def centers(self) -> npt.NDArray[np.float64]:
        """(n,): the cell centres along each axis."""
        e = self.edges
        return (e[:-1] + e[1:]) / 2

    @property
    def density(self) -> npt.NDArray[np.float64]:
        """The share of all configurations whose end origin lies in each cell."""
        return self.counts / max(self.total, 1)

    @property
    def free_density(self) -> npt.NDArray[np.float64]:
        """The share of all configurations that are collision-free and end in each cell."""
        return self.free / max(self.total, 1)

    @property
    def free_fraction(self) -> float:
        """The share of configurations that are collision-free."""
        return self.free_total / self.total if self.total else 0.0

    @property
    def free_fraction_error(self) -> float:
        """The uncertainty of `free_fraction`: 0 when exact; when sampled,
        the larger distance from it to the ends of its Wilson score interval
        at one standard error (z = 1, about 68 %). Away from 0 and 1 that is
        about ``sqrt(p (1 - p) / samples)``, the standard error; unlike it,
        it does not vanish at p = 0 or 1, where a few samples prove little
        (1 / (samples + 1) there: 0.5 for one sample)."""
        if self.exact or not self.total:
            return 0.0
        p, k = self.free_fraction, self.total
        # Wilson: centre (p + 1/2k) / (1 + 1/k), half-width sqrt(p (1 - p) / k + 1/4k^2) / (1 + 1/k).
        centre = (p + 0.5 / k) / (1 + 1 / k)
        half = math.sqrt(p * (1 - p) / k + 0.25 / k**2) / (1 + 1 / k)
        return max(p - (centre - half), centre + half - p)

    @property
    def reachable(self) -> npt.NDArray[np.bool_]:
        """The cells some configuration (or sample) ends in."""
        return self.counts > 0


def _coarse(ws: Workspace, cap: int) -> tuple[int, npt.NDArray[Any], npt.NDArray[Any], str]:
    """The map as a picture of at most `cap` cells a side draws it: the
    block side f (the least that brings n to `cap`), the free and all counts
    summed in blocks of f cells a side (padded with empty cells at the high
    end to a multiple of f: block k spans ``-h + k f Δ`` to ``-h + (k + 1) f Δ``),
    and the sentence that says so (empty when f is 1)."""
    f = -(-ws.n // cap)
    if f == 1:
        return 1, ws.free, ws.counts, ""
    m = -(-ws.n // f)
    d = ws.dim

    def blocks(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
        padded = np.zeros((m * f,) * d, dtype=a.dtype)
        padded[(slice(0, ws.n),) * d] = a
        summed: npt.NDArray[Any] = padded.reshape((m, f) * d).sum(axis=tuple(range(1, 2 * d, 2)))
        return summed

    side = "×".join([str(f)] * d)
    return f, blocks(ws.free), blocks(ws.counts), f"drawn in blocks of {side} cells ({m} a side of the map's {ws.n})"


def _exact_sum(a: npt.NDArray[Any]) -> int:
    """The sum of non-negative integer counts, exact: numpy's uint64 sum
    wraps past 2^64 (two cells of 2^63 summed to 0), so a float sum first
    says whether it can; only then are the cells summed as Python ints."""
    if float(a.sum(dtype=np.float64)) < 2.0**62:  # far below 2^64: the integer sum cannot wrap
        return int(a.sum(dtype=np.uint64))
    return int(a.sum(dtype=object))


def workspace(
    m: Manipulator,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    n: int | None = None,
    samples: int | None = None,
    seed: int = 0,
    half_size: float | None = None,
    collision: str = Options.collision,
    self_collision: bool = True,
    threads: int | None = None,
) -> Workspace:
    """The map of where `m`'s end origin can be (docs/algorithm.md §18).

    Exact (every configuration enumerated, a walk that composes each frame
    once per prefix) when `samples` is None and the manipulator has at most
    2^24 configurations; otherwise ``samples`` uniform random configurations
    (default 2^20), drawn from one SplitMix64 generator seeded with `seed`,
    so the map is the same on any number of threads.

    Args:
        m: The manipulator.
        obstacles: A `dahm.ObstacleGrid`, a `dahm.Obstacles` or None: with
            them, ``free`` counts the collision-free configurations.
        n: Cells per axis (default 128 in 2D, 48 in 3D).
        samples: Samples of a sampled map, or None (exact when possible).
        seed: The seed of the samples.
        half_size: h of the mapped cube ``[-h, h]^d``; default the reach bound.
        collision: "grid" or "exact" (needs an Obstacles).
        self_collision: Whether a configuration that meets itself counts as
            colliding (docs/algorithm.md §16).
        threads: Worker threads (default one per core).

    Returns:
        The map.

    Raises:
        InvalidInputError: naming the argument, for bad input (a map of more
            than 2^24 cells, a bad half size, zero samples).
        KeyboardInterrupt: on Ctrl-C, within about 50 ms.
    """
    m = as_manipulator(m)
    cells = DEFAULT_CELLS[m.dim] if n is None else cv.as_int(n, "n", 1)
    h = None if half_size is None else cv.as_float(half_size, "half_size")
    k = None if samples is None else cv.as_int(samples, "samples", 1, 2**64)
    threads_ = cv.as_threads(threads)
    itself = cv.as_bool(self_collision, "self_collision")
    view = core_view(obstacles, collision, m)
    counts, free, total, free_total, outside, exact, h = m._core.workspace(
        view, itself, cells, h, k, cv.as_seed(seed), threads_
    )
    # The core's fresh maps (up to 2^24 cells each) made read-only in place, so that Workspace need not copy them.
    counts, free = cv.read_only(counts, owned=True), cv.read_only(free, owned=True)
    return Workspace(counts, free, int(total), int(free_total), int(outside), bool(exact), float(h))
