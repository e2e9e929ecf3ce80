"""Refine against the paper method's own answer at small budgets (issue 19):
wherever the paper method, with refine's collision test, answers
collision-free within the budget, refine answers collision-free and no worse."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest

import dahm

# Fields a little smaller than the reach (outside counts as free): said, not an error here.
pytestmark = pytest.mark.filterwarnings("ignore::dahm.DahmWarning")

BUDGETS = (500, 1000, 2000, 3000, 4000, 5000)


def _free(sol, itself: bool) -> bool:
    return bool(sol.collision_free and (sol.self_collision_free or not itself))


def test_the_reported_target_gets_the_papers_answer_once_the_budget_covers_it():
    m = dahm.Manipulator.vgt(10)
    g = dahm.ObstacleGrid.p_field(n=40, half_size=0.8)
    frames, _ = dahm.real_targets(m, g, 12, seed=5)
    paper = dahm.solve(m, frames[6], g, method="paper", self_collision=True)
    assert paper.status == "ok"
    for budget in (paper.evaluations, paper.evaluations + 1, 5000, 10_000):
        s = dahm.solve(m, frames[6], g, method="refine", budget=budget)
        assert s.status == "ok" and s.collision_free and s.self_collision_free
        assert s.error <= paper.error + 1e-12
        assert s.evaluations <= budget
    # Below the paper's cost: still a collision-free answer when one is found.
    s = dahm.solve(m, frames[6], g, method="refine", budget=3000)
    assert s.status == ("ok" if s.collision_free and s.self_collision_free else "collides")


@pytest.mark.parametrize(
    ("dim", "n", "field", "itself"),
    [(2, 6, "p", True), (2, 10, "s", True), (2, 10, "s", False), (3, 6, "s", True)],
)
def test_small_budgets_are_never_worse_than_a_paper_answer_they_cover(dim, n, field, itself):
    m = dahm.Manipulator.vgt(n) if dim == 2 else dahm.Manipulator.rps(n)
    make = dahm.ObstacleGrid.p_field if field == "p" else dahm.ObstacleGrid.s_field
    g = make(dim=dim, n=40 if dim == 2 else 36, half_size=m.l_max * (0.8 if dim == 2 else 1.0))
    frames, _ = dahm.real_targets(m, g, 8, seed=21)
    compared = 0
    for k, target in enumerate(frames):
        paper = dahm.solve(m, target, g, method="paper", seed=k, self_collision=itself)
        for budget in BUDGETS:
            s = dahm.solve(m, target, g, method="refine", seed=k, budget=budget, self_collision=itself)
            assert s.evaluations <= budget
            assert (s.status == "ok") == _free(s, itself)
            if _free(paper, itself) and budget >= paper.evaluations:
                assert s.status == "ok", (k, budget)
                assert s.error <= paper.error + 1e-12, (k, budget, s.error, paper.error)
                compared += 1
    assert compared >= 8


def test_the_beyond_parts_report_issue_19s_goals(tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tqdm")
    from dahm.cli import main

    out = tmp_path / "bench"
    argv = ["bench", "--quick", "--parts", "beyond,beyond-fresh", "--targets", "1", "--out", str(out)]
    assert main(argv) == 0
    beyond = (out / "beyond.md").read_text()
    for text in ("Goals (issue 19", "worst / mean", "The limit near a target", "spacing estimate"):
        assert text in beyond
    assert "Goals (issue 19)" in (out / "beyond-fresh.md").read_text()
    assert (out / "beyond.png").is_file() and (out / "beyond-budget.png").is_file()


def test_huge_restart_counts_cost_what_the_budget_affords():
    m = dahm.Manipulator.vgt(20)
    target = np.eye(3)
    target[:2, 2] = [0.15, 0.95]
    sol = dahm.solve(m, target, method="refine", restarts=10**12, budget=20_000)
    assert sol.evaluations <= 20_000


def test_a_budget_that_pays_for_no_search_says_the_answer_is_not_refined():
    # Modules of 64000 configurations: one search costs more than the
    # default budget, and the answer (every module in configuration 0) is
    # collision-free but was never searched.
    grid = np.linspace(0.05, 0.075, 40)
    m = dahm.Manipulator([dahm.Module.vgt(ad=grid, ac=grid, bc=grid)] * 64)
    target = m.forward(np.arange(64) % 7)
    with pytest.warns(dahm.DahmWarning, match="not refined; pass a larger budget"):
        s = dahm.solve(m, target, None, method="refine")
    assert s.status == "ok" and (s.config == 0).all() and len(s.warnings) == 1
    # A budget that pays for a search gets a refined answer, and no warning.
    s = dahm.solve(m, target, None, method="refine", budget=10**7)
    assert s.error < 0.05 and s.warnings == ()


def test_configuration_0_is_compared_so_a_larger_budget_never_loses_it():
    # The target of configuration 0 itself (adversarial run 4, N10): a budget
    # that paid for no search returned it exact with a "pass a larger budget"
    # notice, and budgets of 200 and 1000 returned searched answers of error
    # 0.071 and 0.0029. Configuration 0 is now evaluated and kept when better.
    m = dahm.Manipulator.vgt(20)
    target = m.forward(np.zeros(20, int))
    for budget in (1, 100, 200, 1000, None):
        s = dahm.solve(m, target, None, method="refine", budget=budget)
        assert s.status == "ok" and s.error == 0.0 and s.warnings == (), budget
        assert 1 <= s.evaluations <= (budget or 200_000)


def test_an_unsearched_answer_says_so_whether_it_collides_or_not():
    # adversarial run 4, N4: a budget that pays for no search over the S-field
    # returned the colliding configuration 0 (or the paper's colliding answer)
    # with status "collides" and no notice.
    m = dahm.Manipulator.vgt(20)
    target = m.forward(np.arange(20) % 8)
    g = dahm.ObstacleGrid.s_field()
    assert dahm.first_collision(m, np.zeros(20, int), g) is not None
    for budget, what in (
        (1, "every module in configuration 0"),
        (100, "every module in configuration 0"),
        (700, "the paper method's answer"),
    ):
        with pytest.warns(dahm.DahmWarning, match="colliding and not refined; pass a larger budget"):
            s = dahm.solve(m, target, g, method="refine", budget=budget)
        assert s.status == "collides" and len(s.warnings) == 1
        assert what in s.warnings[0]
        evaluations = "1 evaluation ran" if budget == 1 else f"{budget} evaluations ran"
        assert f"refine's budget of {evaluations} out before any of its searches gave an answer" in s.warnings[0]
    b = dahm.solve_batch(m, np.stack([target, target]), g, method="refine", budget=100)
    assert list(b.statuses) == ["collides", "collides"]
    assert all(len(w) == 1 and "colliding and not refined" in w[0] for w in b.warnings)
    # Without obstacles every configuration is free: the notice does not say
    # the searches failed to find one.
    s = dahm.solve(m, target, None, method="refine", budget=100)
    assert s.status == "ok" and (s.config == 0).all() and len(s.warnings) == 1
    assert "collision-free but not refined; pass a larger budget" in s.warnings[0]
    assert "found a collision-free" not in s.warnings[0]


def test_an_answer_chosen_toward_a_start_keeps_the_not_refined_notice():
    # Adversarial run 6, F15: with start= the goal is chosen among answers
    # comparable to refine's, and the notice that refine's answer was never
    # searched was dropped; here the start itself (D 0.52, where D 0 exists).
    lengths = np.linspace(0.05, 0.075, 40)
    big = dahm.Module.vgt(ad=lengths, ac=lengths, bc=lengths)
    m = dahm.Manipulator([big] * 6)
    f, c = dahm.real_targets(m, None, 2, seed=1, self_collision=True)
    alone = dahm.solve(m, f[1], None, method="refine")
    s = dahm.solve(m, f[1], None, method="refine", start=c[0])
    assert (s.config == c[0]).all() and s.error > 0.5 and len(alone.warnings) == 1
    assert s.warnings == (
        f"this answer was chosen toward start among answers comparable to the method's; of that: {alone.warnings[0]}",
    )
    # A colliding answer (never searched, at these budgets) farther from the
    # target than the free start gives way to the start (it was the goal
    # itself: D 1.565 colliding, where the start is free at 0.801).
    m = dahm.Manipulator.vgt(20)
    g = dahm.ObstacleGrid.s_field()
    f, c = dahm.real_targets(m, g, 2, seed=2, self_collision=True)
    for budget in (1, 100):
        alone = dahm.solve(m, f[1], g, method="refine", budget=budget)
        s = dahm.solve(m, f[1], g, method="refine", start=c[0], budget=budget)
        assert len(alone.warnings) == 1 and "not refined" in alone.warnings[0] and not alone.collision_free
        assert (s.config == c[0]).all() and s.collision_free and s.error < alone.error and s.method == "start"
        chosen = "this answer was chosen toward start among answers comparable to the method's; of that: "
        assert s.warnings == (chosen + alone.warnings[0],)


def test_searches_stopped_by_the_obstacles_say_so_without_asking_for_budget():
    m = dahm.Manipulator.vgt(20)
    target = m.forward(np.arange(20) % 8)
    occupancy = np.ones((40, 40), bool)
    occupancy[19:21, 19:21] = False  # free only around the base
    g = dahm.ObstacleGrid(occupancy, 2.0)
    s = dahm.solve(m, target, g, method="refine", budget=100_000)
    assert s.status == "collides" and s.evaluations < 100_000 and len(s.warnings) == 1
    assert s.warnings[0].startswith("refine's searches found no collision-free configuration, ")
    assert f"{100_000 - s.evaluations} of its budget of 100000 evaluations left" in s.warnings[0]
    assert "pass a larger budget" not in s.warnings[0]


def test_a_far_answer_gets_more_of_the_default_budget_and_a_given_budget_stays():
    # Issue 19: Table 2 2D P-field target 71, whose every start lies in a poor
    # basin, answered 1.3e-2 at the default budget (36 times the case's mean).
    from dahm.bench.common import TABLE2_SEEDS, grid, manipulator

    m, g = manipulator("2D"), grid("2D", "P")
    frames, _ = dahm.real_targets(m, g, 72, TABLE2_SEEDS[("2D", "P")])
    given = dahm.solve(m, frames[71], g, method="refine", seed=71, budget=dahm._core.DEFAULT_BUDGET)
    default = dahm.solve(m, frames[71], g, method="refine", seed=71)
    assert given.evaluations <= dahm._core.DEFAULT_BUDGET < default.evaluations <= 4 * dahm._core.DEFAULT_BUDGET
    assert default.status == "ok" and default.error < given.error / 1.5
    # A near answer costs the default budget, no more.
    near = dahm.solve(m, frames[0], g, method="refine", seed=0)
    assert near.evaluations <= dahm._core.DEFAULT_BUDGET


def test_an_extended_run_sizes_its_rounds_for_the_budget_it_reaches():
    # Issue 19: the self-collision page's problem 238 (2D S-field) answered
    # 0.0759 after its default budget's extensions to 800000, with the round
    # sizes of 200000, where budget=400000 given answers 3.8e-4.
    m, g = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, g, 239, seed=202)
    s = dahm.solve(m, frames[238], g, method="refine", seed=238, self_collision=True)
    assert dahm._core.DEFAULT_BUDGET < s.evaluations <= 4 * dahm._core.DEFAULT_BUDGET
    assert s.status == "ok" and s.error < 0.01


@pytest.mark.parametrize("threads", [1, 2])
def test_ctrl_c_stops_a_growth_over_modules_of_many_configurations(threads):
    # 64 table modules of 64000 configurations in an S-field: the paper's
    # answer collides and the starts grow. The growth checked for a stop
    # once per module (the budget's check) while it ordered and tested up to
    # 64000 configurations of it, and the poll comes every 1024 checks, so
    # the interrupt came 15-20 s late (adversarial run 5, E10); it now checks
    # for each configuration. On 2 threads the calling thread waits on the
    # workers, whose checks never poll: it came 8-12 s late until the waiting
    # thread looked for a stop (adversarial run 6's re-run).
    s = np.linspace(0.05, 0.075, 40)
    m = dahm.Manipulator([dahm.Module.vgt(ad=s, ac=s, bc=s)] * 64)
    g = dahm.ObstacleGrid.s_field(half_size=m.l_max)
    frames, _ = dahm.real_targets(m, None, 2, seed=1)
    previous = signal.signal(signal.SIGALRM, signal.default_int_handler)
    try:
        start = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        with pytest.raises(KeyboardInterrupt):
            dahm.solve(m, frames[1], g, method="refine", budget=10**9, threads=threads)
        assert time.perf_counter() - start < 5.0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
