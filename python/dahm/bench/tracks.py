"""Goals chosen with the plan in mind and tracks (docs/algorithm.md
§17.6-17.7): a target frame as a plan's goal from a collision-free start,
and paths of targets (a straight line and a circle) tracked against
independent refine answers of the same targets; every plan re-checked by
dense sampling."""

from __future__ import annotations

import statistics
import time

import numpy as np

import dahm
from dahm.plan import check_plan

from .common import DIMS, FIELDS, case_name, grid, manipulator, md_table, ms, progress
from .plans import DENSE, TIME_GOALS, free_starts, rec, strategy_counts

GOAL_SEEDS = {("2D", "P"): 411, ("2D", "S"): 412, ("3D", "P"): 413, ("3D", "S"): 414}
TRACK_SEEDS = {("2D", "P"): 421, ("2D", "S"): 422, ("3D", "P"): 423, ("3D", "S"): 424}
FOUND_GOAL = 0.95  # plans found to target frames (issue 17)
ERROR_GOAL = 2.0  # a chosen goal's error against plain refine's
SWITCH_GOAL = 0.25  # a track's median switches per target step against independent answers'
PATH_LENGTH = 0.2  # of the reach bound: the line's length and the circle's diameter
TRACK_TOL = (0.005, 0.02)  # (position, angle) of the tracks with a tolerance: a tenth of a link, 1.1 degrees


def run_goals(m, g, count: int, seed: int) -> list[dict]:
    """Plans from collision-free starts to independent real target frames.

    Args:
        m: The manipulator.
        g: The grid.
        count: Problems.
        seed: The seed of the starts and targets.

    Returns:
        A record per problem.
    """
    starts = free_starts(m, g, 2 * count, seed)
    frames, _ = dahm.real_targets(m, g, count, seed + 1)
    out = []
    for k in progress(range(min(count, len(starts))), f"goals {m.dim}D"):
        plain = dahm.solve(m, frames[k], g, method="refine", seed=k)
        t = time.perf_counter()
        p = dahm.plan(m, starts[k], frames[k], g, seed=k)
        seconds = time.perf_counter() - t
        dense = check_plan(m, p, g, samples=DENSE) if p.status == "ok" else None
        assert p.solution is not None
        r = rec(p, int(p.solution.switches_from_start or 0), dense)
        r.update(
            error=p.solution.error,
            plain_error=plain.error,
            plain_free=plain.collision_free,
            plain_differ=int(np.sum(plain.config != starts[k])),
            total_seconds=seconds,
            plain_seconds=plain.online_seconds,
        )
        out.append(r)
    return out


def path(m, g, seed: int, kind: str, count: int) -> tuple[np.ndarray, np.ndarray]:
    """A path of `count` targets near a real target: a straight line from it,
    or a circle through it, of `PATH_LENGTH` times the reach bound, the end's
    rotation held; and the collision-free configuration of its first target.

    Args:
        m: The manipulator.
        g: The grid.
        seed: The seed of the real target.
        kind: "line" or "circle".
        count: Targets.

    Returns:
        (targets (count, d+1, d+1), start (N,)).
    """
    frames, configs = dahm.real_targets(m, g, 1, seed)
    f0, d = frames[0], m.dim
    rng = np.random.default_rng(seed)
    u = rng.normal(size=d)
    u /= np.linalg.norm(u)
    v = rng.normal(size=d)
    v -= (v @ u) * u
    v /= np.linalg.norm(v)
    size = PATH_LENGTH * m.reach
    s = np.linspace(0.0, 1.0, count)
    if kind == "line":
        points = f0[:d, d] + np.outer(s * size, u)
    else:
        angle = 2 * np.pi * s
        points = f0[:d, d] + size / 2 * (np.outer(1 - np.cos(angle), u) + np.outer(np.sin(angle), v))
    targets = np.repeat(f0[None], count, axis=0)
    targets[:, :d, d] = points
    return targets, configs[0]


def run_track(m, g, targets: np.ndarray, start: np.ndarray, tol: tuple[float, float] | None) -> dict:
    """A track of `targets` from `start` against independent refine answers.

    Args:
        m: The manipulator.
        g: The grid.
        targets: The path.
        start: The first target's configuration.
        tol: The tolerance of both, or None.

    Returns:
        The record.
    """
    t = time.perf_counter()
    tr = dahm.track(m, targets, g, start=start, tol=tol)
    seconds = time.perf_counter() - t
    independent = [dahm.solve(m, f, g, method="refine", seed=0, tol=tol) for f in targets]
    before, steps = start, []
    for sol in independent:
        steps.append(int(np.sum(sol.config != before)))
        before = sol.config
    dense = sum(check_plan(m, p, g, samples=DENSE) is not None for p in tr.plans if p.status == "ok")
    return dict(
        status=tr.status,
        proven=bool(tr.plans[-1].proven) if tr.status != "ok" else None,
        taken=len(tr.plans),
        count=len(targets),
        errors=[float(e) for e in tr.errors],
        switches=[int(x) for x in tr.switches_per_target],
        differ=[int(s.switches_from_start or 0) for s in tr.solutions],
        independent_errors=[s.error for s in independent],
        independent_free=sum(s.collision_free for s in independent),
        independent_steps=steps,
        seconds=seconds,
        dense=dense,
    )


def run(cfg) -> dict:
    """The part: goals and tracks on the paper's four cases.

    Args:
        cfg: The run's settings.

    Returns:
        The results, JSON-ready.
    """
    out = {}
    count = cfg["targets"]
    path_targets = 50 if count >= 20 else 10
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            goals = run_goals(m, g, count, GOAL_SEEDS[(dim, field)])
            tracks = {}
            for kind in ("line", "circle"):
                targets, start = path(m, g, TRACK_SEEDS[(dim, field)], kind, path_targets)
                tracks[kind] = run_track(m, g, targets, start, None)
                tracks[f"{kind}, tol"] = run_track(m, g, targets, start, TRACK_TOL)
            out[f"{dim}-{field}"] = dict(dim=dim, field=field, goals=goals, tracks=tracks)
    return out


def _median(records: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in records) if records else float("nan")


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def report(res: dict, cfg) -> str:
    """The part's page."""
    goal_rows, track_rows, verdicts = [], [], []
    for case in res.values():
        label = case_name(case["dim"], case["field"])
        goals = case["goals"]
        ok = [r for r in goals if r["status"] == "ok"]
        found = len(ok) / len(goals) if goals else float("nan")
        ratio = [r["error"] / r["plain_error"] for r in goals if r["plain_error"] > 0]
        median_ratio = statistics.median(ratio) if ratio else float("nan")
        worst_ratio = max(ratio) if ratio else float("nan")
        t = statistics.median(r["seconds"] for r in goals) if goals else float("nan")
        dense = sum(r["dense"] is not None for r in goals)
        goal_rows.append(
            [
                label,
                f"{len(ok)}/{len(goals)}",
                sum(r["status"] != "ok" and bool(r["proven"]) for r in goals),
                f"{_median(goals, 'error'):.2e} / {_median(goals, 'plain_error'):.2e}",
                f"{median_ratio:.2f} / {worst_ratio:.2f}",
                f"{_median(goals, 'differ'):g} / {_median(goals, 'plain_differ'):g}",
                ms(t),
                ms(statistics.median(r["total_seconds"] for r in goals)),
                strategy_counts(ok),
                dense,
            ]
        )
        verdicts.append(
            f"- {label}, target frames: plans found {found:.0%} "
            f"(goal ≥ {FOUND_GOAL:.0%}: {_met(found >= FOUND_GOAL)}); "
            f"goal error ≤ {ERROR_GOAL}× plain refine's: {sum(x <= ERROR_GOAL for x in ratio)} of {len(ratio)} "
            f"({_met(all(x <= ERROR_GOAL for x in ratio))}); median planning time {ms(t)} ms "
            f"(goal ≤ {TIME_GOALS[case['dim']] * 1e3:g} ms: {_met(t <= TIME_GOALS[case['dim']])}); "
            f"dense re-checks that found a collision: {dense}."
        )
        for kind, tr in case["tracks"].items():
            steps = tr["switches"][1:]  # target steps (the first leg leaves the start)
            ind = tr["independent_steps"][1 : len(tr["switches"])]
            med, med_ind = (
                (statistics.median(steps) if steps else float("nan")),
                (statistics.median(ind) if ind else float("nan")),
            )
            err = statistics.mean(tr["errors"]) if tr["errors"] else float("nan")
            err_ind = statistics.mean(tr["independent_errors"][: tr["taken"]])
            track_rows.append(
                [
                    label,
                    kind,
                    f"{tr['taken']}/{tr['count']} ({tr['status']})",
                    f"{err:.2e} / {err_ind:.2e}",
                    f"{med:g} / {med_ind:g}",
                    f"{sum(steps)} / {sum(ind)}",
                    f"{tr['seconds']:.1f}",
                    tr["dense"],
                ]
            )
            share = med / med_ind if med_ind else float("nan")
            whole = tr["taken"] == tr["count"] and tr["status"] == "ok"
            why = (
                "" if whole else (" (its last leg proven impossible)" if tr["proven"] else " (undecided at the limit)")
            )
            verdicts.append(
                f"- {label}, {kind}: {tr['taken']} of {tr['count']} targets planned{why} (goal all: {_met(whole)}); "
                f"mean error {err:.2e} against "
                f"{err_ind:.2e} (goal ≤ {ERROR_GOAL}×: {_met(err <= ERROR_GOAL * err_ind)}); median switches per "
                f"target step {med:g} against {med_ind:g} for independent answers ({share:.0%}; goal ≤ "
                f"{SWITCH_GOAL:.0%}: {_met(whole and share <= SWITCH_GOAL)})."
            )
    return "\n\n".join(
        [
            "## Goals chosen with the plan in mind, and tracks",
            f"Target frames: {cfg['targets']} problems per case, the start a real target's configuration that "
            "misses itself, the target an independent real target; `dahm.plan` to the frame (refine, default "
            "options: the search toward the target from the start, then a plan to the goal chosen toward the "
            "start, §17.6; *strategies* says which found each plan: toward-target, or the planner's own to the "
            "chosen goal) against `dahm.solve` (refine) of the same target. "
            "Tracks: a straight line and a circle of "
            f"{PATH_LENGTH:g}× the reach bound (length, diameter) through a real target, the end's rotation held, "
            "from that target's configuration; `dahm.track` (refine) against independent refine answers of the "
            "same targets (their consecutive differing modules), without a tolerance and with "
            f"tol = {TRACK_TOL} (both sides). Every plan re-checked by "
            f"dense sampling ({DENSE} instants a step).",
            md_table(
                [
                    "case",
                    "plans found",
                    "proven none",
                    "median error chosen / plain",
                    "error ratio median / worst",
                    "median modules differing chosen / plain",
                    "median plan time (ms)",
                    "median total (ms)",
                    "strategies",
                    "dense collisions",
                ],
                goal_rows,
            ),
            md_table(
                [
                    "case",
                    "path",
                    "targets planned",
                    "mean error track / independent",
                    "median switches per step track / independent",
                    "total switches track / independent",
                    "time (s)",
                    "dense collisions",
                ],
                track_rows,
            ),
            "Goals (issue 17):",
            "\n".join(verdicts),
        ]
    )


PARTS = {"track": (run, report, None)}
