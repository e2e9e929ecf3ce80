"""A signal handler's exception is meant for the main thread's call, where
Python raises it (adversarial run 6, F1): it stops that call, not another
thread's."""

import signal
import threading

import pytest

import dahm
from conftest import Deadline


def test_the_main_threads_deadline_stops_its_call_and_no_other_threads(alarm_raises_deadline):
    m, grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    _, configs = dahm.real_targets(m, grid, 2, seed=3, self_collision=True)
    empty = dahm.plan(m, configs[0], configs[0], grid)
    done, failures, calls = threading.Event(), [], []

    def other_thread():
        # Short calls, each clearing the stop state at its start, while the main thread's call runs.
        while not done.is_set():
            try:
                dahm.check_plan(m, empty, grid, samples=2)
                calls.append(1)
            except BaseException as e:  # noqa: BLE001 - any exception here is the failure
                failures.append(repr(e))

    worker = threading.Thread(target=other_thread)
    worker.start()
    signal.alarm(1)
    try:
        with pytest.raises(Deadline, match="my deadline"):
            dahm.plan(m, configs[0], configs[1], grid, margin=1e-7)
    finally:
        done.set()
        worker.join()
    assert failures == [] and len(calls) > 0
