"""Refine against the paper method's own answer at small budgets (issue 19):
wherever the paper method, with refine's collision test, answers
collision-free within the budget, refine answers collision-free and no worse."""

from __future__ import annotations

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
