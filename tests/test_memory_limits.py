"""Memory the machine cannot give, in the calls whose buffers grow with what
the user passes (issue 20, adversarial run 3, findings 7-9): a batch's
configurations, the pairs of a folded chain that meet, a workspace map. Each
runs in a child whose address space may grow by a given headroom only (the
harness of test_limits.py); an allocation that fails is a `dahm.DahmError`
naming what needed the memory, never an abort (Rust aborts on a failed
allocation) or a panic."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dahm
from test_limits import CAPPED

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")


def under(headroom_mib: int, body: str) -> str:
    """What `body` prints in a child whose address space may grow by
    `headroom_mib` MiB; asserts the child exited normally."""
    code = CAPPED.format(headroom=headroom_mib * 2**20, body=textwrap.indent(textwrap.dedent(body), "    "))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "panicked" not in run.stderr, run.stderr[-2000:]
    return run.stdout


# 2^20 configurations of 32 modules: 256 MiB of indices.
CONFIGS = """
m = dahm.Manipulator.vgt(32)
configs = {configs}
print(dahm.evaluate(m, m.forward(np.zeros(32, int)), configs, None).distance.shape)
"""


def test_evaluate_reads_a_contiguous_batch_in_place() -> None:
    # The caller's array and evaluate's one copy fit; a second copy (the
    # binding's, which aborted) would not.
    out = under(650, CONFIGS.format(configs="np.zeros((2**20, 32), np.int64)"))
    assert out == "(1048576,)\n"


def test_evaluate_names_configs_when_its_copy_does_not_fit() -> None:
    # A broadcast view costs nothing; the Python layer's one copy (in C
    # order, which the binding reads in place) of 256 MiB does not fit.
    out = under(200, CONFIGS.format(configs="np.broadcast_to(np.zeros(32, np.int64), (2**20, 32))"))
    assert out == (
        "DahmError: configs: a copy of 33554432 elements needs 268435456 bytes, more memory than could be had\n"
    )


def test_a_fortran_ordered_batch_gives_the_answers_of_a_c_ordered_one() -> None:
    m = dahm.Manipulator.vgt(5)
    configs = np.random.default_rng(1).integers(0, 8, (6, 5))
    target = m.forward(configs[0])
    c_order = dahm.evaluate(m, target, configs, None)
    f_order = dahm.evaluate(m, target, np.asfortranarray(configs), None)
    for a, b in zip(c_order, f_order, strict=True):
        np.testing.assert_array_equal(a, b)
    assert c_order.distance[0] == 0.0


FOLDED = """
n = {n}
m = dahm.Manipulator.vgt(n)
c = np.zeros(n, int)
c[::7] = 3
print(len(m.self_collisions(c)))
"""


def test_the_pairs_of_a_folded_chain_that_do_not_fit_as_tuples_are_an_error() -> None:
    # 815297 pairs: 13 MiB as the core's array, about 110 MB as Python
    # tuples (a MemoryError there was a pyo3 panic, then a hang).
    out = under(80, FOLDED.format(n=8192))
    assert out == (
        "DahmError: the 815297 pairs of modules that meet need more memory than could be had as a list of "
        "Python tuples\n"
    )


def test_the_pairs_of_a_folded_chain_that_do_not_fit_in_the_core_are_an_error() -> None:
    out = under(20, FOLDED.format(n=16384))
    assert out.startswith("DahmError: the pairs of modules that meet in this configuration of 16384 modules ("), out
    assert out.endswith("found so far) need more memory than could be had\n"), out


WORKSPACE = """
w = dahm.workspace(dahm.Manipulator.vgt(20), None, n=4096, samples=10_000, threads={threads})
print(w.total, int(w.counts.sum()) + w.outside, w.counts.shape)
"""


def test_a_workspace_map_that_does_not_fit_is_refused_before_the_workers_start() -> None:
    # 2^24 cells: counts and free counts, 128 MiB each, for each of the two
    # threads that three units of samples keep busy.
    out = under(400, WORKSPACE.format(threads=2))
    assert out == (
        "DahmError: a workspace map of 4096^2 cells needs 536870912 bytes (counts and free counts of 16777216 "
        "cells for each of 2 worker threads), more memory than could be had; choose a smaller n or fewer threads\n"
    )


def test_a_workspace_map_holds_one_tally_per_thread() -> None:
    # What two threads could not have, one thread has: its tally alone.
    assert under(400, WORKSPACE.format(threads=1)) == "10000 10000 (4096, 4096)\n"


def test_a_workspace_map_that_fits_is_made_on_two_threads() -> None:
    assert under(700, WORKSPACE.format(threads=2)) == "10000 10000 (4096, 4096)\n"
