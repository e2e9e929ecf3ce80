"""Beyond the paper: method="refine" (docs/algorithm.md §11) against the
paper method, the GA, seeded restarts of the paper method and the
multi-module method, on the Table 2 protocol and on a second target
distribution, and refine's error against time over its budget."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

import dahm

from .common import (
    DIMS,
    FIELDS,
    ITERATIONS,
    MAX_LOOPS,
    RESTART_SEED_STRIDE,
    TABLE2_SEEDS,
    WEIGHT,
    case_name,
    grid,
    manipulator,
    md_table,
    ms,
    progress,
)

RESTARTS = 16  # "restarts": the best of this many paper runs
MULTI_K = 3
DEFAULT_BUDGET = dahm._core.DEFAULT_BUDGET  # refine's default
TEN_X = 10 * DEFAULT_BUDGET
FULL_BUDGETS = (
    2_000,
    5_000,
    10_000,
    20_000,
    50_000,
    100_000,
    200_000,
    400_000,
    1_000_000,
    TEN_X,
    5_000_000,
    10_000_000,
)
QUICK_BUDGETS = (10_000, 200_000)
UNIFORM_SEEDS = {("2D", "P"): 301, ("2D", "S"): 302, ("3D", "P"): 303, ("3D", "S"): 304}
# A third target set (real targets, seeds that no test and no other part uses).
FRESH_SEEDS = {("2D", "P"): 611, ("2D", "S"): 612, ("3D", "P"): 613, ("3D", "S"): 614}
# The goals of issue 7: mean error of refine per dimension.
GOALS = {"2D": 0.001, "3D": 0.01}
# The goals of issue 19: mean error at the default budget and at ten times it,
# the worst answer against the case's mean, refine's median time against the GA's.
GOALS_DEFAULT = {"2D": 3e-4, "3D": 0.005}
GOALS_TEN_X = {"2D": 1e-4, "3D": 0.003}
WORST_RATIO = 5.0
TIME_RATIO = 0.6
# The spacing of reachable end frames near a target, by sampling (first targets of each case).
LIMIT_TARGETS = 10
LIMIT_SAMPLES = 200_000
LIMIT_NEAR = 100
METHODS = ("paper", "ga", "restarts", "multi-module", "refine")


def rec(sol, seconds: float | None = None) -> dict:
    """A solution as a record of the raw results.

    Args:
        sol: The solution.
        seconds: Its wall time, if measured outside the solve.

    Returns:
        The record.
    """
    return dict(
        error=sol.error,
        collision_free=sol.collision_free,
        self_collision_free=sol.self_collision_free,
        status=sol.status,
        online_seconds=sol.online_seconds if seconds is None else seconds,
        evaluations=sol.evaluations,
    )


def solve_all(m, g, frames, budgets=()) -> dict:
    """Every method on every target (problem k with seed k), one after another.

    Args:
        m: The manipulator.
        g: The grid.
        frames: The targets.
        budgets: Refine's budgets to sweep besides its default.

    Returns:
        The records by method (and by budget for refine).
    """
    out: dict[str, Any] = {name: [] for name in (*METHODS, "paper-same")}
    out["sweep"] = {b: [] for b in budgets}
    t = time.perf_counter()
    dahm.solve(m, frames[0], g, method="refine", seed=0)
    out["first_call_seconds"] = time.perf_counter() - t  # includes the tail table's build when not yet cached
    for k, target in enumerate(progress(frames, "beyond")):
        kw: dict[str, Any] = dict(iterations=ITERATIONS, weight=WEIGHT, max_loops=MAX_LOOPS)
        out["paper"].append(rec(dahm.solve(m, target, g, method="paper", seed=k, **kw)))
        # The paper method with refine's collision test (the chain itself too): the start refine promises to beat.
        out["paper-same"].append(rec(dahm.solve(m, target, g, method="paper", seed=k, self_collision=True, **kw)))
        out["ga"].append(rec(dahm.solve(m, target, g, method="ga", weight=WEIGHT, seed=k)))
        runs = [
            dahm.solve(m, target, g, method="paper", seed=k + RESTART_SEED_STRIDE * r, **kw) for r in range(RESTARTS)
        ]
        ok = [s for s in runs if s.collision_free]
        best = min(ok, key=lambda s: s.error) if ok else runs[0]
        out["restarts"].append(rec(best, sum(s.online_seconds for s in runs)))
        out["multi-module"].append(rec(dahm.solve(m, target, g, method="multi-module", k=MULTI_K, seed=k, **kw)))
        out["refine"].append(rec(dahm.solve(m, target, g, method="refine", seed=k)))
        for b in budgets:
            out["sweep"][b].append(rec(dahm.solve(m, target, g, method="refine", seed=k, budget=b)))
    return out


def uniform_targets(m, g, count: int, seed: int) -> np.ndarray:
    """End frames of uniform random configurations, kept only if collision-free.

    Args:
        m: The manipulator.
        g: The grid.
        count: The number of targets.
        seed: The seed of the draws.

    Returns:
        (count, d+1, d+1) frames.
    """
    rng = np.random.default_rng(seed)
    sizes = np.array(m.module_configs)
    frames = []
    for _ in range(2000 * count):
        config = (rng.random(len(sizes)) * sizes).astype(int)
        if g.first_collision(m, config) is None:
            frames.append(m.forward(config))
            if len(frames) == count:
                break
    return np.array(frames)


def limit_estimates(m, g, frames, seed: int) -> list[dict]:
    """The spacing of reachable collision-free end frames near each target,
    by sampling: the distance R to the LIMIT_NEAR-th nearest of LIMIT_SAMPLES
    uniform random configurations that are collision-free (the obstacles and
    the chain itself), scaled to the whole configuration space (J^N
    configurations) by the end frame's degrees of freedom k (3 in 2D, 6 in
    3D): the radius within which one configuration in all would be expected,
    ``R · (J^N · LIMIT_NEAR / LIMIT_SAMPLES)^(-1/k)``. The local exponent
    measured between the LIMIT_NEAR/10-th and LIMIT_NEAR-th nearest says how
    far the count grows like r^k at that scale.

    Args:
        m: The manipulator.
        g: The grid.
        frames: The targets.
        seed: The seed of the sampled configurations.

    Returns:
        Per target: radius, spacing, exponent, free fraction.
    """
    rng = np.random.default_rng(seed)
    sizes = np.array(m.module_configs)
    configs = (rng.random((LIMIT_SAMPLES, len(sizes))) * sizes).astype(np.int64)
    total = float(np.prod(sizes.astype(float)))
    dof = 3 if m.dim == 2 else 6
    out = []
    for target in frames:
        ev = dahm.evaluate(m, target, configs, g, self_collision=True)
        free = (np.asarray(ev.penalty) == 0) & np.asarray(ev.self_collision_free)
        d = np.sort(np.asarray(ev.distance)[free])
        if len(d) < LIMIT_NEAR:
            out.append(dict(radius=float("nan"), spacing=float("nan"), exponent=float("nan"), free=float(free.mean())))
            continue
        r, r10 = float(d[LIMIT_NEAR - 1]), float(d[LIMIT_NEAR // 10 - 1])
        exponent = float(np.log(10) / np.log(r / r10)) if r > r10 > 0 else float("nan")
        scale = total * LIMIT_NEAR / LIMIT_SAMPLES
        out.append(
            dict(
                radius=r,
                spacing=r * scale ** (-1 / dof),
                spacing_local=r * scale ** (-1 / exponent) if exponent == exponent else float("nan"),
                exponent=exponent,
                free=float(free.mean()),
            )
        )
    return out


def run_real(cfg, seeds: dict, sweep: bool) -> dict:
    """Every method on real targets, refine over its budget if `sweep`.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).
        seeds: The real targets' seed per case.
        sweep: Whether to sweep refine's budget and estimate the limit near the targets.

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    budgets = (QUICK_BUDGETS if cfg["targets"] <= 10 else FULL_BUDGETS) if sweep else ()  # the quick run has 10
    out = {}
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            seed = seeds[(dim, field)]
            frames, _ = dahm.real_targets(m, g, cfg["targets"], seed)
            case = dict(dim=dim, field=field, seed=seed, budgets=list(budgets), **solve_all(m, g, frames, budgets))
            if sweep:
                count = min(LIMIT_TARGETS, len(frames), 2 if cfg["targets"] <= 10 else LIMIT_TARGETS)
                case["limit"] = limit_estimates(m, g, frames[:count], seed)
            out[f"{dim}-{field}"] = case
    return out


def run_beyond(cfg) -> dict:
    """Every method on the paper's real targets, refine over its budget.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    return run_real(cfg, TABLE2_SEEDS, sweep=True)


def run_fresh(cfg) -> dict:
    """Every method on real targets of seeds no test uses (the third set).

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    return run_real(cfg, FRESH_SEEDS, sweep=False)


def run_uniform(cfg) -> dict:
    """Every method on targets of uniform random configurations.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    out = {}
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            seed = UNIFORM_SEEDS[(dim, field)]
            frames = uniform_targets(m, g, cfg["targets"], seed)
            out[f"{dim}-{field}"] = dict(dim=dim, field=field, seed=seed, budgets=[], **solve_all(m, g, frames))
    return out


def acceptable(r: dict, itself: bool) -> bool:
    """Whether an answer is acceptable: collision-free (and, if `itself`, free of the chain itself).

    Args:
        r: The record.
        itself: Whether meeting the chain itself makes it unacceptable (refine's rule).

    Returns:
        The verdict.
    """
    return bool(r["collision_free"] and (r.get("self_collision_free", True) or not itself))


def stats(recs: list[dict], itself: bool = False) -> dict:
    """The statistics of one method's records.

    Args:
        recs: The records.
        itself: Whether an answer that meets the chain itself is unacceptable
            (refine's rule; the paper's own counts only the obstacles).

    Returns:
        Unacceptable answers, error (mean, median, 95th percentile and max of
        the acceptable ones, max over mean), time (median, 95th percentile)
        and mean evaluations.
    """
    acc = np.array([r["error"] for r in recs if acceptable(r, itself)])
    times = np.array([r["online_seconds"] for r in recs])

    def q(a: np.ndarray, p: float) -> float:
        return float(np.percentile(a, p)) if len(a) else float("nan")

    return dict(
        n=len(recs),
        unacceptable=len(recs) - len(acc),
        mean=float(acc.mean()) if len(acc) else float("nan"),
        median=q(acc, 50),
        p95=q(acc, 95),
        max=float(acc.max()) if len(acc) else float("nan"),
        ratio=float(acc.max() / acc.mean()) if len(acc) and acc.mean() > 0 else float("nan"),
        t_median=q(times, 50),
        t_p95=q(times, 95),
        evaluations=statistics.fmean(r["evaluations"] for r in recs) if recs else float("nan"),
    )


def e(x: float) -> str:
    """An error with four significant digits, or "–".

    Args:
        x: The error.

    Returns:
        The text.
    """
    return "–" if x != x else f"{x:.2e}"


def methods_table(res: dict) -> tuple[str, list[str]]:
    """The methods compared, one row per method and case.

    Args:
        res: The part's results.

    Returns:
        (the table, the notes under it).
    """
    head = [
        "case",
        "method",
        "n",
        "error mean",
        "median",
        "p95",
        "max",
        "max/mean",
        "unacceptable",
        "time median (ms)",
        "time p95 (ms)",
        "evaluations (mean)",
    ]
    rows, verdicts = [], []
    for c in res.values():
        s = {name: stats(c[name], itself=name == "refine") for name in METHODS}
        for name in METHODS:
            x = s[name]
            rows.append(
                [
                    f"{case_name(c['dim'], c['field'])} (seed {c['seed']})",
                    name,
                    x["n"],
                    e(x["mean"]),
                    e(x["median"]),
                    e(x["p95"]),
                    e(x["max"]),
                    f"{x['ratio']:.1f}",
                    x["unacceptable"],
                    ms(x["t_median"]),
                    ms(x["t_p95"]),
                    f"{x['evaluations']:.0f}",
                ]
            )
        r, ga = s["refine"], s["ga"]
        goal = GOALS[c["dim"]]
        verdicts.append(
            f"- {case_name(c['dim'], c['field'])}: refine mean error {e(r['mean'])} (goal ≤ {goal}: "
            f"{'met' if r['mean'] <= goal else 'MISSED'}), unacceptable {r['unacceptable']} (goal 0: "
            f"{'met' if r['unacceptable'] == 0 else 'MISSED'}), median time {ms(r['t_median'])} ms against GA "
            f"{ms(ga['t_median'])} ms, ratio {r['t_median'] / ga['t_median']:.2f} (goal ≤ 1: "
            f"{'met' if r['t_median'] <= ga['t_median'] else 'MISSED'}); first refine call of the case "
            f"{ms(c['first_call_seconds'])} ms (the tail table's build included when not cached)."
        )
    return md_table(head, rows), verdicts


def sweep_table(res: dict) -> str:
    """Refine's error and time over its budget.

    Args:
        res: The part's results.

    Returns:
        The table.
    """
    head = [
        "case",
        "budget",
        "error mean",
        "median",
        "p95",
        "max",
        "max/mean",
        "unacceptable",
        "time median (ms)",
        "evaluations (mean)",
    ]
    rows = []
    for c in res.values():
        for b in c["budgets"]:
            x = stats(c["sweep"][b], itself=True)
            rows.append(
                [
                    case_name(c["dim"], c["field"]),
                    b,
                    e(x["mean"]),
                    e(x["median"]),
                    e(x["p95"]),
                    e(x["max"]),
                    f"{x['ratio']:.1f}",
                    x["unacceptable"],
                    ms(x["t_median"]),
                    f"{x['evaluations']:.0f}",
                ]
            )
    return md_table(head, rows)


def versus_paper(c: dict, key: str) -> dict:
    """Refine at each budget of the sweep (and its default) against the
    paper method's answer on the problems where that answer is free of the
    obstacles and of the chain itself.

    Args:
        c: A case's results.
        key: "paper" (the paper's own collision test) or "paper-same" (refine's).

    Returns:
        compared / worse: all (problem, budget) pairs; covered / covered_worse:
        those whose budget covers the paper's own evaluations; worst: the
        largest error ratio refine / paper among the worse ones, with its budget.
    """
    compared = worse_count = covered_count = covered_worse = 0
    worst: tuple[float, int | None] = (1.0, None)
    runs = [(b, c["sweep"][b]) for b in c["budgets"]] + [(DEFAULT_BUDGET, c["refine"])]
    for k, p in enumerate(c[key]):
        if not acceptable(p, True):
            continue
        for b, recs in runs:
            r = recs[k]
            worse = not acceptable(r, True) or r["error"] > p["error"] + 1e-12
            covered = b >= p["evaluations"]
            compared += 1
            worse_count += worse
            covered_count += covered
            covered_worse += worse and covered
            if worse:
                ratio = r["error"] / p["error"] if acceptable(r, True) and p["error"] > 0 else float("inf")
                if ratio > worst[0]:
                    worst = (ratio, b)
    return dict(compared=compared, worse=worse_count, covered=covered_count, covered_worse=covered_worse, worst=worst)


def curve_against_points(c: dict) -> list[tuple[str, float, float, float]]:
    """The sweep's curve (mean error against median time, log-log between
    its points) at the time of each other method whose median time is at or
    above the paper method's. Only budgets whose answers are all acceptable
    make the curve (a mean over fewer answers is no point of it); past its
    last point the curve keeps that point's error.

    Args:
        c: A case's results.

    Returns:
        (method, its median time, its mean error, the curve's error there; NaN
        where the curve has not begun).
    """
    sweep = (stats(c["sweep"][b], itself=True) for b in c["budgets"])
    pts = sorted((x["t_median"], x["mean"]) for x in sweep if x["unacceptable"] == 0)
    t_paper = stats(c["paper"])["t_median"]
    out = []
    for name in ("paper", "ga", "restarts", "multi-module"):
        x = stats(c[name])
        t = x["t_median"]
        if t < t_paper:
            continue
        if not pts or t < pts[0][0]:
            curve = float("nan")
        elif t >= pts[-1][0]:
            curve = pts[-1][1]
        else:
            i = max(j for j in range(len(pts)) if pts[j][0] <= t)
            (t0, e0), (t1, e1) = pts[i], pts[i + 1]
            f = (np.log(t) - np.log(t0)) / (np.log(t1) - np.log(t0)) if t1 > t0 else 0.0
            curve = float(np.exp(np.log(e0) + f * (np.log(e1) - np.log(e0))))
        out.append((name, t, x["mean"], curve))
    return out


def verdict(ok: bool) -> str:
    """ "met" or "MISSED".

    Args:
        ok: Whether the goal is met.

    Returns:
        The word.
    """
    return "met" if ok else "MISSED"


def goals19_table(res: dict, sweep: bool) -> str:
    """The goals of issue 19, one row per case.

    Args:
        res: The part's results.
        sweep: Whether the part swept refine's budget.

    Returns:
        The table.
    """
    head = ["case", "default mean (goal)", "worst / mean (≤ 5)", "refine / GA median time (≤ 0.6)"]
    if sweep:
        head += ["10× budget mean (goal)", "worse than the paper's free answer", "curve below the other methods"]
    rows = []
    for c in res.values():
        r, ga = stats(c["refine"], itself=True), stats(c["ga"])
        dim = c["dim"]
        ratio = r["t_median"] / ga["t_median"]
        row = [
            case_name(dim, c["field"]),
            f"{e(r['mean'])} (≤ {GOALS_DEFAULT[dim]:g}: {verdict(r['mean'] <= GOALS_DEFAULT[dim])})",
            f"{e(r['max'])} / {e(r['mean'])} = {r['ratio']:.1f} ({verdict(r['ratio'] <= WORST_RATIO)})",
            f"{ms(r['t_median'])} / {ms(ga['t_median'])} ms = {ratio:.2f} ({verdict(ratio <= TIME_RATIO)})",
        ]
        if sweep:
            ten = stats(c["sweep"][TEN_X], itself=True) if TEN_X in c["sweep"] else None
            row.append(
                "–"
                if ten is None
                else f"{e(ten['mean'])} (≤ {GOALS_TEN_X[dim]:g}: {verdict(ten['mean'] <= GOALS_TEN_X[dim])})"
            )
            own, same = versus_paper(c, "paper"), versus_paper(c, "paper-same")
            row.append(
                f"paper's test: {own['worse']} of {own['compared']} ({own['covered_worse']} of {own['covered']} "
                f"covered); refine's test: {same['worse']} of {same['compared']} ({same['covered_worse']} of "
                f"{same['covered']} covered) ({verdict(own['worse'] == 0 and same['worse'] == 0)})"
            )
            pts = curve_against_points(c)
            full = [x for x in (stats(c["sweep"][b], itself=True) for b in c["budgets"]) if x["unacceptable"] == 0]
            first = min((x["t_median"] for x in full), default=float("nan"))
            below = [(n, t, m_, cv) for n, t, m_, cv in pts if cv == cv and cv <= m_]
            text = "; ".join(f"{n} {ms(t)} ms: {e(cv) if cv == cv else 'not begun'} vs {e(m_)}" for n, t, m_, cv in pts)
            row.append(f"curve from {ms(first)} ms; {text} ({verdict(len(below) == len(pts))})")
        rows.append(row)
    return md_table(head, rows)


def limit_table(res: dict) -> str:
    """The spacing of reachable end frames near the targets and refine's answers against it.

    Args:
        res: The part's results.

    Returns:
        The table.
    """
    head = [
        "case",
        "targets",
        "free samples",
        "R (100th nearest free sample)",
        "local exponent (nominal)",
        "spacing estimate: median (range)",
        "with the local exponent: median",
        "refine at 200k: median error / spacing",
        "refine at 10^7: median error / spacing",
    ]
    rows = []
    for c in res.values():
        lim = c.get("limit") or []
        sp = np.array([x["spacing"] for x in lim])
        if not len(sp) or np.isnan(sp).all():
            continue
        n = len(lim)
        big = max(c["budgets"]) if c["budgets"] else None

        def rel(recs):
            return float(np.median([recs[k]["error"] / sp[k] for k in range(n)]))

        rows.append(
            [
                case_name(c["dim"], c["field"]),
                n,
                f"{np.median([x['free'] for x in lim]):.2%}",
                e(float(np.median([x["radius"] for x in lim]))),
                f"{np.nanmedian([x['exponent'] for x in lim]):.1f} ({3 if c['dim'] == '2D' else 6})",
                f"{e(float(np.median(sp)))} ({e(float(sp.min()))} – {e(float(sp.max()))})",
                e(float(np.nanmedian([x["spacing_local"] for x in lim]))),
                f"{rel(c['refine']):.3g}",
                f"{rel(c['sweep'][big]):.3g}" if big else "–",
            ]
        )
    return md_table(head, rows)


def report_beyond(res: dict, cfg) -> str:
    """The beyond part's tables.

    Args:
        res: The part's results (what its run returned).
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The part's markdown.
    """
    table, verdicts = methods_table(res)
    return "\n".join(
        [
            "## Beyond the paper: refine against the other methods (Table 2 protocol)",
            "",
            f"Each case: {cfg['targets']} real targets (`dahm.real_targets`, the Table 2 seeds), problem k solved with "
            f"`seed=k`, one after another in one process. paper: iterations={ITERATIONS}, W={WEIGHT}, "
            f"max_loops={MAX_LOOPS}; ga: the GA baseline; restarts: the best collision-free answer of {RESTARTS} "
            "paper "
            f"runs with seeds k + {RESTART_SEED_STRIDE}·r (time: their sum); multi-module: k={MULTI_K}; refine: its "
            "defaults (budget 200000 evaluations, 8 paper starts). "
            "Errors over the acceptable (collision-free) answers; "
            "time = `online_seconds` (for the GA the same field).",
            "",
            table,
            "",
            "Goals (issue 7):",
            "",
            *verdicts,
            "",
            "Goals (issue 19; refine's answers acceptable only when free of the chain itself too; the paper's answer "
            "is compared where it is free of both; a budget *covers* the paper's answer when it is at least the "
            "paper's own evaluations):",
            "",
            goals19_table(res, sweep=True),
            "",
            "refine over its budget (the same targets and seeds):",
            "",
            sweep_table(res),
            "",
            "The limit near a target: the spacing of reachable collision-free end frames, estimated by sampling "
            f"({LIMIT_SAMPLES} uniform random configurations per case, the first targets of each case): R is the "
            f"distance to the {LIMIT_NEAR}-th nearest collision-free sample, scaled to all J^N configurations by the "
            "end frame's degrees of freedom k (3 in 2D, 6 in 3D), `R·(J^N·100/samples)^(-1/k)`; the local exponent "
            "(between the 10th and 100th nearest) shows how far the count grows like r^k at that scale; the "
            "estimate is an extrapolation over orders of magnitude, and the spacing with the local exponent in "
            "place of k shows how much it depends on k. Every real target is reached exactly by the "
            "configuration that generated it, so the true optimum is 0; the spacing is how near other reachable "
            "frames lie, the accuracy one can hope for where the target is not itself reached.",
            "",
            limit_table(res),
            "",
            "Figure `beyond-budget.png`: refine's mean, median and worst error against its budget, the goals and the "
            "spacing estimate.",
        ]
    )


def report_uniform(res: dict, cfg) -> str:
    """The uniform-targets part's table.

    Args:
        res: The part's results (what its run returned).
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The part's markdown.
    """
    table, verdicts = methods_table(res)
    return "\n".join(
        [
            "## Beyond the paper: a second target distribution",
            "",
            f"Each case: {cfg['targets']} end frames of uniform random configurations kept only if collision-free "
            "(NumPy `default_rng(seed)`, the seeds shown), otherwise as the Table 2 protocol above.",
            "",
            table,
            "",
            *verdicts,
            "",
            "Goals (issue 19):",
            "",
            goals19_table(res, sweep=False),
        ]
    )


def report_fresh(res: dict, cfg) -> str:
    """The third target set's table.

    Args:
        res: The part's results (what its run returned).
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The part's markdown.
    """
    table, verdicts = methods_table(res)
    seeds = ", ".join(f"{case_name(d, f)} {s}" for (d, f), s in FRESH_SEEDS.items())
    return "\n".join(
        [
            "## Beyond the paper: a third target set (new seeds)",
            "",
            f"Each case: {cfg['targets']} real targets drawn with seeds that no test and no other part uses ({seeds}), "
            "otherwise as the Table 2 protocol above.",
            "",
            table,
            "",
            *verdicts,
            "",
            "Goals (issue 19):",
            "",
            goals19_table(res, sweep=False),
        ]
    )


def plot_budget(res: dict, path: Path) -> None:
    """Refine's error against its budget (mean, median, worst), with the
    goals and the spacing estimate, one panel per case.

    Args:
        res: The part's results.
        path: The PNG file to write.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, c in zip(axes.flat, res.values()):
        b = c["budgets"]
        xs = [stats(c["sweep"][x], itself=True) for x in b]
        ax.plot(b, [x["mean"] for x in xs], "o-", label="mean (of the acceptable answers)")
        for budget, x in zip(b, xs):
            if x["unacceptable"]:
                ax.annotate(
                    f"{x['unacceptable']} unacc.",
                    (budget, x["mean"]),
                    textcoords="offset points",
                    xytext=(4, -10),
                    fontsize=7,
                )
        ax.plot(b, [x["median"] for x in xs], "s--", label="median")
        ax.plot(b, [x["max"] for x in xs], "^:", label="worst")
        dim = c["dim"]
        ax.plot([DEFAULT_BUDGET], [GOALS_DEFAULT[dim]], "k_", markersize=18, label="goal at the default budget")
        ax.plot([TEN_X], [GOALS_TEN_X[dim]], "r_", markersize=18, label="goal at 10× the default")
        sp = [x["spacing"] for x in c.get("limit") or [] if x["spacing"] == x["spacing"]]
        if sp:
            ax.axhline(
                float(np.median(sp)), color="gray", linestyle="--", linewidth=1, label="spacing estimate (median)"
            )
        paper = stats(c["paper-same"], itself=True)["mean"]
        ax.axhline(paper, color="tab:brown", linestyle=":", linewidth=1, label="paper (same test), mean")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("budget (evaluations, log)")
        ax.set_ylabel("error (log)")
        ax.set_title(f"{case_name(dim, c['field'])}, n={len(c['refine'])}", fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("refine: error against budget", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_beyond(res: dict, path: Path) -> None:
    """Error against median time: refine over its budget (a line), the other
    methods as points, one panel per case.

    Args:
        res: The part's results.
        path: The PNG file to write.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, c in zip(axes.flat, res.values()):
        sweep = [stats(c["sweep"][b], itself=True) for b in c["budgets"]]
        ax.plot(
            [x["t_median"] * 1e3 for x in sweep],
            [x["mean"] for x in sweep],
            "o-",
            color="tab:blue",
            label="refine, budget sweep",
        )
        for b, x in zip(c["budgets"], sweep):
            ax.annotate(
                f"{b // 1000}k" + (f" ({x['unacceptable']} unacc.)" if x["unacceptable"] else ""),
                (x["t_median"] * 1e3, x["mean"]),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=7,
            )
        for name, style in (("paper", "s"), ("ga", "^"), ("restarts", "D"), ("multi-module", "v"), ("refine", "*")):
            x = stats(c[name], itself=name == "refine")
            ax.plot(
                [x["t_median"] * 1e3],
                [x["mean"]],
                style,
                markersize=9 if name == "refine" else 7,
                label=f"{name} ({x['unacceptable']} unacc.)",
            )
        ax.axhline(GOALS[c["dim"]], color="gray", linestyle=":", linewidth=1, label="goal")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("median online time per problem (ms, log)")
        ax.set_ylabel("mean error over acceptable answers (log)")
        ax.set_title(f"{case_name(c['dim'], c['field'])}, n={len(c['refine'])}", fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("refine: error against time over its budget, other methods as points", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    plot_budget(res, path.with_name("beyond-budget.png"))


PARTS = {
    "beyond": (run_beyond, report_beyond, plot_beyond),
    "beyond-uniform": (run_uniform, report_uniform, None),
    "beyond-fresh": (run_fresh, report_fresh, None),
}
