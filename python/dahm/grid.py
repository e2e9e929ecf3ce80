"""The obstacle grid of [2.2.2] and the paper's benchmark fields (docs/algorithm.md §4)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from .errors import DahmError, InvalidInputError
from .model import Manipulator, as_manipulator


class ObstacleGrid:
    """Occupancy of the case space `[-h, h]^d`, indexed `[ix, iy(, iz)]`
    (x first), `n` cells per axis with n even, cell size `Δ = 2h / n`
    (docs/algorithm.md §4). Cell `i` along an axis spans the half-open
    interval `(-h + iΔ, -h + (i+1)Δ]`, so the base (the origin) is the upper
    corner of cell `n/2 - 1`; n must be even for the base to sit on cell
    boundaries. Grids are immutable and pickle as their occupancy bits;
    `save` / `load` keep them in a .npz file.

    Args:
        occupancy: A bool array (n, n) or (n, n, n), n even.
        half_size: h > 0.

    Raises:
        InvalidInputError: for a grid that is not square (cubic), of odd n, or
            of a bad half size.

    Attributes:
        dim: 2 or 3.
        n: Cells per axis.
        half_size: h.
        cell_size: Δ = 2h / n.
        occupancy: The bool occupancy, read-only.
    """

    __slots__ = ("_core",)

    @classmethod
    def _from_core(cls, core: _core.ObstacleGrid) -> ObstacleGrid:
        grid = cls.__new__(cls)
        grid._core = core
        return grid

    def __init__(self, occupancy: npt.ArrayLike, half_size: float) -> None:
        self._core = _core.ObstacleGrid(cv.as_occupancy(occupancy), cv.as_float(half_size, "half_size"))

    @classmethod
    def _field(cls, name: str, dim: int, n: int, half_size: float) -> ObstacleGrid:
        grid = cls.__new__(cls)
        grid._core = _core.ObstacleGrid.field(
            name, cv.as_int(dim, "dim"), cv.as_int(n, "n"), cv.as_float(half_size, "half_size")
        )
        return grid

    @classmethod
    def p_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """The paper's P-field: plus-shaped obstacles every 10 cells, an easy
        field [4.1] (docs/algorithm.md §4.5; in 3D extruded along z).

        Args:
            dim: 2 or 3.
            n: Cells per axis (even, >= 32).
            half_size: h (the paper's: L_max = 1.5 for its 20 modules).

        Returns:
            The grid.

        Raises:
            InvalidInputError: for a bad dimension, n or half size.
        """
        return cls._field("p", dim, n, half_size)

    @classmethod
    def s_field(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """The paper's S-field: a square fence around the base with four
        openings, a hard field [4.1] (docs/algorithm.md §4.5).

        Args:
            dim: 2 or 3.
            n: Cells per axis (even, >= 32).
            half_size: h.

        Returns:
            The grid.

        Raises:
            InvalidInputError: for a bad dimension, n or half size.
        """
        return cls._field("s", dim, n, half_size)

    @classmethod
    def empty(cls, dim: int = 2, n: int = 80, half_size: float = 1.5) -> ObstacleGrid:
        """A grid without obstacles.

        Args:
            dim: 2 or 3.
            n: Cells per axis (even).
            half_size: h.

        Returns:
            The grid.
        """
        return cls._field("empty", dim, n, half_size)

    @classmethod
    def from_image(cls, path: str | os.PathLike[str], half_size: float, threshold: float = 0.5) -> ObstacleGrid:
        """A 2D grid from a square image (PNG) of an even number of pixels a
        side, one pixel per cell: dark pixels (grey level below `threshold`,
        in [0, 1]; transparent pixels count as white) are obstacles. The
        image's columns are x, left to right, and its rows y, bottom to top
        (the picture as it looks, y up): `occupancy[ix, iy]` is pixel
        `(row n-1-iy, column ix)`. Needs matplotlib (to read the image).

        Args:
            path: The image file.
            half_size: h of the case space the image covers.
            threshold: The grey level in [0, 1] below which a pixel is an obstacle.

        Returns:
            The grid.

        Raises:
            FileNotFoundError: for a missing file.
            InvalidInputError: for a threshold outside [0, 1], or an image that
                is not square, has an odd size, has more than
                `MAX_IMAGE_PIXELS` pixels (refused from its header, before it
                is decoded), or cannot be read.
            DahmError: without matplotlib.
        """
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileNotFoundError(f"image file {path} does not exist")
        _saved.check_regular(path, "an image file")
        threshold = cv.as_float(threshold, "threshold")
        if not 0.0 <= threshold <= 1.0:  # beyond, every pixel (or none) would be an obstacle
            raise InvalidInputError(f"threshold must be a grey level in [0, 1], got {threshold!r}")
        try:
            import matplotlib.image
        except ImportError:
            raise DahmError("reading images needs matplotlib: pip install 'dahm[plot]'") from None
        _check_image_size(path, getattr(matplotlib.image, "PIL", None))
        try:
            pixels = np.asarray(matplotlib.image.imread(path), dtype=np.float64)
        except Exception as e:  # noqa: BLE001 - any reader failure is a bad file
            raise InvalidInputError(f"cannot read image {path}: {e}") from None
        if pixels.max(initial=0.0) > 1.0:
            pixels = pixels / 255.0  # 8-bit formats other than PNG
        if pixels.ndim == 3:
            grey = pixels[..., :3].mean(axis=2) if pixels.shape[2] >= 3 else pixels[..., 0]
            if pixels.shape[2] in (2, 4):
                alpha = pixels[..., -1]
                grey = grey * alpha + (1.0 - alpha)
        else:
            grey = pixels
        if grey.shape[0] != grey.shape[1] or grey.shape[0] % 2:
            raise InvalidInputError(
                f"image {path} must be square with an even side (one pixel per cell), "
                f"got {grey.shape[1]}x{grey.shape[0]} pixels"
            )
        return cls((grey < threshold)[::-1, :].T, half_size)

    @property
    def occupancy(self) -> np.ndarray:
        """The bool occupancy, read-only (a grid does not change: build a new
        one from an edited copy, `grid.occupancy.copy()`)."""
        occ = self._core.occupancy
        occ.flags.writeable = False
        return occ

    @property
    def cell_size(self) -> float:
        """Δ = 2h / n."""
        return 2.0 * self.half_size / self.n

    def cell_of(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """The cells of points, by the rule of docs/algorithm.md §4:
        `ceil(p / Δ) + n/2 - 1` per axis (cell i holds `(-h + iΔ, -h + (i+1)Δ]`).

        Args:
            points: (…, d) points in the base frame.

        Returns:
            (…, d) int64 cell indices.

        Raises:
            InvalidInputError: for a point outside the case space.
        """
        p = cv.as_real(points, "points")
        if p.ndim == 0 or p.shape[-1] != self.dim:
            raise InvalidInputError(f"points must have {self.dim} coordinates along the last axis, got shape {p.shape}")
        idx = np.ceil(p / self.cell_size) + (self.n // 2 - 1)
        if not np.all((idx >= 0) & (idx <= self.n - 1)):
            raise InvalidInputError(
                f"points must lie in the case space (-{self.half_size:g}, {self.half_size:g}]^{self.dim}"
            )
        return idx.astype(np.int64)

    def cell_center(self, index: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The centres of cells: `-h + (i + 1/2)Δ` per axis.

        Args:
            index: (…, d) integer cell indices.

        Returns:
            (…, d) float64 points.

        Raises:
            InvalidInputError: for indices outside 0 … n-1.
        """
        i = cv.as_array(index, "index")
        if i.ndim == 0 or i.shape[-1] != self.dim or not np.issubdtype(i.dtype, np.integer):
            raise InvalidInputError(
                f"index must be integer cell indices with {self.dim} per cell, got shape {i.shape}, dtype {i.dtype}"
            )
        if i.size and (i.min() < 0 or i.max() >= self.n):
            raise InvalidInputError(f"index must lie in 0 … {self.n - 1}")
        return -self.half_size + (i + 0.5) * self.cell_size

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the grid to a .npz file (versioned): what a pickle holds.

        Args:
            path: The file; `.npz` is added to a name without it.

        Raises:
            FileNotFoundError: when the folder does not exist.
            OSError: when the file cannot be written (an old file stays).
        """
        _saved.save(path, _KIND, self._state())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ObstacleGrid:
        """Reads a file written by `save`.

        Args:
            path: The file.

        Returns:
            The grid.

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
    def n(self) -> int:
        """Cells per axis."""
        return self._core.n

    @property
    def half_size(self) -> float:
        """h of the case space `[-h, h]^d`."""
        return self._core.half_size

    def first_collision(
        self, m: Manipulator, config: npt.ArrayLike, collision: str = "grid", *, self_collision: bool = False
    ) -> int | None:
        """The first module from the base whose area covers an occupied cell
        (with ``self_collision``, or that meets an earlier module;
        `dahm.first_collision` also says which).

        Args:
            m: The manipulator.
            config: One configuration index per module.
            collision: "grid" only; exact collision needs the shapes
                (`dahm.Obstacles.first_collision`).
            self_collision: Whether a module that meets a module at least
                ``m.self_gap`` before it collides (docs/algorithm.md §16).

        Returns:
            The module's 0-based index, or None when no module collides.

        Raises:
            InvalidInputError: for a bad configuration or collision mode.
        """
        m = as_manipulator(m)
        if collision != "grid":
            raise InvalidInputError(
                f"collision={cv.shown(collision)} needs a dahm.Obstacles (shapes); "
                "an ObstacleGrid only has collision='grid'"
            )
        config = cv.as_config(config, "config", m.n_modules)
        contact = m._core.first_contact(self._core, config, cv.as_bool(self_collision, "self_collision"))
        return None if contact is None else contact[0]

    def collision_cells(self, m: Manipulator, config: npt.ArrayLike) -> int:
        """C*: occupied cells covered by the union of all module areas [2.3].

        Args:
            m: The manipulator.
            config: One configuration index per module.

        Returns:
            The number of cells.

        Raises:
            InvalidInputError: for a bad configuration.
        """
        m = as_manipulator(m)
        return int(m._core.penalty(self._core, cv.as_config(config, "config", m.n_modules), False))

    def _state(self) -> dict[str, Any]:
        """The grid as an array and numbers (what pickles and .npz files
        hold): its occupancy packed 8 cells a byte (C order), dim, n and
        half_size."""
        return {
            "dim": self.dim,
            "n": self.n,
            "half_size": self.half_size,
            "bits": np.packbits(self.occupancy, axis=None),
        }

    @classmethod
    def _from_state(cls, state: dict[str, Any]) -> ObstacleGrid:
        """The grid of a `_state` (or of a file saved before occupancy was
        packed: its ``occupancy`` array)."""
        s = _saved.State.of(state)
        half_size = s.number("half_size")
        if "occupancy" in s:
            return cls(s.bools("occupancy"), half_size)
        dim = s.integer("dim", 2, 4)
        # The largest n the core takes in this dimension, checked before the bits are unpacked.
        n = s.integer("n", 2, int(round(_core.MAX_CELLS ** (1 / dim))) + 1)
        if n % 2:
            raise InvalidInputError(f"field 'n' must be even, got {n}")
        bits = s.bytes_("bits")
        if len(bits) != -(-(n**dim) // 8):
            raise InvalidInputError(
                f"field 'bits' must hold {-(-(n**dim) // 8)} bytes for {n}^{dim} cells, got {len(bits)}"
            )
        occupancy = np.unpackbits(bits, count=n**dim).astype(bool).reshape((n,) * dim)
        return cls(occupancy, half_size)

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickles as `_state`: 8 cells a byte."""
        return type(self)._from_state, (self._state(),)

    def __repr__(self) -> str:
        occupied = int(self.occupancy.sum())
        return f"ObstacleGrid(dim={self.dim}, n={self.n}, half_size={self.half_size:.6g}, occupied={occupied})"


_KIND = "dahm.ObstacleGrid"

#: The most pixels `ObstacleGrid.from_image` reads (8192 × 8192): decoded
#: as floats a larger image would take gigabytes before its grid is checked.
MAX_IMAGE_PIXELS = 1 << 26


def _check_image_size(path: str, pil: Any) -> None:
    """Refuses an image of more than `MAX_IMAGE_PIXELS` pixels from its header,
    before it is decoded, with Pillow (``pil``, the module matplotlib reads
    images with; a file it cannot open is left to the reader)."""
    if pil is None or not hasattr(pil, "Image"):
        return
    try:
        with pil.Image.open(path) as image:
            width, height = image.size
    except Exception:  # noqa: BLE001 - not an image Pillow knows: the reader says so
        return
    if width * height > MAX_IMAGE_PIXELS:
        raise InvalidInputError(
            f"image {path} has {width}x{height} pixels; at most {MAX_IMAGE_PIXELS} (8192x8192) are read"
        )
