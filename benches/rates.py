"""How often the paper's method gives up, on enough targets to say so.

The paper's four cases (20 modules: 2D VGT and 3D 3-RPS; the P-field and the
S-field as `dahm.ObstacleGrid.p_field/s_field(dim=...)` build them, n = 80,
half-size 1.5), real targets from `dahm.real_targets(m, grid, count, seed)`
for several target seeds, each batch solved with
`dahm.solve_batch(m, frames, grid, method="paper", threads=1)` (problem i
with seed i). For every case and seed: the share of answers whose status is
not "ok" (they collide: `collision_free` is False exactly for them), how the
runs ended, and the mean error of the "ok" answers; then the spread over the
seeds, and the spread of the rate over windows of 100 targets (what a
100-target benchmark sees); how many of the first seed's failures another
seed solves; optionally refine's rate.

    nice python benches/rates.py                      # 5 seeds x 2000 targets a case
    nice python benches/rates.py --seeds 1,2,3 --count 1000
    nice python benches/rates.py --refine 1000        # also refine on 1000 targets a case

Prints a markdown report (benches/rates-results.md is one).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import time
from collections import Counter

import numpy as np

import dahm

CASES = [
    ("2D", "P", 2),
    ("2D", "S", 2),
    ("3D", "P", 3),
    ("3D", "S", 3),
]


def case(dim_name: str, field: str, dim: int):
    m = dahm.Manipulator.vgt(20) if dim == 2 else dahm.Manipulator.rps(20)
    make = dahm.ObstacleGrid.p_field if field == "P" else dahm.ObstacleGrid.s_field
    return m, make(dim=dim)


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1,2,3,4,5", help="target seeds, comma-separated")
    ap.add_argument("--count", type=int, default=2000, help="targets per case and seed")
    ap.add_argument("--refine", type=int, default=0, help="also solve this many targets a case (seed 1) with refine")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    t_start = time.perf_counter()

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
    except OSError:
        commit = "?"
    print(f"commit {commit or '?'}, dahm {dahm.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"`python benches/rates.py --seeds {args.seeds} --count {args.count} --refine {args.refine}`\n")
    print("## The paper's method: answers that collide (status != ok)\n")
    print("| case | target seed | targets | not ok | no-escape | loop-limit | collision_free False | mean error (ok) |")
    print("|---|---|---|---|---|---|---|---|")
    summary = []
    for dim_name, field, dim in CASES:
        m, grid = case(dim_name, field, dim)
        rates, means, windows = [], [], []
        total = Counter()
        for seed in seeds:
            frames, _ = dahm.real_targets(m, grid, args.count, seed)
            b = dahm.solve_batch(m, frames, grid, method="paper", threads=1)
            st = np.asarray(b.statuses)
            bad = st != "ok"
            cf = np.asarray(b.collision_free)
            assert np.array_equal(bad, ~cf), "status ok must mean collision-free"
            c = Counter(st.tolist())
            total.update(c)
            rate = bad.mean()
            mean_err = float(np.asarray(b.errors)[~bad].mean())
            rates.append(rate)
            means.append(mean_err)
            windows += [bad[i : i + 100].mean() for i in range(0, len(bad) - 99, 100)]
            print(
                f"| {dim_name} {field}-field | {seed} | {len(bad)} | {pct(rate)} | {c['no-escape']} | "
                f"{c['loop-limit']} | {int((~cf).sum())} | {mean_err:.4f} |"
            )
        n_all = sum(total.values())
        summary.append((dim_name, field, rates, means, windows, total, n_all))

    print("\n## Summary: the rate over all seeds, and its spread\n")
    print(
        "| case | targets | not ok (all) | per seed: min – max (sd) | per 100-target window: min – max |"
        " mean error (ok), per seed |"
    )
    print("|---|---|---|---|---|---|")
    for dim_name, field, rates, means, windows, total, n_all in summary:
        sd = statistics.stdev(rates) if len(rates) > 1 else 0.0
        all_rate = 1 - total["ok"] / n_all
        print(
            f"| {dim_name} {field}-field | {n_all} | {pct(all_rate)} | {pct(min(rates))} – {pct(max(rates))} "
            f"({100 * sd:.1f} pt) | {pct(min(windows))} – {pct(max(windows))} | "
            f"{min(means):.4f} – {max(means):.4f} |"
        )

    print(f"\n## Another seed: the failures of target seed {seeds[0]} solved again with seed 100 000 + i\n")
    print("| case | failures | ok with the other seed |")
    print("|---|---|---|")
    for dim_name, field, dim in CASES:
        m, grid = case(dim_name, field, dim)
        frames, _ = dahm.real_targets(m, grid, args.count, seeds[0])
        b = dahm.solve_batch(m, frames, grid, method="paper", threads=1)
        bad = np.flatnonzero(np.asarray(b.statuses) != "ok")
        again = dahm.solve_batch(m, frames[bad], grid, method="paper", threads=1, seeds=bad + 100_000)
        rescued = int((np.asarray(again.statuses) == "ok").sum())
        print(f"| {dim_name} {field}-field | {len(bad)} | {rescued} ({pct(rescued / max(len(bad), 1))}) |")

    if args.refine:
        print(f"\n## refine: answers that collide ({args.refine} targets a case, target seed 1)\n")
        print("| case | targets | not ok | mean error (ok) | median time |")
        print("|---|---|---|---|---|")
        for dim_name, field, dim in CASES:
            m, grid = case(dim_name, field, dim)
            frames, _ = dahm.real_targets(m, grid, args.refine, 1)
            b = dahm.solve_batch(m, frames, grid, method="refine", threads=1)
            st = np.asarray(b.statuses)
            bad = st != "ok"
            assert np.array_equal(bad, ~np.asarray(b.collision_free))
            err = np.asarray(b.errors)[~bad]
            print(
                f"| {dim_name} {field}-field | {len(st)} | {int(bad.sum())} ({pct(bad.mean())}) | "
                f"{err.mean():.4f} | {1e3 * float(np.median(b.online_seconds)):.1f} ms |"
            )
    print(f"\nWall time: {time.perf_counter() - t_start:.0f} s (threads=1).")


if __name__ == "__main__":
    main()
