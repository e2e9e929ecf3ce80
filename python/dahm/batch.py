"""Many problems at once (docs/algorithm.md §14): `solve_batch` solves K
targets on the core's worker threads, or over any
`concurrent.futures.Executor` (a Dask cluster included), and returns a
`Batch` of arrays."""

from __future__ import annotations

import concurrent.futures
import operator
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import fields
from typing import TYPE_CHECKING, Any, NamedTuple, cast, overload

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from .api import solve_checked
from .errors import DahmError, DahmWarning, InvalidInputError
from .model import Manipulator, as_manipulator
from .obstacles import core_view
from .options import METHODS, NAMES, Options, ignored, named_in
from .plan import fingerprint
from .solution import Solution, _same, _TraceColumns

if TYPE_CHECKING:
    from .grid import ObstacleGrid
    from .obstacles import Obstacles

# Targets per core call on this machine: the core's threads share one pool
# of work per call, so a chunk ends on one straggler at most; the bound keeps
# one chunk's answers in flight small (progress and Ctrl-C are handled
# inside a call, about every 50 ms).
MAX_CHUNK = 65536
# Without chunk_size, an executor gets about this many chunks (bounded below).
EXECUTOR_CHUNKS = 64
MAX_EXECUTOR_CHUNK = 5000


class _Column(NamedTuple):
    """How a batch keeps one field of `dahm.Solution`."""

    #: The Batch attribute and the getter of the core's `BatchColumns`.
    name: str
    #: The dtype of its cells; None: a list with one Python value per problem.
    dtype: type | None = None
    #: The shape of one cell: "" a scalar, "N" one per module, "frame" (d+1, d+1).
    cell: str = ""
    #: Whether the Batch attribute is public (else it is ``_`` + name).
    public: bool = True

    @property
    def attribute(self) -> str:
        """The attribute of `Batch` that holds the column."""
        return self.name if self.public else "_" + self.name


# Every field of `dahm.Solution`, and how a batch keeps it: a column per field
# (docs/algorithm.md §14) but `end_frame` (the forward kinematics of `config`),
# `method` (the batch's) and `switches_from_start` (a batch has no start).
# `Batch.__getitem__`, the GA's chunks, the allocation of the batch's arrays
# and its pickles all read this one table; the check below keeps it and the
# fields of `Solution` one list.
COLUMNS: dict[str, _Column] = {
    "config": _Column("configs", np.int64, "N"),
    "error": _Column("errors", np.float64),
    "collision_free": _Column("collision_free", np.bool_),
    "status": _Column("status_codes", np.uint8),
    "loops": _Column("loops", np.int64),
    "online_seconds": _Column("online_seconds", np.float64),
    "trace": _Column("traces", public=False),
    "position_error": _Column("position_errors", np.float64),
    "angle_error": _Column("angle_errors", np.float64),
    "reached": _Column("reached", np.bool_),
    "evaluations": _Column("evaluations", np.uint64),
    "target": _Column("targets", np.float64, "frame"),
    "warnings": _Column("warnings"),
    "self_collision_free": _Column("self_collision_free", np.bool_),
}
_NOT_KEPT = ("end_frame", "method", "switches_from_start")
if sorted([*COLUMNS, *_NOT_KEPT]) != sorted(f.name for f in fields(Solution)):
    raise ImportError("dahm.batch.COLUMNS must name every field of dahm.Solution")
# Column cells held coded: a status by its index in _core.STATUSES, a trace as
# its four arrays (a list made on first read), warnings as a list.
_DECODE: dict[str, Any] = {"status": _core.STATUSES.__getitem__, "trace": _TraceColumns, "warnings": tuple}
# And how the GA's chunks put a Solution's value in its cell (the inverse of _DECODE), given N.
_ENCODE: dict[str, Callable[[Any, int], Any]] = {
    "status": lambda status, n: _core.STATUSES.index(status),
    "trace": lambda steps, n: _TraceColumns.of(steps, n).columns(),
    "warnings": lambda sentences, n: list(sentences),
}
# What `Batch.__getitem__` reads: (field, Batch attribute, decoder or None) per column.
_READ = tuple((field, c.attribute, _DECODE.get(field)) for field, c in COLUMNS.items())


class Batch:
    """The answers of `solve_batch`, in target order, as arrays.

    ``batch[i]`` is the `dahm.Solution` that ``dahm.solve(m, targets[i],
    obstacles, seed=seeds[i], **options)`` returns, equal to it by
    ``Solution.__eq__`` (which leaves out ``online_seconds``, a time): its end
    frame is the forward kinematics of its configuration, and its trace is
    there only if the batch was run with ``trace=True``. ``len(batch)`` is K;
    iterating gives the solutions in order, and a slice ``batch[i:j]`` the
    list of those solutions (a list, not a batch: the wall time is the whole
    batch's). A batch pickles. Its arrays are read-only, as are those of the
    solutions it hands out.

    Two batches are equal when their answers are, as ``Solution.__eq__``
    compares them: the same method, the same chain (by
    `dahm.plan.fingerprint`, which decides the end frames) and every column
    equal (NaN equal to NaN), leaving out the times (``online_seconds`` and
    ``wall_seconds``).

    Attributes:
        method: The method that solved the problems.
        configs: (K, N) int64, the configurations.
        targets: (K, d+1, d+1) float64, the targets steered to (each given
            target, or its projection onto the nearest rigid transform when it
            was only near-rigid).
        errors: (K,) float64, D of each end frame to its target (normalised).
        position_errors: (K,) float64, in length units.
        angle_errors: (K,) float64, in radians.
        collision_free: (K,) bool.
        self_collision_free: (K,) bool, whether no two modules of each answer meet.
        reached: (K,) bool, or None without a ``tol``.
        status_codes: (K,) uint8, indices into ``dahm._core.STATUSES``
            (`statuses` has the names).
        loops: (K,) int64, passes of the loop of each solve.
        evaluations: (K,) uint64, candidates each solve evaluated.
        online_seconds: (K,) float64, each problem's own solve time.
        warnings: One list of sentences per problem, its `Solution.warnings`.
        wall_seconds: The whole batch's wall time, in seconds.
    """

    __slots__ = ("_m", "method", "wall_seconds", *(c.attribute for c in COLUMNS.values()))

    _m: Manipulator
    method: str
    configs: npt.NDArray[np.int64]
    targets: npt.NDArray[np.float64]
    errors: npt.NDArray[np.float64]
    position_errors: npt.NDArray[np.float64]
    angle_errors: npt.NDArray[np.float64]
    collision_free: npt.NDArray[np.bool_]
    self_collision_free: npt.NDArray[np.bool_]
    reached: npt.NDArray[np.bool_] | None
    status_codes: npt.NDArray[np.uint8]
    loops: npt.NDArray[np.int64]
    evaluations: npt.NDArray[np.uint64]
    online_seconds: npt.NDArray[np.float64]
    warnings: list[list[str]]
    wall_seconds: float
    _traces: list[tuple[npt.NDArray[Any], ...]] | None

    def __init__(self, m: Manipulator, method: str, columns: dict[str, Any], wall_seconds: float) -> None:
        """Holds the columns of a batch. `solve_batch` makes batches; one
        built here has every column checked against `COLUMNS` (a name, a
        dtype and a shape per column) and its arrays copied, as a result
        never holds a caller's array.

        Args:
            m: The manipulator (for the end frames of `__getitem__`).
            method: The method that solved the problems (one of `dahm.METHODS`).
            columns: Every column of `COLUMNS`, by name: K rows each.
            wall_seconds: The batch's wall time, >= 0.

        Raises:
            InvalidInputError: naming the argument or the column that is wrong.
        """
        self._hold(m, method, columns, wall_seconds, owned=False)

    def _hold(self, m: Any, method: Any, columns: Any, wall_seconds: Any, owned: bool) -> None:
        """Checks and keeps the fields; ``owned``: the columns were made for
        this batch alone (made read-only in place, not copied)."""
        self._m = as_manipulator(m)
        self.method = cv.as_name(method, "method")
        if self.method not in METHODS:
            raise InvalidInputError(f"unknown method {cv.shown(method)}: expected one of {', '.join(METHODS)}")
        if not isinstance(columns, dict):
            raise InvalidInputError(
                f"columns must be a dict of the columns of dahm.batch.COLUMNS, got {type(columns).__name__}"
            )
        missing = [c.name for c in COLUMNS.values() if c.name not in columns]
        if missing:
            more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
            raise InvalidInputError(
                f"columns lacks {missing[0]!r}{more} of the {len(COLUMNS)} columns of dahm.batch.COLUMNS; "
                "a batch is made by dahm.solve_batch"
            )
        errors = cv.as_array(columns["errors"], "columns['errors']")
        if errors.ndim != 1:  # it gives K
            raise InvalidInputError(f"columns['errors'] must be a 1-D array, got {cv.shown(columns['errors'])}")
        k = len(errors)
        for c in COLUMNS.values():
            # Read-only views: a changed row would disagree with the answer's other columns.
            setattr(self, c.attribute, cv.read_only(_column(c, columns[c.name], k, self._m), owned))
        self.wall_seconds = cv.as_float(wall_seconds, "wall_seconds", 0.0)

    def _columns(self) -> dict[str, Any]:
        """Every column by name."""
        return {c.name: getattr(self, c.attribute) for c in COLUMNS.values()}

    @property
    def statuses(self) -> npt.NDArray[np.str_]:
        """Each answer's status ("ok", "no-escape", ...), built on each
        access from ``status_codes``."""
        return cast("npt.NDArray[np.str_]", np.array(_core.STATUSES)[self.status_codes])

    @property
    def has_trace(self) -> bool:
        """Whether the answers keep their traces (``trace=True``)."""
        return self._traces is not None

    def __len__(self) -> int:
        return len(self.errors)

    @overload
    def __getitem__(self, i: int) -> Solution: ...

    @overload
    def __getitem__(self, i: slice) -> list[Solution]: ...

    def __getitem__(self, i: int | slice) -> Solution | list[Solution]:
        """The `dahm.Solution` of problem ``i``, or the list of those of a slice.

        Args:
            i: An int (negative counts from the end), or a slice.

        Returns:
            The solution, every field read from the columns; for a slice, the
            list of its solutions in the slice's order.

        Raises:
            IndexError: out of range.
            TypeError: for a non-integer index (a bool included).
        """
        k = len(self)
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(k))]
        try:
            if isinstance(i, bool):  # b[True] is no answer 1, as True is no count elsewhere
                raise TypeError
            i = operator.index(i)
        except TypeError:
            raise TypeError(f"batch indices must be integers or slices, got {type(i).__name__}") from None
        if not -k <= i < k:
            raise IndexError(f"batch index {i} out of range for {k} answers")
        i %= k
        values: dict[str, Any] = {"method": self.method}
        for field, attribute, decode in _READ:
            column = getattr(self, attribute)
            if column is None:
                continue  # not kept: the field's default (no trace, no tolerance, no warnings)
            cell = column[i]  # a row of a read-only column is read-only: no copy needed
            if isinstance(cell, np.generic):
                cell = cell.item()
            values[field] = cell if decode is None else decode(cell)
        values["end_frame"] = self._m._core.forward(values["config"])  # an int64 row of the core's
        return Solution(**values)

    def __iter__(self) -> Iterator[Solution]:
        return (self[i] for i in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Batch):
            return NotImplemented
        if self.method != other.method or len(self) != len(other) or fingerprint(self._m) != fingerprint(other._m):
            return False
        return all(
            _same_cells(getattr(self, c.attribute), getattr(other, c.attribute))
            for name, c in COLUMNS.items()
            if name != "online_seconds"
        )

    __hash__ = None  # type: ignore[assignment]  # equal batches are not the same object

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickles as its manipulator, method, columns and wall time."""
        return _own_batch, (self._m, self.method, self._columns(), self.wall_seconds)

    def __repr__(self) -> str:
        ok = int(self.collision_free.sum())
        return (
            f"Batch(method={self.method!r}, n={len(self)}, collision_free={ok}, wall_seconds={self.wall_seconds:.3g})"
        )


def _own_batch(m: Manipulator, method: str, columns: dict[str, Any], wall_seconds: float) -> Batch:
    """A batch of columns made for it alone (`solve_batch`'s, a pickle's):
    checked as `Batch` checks them, made read-only in place, not copied."""
    b = Batch.__new__(Batch)
    b._hold(m, method, columns, wall_seconds, owned=True)
    return b


def _same_cells(a: Any, b: Any) -> bool:
    """Column equality: lists and tuples item by item, the rest (arrays
    included) as `Solution` compares its fields."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(map(_same_cells, a, b))
    return _same(a, b)


#: The columns a batch may hold as None: not kept (no tolerance, no trace).
_OPTIONAL = ("reached", "traces")


def _shape(c: _Column, k: int, m: Manipulator) -> tuple[int, ...]:
    """The shape of array column ``c`` of ``k`` problems of ``m``."""
    return (k, *{"": (), "N": (m.n_modules,), "frame": (m.dim + 1, m.dim + 1)}[c.cell])


def _column(c: _Column, value: Any, k: int, m: Manipulator) -> Any:
    """Column ``c`` of a batch of ``k`` problems, checked: an array of its
    dtype and shape, or a list of k values; or None where it may be."""
    name = f"columns[{c.name!r}]"
    if value is None:
        if c.name not in _OPTIONAL:
            raise InvalidInputError(f"{name} is None; only {' and '.join(_OPTIONAL)} may be (not kept)")
        return None
    if c.dtype is None:
        if not isinstance(value, list) or len(value) != k:
            got = f"{len(value)} items" if isinstance(value, list) else type(value).__name__
            raise InvalidInputError(f"{name} must be a list of {k} items, one per problem, got {got}")
        return list(value)  # the batch's own list, as its arrays are its own
    shape = _shape(c, k, m)
    a = cv.as_array(value, name)
    if a.dtype != np.dtype(c.dtype) or a.shape != shape:
        raise InvalidInputError(
            f"{name} must be {np.dtype(c.dtype)} of shape {shape}, got {a.dtype} of shape {a.shape}"
        )
    return a


def solve_batch(
    m: Manipulator,
    targets: Any,
    obstacles: ObstacleGrid | Obstacles | None = None,
    *,
    seeds: npt.ArrayLike | None = None,
    threads: int | None = None,
    executor: concurrent.futures.Executor | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
    **options: Any,
) -> Batch:
    """Solves K problems: target ``targets[i]`` with the seed ``seeds[i]`` and
    the same options.

    Answer i is the one of ``dahm.solve(m, targets[i], obstacles,
    seed=seeds[i], **options)`` on any thread count, chunking or executor.
    Runs in the core with the GIL released, one chunk per call, the threads
    taking problems one by one from the whole chunk; Ctrl-C stops the
    problems in flight and raises KeyboardInterrupt within about 50 ms.
    Method "ga" runs in Python, one target after another: it is not parallel
    unless an executor is given. Every argument is checked before any
    problem is solved.

    Args:
        m: The manipulator.
        targets: (K, d+1, d+1) rigid frames, or a sequence of them (or of
            objects with a ``.A`` matrix).
        obstacles: As for `dahm.solve` (passed on unchanged).
        seeds: K integers in [0, 2**64) (default ``range(K)``).
        threads: Worker threads of the core (default: one per core; on an
            executor, per worker).
        executor: A `concurrent.futures.Executor` (e.g.
            ``distributed.Client(...).get_executor()``) to map chunks of
            targets over; each chunk is solved by the core's threads where the
            executor runs it, and the answers come back in order.
        chunk_size: Targets per chunk (default: up to 65 536 per core call
            locally, ~64 chunks on an executor).
        progress: Show a tqdm bar (needs tqdm) once the batch takes more than
            half a second.
        **options: Every option of `dahm.solve` (`dahm.Options`) but ``seed``;
            ``trace`` defaults to False here.

    Returns:
        The answers.

    Raises:
        InvalidInputError: naming the bad argument (a bad target as
            ``targets[i]``), before any problem is solved.
        TypeError: for a keyword that is not an option, or ``seed``.
        KeyboardInterrupt: on Ctrl-C.
    """
    m = as_manipulator(m)
    unknown = sorted(set(options) - set(NAMES))
    if unknown:
        raise TypeError(f"solve_batch() got an unexpected keyword argument {cv.shown(unknown[0])}")
    if "seed" in options:
        raise TypeError("solve_batch() takes seeds= (one per target), not seed=")
    options.setdefault("trace", False)
    opts = Options(**options)
    for message in ignored(opts):  # threads here are the batch's, which every method uses
        warnings.warn(message, DahmWarning, stacklevel=2)
    given = cv.matrices_view(targets, "targets", m.dim)
    k = len(given)
    # The answers' columns first: a batch too large for the memory the
    # process may have is refused before the targets are copied and checked.
    out = _Answers(k, m, opts)
    frames = cv.copy_of(given, "targets", np.float64, order="C")
    _core.check_targets(m._core, frames)
    seeds = _as_seeds(seeds, k)
    threads = cv.as_threads(threads)
    if chunk_size is not None:
        chunk_size = cv.as_int(chunk_size, "chunk_size", 1)
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        # A Dask client is not one; its executor is (the README's spelling).
        raise InvalidInputError(
            f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}"
            + (" (use client.get_executor())" if hasattr(executor, "get_executor") else "")
        )
    if not isinstance(progress, bool):
        raise InvalidInputError(f"progress must be True or False, got {cv.shown(progress)}")
    bar = _bar(k) if progress else None
    _check_obstacles(m, frames, obstacles, opts)

    start = time.perf_counter()
    job = _Job(m, frames, obstacles, opts, seeds, threads, chunk_size)
    try:
        if executor is None:
            _run_local(job, out, bar)
        else:
            _run_executor(executor, job, out, bar)
    finally:
        if bar is not None:
            bar.close()
    return _own_batch(m, opts.method, out.columns, time.perf_counter() - start)


def solve_chunk(
    m: Manipulator,
    targets: npt.NDArray[np.float64],
    obstacles: Any,
    opts: Options,
    seeds: npt.NDArray[np.uint64],
    threads: int,
    first: int,
    progress: Any = None,
) -> dict[str, Any]:
    """One chunk where it runs (in this process or on an executor's worker).

    Args:
        m: The manipulator.
        targets: The chunk's targets, ``first … first + len(targets) - 1`` of the batch.
        obstacles: As given to `solve_batch`.
        opts: The checked options.
        seeds: One per target.
        threads: The core's worker threads (0: one per core).
        first: The index of ``targets[0]`` in the batch (for error messages).
        progress: If given, called with the number of the chunk's problems
            solved so far.

    Returns:
        Every column of `COLUMNS` by name (None where not kept).
    """
    if opts.method == "ga":
        return _ga_chunk(m, targets, obstacles, opts, seeds, progress)
    view = core_view(obstacles, opts.collision, m)
    columns = _core.solve_batch(m._core, targets, view, opts.core(), seeds, threads, first, progress)
    out = {c.name: getattr(columns, c.name) for c in COLUMNS.values()}
    out["warnings"] = [ws and [named_in(w) for w in ws] for ws in out["warnings"]]  # the options named here
    return out


def _as_seeds(seeds: npt.ArrayLike | None, k: int) -> npt.NDArray[np.uint64]:
    """K seeds in [0, 2**64) as uint64 (default 0 … K-1)."""
    if seeds is None:
        try:
            return np.arange(k, dtype=np.uint64)
        except MemoryError:
            raise InvalidInputError(
                f"seeds: the default range({k}) needs {k * 8 / 2**30:.3g} GiB, more memory than could be had: "
                "solve fewer targets at once"
            ) from None
    if not isinstance(seeds, np.ndarray):
        # A sequence is read item by item: NumPy would turn a list mixing large and small ints into floats.
        items = cv.as_sequence(seeds, "seeds")
        if len(items) != k:
            raise InvalidInputError(f"seeds must give one seed per target: {k} seeds, got {len(items)}")
        return np.array([cv.as_int(s, f"seeds[{i}]", 0, 2**64) for i, s in enumerate(items)], dtype=np.uint64)
    a = cv.as_array(seeds, "seeds")
    if a.shape != (k,):
        raise InvalidInputError(f"seeds must give one seed per target: shape ({k},), got {a.shape}")
    if a.dtype.kind == "u":
        return a.astype(np.uint64)
    if a.dtype.kind == "i":
        if k and a.min() < 0:
            i = int(np.argmax(a < 0))
            raise InvalidInputError(f"seeds[{i}] must be a non-negative integer below 2**64, got {a[i]}")
        return a.astype(np.uint64)
    if a.dtype == object or k == 0:  # Python ints beyond int64, or an empty list
        return np.array([cv.as_int(s, f"seeds[{i}]", 0, 2**64) for i, s in enumerate(a)], dtype=np.uint64)
    raise InvalidInputError(f"seeds must be integers, got dtype {a.dtype}")


def _check_obstacles(m: Manipulator, frames: npt.NDArray[np.float64], obstacles: Any, opts: Options) -> None:
    """The obstacles' type and dimension and the options' values, checked
    by the core on zero problems, so that nothing fails after work began."""
    view = core_view(obstacles, opts.collision, m)
    if opts.method == "ga":
        if len(frames):
            m._core.evaluate(frames[0], view, np.zeros((0, m.n_modules), dtype=np.int64), opts.L, opts.avoids_itself)
        return
    empty = np.zeros((0, m.dim + 1, m.dim + 1))
    _core.solve_batch(m._core, empty, view, opts.core(), np.zeros(0, dtype=np.uint64), 1, 0)


def _ga_chunk(
    m: Manipulator,
    targets: npt.NDArray[np.float64],
    obstacles: Any,
    opts: Options,
    seeds: npt.NDArray[np.uint64],
    progress: Any = None,
) -> dict[str, Any]:
    """Method "ga" (python/dahm/ga.py), one target after another."""
    out = _Answers(len(targets), m, opts)
    for i, (target, seed) in enumerate(zip(targets, seeds)):
        out.set(i, solve_checked(m, target, obstacles, opts.replace(seed=int(seed))))
        if progress is not None:
            progress(i + 1)
    return out.columns


class _Answers:
    """A batch's columns (`COLUMNS`), allocated once and filled chunk by
    chunk (or solution by solution, for the GA)."""

    def __init__(self, k: int, m: Manipulator, opts: Options) -> None:
        kept = {"reached": opts.tol is not None, "trace": opts.trace}
        self.columns: dict[str, Any] = {}
        for field, c in COLUMNS.items():
            column: Any
            if not kept.get(field, True):
                column = None
            elif c.dtype is None:
                column = [None] * k
            else:
                column = _zeros(_shape(c, k, m), np.dtype(c.dtype), c.name)
            self.columns[c.name] = column
        self.n_modules = m.n_modules

    def set(self, i: int, s: Solution) -> None:
        """Puts solution ``s`` in row ``i``: each field coded as its column holds it."""
        for field, c in COLUMNS.items():
            column = self.columns[c.name]
            if column is None:
                continue
            value = getattr(s, field)
            column[i] = _ENCODE[field](value, self.n_modules) if field in _ENCODE else value

    def put(self, first: int, chunk: dict[str, Any]) -> None:
        """Copies a chunk's columns into rows ``first …``; a column the chunk
        does not report (None) is not kept."""
        n = len(chunk[COLUMNS["error"].name])
        for name, column in self.columns.items():
            if chunk[name] is None:
                self.columns[name] = None
            elif column is not None:
                column[first : first + n] = chunk[name]


class _Job(NamedTuple):
    """What `solve_batch` checked, shared by its local and executor runners."""

    m: Manipulator
    frames: npt.NDArray[np.float64]
    obstacles: Any
    opts: Options
    seeds: npt.NDArray[np.uint64]
    threads: int
    chunk_size: int | None

    def chunk(
        self, first: int, last: int
    ) -> tuple[Manipulator, npt.NDArray[np.float64], Any, Options, npt.NDArray[np.uint64], int, int]:
        """The arguments of `solve_chunk` for targets ``first … last - 1``."""
        return (self.m, self.frames[first:last], self.obstacles, self.opts, self.seeds[first:last], self.threads, first)


def _run_local(job: _Job, out: _Answers, bar: Any) -> None:
    """Chunks in turn on this machine, each one core call with the GIL
    released; the core hands back progress and looks for Ctrl-C meanwhile."""
    k = len(job.frames)
    size = job.chunk_size or MAX_CHUNK
    for first in range(0, k, size):
        last = min(k, first + size)
        progress = None if bar is None else _Progress(bar, first)
        out.put(first, solve_chunk(*job.chunk(first, last), progress))
        if progress is not None:
            progress(last - first)


class _Progress:
    """A chunk's progress callback: moves the bar to ``first + done``."""

    def __init__(self, bar: Any, first: int) -> None:
        self.bar, self.first = bar, first

    def __call__(self, done: int) -> None:
        if self.first + done > self.bar.n:
            self.bar.update(self.first + done - self.bar.n)


def executor_chunk_size(k: int) -> int:
    """The default chunk size on an executor.

    Args:
        k: The number of targets.

    Returns:
        About K / EXECUTOR_CHUNKS (enough chunks to balance the workers), at
        least 1 and at most MAX_EXECUTOR_CHUNK.
    """
    return min(MAX_EXECUTOR_CHUNK, max(1, -(-k // EXECUTOR_CHUNKS)))


def _run_executor(executor: concurrent.futures.Executor, job: _Job, out: _Answers, bar: Any) -> None:
    """Every chunk submitted at once; answers placed by their first index
    as they come back. On any error or interrupt the pending chunks are
    cancelled."""
    k = len(job.frames)
    size = job.chunk_size or executor_chunk_size(k)
    futures: dict[concurrent.futures.Future[dict[str, Any]], int] = {}
    try:
        for first in range(0, k, size):
            last = min(k, first + size)
            f = executor.submit(solve_chunk, *job.chunk(first, last))
            futures[f] = first
        for f in concurrent.futures.as_completed(futures):
            first = futures[f]
            chunk = _checked_chunk(f.result(), executor, first, min(k, first + size))
            out.put(first, chunk)
            if bar is not None:
                bar.update(len(chunk[COLUMNS["error"].name]))
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def _checked_chunk(chunk: Any, executor: concurrent.futures.Executor, first: int, last: int) -> dict[str, Any]:
    """What an executor's future gave for targets ``first … last - 1``,
    checked to be what `solve_chunk` returns for them (an executor that
    does not hand back its function's result is named, not NumPy's error)."""
    name = type(executor).__name__
    targets = f"targets {first} … {last - 1}" if last - first > 1 else f"target {first}"
    if not isinstance(chunk, dict) or any(c.name not in chunk for c in COLUMNS.values()):
        raise DahmError(
            f"executor {name} gave {'None' if chunk is None else type(chunk).__name__} for {targets}, not the "
            "columns solve_chunk returns: its futures must give the submitted function's result"
        )
    n = len(chunk[COLUMNS["error"].name])
    if n != last - first:
        raise DahmError(f"executor {name} gave {n} answers for the {last - first} {targets}")
    return chunk


def _bar(total: int) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:
        raise DahmError("progress=True needs tqdm: pip install tqdm") from None
    return tqdm(total=total, unit="problem", delay=0.5, file=sys.stderr, dynamic_ncols=True, leave=True)


def _zeros(shape: tuple[int, ...], dtype: np.dtype[Any], name: str) -> npt.NDArray[Any]:
    """A zeroed answer column, or an error saying how much memory a batch
    too large for this machine would need (instead of NumPy's MemoryError)."""
    try:
        return np.zeros(shape, dtype=dtype)
    except MemoryError:
        size = np.prod(shape, dtype=np.float64) * dtype.itemsize / 2**30
        raise InvalidInputError(
            f"targets: the batch's {name} column, shape {shape}, needs {size:.3g} GiB, more memory than could be "
            "had: solve fewer targets at once"
        ) from None
