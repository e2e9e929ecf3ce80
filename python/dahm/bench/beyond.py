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
FULL_BUDGETS = (2_000, 5_000, 10_000, 20_000, 50_000, 100_000, 200_000, 400_000)
QUICK_BUDGETS = (10_000, 200_000)
UNIFORM_SEEDS = {("2D", "P"): 301, ("2D", "S"): 302, ("3D", "P"): 303, ("3D", "S"): 304}
# The goals of issue 7: mean error of refine per dimension.
GOALS = {"2D": 0.001, "3D": 0.01}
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
    out: dict[str, Any] = {name: [] for name in METHODS}
    out["sweep"] = {b: [] for b in budgets}
    t = time.perf_counter()
    dahm.solve(m, frames[0], g, method="refine", seed=0)
    out["first_call_seconds"] = time.perf_counter() - t  # includes the tail table's build when not yet cached
    for k, target in enumerate(progress(frames, "beyond")):
        kw: dict[str, Any] = dict(iterations=ITERATIONS, weight=WEIGHT, max_loops=MAX_LOOPS)
        out["paper"].append(rec(dahm.solve(m, target, g, method="paper", seed=k, **kw)))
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


def run_beyond(cfg) -> dict:
    """Every method on the paper's real targets, refine over its budget.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    budgets = QUICK_BUDGETS if cfg["targets"] <= 10 else FULL_BUDGETS  # the quick run has 10 targets
    out = {}
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            seed = TABLE2_SEEDS[(dim, field)]
            frames, _ = dahm.real_targets(m, g, cfg["targets"], seed)
            out[f"{dim}-{field}"] = dict(
                dim=dim, field=field, seed=seed, budgets=list(budgets), **solve_all(m, g, frames, budgets)
            )
    return out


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


def stats(recs: list[dict]) -> dict:
    """The statistics of one method's records.

    Args:
        recs: The records.

    Returns:
        Unacceptable answers, error (mean, median, 95th percentile and max of
        the acceptable ones), time (median, 95th percentile) and mean evaluations.
    """
    acc = np.array([r["error"] for r in recs if r["collision_free"]])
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
        "unacceptable",
        "time median (ms)",
        "time p95 (ms)",
        "evaluations (mean)",
    ]
    rows, verdicts = [], []
    for c in res.values():
        s = {name: stats(c[name]) for name in METHODS}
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
    head = ["case", "budget", "error mean", "median", "p95", "unacceptable", "time median (ms)", "evaluations (mean)"]
    rows = []
    for c in res.values():
        for b in c["budgets"]:
            x = stats(c["sweep"][b])
            rows.append(
                [
                    case_name(c["dim"], c["field"]),
                    b,
                    e(x["mean"]),
                    e(x["median"]),
                    e(x["p95"]),
                    x["unacceptable"],
                    ms(x["t_median"]),
                    f"{x['evaluations']:.0f}",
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
            "refine over its budget (the same targets and seeds):",
            "",
            sweep_table(res),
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
        ]
    )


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
        sweep = [stats(c["sweep"][b]) for b in c["budgets"]]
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
            x = stats(c[name])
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


PARTS = {
    "beyond": (run_beyond, report_beyond, plot_beyond),
    "beyond-uniform": (run_uniform, report_uniform, None),
}
