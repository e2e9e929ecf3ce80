"""A caller's code that raises while a batch runs on worker threads (issue 20):
a progress callback or its tqdm bar. Its exception reaches the caller as
itself at once (the problems in flight stop too, on their call's own stop),
the workers stop without an abort or a hang, no partial batch is returned,
and calls of other threads go on unharmed (docs/algorithm.md §15.1)."""

import threading
import time

import numpy as np
import pytest

import dahm
from dahm import batch as batch_module


def _case():
    m, grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 24, seed=1)
    return m, grid, frames


class _Broke(Exception):
    pass


@pytest.mark.parametrize("threads", [2])
def test_a_callback_raising_mid_batch_stops_it_with_its_own_exception(threads):
    m, grid, frames = _case()
    # Problems of about a second each, so that stopping those in flight shows.
    frames = frames[:6]
    opts = dahm.Options(method="refine", trace=False, budget=20_000_000)
    seeds = np.arange(len(frames), dtype=np.uint64)
    started = time.perf_counter()
    whole = batch_module.solve_chunk(m, frames, grid, opts, seeds, threads, 0)
    longest = float(np.max(whole["online_seconds"]))
    full = time.perf_counter() - started
    raised, calls = [], []

    def fail(done):
        calls.append(done)
        if done:
            raised.append(time.perf_counter())
            raise _Broke(f"handler broke at {done}")

    with pytest.raises(_Broke, match="handler broke at") as e:
        batch_module.solve_chunk(m, frames, grid, opts, seeds, threads, 0, fail)
    late = time.perf_counter() - raised[0]
    assert e.value.__traceback__ is not None and len(raised) == 1  # raised once, never called again
    # The problems in flight stop too (their call's own stop), none starts after it.
    assert late < min(0.3, longest / 2), (late, longest, full)
    # The workers are left in order: the same answers again.
    again = batch_module.solve_chunk(m, frames, grid, opts, seeds, threads, 0)
    assert np.array_equal(again["configs"], whole["configs"])


def test_a_tqdm_bar_that_raises_stops_solve_batch_and_is_closed(monkeypatch):
    m, grid, frames = _case()
    bars = []

    class Bar:
        n = 0

        def update(self, k):
            raise _Broke("stderr is gone")

        def close(self):
            bars.append("closed")

    monkeypatch.setattr(batch_module, "_bar", lambda total: Bar())
    with pytest.raises(_Broke, match="stderr is gone"):
        dahm.solve_batch(m, np.tile(frames, (4, 1, 1)), grid, threads=2, progress=True, method="refine")
    assert bars == ["closed"]


def test_another_threads_calls_go_on_while_a_callback_stops_a_batch():
    m, grid, frames = _case()
    opts = dahm.Options(method="refine", trace=False)
    small, small_grid = dahm.Manipulator.vgt(8), dahm.ObstacleGrid.p_field()
    target, _ = dahm.real_targets(small, small_grid, 1, seed=0)
    want = dahm.solve(small, target[0], small_grid)
    done, failures, answers = threading.Event(), [], []

    def other():
        while not done.is_set():
            try:
                answers.append(dahm.solve(small, target[0], small_grid) == want)
            except BaseException as e:  # noqa: BLE001 - any exception here is the failure
                failures.append(repr(e))

    worker = threading.Thread(target=other)
    worker.start()

    def fail(done_count):
        if done_count:
            raise _Broke("stop")

    try:
        with pytest.raises(_Broke):
            batch_module.solve_chunk(m, frames, grid, opts, np.arange(len(frames), dtype=np.uint64), 2, 0, fail)
    finally:
        done.set()
        worker.join()
    assert failures == [] and answers and all(answers)


@pytest.mark.parametrize("call", ["refine", "batch"])
def test_a_deadline_on_worker_threads_is_raised_while_another_thread_starts_calls(alarm_raises_deadline, call):
    """The caller's SIGALRM handler raises during a call on worker threads
    while another thread keeps starting short calls (each withdraws the
    process-wide stop at its start): the deadline still comes out of the
    main thread's call, never a plain answer."""
    import signal

    from conftest import Deadline

    m, grid, frames = _case()
    small, small_grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.p_field()
    target, _ = dahm.real_targets(small, small_grid, 1, seed=0)
    done, failures = threading.Event(), []

    def other():
        while not done.is_set():
            try:
                dahm.solve(small, target[0], small_grid)
            except BaseException as e:  # noqa: BLE001 - any exception here is the failure
                failures.append(repr(e))

    worker = threading.Thread(target=other)
    worker.start()
    # Refine's budget makes the call last about a second (4 times the deadline) on two threads.
    signal.setitimer(signal.ITIMER_REAL, 0.2)
    try:
        with pytest.raises(Deadline, match="my deadline"):
            if call == "refine":
                dahm.solve(m, frames[0], grid, method="refine", budget=20_000_000, threads=2)
            else:
                dahm.solve_batch(m, frames, grid, method="refine", budget=2_000_000, threads=2)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        done.set()
        worker.join()
    # The deadline stopped the main thread's call only: no KeyboardInterrupt nobody pressed.
    assert failures == []
