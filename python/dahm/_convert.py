"""Argument checks at the API boundary: types and shapes here, values in the
core. Every failure is an `InvalidInputError` (a `DahmError`) naming the
argument; inputs are never modified (arrays are converted into new ones)."""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import InvalidInputError

# The core counts in 64-bit integers.
INT_LIMIT = 2**63
# The most configuration indices one call takes (P configurations of N
# modules, P·N; 2 GiB as int64): their copy alone takes a second or more,
# so larger batches are refused before any conversion (docs/algorithm.md §15.2).
MAX_CONFIG_INDICES = 2**28
# Indices converted and checked at a time (8 MiB), Ctrl-C heard between.
CONFIG_BLOCK = 2**20


#: About the most characters of a caller's value that a message echoes.
SHOWN = 80


def shown(value: Any) -> str:
    """``repr(value)`` for a message, its middle left out beyond about
    `SHOWN` characters: a message stays one readable line whatever was
    passed (``method="p" * 10**6`` made one of a megabyte).

    Args:
        value: What the caller passed.

    Returns:
        The repr, or its start and end with the length between.
    """
    text = repr(value)
    if len(text) <= SHOWN:
        return text
    return f"{text[: SHOWN - 24]} ...({len(text)} characters)... {text[-12:]}"


def as_int(value: Any, name: str, lo: int = 0, hi: int = INT_LIMIT) -> int:
    """An integer in ``[lo, hi)`` (a bool is not one).

    Args:
        value: The argument.
        name: Its name, for the message.
        lo: The least value.
        hi: One more than the largest value (the default: the core's 64-bit range).

    Returns:
        The int.

    Raises:
        InvalidInputError: naming the argument and the range it wants.
    """
    if isinstance(value, bool):
        raise InvalidInputError(f"{name} must be an integer, got {shown(value)}")
    try:
        v = operator.index(value)
    except TypeError:
        raise InvalidInputError(f"{name} must be an integer, got {shown(value)}") from None
    if v < lo or v >= hi:
        raise InvalidInputError(f"{name} must be {_range_text(lo, hi, v >= hi)}, got {v}")
    return v


def _range_text(lo: int, hi: int, too_large: bool = False) -> str:
    """How a range reads in a message: "a positive integer", "an integer from
    2 to 9", ...; the core's 64-bit bound only for a value beyond it."""
    kind = {0: "a non-negative integer", 1: "a positive integer"}.get(lo, f"an integer of at least {lo}")
    if hi == 2**64:
        return f"{kind} below 2**64"
    if hi >= INT_LIMIT:
        return f"{kind} below 2**63" if too_large else kind
    return f"{kind} at most {hi - 1}" if lo in (0, 1) else f"an integer from {lo} to {hi - 1}"


def as_seed(seed: Any) -> int:
    """A seed: an integer in [0, 2**64).

    Args:
        seed: The argument.

    Returns:
        The int.

    Raises:
        InvalidInputError: for anything else.
    """
    return as_int(seed, "seed", 0, 2**64)


#: The most worker threads a call may ask for: more would only start threads
#: until the system refuses.
MAX_THREADS = 1024


def as_threads(value: Any) -> int:
    """Worker threads: None for one per core (0 to the core), else 1 … `MAX_THREADS`.

    Args:
        value: The argument.

    Returns:
        The count the core takes.

    Raises:
        InvalidInputError: for anything else.
    """
    return 0 if value is None else as_int(value, "threads", 1, MAX_THREADS + 1)


def as_path(value: Any, name: str = "path") -> str:
    """A file name as a str: a str, bytes or os.PathLike, decoded as
    ``open()`` takes them (`os.fsdecode`).

    Args:
        value: The argument.
        name: Its name, for the message.

    Returns:
        The name.

    Raises:
        InvalidInputError: for anything else, or a name holding a NUL
            character (which no file name can hold: ``open`` raised a bare
            ValueError naming no argument).
    """
    try:
        text = os.fsdecode(value)
    except TypeError:
        raise InvalidInputError(f"{name} must be a str, bytes or os.PathLike, got {type(value).__name__}") from None
    if "\0" in text:
        raise InvalidInputError(f"{name} contains a NUL character, which no file name can hold: {shown(text)}")
    return text


def as_load_path(value: Any, example: str) -> str:
    """A file to read: `as_path`, not empty (read as the current folder).

    Args:
        value: The argument (``path``).
        example: A file name to suggest.

    Returns:
        The name.

    Raises:
        InvalidInputError: for what `as_path` refuses and an empty name.
    """
    text = as_path(value)
    if not text:
        raise InvalidInputError(f"cannot load an empty file name; give one such as {example}")
    return text


def as_bool(value: Any, name: str) -> bool:
    """A bool (True or False, NumPy's bools too; not 0, 1 or None).

    Args:
        value: The argument.
        name: Its name, for the message.

    Returns:
        The bool.

    Raises:
        InvalidInputError: for anything else.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidInputError(f"{name} must be True or False, got {shown(value)}")


def as_float(value: Any, name: str, lo: float | None = None) -> float:
    # float() reads text too ("0.5", b"0.1"): a number given as text is refused, as a bool is.
    if isinstance(value, (bool, str, bytes, bytearray)):
        raise InvalidInputError(f"{name} must be a number, got {shown(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name} must be a number, got {shown(value)}") from None
    if not math.isfinite(v) or (lo is not None and v < lo):
        at_least = f" >= {lo}" if lo is not None else ""
        raise InvalidInputError(f"{name} must be a finite number{at_least}, got {shown(value)}")
    return v


def as_tol(value: Any) -> tuple[float, float] | None:
    """None, or (position, angle): two finite numbers (their bounds are the core's)."""
    if value is None:
        return None
    items = as_sequence(value, "tol")
    if len(items) != 2:
        raise InvalidInputError(f"tol must be (position, angle), got {shown(value)}")
    return as_float(items[0], "tol[0] (position)"), as_float(items[1], "tol[1] (angle)")


def as_name(value: Any, name: str) -> str:
    if not isinstance(value, str):
        raise InvalidInputError(f"{name} must be a string, got {shown(value)}")
    return value


def as_array(value: Any, name: str, dtype: npt.DTypeLike | None = None) -> np.ndarray:
    """np.asarray that reports ragged or unconvertible input as an InvalidInputError."""
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError, OverflowError) as e:
        raise InvalidInputError(f"{name} is not a rectangular array{' of numbers' if dtype else ''}: {e}") from None


def copy_of(a: np.ndarray, name: str, dtype: npt.DTypeLike, order: Any = "K") -> np.ndarray:
    """A new array of `a`'s elements (inputs are never aliased), or an error
    naming the argument when the copy does not fit in memory (a broadcast
    view can stand for far more elements than it holds); worded as the
    bindings' own refusal of a copy (``elements``), so that one input says
    the same whichever of the two refuses it."""
    try:
        return np.array(a, dtype=dtype, order=order)
    except MemoryError:
        n = math.prod(a.shape)
        raise InvalidInputError(
            f"{name}: a copy of {n} elements needs {n * np.dtype(dtype).itemsize} bytes, more memory than could be had"
        ) from None


def as_real(value: Any, name: str) -> npt.NDArray[np.float64]:
    """A new float64 array from real numbers (int or float; a bool, complex
    or non-numeric input is an error, not silently cast: True is no length,
    as ``radius=True`` is none)."""
    return copy_of(_real(value, name), name, np.float64)


def _real(value: Any, name: str) -> np.ndarray:
    """`value` as an array of real numbers, not copied when it is one."""
    a = as_array(value, name)
    if a.dtype.kind == "b":
        raise InvalidInputError(f"{name} must be numbers, got booleans")
    if a.dtype.kind not in "iuf":
        raise InvalidInputError(f"{name} must be an array of real numbers, got dtype {a.dtype}")
    return a


def unwrap_pose(value: Any) -> Any:
    """A pose object holding its matrix in `.A` (spatialmath's SE2 / SE3) as
    that matrix; anything else as it is."""
    if not isinstance(value, np.ndarray) and hasattr(value, "A"):
        return value.A
    return value


def as_matrix(value: Any, name: str, dim: int, of: str = "manipulator") -> npt.NDArray[np.float64]:
    """A (dim+1, dim+1) float64 array from an array or an object with `.A`;
    rigidity is checked by the core. `of` names what fixes the dimension in
    the error message ("for a 2D manipulator")."""
    # Several poses (a list of matrices, or an SE2/SE3 whose .A holds k > 1) are not one: never take the first.
    shape = shape_of(getattr(value, "A", value))
    if len(shape) == 3 and shape[0] > 1 and shape[1:] == (dim + 1, dim + 1):
        raise InvalidInputError(f"{name} must be one pose, a ({dim + 1}, {dim + 1}) matrix, got {shape[0]} poses")
    g = as_real(unwrap_pose(value), name)
    if g.shape != (dim + 1, dim + 1):
        hint = " (a position alone is no pose: give the homogeneous matrix)" if g.shape == (dim,) else ""
        raise InvalidInputError(f"{name} must have shape ({dim + 1}, {dim + 1}) for a {dim}D {of}, got {g.shape}{hint}")
    return g


def as_matrices(value: Any, name: str, dim: int) -> npt.NDArray[np.float64]:
    """(K, d+1, d+1) float64 from an array or a sequence of matrices (or of
    objects with a ``.A`` matrix), a new C-contiguous array; rigidity is
    checked by the core."""
    return copy_of(matrices_view(value, name, dim), name, np.float64, order="C")


def matrices_view(value: Any, name: str, dim: int) -> np.ndarray:
    """`as_matrices` before its copy: an array of real numbers of shape (K,
    d+1, d+1), the caller's own when it is one (a broadcast view of 10^8
    targets is checked, and counted, without taking their memory)."""
    if not isinstance(value, np.ndarray):
        items = as_sequence(value, name)
        if not items:
            return np.zeros((0, dim + 1, dim + 1))
        value = [getattr(t, "A", t) for t in items]
    try:
        a = _real(value, name)
    except InvalidInputError:
        if isinstance(value, list):  # matrices of several shapes: name the first of another shape
            want = (dim + 1, dim + 1)
            for i, t in enumerate(value):
                shape = shape_of(t)
                if shape != want:
                    got = f"shape {shape}" if shape else "no matrix shape"
                    raise InvalidInputError(
                        f"{name}[{i}] has {got}, expected {want} for a {dim}D manipulator"
                    ) from None
        raise
    if a.ndim != 3 or a.shape[1:] != (dim + 1, dim + 1):
        raise InvalidInputError(
            f"{name} must have shape (K, {dim + 1}, {dim + 1}) for a {dim}D manipulator, got {a.shape}"
        )
    return a


def as_pose(value: Any, name: str, dim: int, of: str) -> npt.NDArray[np.float64]:
    """A pose: None (the identity), a (dim+1, dim+1) homogeneous matrix, or
    an object with such a matrix in `.A`; `of` as for `as_matrix`."""
    if value is None:
        return np.eye(dim + 1)
    return as_matrix(value, name, dim, of)


def as_points(value: Any, name: str, dims: Sequence[int] = (2, 3)) -> npt.NDArray[np.float64]:
    """A (K, d) float64 array of K >= 1 points, d in `dims`."""
    a = as_real(value, name)
    if a.ndim != 2 or a.shape[1] not in dims or a.shape[0] == 0:
        want = " or ".join(f"(K, {d})" for d in dims)
        raise InvalidInputError(f"{name} must be an array of points of shape {want}, got shape {a.shape}")
    return a


def shape_of(value: npt.ArrayLike) -> tuple[int, ...]:
    """np.shape, or () for what has none (ragged or not array-like)."""
    try:
        return tuple(int(k) for k in np.shape(value))
    except (TypeError, ValueError):
        return ()


def as_float_array(value: Any, name: str, ndim: int) -> npt.NDArray[np.float64]:
    a = as_real(value, name)
    if a.ndim != ndim:
        raise InvalidInputError(f"{name} must be a {ndim}-D array, got {a.ndim}-D")
    return a


def as_config(value: Any, name: str, n_modules: int, batch: bool = False) -> npt.NDArray[np.int64]:
    """An int64 array of one configuration index per module: shape (N,), or
    (P, N) for a batch. Index ranges are checked by the core."""
    a = as_array(value, name)
    # kind, not issubdtype: NumPy files timedelta64 under the signed integers.
    if a.dtype.kind not in "iu" and a.size != 0:
        _out_of_range(value, a.shape, name)
        raise InvalidInputError(f"{name} must be an array of integer configuration indices, got dtype {a.dtype}")
    if batch and (a.ndim != 2 or a.shape[1] != n_modules):
        raise InvalidInputError(f"{name} must have shape (P, {n_modules}), one row per configuration, got {a.shape}")
    if not batch and a.shape != (n_modules,):
        raise InvalidInputError(f"{name} must have shape ({n_modules},), one index per module, got {a.shape}")
    if a.size > MAX_CONFIG_INDICES:
        raise InvalidInputError(
            f"{name} holds {a.shape[0]} configurations of {n_modules} modules, {a.size} indices: more than the "
            f"{MAX_CONFIG_INDICES} (2^28) one call takes; pass them in parts"
        )
    try:  # C order, which the bindings read in place (no second copy)
        out = np.empty(a.shape, np.int64)
    except MemoryError:
        raise InvalidInputError(
            f"{name}: a copy of {a.size} elements needs {8 * a.size} bytes, more memory than could be had"
        ) from None
    # Copied and checked a block of rows at a time, in one pass: Python hears
    # Ctrl-C between blocks (whole-array min, max and copy of 2^28 indices
    # took seconds, deaf). An index of 2^63 or more (uint64) copies as negative.
    rows, copied = (a, out) if batch else (a[np.newaxis], out[np.newaxis])
    step = max(1, CONFIG_BLOCK // max(1, n_modules))
    for lo in range(0, len(rows), step):
        block = copied[lo : lo + step]
        block[...] = rows[lo : lo + step]
        if block.size and block.min() < 0:
            flat = int(np.argmax(a < 0)) if a.min() < 0 else int(np.argmax(a > np.iinfo(np.int64).max))
            where = ", ".join(map(str, np.unravel_index(flat, a.shape)))
            raise InvalidInputError(
                f"{name}[{where}] = {a.flat[flat]} is out of range: configuration indices are 0 to a module's count - 1"
            )
    return out


def _out_of_range(value: Any, shape: tuple[int, ...], name: str) -> None:
    """For integers that NumPy could not hold as int64 (a list of Python ints
    beyond 2**63, which it makes floats or objects): raises the error naming
    the first one; returns for anything else."""
    try:
        items = np.asarray(value, dtype=object)
    except (TypeError, ValueError):
        return
    integers = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in items.flat)
    if items.shape != shape or not integers:
        return
    flat = next((k for k, v in enumerate(items.flat) if not 0 <= v < 2**63), None)
    if flat is not None:
        where = ", ".join(map(str, np.unravel_index(flat, shape)))
        raise InvalidInputError(
            f"{name}[{where}] = {items.flat[flat]} is out of range: configuration indices are 0 to a module's count - 1"
        )


def as_occupancy(value: Any) -> npt.NDArray[np.bool_]:
    """A bool array of 2 or 3 axes, not copied: the core checks its size
    before it reads a cell (a copy here of an array too large, e.g. a
    broadcast view, would take seconds before that check) and reads any
    strides."""
    a = as_array(value, "occupancy")
    if a.dtype != np.bool_:
        raise InvalidInputError(f"occupancy must be a bool array, got dtype {a.dtype}")
    if a.ndim not in (2, 3):
        raise InvalidInputError(f"occupancy must be a 2D or 3D array, got {a.ndim}D")
    return a


def read_only(value: Any, owned: bool = False) -> Any:
    """An array as a read-only view that cannot be made writable again
    (``setflags(write=True)`` raises: every array under it is read-only),
    anything else as it is: what a frozen result hands out cannot be
    changed behind its other fields' backs.

    Args:
        value: The array (or anything else, handed back as it is).
        owned: Whether the library made ``value`` and nothing but the
            result will hold it (a core call's fresh array): it is then made
            read-only in place, not copied. Never for a caller's array.

    Returns:
        A view of ``value`` when every array under it is read-only (after
        ``owned`` made it so), else a view of a read-only copy: a caller's
        array is never altered, nor its flags, and later changes to it do
        not reach the result.
    """
    if not isinstance(value, np.ndarray):
        return value
    if owned:
        value.flags.writeable = False
    view = value.view()
    view.flags.writeable = False
    if _reopenable(view):
        copy = np.array(value)
        copy.flags.writeable = False
        view = copy.view()
        view.flags.writeable = False
    return view


def held(value: Any, name: str, kind: str, ndim: int) -> np.ndarray:
    """A frozen result's array field: `value` (an array or a nested list) as
    a read-only array of `ndim` axes, of integers (`kind` "i": any integer
    dtype, kept) or of real numbers ("f": as float64), that nothing the
    caller holds can change (`read_only`; anything but the caller's array
    itself is copied). Ragged, non-numeric, booleans or other axes: an
    InvalidInputError naming `name`."""
    a = as_array(value, name)
    empty_list = a.size == 0 and not isinstance(value, np.ndarray)  # [] is float64: no dtype was given
    if a.ndim != ndim or (a.dtype.kind not in ("iu" if kind == "i" else "iuf") and not empty_list):
        what = "integers" if kind == "i" else "real numbers"
        raise InvalidInputError(f"{name} must be a {ndim}-D array of {what}, got shape {a.shape} of {a.dtype}")
    want = np.dtype(np.float64) if kind == "f" else a.dtype if a.dtype.kind in "iu" else np.dtype(np.int64)
    if a is value and a.dtype == want:
        kept: np.ndarray = read_only(a)
        return kept
    owned: np.ndarray = read_only(copy_of(a, name, want), owned=True)
    return owned


def _reopenable(view: np.ndarray) -> bool:
    """Whether a view's writes could be enabled again (some array or buffer
    under it is writable): tried on a view of its own, so ``view`` keeps
    its flags."""
    probe = view.view()
    try:
        probe.flags.writeable = True
    except ValueError:
        return False
    return True


def as_sequence(value: Any, name: str) -> list[Any]:
    """A list of the items of an iterable argument."""
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(f"{name} must be a sequence, got {shown(value)}")
    try:
        return list(value)
    except TypeError:
        raise InvalidInputError(f"{name} must be a sequence, got {type(value).__name__}") from None
