"""The paper's numerical results [4.2]: Table 2, Figure 9, Figure 10, a
speed comparison with the plain-Python reference, and seeded restarts."""

from __future__ import annotations

import statistics
import time
from collections import Counter
from pathlib import Path

import numpy as np

import dahm
from dahm import reference as ref

from .common import (
    DIMS,
    DIVISIONS,
    FIELDS,
    FIG9_METHODS,
    FIG9_SEEDS,
    HALF_SIZE,
    ITERATIONS,
    MAX_LOOPS,
    N_MODULES,
    PAPER_TABLE2,
    RESTART_SEED_STRIDE,
    SPEED_MAX_LOOPS,
    TABLE2_SEEDS,
    WEIGHT,
    case_name,
    grid,
    manipulator,
    md_table,
    ms,
    num,
    progress,
    record,
    status_cell,
    summary,
    timed_offline,
)

# ---------------------------------------------------------------- the parts


def obstacle_cases(n: int):
    """The paper's four cases with their real targets: (dim, field, m, grid, seed, frames).

    Args:
        n: Real targets per case.

    Yields:
        One tuple per case.
    """
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            seed = TABLE2_SEEDS[(dim, field)]
            frames, _ = dahm.real_targets(m, g, n, seed)
            yield dim, field, m, g, seed, frames


def run_table2(cfg) -> dict:
    """The paper's Table 2: the proposed method and the GA on the four cases.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    out = {}
    n = cfg["targets"]
    for dim, field, m, g, seed, frames in obstacle_cases(n):
        offline = timed_offline(dim, field, cfg["offline_repeats"])
        paper, ga = [], []
        for k in progress(range(n), f"Table 2 {case_name(dim, field)}"):
            paper.append(
                record(
                    dahm.solve(
                        m,
                        frames[k],
                        g,
                        method="paper",
                        iterations=ITERATIONS,
                        weight=WEIGHT,
                        seed=k,
                        max_loops=MAX_LOOPS,
                    ),
                    k,
                )
            )
            ga.append(record(dahm.solve(m, frames[k], g, method="ga", weight=WEIGHT, seed=k), k))
        out[f"{dim}-{field}"] = dict(dim=dim, field=field, seed=seed, offline=offline, paper=paper, ga=ga)
    return out


def run_fig9(cfg) -> dict:
    """The paper's Figure 9: the inverse-kinematics methods without obstacles.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    out = {}
    n = cfg["fig9_targets"]
    for dim in DIMS:
        m = manipulator(dim)
        frames, _ = dahm.real_targets(m, None, n, FIG9_SEEDS[dim])
        res = {}
        for label, method, mean in progress(FIG9_METHODS, f"Figure 9 {dim}"):
            res[label] = [
                record(
                    dahm.solve(
                        m, frames[k], None, method=method, iterations=ITERATIONS, weight=WEIGHT, seed=k, mean=mean
                    ),
                    k,
                )
                for k in range(n)
            ]
        out[dim] = dict(seed=FIG9_SEEDS[dim], results=res)
    return out


def run_fig10(cfg) -> dict:
    """The paper's Figure 10: error and time against the iterations of reconfiguration.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    out = {}
    n = cfg["targets"]
    for dim, field, m, g, seed, frames in obstacle_cases(n):
        res = {}
        for it in progress(cfg["iterations"], f"Figure 10 {case_name(dim, field)}"):
            res[it] = [
                record(
                    dahm.solve(
                        m, frames[k], g, method="paper", iterations=it, weight=WEIGHT, seed=k, max_loops=MAX_LOOPS
                    ),
                    k,
                )
                for k in range(n)
            ]
        out[f"{dim}-{field}"] = dict(dim=dim, field=field, seed=seed, results=res)
    return out


def run_speed(cfg) -> dict:
    """The Rust core against the plain-Python reference on the same problems
    (the first targets of each Table 2 case), same seeds, max_loops=100.

    Args:
        cfg: The run's settings.

    Returns:
        The times of both implementations per case.
    """
    out = {}
    n = cfg["speed_targets"]
    for dim in DIMS:
        m = manipulator(dim)
        rm = ref.Manipulator.vgt(N_MODULES) if dim == "2D" else ref.Manipulator.rps(N_MODULES)
        for field in FIELDS:
            g = grid(dim, field)
            make = ref.ObstacleGrid.p_field if field == "P" else ref.ObstacleGrid.s_field
            rg = make(dim=2 if dim == "2D" else 3, n=DIVISIONS, half_size=HALF_SIZE)
            frames, _ = dahm.real_targets(m, g, n, TABLE2_SEEDS[(dim, field)])
            rows = []
            for k in progress(range(n), f"Speed {case_name(dim, field)}"):
                kw = dict(method="paper", iterations=ITERATIONS, weight=WEIGHT, seed=k, max_loops=SPEED_MAX_LOOPS)
                t = time.perf_counter()
                a = dahm.solve(m, frames[k], g, **kw)
                core_wall = time.perf_counter() - t
                t = time.perf_counter()
                b = ref.solve(rm, frames[k], rg, **kw)
                ref_wall = time.perf_counter() - t
                rows.append(
                    dict(
                        k=k,
                        core_online=a.online_seconds,
                        core_wall=core_wall,
                        ref_online=b.online_seconds,
                        ref_wall=ref_wall,
                        status=a.status,
                        loops=a.loops,
                        same=bool(np.array_equal(a.config, b.config) and a.status == b.status and a.loops == b.loops),
                    )
                )
            out[f"{dim}-{field}"] = dict(dim=dim, field=field, seed=TABLE2_SEEDS[(dim, field)], rows=rows)
    return out


def run_restarts(cfg) -> dict:
    """Beyond the paper: R independent runs of the proposed method (different
    seeds, so different two-by-two orders and iteration pairs), keeping the
    collision-free answer of least error. Time = the sum of the R runs.

    Args:
        cfg: The run's settings.

    Returns:
        Error and time per number of restarts and case.
    """
    out = {}
    n, most = cfg["targets"], max(cfg["restarts"])
    for dim, field, m, g, seed, frames in obstacle_cases(n):
        runs = []
        for k in progress(range(n), f"Restarts {case_name(dim, field)}"):
            runs.append(
                [
                    record(
                        dahm.solve(
                            m,
                            frames[k],
                            g,
                            method="paper",
                            iterations=ITERATIONS,
                            weight=WEIGHT,
                            seed=k + RESTART_SEED_STRIDE * r,
                            max_loops=MAX_LOOPS,
                        ),
                        k,
                    )
                    for r in range(most)
                ]
            )
        out[f"{dim}-{field}"] = dict(dim=dim, field=field, seed=seed, runs=runs)
    return out


# ---------------------------------------------------------------- reports


def report_table2(res: dict) -> str:
    """Table 2 beside the paper's numbers.

    Args:
        res: The part's results (what its run returned).

    Returns:
        The part's markdown.
    """
    head = [
        "case",
        "method",
        "offline (ms)",
        "online mean (ms)",
        "total (ms)",
        "error (mean ± s.e., n acc.)",
        "unacceptable",
        "status ok / no-escape / loop-limit",
        "paper: offline / online / total (ms)",
        "paper: error",
        "paper: unacc.",
    ]
    rows = []
    notes = []
    for c in res.values():
        dim, field = c["dim"], c["field"]
        off = c["offline"]["median"]
        for method in ("paper", "ga"):
            s = summary(c[method])
            p = PAPER_TABLE2[(dim, field, method)]
            st = s["status"]
            status = status_cell(st) if method == "paper" else "– (GA)"
            rows.append(
                [
                    case_name(dim, field) + f" (seed {c['seed']})",
                    "proposed" if method == "paper" else "GA",
                    ms(off),
                    ms(s["time"]),
                    ms(off + s["time"]),
                    f"{num(s['error'])} ± {num(s['error_se'])} (n={s['n_acc']})",
                    f"{s['unacceptable']} of {s['n']}",
                    status,
                    f"{p[0] * 1e3:.1f} / {p[1] * 1e3:.1f} / {p[2] * 1e3:.1f}",
                    f"{p[3]:.4f}",
                    f"{p[4]} of 100",
                ]
            )
        s = summary(c["paper"])
        cyc = [r for r in c["paper"] if r["status"] == "loop-limit"]
        if cyc:
            desc = "; ".join(f"k={r['k']}: m_col {r['cycle']['m_col']}, m_pos {r['cycle']['m_pos']}" for r in cyc)
            notes.append(
                f"- {case_name(dim, field)}: {len(cyc)} of {s['n']} proposed-method runs hit the loop limit "
                f"({MAX_LOOPS} loops); modules (1-based) in their last 50 escaping steps: {desc}."
            )
        noesc = [r["k"] for r in c["paper"] if r["status"] == "no-escape"]
        if noesc:
            notes.append(f"- {case_name(dim, field)}: no-escape for k = {noesc}.")
    detail_head = [
        "case",
        "method",
        "n",
        "online median (ms)",
        "online mean over status ok (ms)",
        "mean loops",
        "error mean incl. unacceptable",
        "offline first build (ms)",
    ]
    detail = []
    for c in res.values():
        for method in ("paper", "ga"):
            s = summary(c[method])
            detail.append(
                [
                    case_name(c["dim"], c["field"]),
                    "proposed" if method == "paper" else "GA",
                    s["n"],
                    ms(s["time_median"]),
                    ms(s["time_ok"]) if method == "paper" else "–",
                    f"{s['loops']:.1f}" if method == "paper" else "–",
                    num(s["error_all"]),
                    ms(c["offline"]["first"]),
                ]
            )
    common_head = ["case", "n (both acceptable)", "proposed error mean", "GA error mean", "proposed lower in"]
    common = []
    for c in res.values():
        both = [
            (p["error"], g["error"]) for p, g in zip(c["paper"], c["ga"]) if p["collision_free"] and g["collision_free"]
        ]
        if both:
            common.append(
                [
                    case_name(c["dim"], c["field"]),
                    len(both),
                    num(statistics.fmean(a for a, _ in both)),
                    num(statistics.fmean(b for _, b in both)),
                    f"{sum(a < b - 1e-12 for a, b in both)} of {len(both)}",
                ]
            )
    n_off = next(iter(res.values()))["offline"]["n"]
    text = [
        "## Table 2: obstacle avoidance, proposed method and GA",
        "",
        f"Each case: {next(iter(res.values()))['paper'].__len__()} real targets (`dahm.real_targets`, seed per case "
        f"as shown), problem k solved with `seed=k`; proposed method with iterations={ITERATIONS}, W={WEIGHT}, "
        f"max_loops={MAX_LOOPS}; GA population 20, 100 generations, 2 elites, crossover fraction 0.8, W={WEIGHT}. "
        f"Offline = median wall time of {n_off} builds of the manipulator's tables and the grid (the same tables "
        "serve both methods). Online = mean of `online_seconds` over all problems (acceptable or not). Error = "
        "mean normalised D over the acceptable (collision-free) answers ± its standard error (sd/√n), "
        "n acc. = how many. Times in ms; the "
        "paper's in ms converted from its seconds (MATLAB, Intel 1.66 GHz).",
        "",
        md_table(head, rows),
        "",
        *notes,
        "",
        "Details:",
        "",
        md_table(detail_head, detail),
        "",
        "The two methods on the same problems (those both answered without collision):",
        "",
        md_table(common_head, common),
    ]
    return "\n".join(text)


def report_fig9(res: dict) -> str:
    """Figure 9 as a table.

    Args:
        res: The part's results (what its run returned).

    Returns:
        The part's markdown.
    """
    head = ["case", "method", "n", "error mean ± s.e.", "error median", "time mean (ms)", "time median (ms)"]
    rows = []
    for dim, c in res.items():
        for label, recs in c["results"].items():
            s = summary(recs)
            errs = [r["error"] for r in recs]
            rows.append(
                [
                    f"{case_name(dim)} (seed {c['seed']})",
                    label,
                    s["n"],
                    f"{num(s['error'])} ± {num(s['error_se'])}",
                    num(statistics.median(errs)),
                    ms(s["time"]),
                    ms(s["time_median"]),
                ]
            )
    return "\n".join(
        [
            "## Figure 9: inverse kinematics without obstacles",
            "",
            f"Real targets without obstacles (uniform random configurations), problem k solved with `seed=k`; "
            f"It-M with {ITERATIONS} iterations; GA F = D. Error = normalised D (every answer is acceptable "
            "without obstacles). Time = `online_seconds`.",
            "",
            md_table(head, rows),
        ]
    )


def report_fig10(res: dict) -> str:
    """Figure 10 as a table.

    Args:
        res: The part's results (what its run returned).

    Returns:
        The part's markdown.
    """
    head = [
        "case",
        "iterations",
        "n",
        "error mean ± s.e. (n acc.)",
        "unacceptable",
        "ok / no-escape / loop-limit",
        "time mean (ms)",
        "time median (ms)",
        "mean loops",
    ]
    rows = []
    for c in res.values():
        for it, recs in c["results"].items():
            s = summary(recs)
            st = s["status"]
            rows.append(
                [
                    f"{case_name(c['dim'], c['field'])} (seed {c['seed']})",
                    it,
                    s["n"],
                    f"{num(s['error'])} ± {num(s['error_se'])} (n={s['n_acc']})",
                    s["unacceptable"],
                    status_cell(st),
                    ms(s["time"]),
                    ms(s["time_median"]),
                    f"{s['loops']:.1f}",
                ]
            )
    return "\n".join(
        [
            "## Figure 10: proposed method against the number of iterations",
            "",
            f"The Table 2 targets (same seeds), W={WEIGHT}, max_loops={MAX_LOOPS}, problem k solved with `seed=k`. "
            "Error over the acceptable answers; time = mean `online_seconds` over all answers (and its median; the "
            "figure's lower panels also show the mean over the status-ok runs).",
            "",
            md_table(head, rows),
        ]
    )


def report_speed(res: dict) -> str:
    """The core against the reference.

    Args:
        res: The part's results (what its run returned).

    Returns:
        The part's markdown.
    """
    head = [
        "case",
        "n",
        "statuses",
        "core online median (ms)",
        "core call median (ms)",
        "reference median (ms)",
        "ratio ref / core online",
        "ratio ref / core call",
        "identical answers",
    ]
    rows = []
    ratios = []
    for c in res.values():
        r = c["rows"]
        co = statistics.median(x["core_online"] for x in r)
        cw = statistics.median(x["core_wall"] for x in r)
        ro = statistics.median(x["ref_online"] for x in r)
        ratios += [x["ref_online"] / x["core_online"] for x in r]
        st = Counter(x["status"] for x in r)
        rows.append(
            [
                f"{case_name(c['dim'], c['field'])} (seed {c['seed']})",
                len(r),
                ", ".join(f"{k} {v}" for k, v in sorted(st.items())),
                ms(co),
                ms(cw),
                ms(ro),
                f"{ro / co:.0f}×",
                f"{ro / cw:.0f}×",
                f"{sum(x['same'] for x in r)} of {len(r)}",
            ]
        )
    return "\n".join(
        [
            "## Speed: Rust core against the plain-Python reference",
            "",
            f"Proposed method, iterations={ITERATIONS}, W={WEIGHT}, max_loops={SPEED_MAX_LOOPS} "
            "on both sides, the first "
            "targets of each Table 2 case, same seeds, run one after the other in the same process. "
            "`core online` is the core's own `online_seconds`; `core call` is the wall time of the whole "
            "`dahm.solve` call (argument checks and conversions included); the reference's is its "
            "`online_seconds`. Identical = same configuration, status and loop count.",
            "",
            md_table(head, rows),
            "",
            f"Median of the per-problem ratios (reference / core online), n={len(ratios)}: "
            f"{statistics.median(ratios):.0f}×."
            if ratios
            else "",
        ]
    )


def report_restarts(res: dict, restarts) -> str:
    """Restarts of the proposed method.

    Args:
        res: The part's results (what its run returned).
        restarts: The numbers of restarts run.

    Returns:
        The part's markdown.
    """
    head = [
        "case",
        "restarts R",
        "n",
        "unacceptable",
        "error mean ± s.e. (n acc.)",
        "time mean (ms)",
        "time median (ms)",
        "paper: error / unacc. / online (ms)",
    ]
    rows = []
    for c in res.values():
        paper = PAPER_TABLE2[(c["dim"], c["field"], "paper")]
        for r in restarts:
            best, seconds = [], []
            for runs in c["runs"]:
                ok = [x["error"] for x in runs[:r] if x["collision_free"]]
                best.append(min(ok) if ok else None)
                seconds.append(sum(x["online_seconds"] for x in runs[:r]))
            acc = np.array([b for b in best if b is not None])
            err = (
                f"{acc.mean():.4f} ± {acc.std(ddof=1) / np.sqrt(len(acc)):.4f} (n={len(acc)})" if len(acc) > 1 else "–"
            )
            rows.append(
                [
                    case_name(c["dim"], c["field"]),
                    r,
                    len(best),
                    sum(b is None for b in best),
                    err,
                    ms(float(np.mean(seconds))),
                    ms(float(np.median(seconds))),
                    f"{paper[3]} / {paper[4]} / {paper[1] * 1e3:.0f}",
                ]
            )
    return "\n".join(
        [
            "## Beyond the paper: restarts of the proposed method",
            "",
            f"Each Table 2 problem k solved R times by the proposed method with seeds k + {RESTART_SEED_STRIDE}·r "
            f"(r = 0 … R-1; r = 0 is the Table 2 run), iterations={ITERATIONS}, W={WEIGHT}, max_loops={MAX_LOOPS}; "
            "the answer is the collision-free one of least error (unacceptable when none of the R is). "
            "Time = the sum of the R runs' `online_seconds` (run one after another).",
            "",
            md_table(head, rows),
        ]
    )


# ---------------------------------------------------------------- plots


def plot_fig9(res: dict, path: Path) -> None:
    """The paper's Figure 9: mean error of each inverse-kinematics method.

    Args:
        res: The part's results.
        path: The PNG file to write.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    colors = ["#4c72b0", "#4c72b0", "#dd8452", "#dd8452", "#55a868", "#55a868", "#c44e52"]
    hatches = ["", "//", "", "//", "", "//", ""]
    for row, (dim, c) in enumerate(res.items()):
        labels = list(c["results"])
        sums = [summary(c["results"][lab]) for lab in labels]
        x = np.arange(len(labels))
        short = [lab.replace(" module-means", "\nmod.-means").replace(" workspace-mean", "\nws-mean") for lab in labels]
        for col, (key, ylabel, scale) in enumerate(
            (("error", "mean error (normalised D)", 1.0), ("time", "mean online time (ms, log scale)", 1e3))
        ):
            ax = axes[row, col]
            vals = [s[key] * scale for s in sums]
            bars = ax.bar(x, vals, color=colors, hatch=hatches, edgecolor="black", linewidth=0.6)
            ax.set_xticks(x, short, fontsize=8)
            ax.set_ylabel(ylabel)
            if key == "time":
                ax.set_yscale("log")
            for b, v in zip(bars, vals):
                ax.annotate(f"{v:.3g}", (b.get_x() + b.get_width() / 2, v), ha="center", va="bottom", fontsize=7)
            ax.set_title(
                f"({'ab'[row]}{'' if col == 0 else chr(39)}) {case_name(dim)}: "
                f"{'error' if key == 'error' else 'online time'}"
                f" (n={sums[0]['n']} targets)",
                fontsize=10,
            )
    fig.suptitle("Figure 9 (dahm): inverse kinematics without obstacles", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig10(res: dict, path: Path) -> None:
    """Top row as the paper's Figure 10 (error solid, mean time dashed);
    bottom row: unacceptable answers and the mean time over status-ok runs
    (the loop-limit runs dominate the plain mean).

    Args:
        res: The part's results.
        path: The PNG file to write.
    """
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(2, 2, figsize=(13, 10))
    for col, dim in enumerate(DIMS):
        ax, bx = axes[0, col], axes[1, col]
        ax2, bx2 = ax.twinx(), bx.twinx()
        n = None
        for field, marker in (("P", "+"), ("S", "s")):
            c = res.get(f"{dim}-{field}")
            if c is None:
                continue
            its = list(c["results"])
            sums = [summary(c["results"][it]) for it in its]
            n = sums[0]["n"]
            kw = dict(marker=marker, mfc="none", markersize=8)
            ax.plot(its, [s["error"] for s in sums], "-", color="black", label=f"{field}-field error", **kw)
            ax2.plot(its, [s["time"] * 1e3 for s in sums], "--", color="tab:blue", label=f"{field}-field time", **kw)
            bx.plot(
                its, [s["unacceptable"] for s in sums], "-", color="tab:red", label=f"{field}-field unacceptable", **kw
            )
            bx2.plot(
                its,
                [s["time_ok"] * 1e3 for s in sums],
                ":",
                color="tab:blue",
                label=f"{field}-field time (ok runs)",
                **kw,
            )
        for a in (ax, bx):
            a.set_xlabel("number of iterations")
        ax.set_ylabel("mean error over acceptable answers (solid)")
        ax2.set_ylabel("mean online time, ms (dashed)", color="tab:blue")
        bx.set_ylabel(f"unacceptable answers, count of {n} (solid)", color="tab:red")
        bx2.set_ylabel("mean online time of status-ok runs, ms (dotted)", color="tab:blue")
        for a in (ax, ax2, bx, bx2):
            a.set_ylim(bottom=0)
        bx.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title(f"({'ab'[col]}) {case_name(dim)}, n={n} targets per field", fontsize=10)
        bx.set_title(
            f"({'ab'[col]}') {case_name(dim)}: unacceptable answers, time without loop-limit runs", fontsize=10
        )
        for a, a2 in ((ax, ax2), (bx, bx2)):
            h1, l1 = a.get_legend_handles_labels()
            h2, l2 = a2.get_legend_handles_labels()
            a.legend(
                h1 + h2, l1 + l2, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False
            )
    fig.suptitle("Figure 10 (dahm): proposed method against the number of iterations", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


PARTS = {
    "table2": (run_table2, lambda res, cfg: report_table2(res), None),
    "fig9": (run_fig9, lambda res, cfg: report_fig9(res), plot_fig9),
    "fig10": (run_fig10, lambda res, cfg: report_fig10(res), plot_fig10),
    "speed": (run_speed, lambda res, cfg: report_speed(res), None),
    "restarts": (run_restarts, lambda res, cfg: report_restarts(res, cfg["restarts"]), None),
}
