"""The chain against itself (docs/algorithm.md §16): how many answers of each
method meet themselves with the option off and on, on the paper's four
cases and two target distributions, and what avoiding it costs refine in
error and time (the same run, one process)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import dahm

from .beyond import UNIFORM_SEEDS, uniform_targets
from .common import DIMS, FIELDS, TABLE2_SEEDS, case_name, grid, manipulator, md_table, ms, progress

METHODS = ("paper", "two-by-two", "multi-module", "refine", "ga")
# The goals of issue 16, with the option on: no answer meets itself; refine's mean error and median time
# against the option off, in the same run.
ERROR_GOAL = 1.5
TIME_GOAL = 1.3


def solve_both(m, g, frames) -> dict:
    """Every method on every target (problem k with seed k), the option off and on.

    Args:
        m: The manipulator.
        g: The grid.
        frames: The targets.

    Returns:
        Per method and setting ("off", "on"), the records of the answers.
    """
    out: dict[str, Any] = {method: {"off": [], "on": []} for method in METHODS}
    dahm.solve(m, frames[0], g, method="refine")  # the tail table, built once before any timing
    for k, target in enumerate(progress(frames, "self-collision")):
        for method in METHODS:
            for setting, flag in (("off", False), ("on", True)):
                t = time.perf_counter()
                s = dahm.solve(m, target, g, method=method, seed=k, self_collision=flag, trace=False)
                out[method][setting].append(
                    dict(
                        error=s.error,
                        ok=s.status == "ok",
                        collision_free=s.collision_free,
                        self_collision_free=s.self_collision_free,
                        seconds=time.perf_counter() - t,
                    )
                )
    return out


def run(cfg, uniform: bool) -> dict:
    """The part on real targets (Table 2's seeds) or uniform ones.

    Args:
        cfg: The run's settings.
        uniform: Uniform random collision-free configurations' end frames
            instead of real targets.

    Returns:
        The results, JSON-ready.
    """
    out = {}
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            if uniform:
                seed = UNIFORM_SEEDS[(dim, field)]
                frames = uniform_targets(m, g, cfg["targets"], seed)
                meeting = None
            else:
                seed = TABLE2_SEEDS[(dim, field)]
                frames, configs = dahm.real_targets(m, g, cfg["targets"], seed)
                meeting = int(np.sum(~dahm.evaluate(m, frames[0], configs).self_collision_free))
            out[f"{dim}-{field}"] = dict(
                dim=dim, field=field, seed=seed, targets_meeting=meeting, **solve_both(m, g, frames)
            )
    return out


def summary(recs: list[dict]) -> dict:
    """The figures of one method and setting.

    Args:
        recs: Its records.

    Returns:
        Answers that meet themselves (all, and among the collision-free),
        "ok" answers that meet themselves, the mean error of the acceptable
        answers (collision-free and not meeting themselves) and the median time.
    """
    acceptable = [r["error"] for r in recs if r["collision_free"] and r["self_collision_free"]]
    return dict(
        n=len(recs),
        meeting=sum(not r["self_collision_free"] for r in recs),
        meeting_free=sum(r["collision_free"] and not r["self_collision_free"] for r in recs),
        ok_meeting=sum(r["ok"] and not r["self_collision_free"] for r in recs),
        acceptable=len(acceptable),
        mean=float(np.mean(acceptable)) if acceptable else float("nan"),
        all_mean=float(np.mean([r["error"] for r in recs if r["collision_free"]] or [np.nan])),
        t_median=float(np.median([r["seconds"] for r in recs])),
    )


def report(res: dict, cfg, title: str) -> str:
    """The part's page.

    Args:
        res: The results of `run`.
        cfg: The run's settings.
        title: What the targets are.

    Returns:
        Markdown.
    """
    rows, goals = [], []
    for case in res.values():
        label = case_name(case["dim"], case["field"])
        for method in METHODS:
            off, on = summary(case[method]["off"]), summary(case[method]["on"])
            rows.append(
                [
                    label,
                    method,
                    f"{off['meeting']} ({off['meeting_free']})",
                    f"{on['meeting']} ({on['meeting_free']})",
                    on["ok_meeting"],
                    f"{off['all_mean']:.3g}",
                    f"{on['mean']:.3g}",
                    ms(off["t_median"]),
                    ms(on["t_median"]),
                ]
            )
        off, on = summary(case["refine"]["off"]), summary(case["refine"]["on"])
        ratio_e, ratio_t = on["mean"] / off["all_mean"], on["t_median"] / off["t_median"]
        ok_meeting = sum(summary(case[m]["on"])["ok_meeting"] for m in METHODS)
        goals.append(
            f"- {label}: with the option on, {ok_meeting} answers reported ok meet themselves (goal 0: "
            f"{'met' if ok_meeting == 0 else 'NOT met'}); refine meets itself in {on['meeting']} answers (goal 0: "
            f"{'met' if on['meeting'] == 0 else 'NOT met'}); refine's mean error on/off {on['mean']:.3g} / "
            f"{off['all_mean']:.3g} = {ratio_e:.2f} "
            f"(goal ≤ {ERROR_GOAL}: {'met' if ratio_e <= ERROR_GOAL else 'NOT met'}), "
            f"median time {ratio_t:.2f}× (goal ≤ {TIME_GOAL}: {'met' if ratio_t <= TIME_GOAL else 'NOT met'})"
            + (
                ""
                if case["targets_meeting"] is None
                else f"; {case['targets_meeting']} of the targets' own configurations meet themselves"
            )
            + "."
        )
    table = md_table(
        [
            "case",
            "method",
            "meet themselves, off (of them collision-free)",
            "on",
            "ok but meeting, on",
            "mean error off",
            "mean error on",
            "median time off",
            "on",
        ],
        rows,
    )
    return "\n\n".join(
        [
            f"## Self-collision ({title})",
            f"{cfg['targets']} targets per case, problem k solved with seed k by every method, once with "
            "`self_collision=False` and once with `True` (docs/algorithm.md §16). Errors are the mean over "
            "the collision-free answers (off) and over those that also miss themselves (on); times are each "
            "solve's wall time.",
            table,
            "Goals (issue 16):",
            "\n".join(goals),
        ]
    )


PARTS = {
    "self-collision": (lambda cfg: run(cfg, False), lambda r, c: report(r, c, "real targets"), None),
    "self-collision-uniform": (lambda cfg: run(cfg, True), lambda r, c: report(r, c, "uniform targets"), None),
}
