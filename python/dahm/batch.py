"""Many problems at once (docs/algorithm.md §14): `solve_batch` solves K
targets on the core's worker threads, or over any
`concurrent.futures.Executor` (a Dask cluster included), and returns a
`Batch` of arrays."""

from __future__ import annotations

import concurrent.futures
import inspect
import operator
import sys
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core, api
from .errors import DahmError
from .solution import Solution, TraceStep

if TYPE_CHECKING:
    from .model import Manipulator
    from .obstacles import ObstacleGrid
    from .shapes import Obstacles

# Targets per core call on this machine: the core's threads share one pool
# of work per call, so a chunk ends on one straggler at most; the bound keeps
# one chunk's answers in flight small (progress and Ctrl-C are handled
# inside a call, about every 50 ms).
MAX_CHUNK = 65536
# Without chunk_size, an executor gets about this many chunks (bounded below).
EXECUTOR_CHUNKS = 64
MAX_EXECUTOR_CHUNK = 5000

# The options solve_batch passes on to `dahm.solve`'s checks.
OPTION_NAMES = tuple(inspect.signature(api.options).parameters)
_FLOAT_COLUMNS = ("errors", "position_errors", "angle_errors", "online_seconds")


class Batch:
    """The answers of `solve_batch`, in target order, as arrays.

    Arrays (length K unless said): ``configs`` (K, N) int64, ``errors``,
    ``position_errors``, ``angle_errors``, ``online_seconds`` (each
    problem's own solve time) float64, ``collision_free`` bool, ``reached``
    bool (None without a ``tol``), ``statuses`` str, ``status_codes`` uint8
    (indices into ``dahm._core.STATUSES``), ``loops`` int64,
    ``evaluations`` uint64. ``wall_seconds`` is the whole batch's wall time.

    ``batch[i]`` is the `dahm.Solution` that ``dahm.solve(m, targets[i],
    obstacles, seed=seeds[i], **options)`` returns (its ``online_seconds``
    aside, a time): its end frame is recomputed from the configuration, and
    its trace is there only if the batch was run with ``trace=True``.
    """

    __slots__ = (
        "_m",
        "method",
        "configs",
        "errors",
        "position_errors",
        "angle_errors",
        "collision_free",
        "reached",
        "status_codes",
        "loops",
        "evaluations",
        "online_seconds",
        "wall_seconds",
        "_traces",
    )

    _m: Manipulator
    method: str
    configs: npt.NDArray[np.int64]
    errors: npt.NDArray[np.float64]
    position_errors: npt.NDArray[np.float64]
    angle_errors: npt.NDArray[np.float64]
    collision_free: npt.NDArray[np.bool_]
    reached: npt.NDArray[np.bool_] | None
    status_codes: npt.NDArray[np.uint8]
    loops: npt.NDArray[np.int64]
    evaluations: npt.NDArray[np.uint64]
    online_seconds: npt.NDArray[np.float64]
    wall_seconds: float
    _traces: list[list[_core.TraceRow]] | None

    def __init__(self, m: Manipulator, method: str, columns: dict[str, Any], wall_seconds: float) -> None:
        self._m = m
        self.method = method
        for name in ("configs", *_FLOAT_COLUMNS, "collision_free", "reached", "loops", "evaluations"):
            setattr(self, name, columns[name])
        self.status_codes = columns["statuses"]
        self._traces = columns["traces"]
        self.wall_seconds = wall_seconds

    @property
    def statuses(self) -> npt.NDArray[np.str_]:
        """Each answer's status ("ok", "no-escape", "loop-limit"), built on
        each access from ``status_codes``."""
        return cast("npt.NDArray[np.str_]", np.array(_core.STATUSES)[self.status_codes])

    @property
    def has_trace(self) -> bool:
        """Whether the answers keep their traces (``trace=True``)."""
        return self._traces is not None

    def __len__(self) -> int:
        return len(self.errors)

    def __getitem__(self, i: int) -> Solution:
        """The `dahm.Solution` of problem ``i`` (an int; negative counts from the end).

        Raises IndexError out of range, TypeError for a non-integer index.
        """
        k = len(self)
        try:
            i = operator.index(i)
        except TypeError:
            raise TypeError(f"batch indices must be integers, got {type(i).__name__}") from None
        if not -k <= i < k:
            raise IndexError(f"batch index {i} out of range for {k} answers")
        i %= k
        config = self.configs[i].copy()
        return Solution(
            config=config,
            end_frame=self._m.forward(config),
            error=float(self.errors[i]),
            collision_free=bool(self.collision_free[i]),
            status=_core.STATUSES[self.status_codes[i]],
            loops=int(self.loops[i]),
            online_seconds=float(self.online_seconds[i]),
            trace=[TraceStep(*row) for row in self._traces[i]] if self._traces is not None else [],
            method=self.method,
            position_error=float(self.position_errors[i]),
            angle_error=float(self.angle_errors[i]),
            reached=None if self.reached is None else bool(self.reached[i]),
            evaluations=int(self.evaluations[i]),
        )

    def __iter__(self) -> Iterator[Solution]:
        return (self[i] for i in range(len(self)))

    def __repr__(self) -> str:
        ok = int(self.collision_free.sum())
        return (
            f"Batch(method={self.method!r}, n={len(self)}, collision_free={ok}, wall_seconds={self.wall_seconds:.3g})"
        )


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
    the same ``options``. Answer i is the one of ``dahm.solve(m, targets[i],
    obstacles, seed=seeds[i], **options)`` on any thread count, chunking or
    executor.

    m: a `dahm.Manipulator`. targets: (K, d+1, d+1) rigid frames, or a
    sequence of them (or of objects with a ``.A`` matrix). obstacles: as
    for `dahm.solve` (passed on unchanged). seeds: K integers in [0, 2**64)
    (default ``range(K)``). threads: worker threads of the core (default:
    one per core; on an executor, per worker). executor: a
    `concurrent.futures.Executor` (e.g. ``distributed.Client(...)
    .get_executor()``) to map chunks of targets over; each chunk is solved
    by the core's threads where the executor runs it, and the answers come
    back in order. chunk_size: targets per chunk (default: up to 65 536
    per core call locally, ~64 chunks on an executor). progress: show a
    tqdm bar (needs tqdm) once the batch takes more than half a second.
    options: every option of `dahm.solve` except ``seed``; ``trace``
    defaults to False here.

    Runs in the core with the GIL released, one chunk per call, the
    threads taking problems one by one from the whole chunk; Ctrl-C stops
    the problems in flight and raises KeyboardInterrupt within about
    50 ms. Method "ga" runs in Python, one target after another: it is not
    parallel unless an executor is given.

    Returns a `Batch`. Raises DahmError naming the bad argument (a bad
    target as ``targets[i]``) before any problem is solved.
    """
    m = api._manipulator(m)
    unknown = sorted(set(options) - set(OPTION_NAMES) - {"seed"})
    if unknown:
        raise DahmError(f"unknown option {unknown[0]!r}: solve_batch takes {', '.join(OPTION_NAMES)}")
    if "seed" in options:
        raise DahmError("solve_batch takes seeds= (one per target), not seed=")
    options.setdefault("trace", False)
    opts = api.options(**options)
    frames = _as_targets(targets, m.dim)
    k = len(frames)
    _core.check_targets(m._core, frames)
    seeds = _as_seeds(seeds, k)
    threads = 0 if threads is None else cv.as_int(threads, "threads", 1)
    if chunk_size is not None:
        chunk_size = cv.as_int(chunk_size, "chunk_size", 1)
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise DahmError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    if not isinstance(progress, bool):
        raise DahmError(f"progress must be True or False, got {progress!r}")
    bar = _bar(k) if progress else None
    _check_obstacles(m, frames, obstacles, opts)

    start = time.perf_counter()
    out = _Columns(k, m.n_modules, opts)
    job = _Job(m, frames, obstacles, opts, seeds, threads, chunk_size)
    try:
        if executor is None:
            _run_local(job, out, bar)
        else:
            _run_executor(executor, job, out, bar)
    finally:
        if bar is not None:
            bar.close()
    return Batch(m, opts["method"], out.columns, time.perf_counter() - start)


def solve_chunk(
    m: Manipulator,
    targets: npt.NDArray[np.float64],
    obstacles: Any,
    opts: dict[str, Any],
    seeds: npt.NDArray[np.uint64],
    threads: int,
    first: int,
    progress: Any = None,
) -> dict[str, Any]:
    """One chunk where it runs (in this process or on an executor's
    worker): the columns of targets ``first … first + len(targets) - 1``.
    Arguments are those `solve_batch` checked; ``progress``, if given, is
    called with the number of the chunk's problems solved so far."""
    if opts["method"] == "ga":
        return _ga_chunk(m, targets, obstacles, opts, seeds, progress)
    options = api.core_options(opts)
    obstacles = api._obstacles(obstacles, opts["collision"])
    return _core.solve_batch(m._core, targets, obstacles, options, seeds, threads, first, progress)


def _as_targets(targets: Any, dim: int) -> npt.NDArray[np.float64]:
    """(K, d+1, d+1) float64 from an array or a sequence of matrices (or of
    objects with a ``.A`` matrix); rigidity is checked by the core."""
    if not isinstance(targets, np.ndarray):
        items = cv.as_sequence(targets, "targets")
        if not items:
            return np.zeros((0, dim + 1, dim + 1))
        targets = [getattr(t, "A", t) for t in items]
    a = cv.as_real(targets, "targets")
    if a.ndim != 3 or a.shape[1:] != (dim + 1, dim + 1):
        raise DahmError(f"targets must have shape (K, {dim + 1}, {dim + 1}) for a {dim}D manipulator, got {a.shape}")
    return np.ascontiguousarray(a)


def _as_seeds(seeds: npt.ArrayLike | None, k: int) -> npt.NDArray[np.uint64]:
    """K seeds in [0, 2**64) as uint64 (default 0 … K-1)."""
    if seeds is None:
        return np.arange(k, dtype=np.uint64)
    a = cv.as_array(seeds, "seeds")
    if a.shape != (k,):
        raise DahmError(f"seeds must give one seed per target: shape ({k},), got {a.shape}")
    if a.dtype.kind == "u":
        return a.astype(np.uint64)
    if a.dtype.kind == "i":
        if k and a.min() < 0:
            i = int(np.argmax(a < 0))
            raise DahmError(f"seeds[{i}] must be in [0, {2**64}), got {a[i]}")
        return a.astype(np.uint64)
    if a.dtype == object or k == 0:  # Python ints beyond int64, or an empty list
        return np.array([cv.as_int(s, f"seeds[{i}]", 0, 2**64) for i, s in enumerate(a)], dtype=np.uint64)
    raise DahmError(f"seeds must be integers, got dtype {a.dtype}")


def _check_obstacles(m: Manipulator, frames: npt.NDArray[np.float64], obstacles: Any, opts: dict[str, Any]) -> None:
    """The obstacles' type and dimension and the options' values, checked
    by the core on zero problems, so that nothing fails after work began."""
    core_obstacles = api._obstacles(obstacles, opts["collision"])
    if opts["method"] == "ga":
        if len(frames):
            m._core.evaluate(frames[0], core_obstacles, np.zeros((0, m.n_modules), dtype=np.int64), opts["l"])
        return
    empty = np.zeros((0, m.dim + 1, m.dim + 1))
    _core.solve_batch(m._core, empty, core_obstacles, api.core_options(opts), np.zeros(0, dtype=np.uint64), 1, 0)


def _ga_chunk(
    m: Manipulator,
    targets: npt.NDArray[np.float64],
    obstacles: Any,
    opts: dict[str, Any],
    seeds: npt.NDArray[np.uint64],
    progress: Any = None,
) -> dict[str, Any]:
    """Method "ga" (python/dahm/ga.py), one target after another."""
    out = _Columns(len(targets), m.n_modules, opts)
    cols = out.columns
    for i, (target, seed) in enumerate(zip(targets, seeds)):
        s = api.solve_checked(m, target, obstacles, {**opts, "seed": int(seed)})
        cols["configs"][i] = s.config
        for name, value in zip(_FLOAT_COLUMNS, (s.error, s.position_error, s.angle_error, s.online_seconds)):
            cols[name][i] = value
        cols["collision_free"][i] = s.collision_free
        if cols["reached"] is not None:
            cols["reached"][i] = s.reached
        cols["statuses"][i] = _core.STATUSES.index(s.status)
        cols["loops"][i], cols["evaluations"][i] = s.loops, s.evaluations
        if cols["traces"] is not None:
            cols["traces"][i] = [(t.step, t.m_col, t.m_pos, t.config) for t in s.trace]
        if progress is not None:
            progress(i + 1)
    return cols


class _Columns:
    """The batch's arrays, allocated once and filled chunk by chunk."""

    def __init__(self, k: int, n: int, opts: dict[str, Any]) -> None:
        self.columns: dict[str, Any] = dict(
            configs=np.zeros((k, n), dtype=np.int64),
            **{name: np.zeros(k) for name in _FLOAT_COLUMNS},
            collision_free=np.zeros(k, dtype=bool),
            reached=None if opts["tol"] is None else np.zeros(k, dtype=bool),
            statuses=np.zeros(k, dtype=np.uint8),
            loops=np.zeros(k, dtype=np.int64),
            evaluations=np.zeros(k, dtype=np.uint64),
            traces=[[] for _ in range(k)] if opts["trace"] else None,
        )

    def put(self, first: int, chunk: dict[str, Any]) -> None:
        """Copies a chunk's columns into rows ``first …``."""
        n = len(chunk["errors"])
        for name, column in self.columns.items():
            if column is not None:
                column[first : first + n] = chunk[name]


class _Job(NamedTuple):
    """What `solve_batch` checked, shared by its local and executor runners."""

    m: Manipulator
    frames: npt.NDArray[np.float64]
    obstacles: Any
    opts: dict[str, Any]
    seeds: npt.NDArray[np.uint64]
    threads: int
    chunk_size: int | None

    def chunk(
        self, first: int, last: int
    ) -> tuple[Manipulator, npt.NDArray[np.float64], Any, dict[str, Any], npt.NDArray[np.uint64], int, int]:
        """The arguments of `solve_chunk` for targets ``first … last - 1``."""
        return (self.m, self.frames[first:last], self.obstacles, self.opts, self.seeds[first:last], self.threads, first)


def _run_local(job: _Job, out: _Columns, bar: Any) -> None:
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
    """The default chunk size on an executor: about EXECUTOR_CHUNKS chunks
    (enough to balance the workers), at most MAX_EXECUTOR_CHUNK targets."""
    return min(MAX_EXECUTOR_CHUNK, max(1, -(-k // EXECUTOR_CHUNKS)))


def _run_executor(executor: concurrent.futures.Executor, job: _Job, out: _Columns, bar: Any) -> None:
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
            chunk = f.result()
            out.put(futures[f], chunk)
            if bar is not None:
                bar.update(len(chunk["errors"]))
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def _bar(total: int) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:
        raise DahmError("progress=True needs tqdm: pip install tqdm") from None
    return tqdm(total=total, unit="problem", delay=0.5, file=sys.stderr, dynamic_ncols=True, leave=False)
