"""Adversarial run 6, the core's edges: a workspace of any number of samples
(F18), thread counts beyond the cores (F14), large open meshes (F13)."""

import subprocess
import sys

import numpy as np
import pytest

import dahm

# Stopped by the caller's own SIGALRM handler: the call must raise its
# exception, never abort the interpreter (2**60 samples once asked the
# allocator for 9 PB, one result per unit of 4096 samples).
STOPPED = """
import signal, dahm
def deadline(*_):
    raise TimeoutError("deadline")
signal.signal(signal.SIGALRM, deadline)
signal.setitimer(signal.ITIMER_REAL, 0.5)
try:
    dahm.workspace(dahm.Manipulator.vgt(4), dahm.ObstacleGrid.s_field(), samples={samples}, threads={threads})
except TimeoutError as e:
    print("stopped:", e)
"""


@pytest.mark.parametrize("samples", ["2**60", "2**64 - 1"])
@pytest.mark.parametrize("threads", [1, 2])
def test_a_workspace_of_any_number_of_samples_runs_until_stopped(samples: str, threads: int) -> None:
    run = subprocess.run(
        [sys.executable, "-c", STOPPED.format(samples=samples, threads=threads)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (run.returncode, run.stdout, run.stderr) == (0, "stopped: deadline\n", "")


def test_threads_beyond_the_cores_give_the_same_answers() -> None:
    m, g = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, g, 4, seed=1)
    one = dahm.solve_batch(m, frames, g, threads=1, max_loops=50)
    many = dahm.solve_batch(m, frames, g, threads=1024, max_loops=50)
    assert np.array_equal(one.configs, many.configs) and np.array_equal(one.errors, many.errors)
    small = dahm.Manipulator.vgt(4)
    assert dahm.workspace(small, g, n=8, threads=1024) == dahm.workspace(small, g, n=8, threads=1)
    sampled = [dahm.workspace(small, g, n=8, samples=20_000, threads=t) for t in (1, 3, 1024)]
    assert sampled[0] == sampled[1] == sampled[2]


def test_a_large_open_mesh_is_refused_for_being_open() -> None:
    # 2**18 disjoint triangles: every edge is used once.
    base = np.random.default_rng(0).random((1 << 18, 3))
    vertices = np.stack([base, base + [0.01, 0, 0], base + [0, 0.01, 0]], axis=1).reshape(-1, 3)
    triangles = np.arange(len(vertices)).reshape(-1, 3)
    with pytest.raises(dahm.DahmError, match="a mesh must be closed and consistently oriented"):
        dahm.Mesh(vertices, triangles)


def test_a_closed_mesh_given_corner_by_corner_with_negative_zeros_is_one_solid() -> None:
    # A tetrahedron as an STL writes it: each triangle its own three corners,
    # and -0.0 where another triangle has 0.0.
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    own = corners[faces]
    own[1::2][own[1::2] == 0.0] = -0.0
    assert np.signbit(own).any()
    mesh = dahm.Mesh(own.reshape(-1, 3), np.arange(12).reshape(4, 3))
    box = dahm.Obstacles([mesh], half_size=1.5, n=32)
    inside, outside = np.array([0.1, 0.1, 0.1]), np.array([0.9, 0.9, 0.9])
    assert box.occupancy[tuple(((inside + 1.5) / 3 * 32).astype(int))]
    assert not box.occupancy[tuple(((outside + 1.5) / 3 * 32).astype(int))]
