"""Options a method ignores (issue 20, adversarial run 2 finding 23): one list
of what each method reads (the core's, and the GA's), and a `DahmWarning`
naming the option and the method when one it ignores is given."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import dahm
from dahm.options import METHOD_OPTIONS, METHODS, NAMES, READ_BY_ALL


def test_every_method_has_a_list_of_options_of_dahm_solve():
    # The core's methods' lists are the core's (renamed to Python's names); each names an option.
    assert set(METHOD_OPTIONS) == set(METHODS)
    for method, reads in METHOD_OPTIONS.items():
        assert set(reads) <= {*NAMES, "threads"} and not set(reads) & set(READ_BY_ALL), (method, reads)
    assert len(set(READ_BY_ALL)) == len(READ_BY_ALL) and set(READ_BY_ALL) <= set(NAMES)
    # Every option is read by all or by a method's list; threads is solve's own argument.
    listed = {o for reads in METHOD_OPTIONS.values() for o in reads}
    assert listed | set(READ_BY_ALL) == {*NAMES, "threads"}


@pytest.fixture(scope="module")
def problem():
    m = dahm.Manipulator.vgt(8)
    g = dahm.ObstacleGrid.s_field(2, 40, m.l_max)
    frames, _ = dahm.real_targets(m, None, 4, seed=3)  # reachable, and most paper starts collide in the S-field
    return m, g, frames


def ignored_warnings(record: list[warnings.WarningMessage]) -> list[str]:
    return [str(w.message) for w in record if "is ignored by method" in str(w.message)]


def test_an_ignored_option_warns_naming_it_and_the_method_and_leaves_the_answer(problem):
    m, g, frames = problem
    for target in frames:
        plain = dahm.solve(m, target, g, method="paper")
        with pytest.warns(dahm.DahmWarning) as record:
            sol = dahm.solve(m, target, g, method="paper", budget=5, restarts=5, k=7)
        assert ignored_warnings(record) == [
            "k is ignored by method 'paper' (read by multi-module)",
            "budget is ignored by method 'paper' (read by refine)",
            "restarts is ignored by method 'paper' (read by refine)",
        ]
        assert sol == plain  # the paper's answers do not change
    with pytest.warns(dahm.DahmWarning, match=r"^k is ignored by method 'ga' \(read by multi-module\)$"):
        dahm.solve(m, frames[0], g, method="ga", k=999)
    with pytest.warns(dahm.DahmWarning, match=r"^threads is ignored by method 'paper' \(read by refine\)$"):
        dahm.solve(m, frames[0], g, threads=2)


def test_solve_batch_warns_once_per_ignored_option(problem):
    m, g, frames = problem
    with pytest.warns(dahm.DahmWarning) as record:
        b = dahm.solve_batch(m, frames, g, threads=1, method="ga", budget=3, mean="workspace-mean")
    assert ignored_warnings(record) == [
        "mean is ignored by method 'ga' (read by suthakorn, two-by-two, iteration, paper, multi-module, refine)",
        "budget is ignored by method 'ga' (read by refine)",
    ]
    assert np.array_equal(b.configs, dahm.solve_batch(m, frames, g, threads=1, method="ga").configs)
    # The batch's threads are its own workers, used by every method.
    dahm.solve_batch(m, frames, g, threads=2, method="paper")


def test_options_a_method_reads_or_left_at_their_default_do_not_warn(problem):
    m, g, frames = problem
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*is ignored by method")
        dahm.solve(m, frames[0], g, method="refine", budget=500, restarts=2, threads=2)
        dahm.solve(m, frames[0], g, method="multi-module", k=4, weight=2.0)
        dahm.solve(m, frames[0], g, method="ga", weight=2.0, seed=5, L=0.2, tol=(0.1, 0.1), k=3, budget=None)
        dahm.solve(m, frames[0], g, method="exhaustive", trace=False, self_collision=True)


# What the GA (python/dahm/ga.py) ignores, each set to another value than its default.
GA_IGNORED = {"iterations": 0, "mean": "workspace-mean", "max_loops": 2, "k": 2, "budget": 9, "restarts": 2}
GA_READS = {"L": 0.7, "seed": 11, "weight": 30.0}


def test_the_gas_list_is_true(problem):
    """The Python list's "ga" entry, the one the core's test does not check:
    what it ignores leaves its answers, what it reads changes one."""
    m, g, frames = problem
    assert set(GA_IGNORED) | set(GA_READS) | {"threads"} == set(NAMES) - set(READ_BY_ALL) | {"threads"}
    assert set(GA_READS) == set(METHOD_OPTIONS["ga"])
    plain = [dahm.solve(m, t, g, method="ga") for t in frames]
    for name, value in GA_IGNORED.items():
        with pytest.warns(dahm.DahmWarning, match=f"^{name} is ignored by method 'ga'"):
            other = [dahm.solve(m, t, g, method="ga", **{name: value}) for t in frames]
        assert other == plain, name
    for name, value in GA_READS.items():
        assert [dahm.solve(m, t, g, method="ga", **{name: value}) for t in frames] != plain, name


def test_plans_and_tracks_to_a_target_frame_warn_of_a_budget_their_method_ignores(problem):
    m, g, frames = problem
    _, configs = dahm.real_targets(m, g, 1, seed=4)
    with pytest.warns(dahm.DahmWarning, match=r"^budget is ignored by method 'paper' \(read by refine\)$") as record:
        dahm.plan(m, configs[0], frames[0], g, method="paper", budget=50)
    assert record[0].filename == __file__  # the caller's line
    with pytest.warns(dahm.DahmWarning, match=r"^budget is ignored by method 'paper'") as record:
        dahm.track(m, frames[:1], g, start=configs[0], method="paper", budget=50)
    assert record[0].filename == __file__
    # Refine, the default, reads it (and says that 50 evaluations gave no answer: adversarial run 7, G2).
    with pytest.warns(dahm.DahmWarning, match="refine's budget of 50 evaluations ran out") as record:
        dahm.plan(m, configs[0], frames[0], g, budget=50)
    assert not [w for w in record if "is ignored by method" in str(w.message)]


def test_the_cli_warns_of_an_ignored_option_in_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "dahm", "solve", "--method", "ga", "--k", "5", "--modules", "6"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "dahm: warning: --k is ignored by method 'ga' (read by multi-module)" in r.stderr.splitlines(), r.stderr
