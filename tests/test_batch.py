"""dahm.solve_batch: the same answers as one dahm.solve per target (any
thread count, chunking or executor), checks before any work, Ctrl-C."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

import dahm
import dahm.batch as batch_module
import dahm.cli
from conftest import MEETS_ITSELF, Deadline, allow
from dahm.options import read_by

FIELDS = (
    "error",
    "position_error",
    "angle_error",
    "collision_free",
    "status",
    "loops",
    "evaluations",
    "reached",
    "method",
)


@functools.cache
def case_2d(n_targets: int = 30):
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, n_targets, seed=5)
    return m, grid, frames


@functools.cache
def case_3d():
    m = dahm.Manipulator.rps(20)
    grid = dahm.ObstacleGrid.p_field(dim=3)
    frames, _ = dahm.real_targets(m, grid, 6, seed=8)
    return m, grid, frames


def assert_same(a: dahm.Solution, b: dahm.Solution, what: str) -> None:
    """Equal in everything but the solve time."""
    for name in FIELDS:
        assert getattr(a, name) == getattr(b, name), f"{what}: {name}"
    assert np.array_equal(a.config, b.config), what
    assert np.array_equal(a.end_frame, b.end_frame), what
    assert len(a.trace) == len(b.trace), what
    for s, t in zip(a.trace, b.trace):
        assert (s.step, s.m_col, s.m_pos) == (t.step, t.m_col, t.m_pos) and np.array_equal(s.config, t.config)


def assert_batch_is_solves(batch, m, frames, grid, seeds, **options):
    assert len(batch) == len(frames)
    for i, sol in enumerate(batch):
        assert_same(sol, dahm.solve(m, frames[i], grid, seed=int(seeds[i]), **options), f"problem {i}")


def same_columns(a: dahm.Batch, b: dahm.Batch) -> bool:
    names = (
        "configs",
        "errors",
        "position_errors",
        "angle_errors",
        "collision_free",
        "status_codes",
        "loops",
        "evaluations",
    )
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in names)


def test_each_answer_is_the_single_solve_with_its_seed():
    m, grid, frames = case_2d()
    seeds = [3 * i + 2**63 + 11 for i in range(len(frames))]  # beyond int64 too
    options = dict(max_loops=50, tol=(0.05, 0.1))
    b = dahm.solve_batch(m, frames, grid, seeds=seeds, threads=2, chunk_size=7, **options)
    assert_batch_is_solves(b, m, frames, grid, seeds, trace=False, **options)
    assert b.configs.shape == (len(frames), 20) and b.configs.dtype == np.int64
    assert set(b.statuses) >= {"ok"} and not b.has_trace
    assert len(set(b.statuses)) > 1, "the S-field case should have failures too"
    assert b.reached is not None and b.reached.dtype == bool


@allow(MEETS_ITSELF)
def test_thread_count_and_chunking_change_nothing():
    m, grid, frames = case_2d()
    base = dahm.solve_batch(m, frames, grid, threads=1, max_loops=50)
    for threads, chunk in ((2, None), (3, 1), (1, 4), (None, 100)):
        assert same_columns(dahm.solve_batch(m, frames, grid, threads=threads, chunk_size=chunk, max_loops=50), base)
    assert np.array_equal(
        base.errors, [dahm.solve(m, f, grid, seed=k, max_loops=50).error for k, f in enumerate(frames)]
    )


def test_traces_on_demand():
    m, grid, frames = case_2d()
    b = dahm.solve_batch(m, frames[:8], grid, trace=True, threads=2, max_loops=50)
    assert b.has_trace
    assert_batch_is_solves(b, m, frames[:8], grid, range(8), trace=True, max_loops=50)
    assert all(len(s.trace) >= 2 for s in b)
    default = dahm.solve_batch(m, frames[:3], grid)
    assert not default.has_trace and default[0].trace == ()
    assert dahm.solve(m, frames[0], grid, trace=False).trace == ()


@pytest.mark.parametrize("method", ["suthakorn", "two-by-two", "iteration", "multi-module", "ga"])
@allow(MEETS_ITSELF)
def test_every_method(method):
    m, grid, frames = case_2d()
    k = 2 if method == "ga" else 10
    options = dict(method=method, **read_by(method, dict(iterations=3, max_loops=20, k=3)))
    b = dahm.solve_batch(m, frames[:k], grid, seeds=range(100, 100 + k), threads=2, trace=True, **options)
    assert_batch_is_solves(b, m, frames[:k], grid, range(100, 100 + k), trace=True, **options)
    assert b.method == method


def test_3d_and_spatial_objects():
    m, grid, frames = case_3d()

    class Pose:  # anything with a homogeneous matrix `.A`, as spatialmath's SE3
        def __init__(self, a):
            self.A = a

    b = dahm.solve_batch(m, [Pose(f) for f in frames], grid, seeds=np.arange(6, dtype=np.int64) * 5, threads=2)
    assert_batch_is_solves(b, m, frames, grid, np.arange(6) * 5, trace=False)
    assert b[-1].config.tolist() == b.configs[5].tolist()
    with pytest.raises(IndexError):
        b[6]
    with pytest.raises(TypeError):
        b["0"]
    with pytest.raises(TypeError, match="batch indices must be integers or slices, got bool"):
        b[True]  # was answer 1: a bool is no index, as it is no count elsewhere


def test_empty_batch():
    m, grid, _ = case_2d()
    b = dahm.solve_batch(m, [], grid)
    assert len(b) == 0 and b.configs.shape == (0, 20) and list(b) == []


def test_bad_arguments_are_named_before_any_work(monkeypatch):
    m, grid, frames = case_2d()
    monkeypatch.setattr(batch_module, "solve_chunk", lambda *a: pytest.fail("work started"))
    bad = frames.copy()
    bad[17, 0, 0] = 2.0
    cases = [
        (dict(targets=bad), "targets[17] is not a rigid transform"),
        (dict(targets=np.where(np.arange(30)[:, None, None] == 4, np.nan, frames)), "targets[4] has non-finite"),
        (dict(targets=frames[:, :2]), "targets must have shape (K, 3, 3)"),
        (dict(targets="abc"), "targets must be a sequence"),
        # NumPy's "inhomogeneous shape after 1 dimensions" was passed on.
        (dict(targets=[frames[0], np.eye(4)]), "targets[1] has shape (4, 4), expected (3, 3) for a 2D manipulator"),
        (dict(seeds=range(29)), "seeds must give one seed per target"),
        (dict(seeds=[-1] + [0] * 29), "seeds[0] must be a non-negative integer below 2**64"),
        (dict(seeds=[0] * 29 + [2**64]), "seeds[29] must be a non-negative integer below 2**64"),
        (dict(seeds=np.zeros(30)), "seeds must be integers"),
        (dict(threads=0), "threads must be a positive integer"),
        (dict(chunk_size=0), "chunk_size must be a positive integer"),
        (dict(executor=object()), "executor must be a concurrent.futures.Executor"),
        (dict(progress=1), "progress must be True or False"),
        (dict(method="nope"), "unknown method 'nope'"),
        (dict(max_loops=0), "max_loops must be at least 1, got 0"),
        (dict(k=30, method="multi-module"), "k must be in 2..=20"),
        (dict(obstacles="grid"), "obstacles must be"),
        (dict(obstacles=dahm.ObstacleGrid.p_field(dim=3, n=32)), "obstacles are 3D but the manipulator is 2D"),
        (dict(obstacles=dahm.ObstacleGrid.p_field(dim=3, n=32), method="ga"), "obstacles are 3D"),
    ]
    for kw, message in cases:
        args = dict(targets=frames, obstacles=grid) | kw
        with pytest.raises(dahm.DahmError) as e:
            dahm.solve_batch(m, args.pop("targets"), args.pop("obstacles"), **args)
        assert message in str(e.value), (kw, str(e.value))
    with pytest.raises(dahm.DahmError, match="m must be a dahm.Manipulator"):
        dahm.solve_batch("m", frames)
    # A keyword that is not an option is a TypeError, as for any Python function (and as in dahm.solve).
    for kw, message in (
        (dict(seed=3), "solve_batch() takes seeds="),
        (dict(sed=3), "unexpected keyword argument 'sed'"),
    ):
        with pytest.raises(TypeError) as e:
            dahm.solve_batch(m, frames, grid, **kw)
        assert message in str(e.value), (kw, str(e.value))
    with pytest.raises(TypeError, match="unexpected keyword argument 'sed'"):
        dahm.solve(m, frames[0], grid, sed=3)


def test_progress_bar(monkeypatch, capsys):
    m, grid, frames = case_2d()
    b = dahm.solve_batch(m, frames[:5], grid, progress=True)
    assert same_columns(b, dahm.solve_batch(m, frames[:5], grid))
    monkeypatch.setitem(sys.modules, "tqdm", None)
    with pytest.raises(dahm.DahmError, match="progress=True needs tqdm"):
        dahm.solve_batch(m, frames[:5], grid, progress=True)


@pytest.mark.parametrize("threads", [1, 2])
def test_progress_is_reported_during_a_core_call(threads):
    m, grid, frames = case_2d()
    seen = []
    chunk = batch_module.solve_chunk(
        m, frames, grid, dahm.Options(trace=False), np.arange(30, dtype=np.uint64), threads, 0, seen.append
    )
    assert len(chunk["errors"]) == 30
    # Called once before the first problem, then as problems are solved (every ~50 ms).
    assert seen[0] == 0 and seen == sorted(seen) and seen[-1] <= 30, seen


@pytest.mark.parametrize("threads", [1, 2])
def test_a_failing_progress_callback_stops_the_batch_with_its_error(threads):
    m, grid, frames = case_2d()

    def fail(done):
        raise RuntimeError(f"bar broke at {done}")

    with pytest.raises(RuntimeError, match="bar broke at 0"):
        batch_module.solve_chunk(
            m, frames, grid, dahm.Options(trace=False), np.arange(30, dtype=np.uint64), threads, 0, fail
        )
    # The pool is left in order: the next batch runs in full.
    assert same_columns(dahm.solve_batch(m, frames[:4], grid, threads=threads), dahm.solve_batch(m, frames[:4], grid))


def test_a_small_batch_beside_a_large_one_does_not_wait_for_it():
    import threading

    m, grid, frames = case_2d()
    many = np.tile(frames, (100, 1, 1))  # 3000 problems: seconds on two threads
    big = threading.Thread(target=lambda: dahm.solve_batch(m, many, grid, threads=2))
    big.start()
    try:
        time.sleep(0.2)
        small = dahm.solve_batch(m, frames[:4], grid, threads=2)
        # Its own workers: it ends long before the large batch (one shared pool made it wait for all of it).
        assert big.is_alive()
    finally:
        big.join()
    assert same_columns(small, dahm.solve_batch(m, frames[:4], grid, threads=1))


def test_a_keyboard_interrupt_from_the_progress_callback_is_raised():
    m, grid, frames = case_2d()

    def interrupt(done):
        if done:
            raise KeyboardInterrupt

    many = np.tile(frames, (20, 1, 1))
    with pytest.raises(KeyboardInterrupt):
        batch_module.solve_chunk(
            m, many, grid, dahm.Options(trace=False), np.arange(len(many), dtype=np.uint64), 2, 0, interrupt
        )
    assert same_columns(dahm.solve_batch(m, frames[:4], grid, threads=2), dahm.solve_batch(m, frames[:4], grid))


def test_progress_bar_reaches_the_batch_size(monkeypatch):
    pytest.importorskip("tqdm")
    m, grid, frames = case_2d()
    bars = []
    real = batch_module._bar

    def keep(total):
        bars.append(real(total))
        return bars[-1]

    monkeypatch.setattr(batch_module, "_bar", keep)
    dahm.solve_batch(m, frames, grid, progress=True, chunk_size=7, max_loops=50)
    assert bars[0].n == 30 and bars[0].total == 30


def test_thread_pool_executor_gives_the_local_answers():
    m, grid, frames = case_2d()
    local = dahm.solve_batch(m, frames, grid, max_loops=50)
    with concurrent.futures.ThreadPoolExecutor(3) as ex:
        remote = dahm.solve_batch(m, frames, grid, executor=ex, chunk_size=4, threads=1, max_loops=50)
    assert same_columns(local, remote)
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        ga = dahm.solve_batch(m, frames[:2], grid, executor=ex, chunk_size=1, method="ga")
    assert_batch_is_solves(ga, m, frames[:2], grid, range(2), method="ga", trace=False)


def run_script(code: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout
    )


def test_forked_processes_get_their_own_worker_threads():
    """A process forked after a batch (multiprocessing's default on Linux)
    copies the thread pools but not their threads; it must not hang."""
    r = run_script("""
        import concurrent.futures, multiprocessing
        import numpy as np, dahm
        m = dahm.Manipulator.vgt(20); g = dahm.ObstacleGrid.s_field()
        frames, _ = dahm.real_targets(m, g, 12, seed=2)
        local = dahm.solve_batch(m, frames, g, threads=2, max_loops=50)
        ctx = multiprocessing.get_context("fork")
        with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as ex:
            forked = dahm.solve_batch(m, frames, g, executor=ex, chunk_size=3, threads=2, max_loops=50)
        assert np.array_equal(local.configs, forked.configs) and np.array_equal(local.errors, forked.errors)
        print("same")
    """)
    assert r.returncode == 0 and r.stdout.strip() == "same", r.stderr


def test_ctrl_c_stops_a_long_batch():
    script = """
        import sys, time
        import numpy as np, dahm
        m = dahm.Manipulator.vgt(20); g = dahm.ObstacleGrid.p_field()
        frames, _ = dahm.real_targets(m, g, 100, seed=1)
        targets = np.tile(frames, (20000, 1, 1))  # 2·10^6 problems: minutes of work
        print("start", flush=True)
        try:
            dahm.solve_batch(m, targets, g, threads=2)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        print("finished", flush=True)
    """
    p = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert p.stdout.readline().strip() == "start"
        time.sleep(2.0)  # well into the batch
        assert p.poll() is None
        sent = time.perf_counter()
        os.kill(p.pid, signal.SIGINT)
        out, err = p.communicate(timeout=30)
        waited = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
    assert out.strip() == "interrupted", err
    # The core looks for Ctrl-C every ~50 ms; a few seconds allow for a loaded machine.
    assert waited < 5.0, waited


@pytest.mark.parametrize("threads", [1, 2])
def test_a_signal_handlers_exception_stops_a_batch_within_a_second(alarm_raises_deadline, threads):
    # The batch's watch looks for signals as every wait on workers does (interrupt::watching): the
    # handler's own exception comes out of the call, which stops, on the calling thread or waiting on 2.
    m, g = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.p_field()
    frames, _ = dahm.real_targets(m, g, 100, seed=1)
    targets = np.tile(frames, (2000, 1, 1))  # 2·10^5 problems: a minute of work at least
    start = time.perf_counter()
    signal.setitimer(signal.ITIMER_REAL, 0.5)
    with pytest.raises(Deadline, match="my deadline"):
        dahm.solve_batch(m, targets, g, threads=threads)
    assert time.perf_counter() - start < 1.5
    # The next call starts afresh.
    assert len(dahm.solve_batch(m, frames[:3], g, threads=threads)) == 3


def test_dask_local_cluster_gives_the_local_answers():
    distributed = pytest.importorskip("distributed")
    m, grid, frames = case_2d()
    local = dahm.solve_batch(m, frames, grid, max_loops=50, trace=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = dahm.solve_batch(
                m, frames, grid, executor=client.get_executor(), threads=1, chunk_size=6, max_loops=50, trace=True
            )
    assert same_columns(local, remote)
    assert_same(remote[11], local[11], "problem 11")


# ----------------------------------------------------------------- one list of answer fields
@functools.cache
def small_case(method: str):
    """A small manipulator for each method (exhaustive searches all 8^5), in a P-field that leaves room."""
    m = dahm.Manipulator.vgt(5 if method == "exhaustive" else 7)
    n, h = dahm.cli.field_size(m)
    grid = dahm.ObstacleGrid.p_field(n=n, half_size=h)
    frames, _ = dahm.real_targets(m, grid, 4, seed=3)
    return m, grid, frames


@pytest.mark.parametrize("method", dahm.METHODS)
def test_batch_items_equal_the_single_solves(method):
    m, grid, frames = small_case(method)
    seeds = np.array([5, 9, 13, 2**64 - 1], dtype=np.uint64)
    options = dict(method=method, **read_by(method, dict(trace=True, tol=(0.02, 0.05), max_loops=30, budget=3000)))
    b = dahm.solve_batch(m, frames, grid, seeds=seeds, threads=2, chunk_size=3, **options)
    for i, target in enumerate(frames):
        with warnings.catch_warnings():
            warnings.simplefilter("error", dahm.DahmWarning)  # these problems warn of nothing
            sol = dahm.solve(m, target, grid, seed=int(seeds[i]), **options)
        assert b[i] == sol, (method, i)
        assert np.array_equal(b[i].target, sol.target) and b[i].warnings == sol.warnings == ()
    assert b.targets.shape == (4, 3, 3) and np.array_equal(b.targets, frames)
    assert pickle.loads(pickle.dumps(b))[3] == b[3]


@pytest.mark.parametrize("method", dahm.METHODS)
def test_batch_items_keep_the_warnings_and_the_projected_target(method):
    m = dahm.Manipulator.vgt(5)
    far = np.eye(3)
    far[:2, 2] = [5.0, 0.0]
    typed = np.array([[0.866, -0.5, 0.1], [0.5, 0.866, 0.3], [0.0, 0.0, 1.0]])  # near-rigid: projected
    options = dict(method=method, **read_by(method, dict(trace=True, budget=2000)))
    b = dahm.solve_batch(m, [far, typed], threads=1, **options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)
        sols = [dahm.solve(m, t, seed=k, **options) for k, t in enumerate((far, typed))]
    assert np.array_equal(b[1].target, sols[1].target) and not np.array_equal(b[1].target, typed)
    assert [b[0] == sols[0], b[1] == sols[1]] == [True, True]
    assert b[0].warnings == sols[0].warnings
    assert b.warnings[0] == list(sols[0].warnings)
    assert method == "ga" or "beyond the manipulator's reach" in b.warnings[0][0]  # the GA is measured in Python


def test_the_columns_are_the_fields_of_a_solution():
    names = {f.name for f in dataclasses.fields(dahm.Solution)}
    assert set(batch_module.COLUMNS) | {"end_frame", "method", "switches_from_start"} == names
    # The core's BatchColumns has one getter per column, of the dtype and cell shape the table says.
    m, grid, frames = small_case("paper")
    opts = dahm.Options(trace=True, tol=(0.1, 0.1))
    chunk = batch_module.solve_chunk(m, frames, grid, opts, np.arange(4, dtype=np.uint64), 1, 0)
    ga = batch_module.solve_chunk(m, frames[:1], grid, opts.replace(method="ga"), np.zeros(1, np.uint64), 1, 0)
    cells = {"": (), "N": (m.n_modules,), "frame": (3, 3)}
    for field, c in batch_module.COLUMNS.items():
        for columns, k in ((chunk, 4), (ga, 1)):
            column = columns[c.name]
            if c.dtype is None:
                assert isinstance(column, list) and len(column) == k, field
            else:
                assert column.dtype == c.dtype and column.shape == (k, *cells[c.cell]), field


def test_a_batch_built_by_hand_is_checked_column_by_column():
    # Batch(m, "paper", {}, 0.0) and Batch(5, ...) were KeyError: 'configs'.
    m, grid, frames = small_case("paper")
    columns = dahm.solve_batch(m, frames, grid)._columns()
    for args, says in (
        ((m, "paper", {}, 0.0), r"columns lacks 'configs' and 13 more of the 14 columns"),
        ((5, "paper", columns, 0.0), "m must be a dahm.Manipulator, got int"),
        ((m, "nope", columns, 0.0), "unknown method 'nope'"),
        ((m, "paper", [], 0.0), "columns must be a dict"),
        ((m, "paper", columns | {"configs": columns["configs"][:, :3]}, 0.0), r"columns\['configs'\] must be int64"),
        ((m, "paper", columns | {"loops": columns["loops"].astype(float)}, 0.0), r"columns\['loops'\] must be int64"),
        ((m, "paper", columns | {"errors": None}, 0.0), r"columns\['errors'\] must be a 1-D array, got None"),
        ((m, "paper", columns | {"loops": None}, 0.0), r"columns\['loops'\] is None; only reached and traces"),
        ((m, "paper", columns | {"warnings": []}, 0.0), r"columns\['warnings'\] must be a list of 4 items"),
        ((m, "paper", columns, -1.0), "wall_seconds must be a finite number >= 0"),
    ):
        with pytest.raises(dahm.InvalidInputError, match=says):
            dahm.Batch(*args)
    assert same_columns(dahm.Batch(m, "paper", columns, 0.0), dahm.solve_batch(m, frames, grid))


class _LosingExecutor(concurrent.futures.ThreadPoolExecutor):
    """Its futures give None, not the submitted function's result."""

    def submit(self, fn, /, *args, **kwargs):
        return super().submit(lambda: None)


def test_an_executor_that_loses_the_results_is_named():
    # Was TypeError: 'NoneType' object is not subscriptable.
    m, grid, frames = small_case("paper")
    with (
        _LosingExecutor(1) as ex,
        pytest.raises(
            dahm.DahmError,
            match=r"executor _LosingExecutor gave None for targets 0 … 1, not the columns solve_chunk returns",
        ),
    ):
        dahm.solve_batch(m, frames, grid, executor=ex, chunk_size=2)
