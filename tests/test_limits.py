"""Resource limits (docs/algorithm.md §15.2): sizes a user chooses are
checked before the memory is taken, and memory the machine cannot give is a
`dahm.DahmError` naming what needed it, never an abort of the interpreter
(Rust aborts on a failed allocation). The memory tests run in a child
process whose address space is capped just above what it uses, so they meet
the limits without allocating gigabytes."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dahm

# Raises the child's cap to its current size plus this much.
HEADROOM = 400 * 2**20

CAPPED = """
import resource
import dahm, numpy as np

def vm_size():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024

cap = vm_size() + {headroom}
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
try:
{body}
except dahm.DahmError as e:
    print("DahmError:", e)
"""


def capped(body: str) -> subprocess.CompletedProcess[str]:
    """Runs `body` (Python, with dahm and np imported) in a child whose
    address space may grow by HEADROOM only."""
    code = CAPPED.format(headroom=HEADROOM, body=textwrap.indent(textwrap.dedent(body), "    "))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
@pytest.mark.parametrize(
    ("body", "needed"),
    [
        # A scene's 1024³ grid: its cells as bools (1 GiB) before its bits.
        ("dahm.Obstacles([dahm.Ball(0.1, [0, 0, 0])], n=1024, half_size=1.0)", "a scene's grid of n = 1024 in 3D"),
        # The bits fit (128 MiB); the occupancy asked for does not.
        ("dahm.ObstacleGrid.empty(dim=3, n=1024).occupancy", "the occupancy of a grid of n = 1024 in 3D"),
        # 2^20 answers of 65 536 modules: 512 GiB of configurations.
        (
            "dahm.solve_batch(dahm.Manipulator.vgt(65536), np.broadcast_to(np.eye(3), (2**20, 3, 3)), "
            "method='suthakorn')",
            "targets: the batch's configs column, shape (1048576, 65536), needs 512 GiB",
        ),
        # 10^6 real targets of 200 modules: 1.6 GB of configurations, past
        # the cap but within the machine (that aborted once they were drawn).
        ("dahm.real_targets(dahm.Manipulator.vgt(200), None, count=10**6)", "count = 1000000 real targets needs"),
    ],
)
def test_memory_the_machine_cannot_give_is_an_error_not_an_abort(body: str, needed: str) -> None:
    run = capped(body)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("DahmError: " + needed), run.stdout
    assert "more memory than could be had" in run.stdout


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
@pytest.mark.parametrize("headroom_mib", [1000, 1600])
def test_a_batch_beyond_the_process_memory_is_refused_before_its_targets_are_copied(headroom_mib: int) -> None:
    # Adversarial run 2, finding 31: 10^7 targets (a broadcast view) under a
    # cap that holds one copy of them. They were copied twice (NumPy's
    # MemoryError at 1000 MiB) or once more by the bindings (a Rust abort at
    # 1600 MiB), then checked one by one, before the answers' columns were
    # found not to fit; the columns now come first, and the check copies nothing.
    body = (
        "m = dahm.Manipulator.vgt(20); f = m.forward([0] * 20)\n"
        "dahm.solve_batch(m, np.broadcast_to(f, (10**7, 3, 3)), None, threads=1, chunk_size=1)"
    )
    code = CAPPED.format(headroom=headroom_mib * 2**20, body=textwrap.indent(body, "    "))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("DahmError: targets: the batch's "), run.stdout
    assert "more memory than could be had: solve fewer targets at once" in run.stdout


def test_targets_checked_a_block_at_a_time_are_named_by_their_index_in_the_batch() -> None:
    m = dahm.Manipulator.vgt(3)
    targets = np.repeat(m.forward([0, 0, 0])[None], 9000, axis=0)
    targets[8500, 0, 0] = 3.0  # in the third block of 4096
    with pytest.raises(dahm.InvalidInputError, match=r"^targets\[8500\]"):
        dahm.solve_batch(m, targets, threads=1)


def test_a_grid_at_its_cell_limit_needs_only_its_bits() -> None:
    # The empty and benchmark fields at 1024³ list their occupied cells instead
    # of holding 2^30 bools (they stayed within the child's cap above).
    run = capped("g = dahm.ObstacleGrid.s_field(dim=3, n=1024); e = dahm.ObstacleGrid.empty(dim=3, n=1024)\nprint(g.n)")
    assert (run.returncode, run.stdout) == (0, "1024\n"), run.stderr[-2000:]


def test_a_multi_module_k_too_large_says_the_limit_in_a_short_message() -> None:
    m = dahm.Manipulator.vgt(2000)
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.solve(m, np.eye(3), method="multi-module", k=2000)
    message = str(e.value)
    assert message == (
        "k = 2000 pending modules: every search would scan more than 67108864 combinations of their "
        "configurations; choose a smaller k"
    )
    # At the limit (8^8 = 2^24 combinations) the search runs.
    assert dahm.solve(dahm.Manipulator.vgt(16), np.eye(3), method="multi-module", k=8).status


def test_evaluate_refuses_a_batch_beyond_its_limit_before_converting_it() -> None:
    m = dahm.Manipulator.vgt(20)
    # 10^8 configurations that take no memory (a broadcast view): refused
    # before NumPy copies or scans a single one.
    huge = np.broadcast_to(np.zeros(20, dtype=np.int64), (10**8, 20))
    with pytest.raises(dahm.InvalidInputError, match=r"configs holds 100000000 configurations of 20 modules"):
        dahm.evaluate(m, np.eye(3), huge)
    at_limit = np.broadcast_to(np.zeros(16, dtype=np.int64), (2**24, 16))
    with pytest.raises(dahm.InvalidInputError, match="is out of range"):
        # Accepted by the size check (2^28 indices): the core's index check runs.
        dahm.evaluate(dahm.Manipulator.vgt(16), np.eye(3), at_limit + np.int64(8))


def test_a_polygon_has_a_point_limit_and_one_at_it_builds() -> None:
    def ring(k: int) -> np.ndarray:
        a = np.linspace(0, 2 * np.pi, k, endpoint=False)
        return np.c_[np.cos(a), np.sin(a)]

    with pytest.raises(dahm.InvalidInputError, match="a polygon may have at most 4096 points, got 10000"):
        dahm.Polygon(0.3 * ring(10_000))
    assert dahm.Obstacles([dahm.Polygon(0.3 * ring(4096))], n=16).grid.occupancy.any()


def test_real_targets_refuses_a_chain_whose_growth_lists_would_not_fit() -> None:
    # A growth keeps every module's shuffled configurations: 1025 modules of
    # 65 536 configurations pass 2^26 in all (they took 32 GiB at 65 536
    # modules, then an abort); 1024 of them are at the limit.
    c = 2**16
    angles = np.linspace(-1.0, 1.0, c)
    frames = np.zeros((c, 3, 3))
    frames[:, 0, 0] = frames[:, 1, 1] = np.cos(angles)
    frames[:, 1, 0] = np.sin(angles)
    frames[:, 0, 1] = -np.sin(angles)
    frames[:, 0, 2] = frames[:, 2, 2] = 1.0
    module = dahm.Module.from_table(frames, [np.array([[0, -0.1], [0, 0.1], [1, 0.1], [1, -0.1]])] * c)
    with pytest.raises(dahm.InvalidInputError, match=r"more than 67108864 \(2\^26\) configurations in all"):
        dahm.real_targets(dahm.Manipulator([module] * 1025), count=1)
    frames_at_limit, _ = dahm.real_targets(dahm.Manipulator([module] * 1024), count=0)
    assert frames_at_limit.shape == (0, 3, 3)


def test_a_view_too_large_to_copy_is_an_error_naming_the_argument() -> None:
    # 10^12 points that take 16 bytes (a broadcast view); their copy would take 15 TiB.
    points = np.broadcast_to(np.zeros(2), (10**12, 2))
    with pytest.raises(
        dahm.InvalidInputError,
        match=r"^points: a copy of 2000000000000 elements needs 16000000000000 bytes, more memory",
    ):
        dahm.ObstacleGrid.s_field().cell_of(points)


def test_exhaustive_on_a_long_chain_is_refused_in_one_short_sentence() -> None:
    # 65 536 modules made a message of 190 000 characters (every count and the exact product).
    with pytest.raises(dahm.InvalidInputError) as e:
        dahm.solve(dahm.Manipulator.vgt(65536), np.eye(3), method="exhaustive")
    assert str(e.value) == (
        'method "exhaustive" is limited to MAX_CONFIGURATIONS = 16777216 configurations (the product of the '
        "modules' configuration counts); this manipulator's 65536 modules have at least 10^59184"
    )
    # A short chain still gets the exact count.
    with pytest.raises(dahm.InvalidInputError, match="= 1152921504606846976$"):
        dahm.solve(dahm.Manipulator.vgt(20), np.eye(3), method="exhaustive")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_a_plan_search_that_outgrows_memory_is_an_error_not_an_abort() -> None:
    # limit=2**62 let the search grow until an allocation failed and the
    # interpreter aborted; 150 MB of room is spent in about 10 s.
    code = CAPPED.replace("{headroom}", str(150 * 2**20)).replace(
        "{body}",
        "    m = dahm.Manipulator.vgt(20); g = dahm.ObstacleGrid.s_field()\n"
        "    f, c = dahm.real_targets(m, g, count=40, seed=3)\n"
        "    dahm.plan(m, c[0], c[1], g, limit=2**62)",
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("DahmError: the plan's search ran out of memory after"), run.stdout
