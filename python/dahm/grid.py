"""The obstacle grid of [2.2.2] and the paper's benchmark fields (docs/algorithm.md §4)."""

from __future__ import annotations

import os
import re
import warnings
import weakref
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, _saved
from .errors import DahmError, InvalidInputError
from .model import Manipulator, as_manipulator, first_contact
from .options import Options, as_collision


class ObstacleGrid(_saved.ByState):
    """Occupancy of the case space `[-h, h]^d`, indexed `[ix, iy(, iz)]`
    (x first), `n` cells per axis with n even, cell size `Δ = 2h / n`
    (docs/algorithm.md §4). Cell `i` along an axis spans the half-open
    interval `(-h + iΔ, -h + (i+1)Δ]`, so the base (the origin) is the upper
    corner of cell `n/2 - 1`; n must be even for the base to sit on cell
    boundaries. Grids are immutable and pickle as their occupancy bits;
    `save` / `load` keep them in a .npz file. Grids compare (and hash) by value:
    one equals its pickled or loaded copy; neither unpacks the cells.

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

    # _occupancy: a weak reference to the occupancy array last read, so that
    # reads while one is held give that array, and a grid keeps no bools
    # (8 times its bits) of its own.
    __slots__ = ("_core", "_occupancy")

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
    def from_image(
        cls, path: str | bytes | os.PathLike[str] | os.PathLike[bytes], half_size: float, threshold: float = 0.5
    ) -> ObstacleGrid:
        """A 2D grid from a square image (PNG) of an even number of pixels a
        side, one pixel per cell: dark pixels (grey level below `threshold`,
        in [0, 1]; transparent pixels count as white) are obstacles. The
        image's columns are x, left to right, and its rows y, bottom to top
        (the picture as it looks, y up): `occupancy[ix, iy]` is pixel
        `(row n-1-iy, column ix)`. Grey levels are scaled by the image's
        bit depth (8-bit levels by 255, 16-bit by 65535; a floating-point
        image must hold levels in [0, 1]); a colour pixel's level is the
        mean of its red, green and blue. Needs Pillow (installed with
        matplotlib: ``pip install 'dahm[plot]'``).

        Args:
            path: The image file.
            half_size: h of the case space the image covers.
            threshold: The grey level in [0, 1] below which a pixel is an obstacle.

        Returns:
            The grid.

        Raises:
            FileNotFoundError: for a missing file.
            InvalidInputError: for an empty name or one holding a NUL, a
                threshold outside [0, 1], or an image that
                is not square, has an odd size, has more than
                `MAX_IMAGE_PIXELS` pixels (refused from its header, before it
                is decoded), has several frames (an animated GIF or PNG, a
                multi-page TIFF), holds integer levels of no known range (32-bit,
                signed) or floating-point levels outside [0, 1], or cannot be
                read.
            DahmError: without Pillow.
        """
        path = cv.as_load_path(path, "map.png")
        if not os.path.exists(path):
            raise FileNotFoundError(f"image file {path} does not exist")
        _saved.check_regular(path, "an image file")
        threshold = cv.as_float(threshold, "threshold")
        if not 0.0 <= threshold <= 1.0:  # beyond, every pixel (or none) would be an obstacle
            raise InvalidInputError(f"threshold must be a grey level in [0, 1], got {cv.shown(threshold)}")
        grey = _grey_levels(path)
        if grey.shape[0] != grey.shape[1] or grey.shape[0] % 2:
            raise InvalidInputError(
                f"image {path} must be square with an even side (one pixel per cell), "
                f"got {grey.shape[1]}x{grey.shape[0]} pixels"
            )
        return cls((grey < threshold)[::-1, :].T, half_size)

    @property
    def occupancy(self) -> np.ndarray:
        """The bool occupancy, read-only (a grid does not change: build a new
        one from an edited copy, `grid.occupancy.copy()`). While one read's
        array is held, every read gives that array."""
        held = getattr(self, "_occupancy", None)
        occ = None if held is None else held()
        if occ is None:
            occ = self._core.occupancy
            occ.flags.writeable = False
            self._occupancy = weakref.ref(occ)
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
        if i.ndim == 0 or i.shape[-1] != self.dim or i.dtype.kind not in "iu":
            raise InvalidInputError(
                f"index must be integer cell indices with {self.dim} per cell, got shape {i.shape}, dtype {i.dtype}"
            )
        if i.size and (i.min() < 0 or i.max() >= self.n):
            raise InvalidInputError(f"index must lie in 0 … {self.n - 1}")
        return -self.half_size + (i.astype(np.float64) + 0.5) * self.cell_size

    def save(self, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> None:
        """Writes the grid to a .npz file (versioned): what a pickle holds.

        Args:
            path: The file; `.npz` is added to a name without it. The file
                is created as ``open`` creates one (``0o666`` less the umask).

        Raises:
            InvalidInputError: for an empty name, a folder, or a FIFO or
                device.
            FileNotFoundError: when the folder does not exist.
            OSError: when the file cannot be written (an old file stays).
        """
        _saved.save(path, _KIND, self._state())

    @classmethod
    def load(cls, path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> ObstacleGrid:
        """Reads a file written by `save`.

        Args:
            path: The file; a name without `.npz` that names no file is read
                as name + ".npz", the file `save` wrote for it.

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
        self, m: Manipulator, config: npt.ArrayLike, collision: str = Options.collision, *, self_collision: bool = False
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
                Default False: the grid's own test, the paper's (§4.3);
                `dahm.first_collision` defaults to True (§16.3).

        Returns:
            The module's 0-based index, or None when no module collides.

        Raises:
            InvalidInputError: for a bad configuration or collision mode.
        """
        if as_collision(collision) != "grid":
            raise InvalidInputError(
                f"collision={cv.shown(collision)} needs a dahm.Obstacles (shapes); "
                "an ObstacleGrid only has collision='grid'"
            )
        contact = first_contact(m, config, self._core, self_collision)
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
        hold): its occupancy packed 8 cells a byte (C order, NumPy's
        ``packbits``) by the core from its own bits, dim, n and half_size."""
        return {"dim": self.dim, "n": self.n, "half_size": self.half_size, "bits": self._core.packed()}

    @classmethod
    def _from_state(cls, state: dict[str, Any]) -> ObstacleGrid:
        """The grid of a `_state` (or of a file saved before occupancy was
        packed: its ``occupancy`` array); a pickle's state that lacks a
        key is an `InvalidInputError` naming it (`load` names the file's)."""
        s = _saved.State.of(state)
        try:
            return cls._from_fields(s)
        except KeyError as e:
            if isinstance(state, _saved.State):
                raise
            raise InvalidInputError(f"a pickled {_KIND} lacks the key {e.args[0]!r}") from None

    @classmethod
    def _from_fields(cls, s: _saved.State) -> ObstacleGrid:
        half_size = s.number("half_size")
        if "occupancy" in s:
            return cls(s.bools("occupancy"), half_size)
        dim = s.integer("dim", 2, 4)
        # The largest n the core takes in this dimension, checked before the core reads the bits.
        n = s.integer("n", 2, int(round(_core.MAX_CELLS ** (1 / dim))) + 1)
        if n % 2:
            raise InvalidInputError(f"field 'n' must be even, got {n}")
        bits = s.bytes_("bits")
        if len(bits) != -(-(n**dim) // 8):
            raise InvalidInputError(
                f"field 'bits' must hold {-(-(n**dim) // 8)} bytes for {n}^{dim} cells, got {len(bits)}"
            )
        return cls._from_core(_core.ObstacleGrid.from_packed(dim, n, half_size, bits))

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickles as `_state`: 8 cells a byte, never unpacked to bools."""
        return type(self)._from_state, (self._state(),)

    def __eq__(self, other: object) -> bool:
        """By value, as `_state` compares, from the core's bits."""
        if self is other:
            return True
        if type(self) is not type(other):
            return NotImplemented
        assert isinstance(other, ObstacleGrid)
        return self.half_size == other.half_size and self._core.same_cells(other._core)

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.dim, self.n, self.half_size, self._core.n_occupied))

    def __repr__(self) -> str:
        return (
            f"ObstacleGrid(dim={self.dim}, n={self.n}, half_size={self.half_size:.6g}, "
            f"occupied={self._core.n_occupied})"
        )


_KIND = "dahm.ObstacleGrid"

#: The most pixels `ObstacleGrid.from_image` reads (8192 × 8192): decoded
#: as floats a larger image would take gigabytes before its grid is checked.
MAX_IMAGE_PIXELS = 1 << 26


def _grey_levels(path: str) -> np.ndarray:
    """The image's grey levels in [0, 1], (rows, columns), transparent
    pixels white; scaled by the image's mode (its bit depth), never guessed
    from its content (a 16-bit image's dark pixels were read as white, and
    an 8-bit image no brighter than level 1 as all white)."""
    try:
        from PIL import Image
    except ImportError:
        raise DahmError("reading images needs Pillow (installed with matplotlib): pip install 'dahm[plot]'") from None
    try:
        with warnings.catch_warnings():
            # Pillow's own size warning: the size is checked below, against a lower limit.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path)
    except Image.DecompressionBombError as e:
        # Beyond twice Pillow's limit its header is refused before the size is known: its message holds the count.
        counted = re.search(r"\((\d+) pixels\)", str(e))
        count = counted.group(1) if counted else f"more than {2 * (Image.MAX_IMAGE_PIXELS or 0)}"
        raise _too_large(path, count) from None
    except Exception as e:  # noqa: BLE001 - any reader failure is a bad file
        raise InvalidInputError(f"cannot read image {path}: {_reason(e)}") from None
    with image:
        width, height = image.size
        if width * height > MAX_IMAGE_PIXELS:
            raise _too_large(path, f"{width}x{height}")
        try:
            frames = int(getattr(image, "n_frames", 1))  # counted from the frames' headers, none decoded
        except Exception as e:  # noqa: BLE001 - a damaged later frame
            raise InvalidInputError(f"cannot read image {path}: {_reason(e)}") from None
        if frames > 1:  # never the first frame taken silently
            raise InvalidInputError(
                f"image {path} has {frames} frames (an animation or a multi-page file); "
                "from_image reads one picture: save the frame wanted as an image of its own"
            )
        mode = image.mode
        try:
            as_read = mode in ("1", "L", "LA", "RGB", "RGBA", "F") or mode.startswith("I")  # I, I;16, ...
            # Palette, CMYK, ...: as their colours.
            pixels: np.ndarray = np.asarray(image if as_read else image.convert("RGBA"))
        except Exception as e:  # noqa: BLE001 - a header the decoder then cannot follow
            raise InvalidInputError(f"cannot read image {path}: {_reason(e)}") from None
    levels: np.ndarray
    if pixels.dtype == np.uint8:
        levels = pixels / 255.0
    elif pixels.dtype.kind == "u" and pixels.dtype.itemsize == 2:
        levels = pixels / 65535.0
    elif pixels.dtype.kind in "bf":  # modes "1" and "F"
        levels = pixels.astype(np.float64)
        finite = np.isfinite(levels).all()
        if not (finite and 0.0 <= levels.min(initial=0.0) and levels.max(initial=0.0) <= 1.0):
            low, high = (np.nanmin(levels), np.nanmax(levels)) if levels.size else (0.0, 0.0)
            raise InvalidInputError(
                f"image {path} holds floating-point grey levels "
                + (f"from {low:g} to {high:g}" if finite else "that are not finite")
                + "; they must lie in [0, 1]"
            )
    else:  # 32-bit integers (mode "I"), signed 16-bit ones
        raise InvalidInputError(
            f"image {path} holds grey levels of type {pixels.dtype} (mode {mode}), of no known range; "
            "save it with 8- or 16-bit levels"
        )
    if levels.ndim == 2:
        return levels
    grey: np.ndarray = levels[..., :3].mean(axis=2) if levels.shape[2] >= 3 else levels[..., 0]
    if levels.shape[2] in (2, 4):
        alpha = levels[..., -1]
        grey = grey * alpha + (1.0 - alpha)
    return grey


def _too_large(path: str, count: str) -> InvalidInputError:
    return InvalidInputError(f"image {path} has {count} pixels; at most {MAX_IMAGE_PIXELS} (8192x8192) are read")


def _reason(e: Exception) -> str:
    """An exception's text, or its type when it has none (a reader's bare error read "cannot read image x: ")."""
    return cv.shown(str(e))[1:-1] if str(e) else type(e).__name__
