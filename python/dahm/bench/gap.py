"""The optimality-gap yardstick (docs/algorithm.md §12): every method's error
against the exact optimum of `method="exhaustive"` on manipulators small
enough to solve exactly, and the exhaustive method's own cost, including its
worst case inside the size limit.

Gap of a method on a problem = its error − the optimal error, over the
problems where its answer is collision-free; colliding answers are counted
apart. Targets are real targets (§8), so every problem has an exact solution
and the optimum is 0 up to rounding.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import dahm
from dahm import METHODS

from .common import DIMS, FIELDS, ITERATIONS, QUICK, WEIGHT, md_table, ms, progress

# Manipulators of 6 and 8 modules (8^8 = 2^24 configurations: the size limit).
MODULES = {"full": (6, 8), "quick": (6,)}
QUICK_TARGETS = 3
# Divisions of the fields: even, >= 32, and leaving the base module free in
# the P-field (n = 32 puts a plus right under the base); cells of 2·L_max/40.
DIVISIONS = 40
K = 3  # pending modules per search of "multi-module"
# Random configurations drawn to estimate the share of collision-free ones.
FREE_SAMPLES = 20000
# The methods compared with the optimum; "refine" joins when the core has it.
BASE_METHODS = ("suthakorn", "two-by-two", "iteration", "paper", "multi-module", "ga")


def methods() -> tuple[str, ...]:
    """The compared methods present in this build.

    Returns:
        The methods' names.
    """
    return BASE_METHODS + (("refine",) if "refine" in METHODS else ())


def is_quick(cfg: dict) -> bool:
    """Whether the runner was started with --quick (its iteration list is
    the one setting --targets never overrides).

    Args:
        cfg: The run's settings.

    Returns:
        Whether it is the quick run.
    """
    return list(cfg["iterations"]) == list(QUICK["iterations"])


def manipulator(dim: str, n: int) -> dahm.Manipulator:
    """A small manipulator for the exact optimum.

    Args:
        dim: 2 (VGT) or 3 (3-RPS).
        n: The number of modules.

    Returns:
        The manipulator.
    """
    return dahm.Manipulator.vgt(n) if dim == "2D" else dahm.Manipulator.rps(n)


def field_grid(m: dahm.Manipulator, field: str) -> dahm.ObstacleGrid:
    """The benchmark field scaled to the manipulator: case space [-L_max, L_max]^d.

    Args:
        m: The manipulator.
        field: "P" or "S".

    Returns:
        The grid.
    """
    make = dahm.ObstacleGrid.p_field if field == "P" else dahm.ObstacleGrid.s_field
    return make(dim=m.dim, n=DIVISIONS, half_size=m.l_max)


def free_share(m: dahm.Manipulator, g: dahm.ObstacleGrid, seed: int) -> float:
    """The share of collision-free configurations among FREE_SAMPLES uniform ones.

    Args:
        m: The manipulator.
        g: The grid.
        seed: The seed of the samples.

    Returns:
        The share.
    """
    rng = np.random.default_rng(seed)
    configs = (rng.random((FREE_SAMPLES, m.n_modules)) * np.array(m.module_configs)).astype(np.int64)
    cells = dahm.evaluate(m, np.eye(m.dim + 1), configs, g).penalty
    return float(np.mean(np.asarray(cells) == 0))


def case_seed(dim: str, n: int, field: str) -> int:
    """The real-target seed of a case: 7000 + 100·dim + 10·N + field.

    Args:
        dim: 2 or 3.
        n: The number of modules.
        field: "P" or "S".

    Returns:
        The seed.
    """
    return 7000 + 100 * int(dim[0]) + 10 * n + FIELDS.index(field)


def solve_all(m, target, g, k: int) -> dict:
    """The optimum and every method's answer to one problem (seed k).

    Args:
        m: The manipulator.
        target: The target.
        g: The grid.
        k: The problem's index (its seed).

    Returns:
        The records by method, with the optimum's.
    """
    t = time.process_time()
    opt = dahm.solve(m, target, g, method="exhaustive", trace=False)
    rec = dict(
        k=k,
        optimum=opt.error,
        status=opt.status,
        nodes=opt.evaluations,
        seconds=opt.online_seconds,
        cpu_seconds=time.process_time() - t,
    )
    for method in methods():
        s = dahm.solve(m, target, g, method=method, iterations=ITERATIONS, weight=WEIGHT, seed=k, k=K, trace=False)
        rec[method] = dict(error=s.error, collision_free=s.collision_free, seconds=s.online_seconds)
    return rec


def worst_case(dim: str, n: int) -> dict:
    """The full tree: N-1 ordinary modules and a last one whose area covers
    the whole case space (a far corner point), with one occupied cell in a
    corner the others never reach. Every prefix is free and every last module
    collides, so nothing is cut: the search visits every node, proves
    infeasibility, then solves again without obstacles.

    Args:
        dim: 2 or 3.
        n: The number of modules.

    Returns:
        The exhaustive search's status, nodes (against the full tree) and times on it.
    """
    m0 = manipulator(dim, n)
    last = m0.modules[-1]
    far = 4 * m0.l_max * np.eye(m0.dim)[0]
    wide = dahm.Module.from_table(last.frames, [(c + far)[None, :] for c in last.centers])
    m = dahm.Manipulator([*m0.modules[:-1], wide])
    occ = np.zeros((DIVISIONS,) * m.dim, dtype=bool)
    occ[(0,) * m.dim] = True
    g = dahm.ObstacleGrid(occ, m.l_max)
    target = m.forward(np.zeros(n, dtype=np.int64))
    runs, cpu = [], []
    for _ in range(3):
        t = time.process_time()
        runs.append(dahm.solve(m, target, g, method="exhaustive", trace=False))
        cpu.append(time.process_time() - t)
    full_tree = sum(int(np.prod(m.module_configs[: i + 1])) for i in range(n))
    return dict(
        dim=dim,
        n=n,
        status=runs[0].status,
        nodes=runs[0].evaluations,
        full_tree=full_tree,
        seconds=[r.online_seconds for r in runs],
        cpu_seconds=cpu,
    )


def run_gap(cfg: dict) -> dict:
    """Optimality gaps: every method against the exact optimum of small manipulators.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    quick = is_quick(cfg)
    count = min(cfg["targets"], QUICK_TARGETS) if quick else cfg["targets"]
    sizes = MODULES["quick" if quick else "full"]
    cases = {}
    for dim in DIMS:
        for n in sizes:
            m = manipulator(dim, n)
            for field in FIELDS:
                g = field_grid(m, field)
                seed = case_seed(dim, n, field)
                frames, _ = dahm.real_targets(m, g, count, seed)
                recs = [solve_all(m, frames[k], g, k) for k in progress(range(count), f"gap {dim} N={n} {field}-field")]
                cases[f"{dim}-{n}-{field}"] = dict(
                    dim=dim, n=n, field=field, seed=seed, free=free_share(m, g, seed), problems=recs
                )
    worst = [worst_case(dim, max(sizes)) for dim in DIMS]
    return dict(methods=list(methods()), divisions=DIVISIONS, k=K, cases=cases, worst=worst)


def gap_row(recs: list[dict], method: str) -> list:
    """One method's row of the gap table.

    Args:
        recs: The records of a case.
        method: The method.

    Returns:
        The row's cells.
    """
    free = [r for r in recs if r[method]["collision_free"]]
    gaps = [r[method]["error"] - r["optimum"] for r in free]
    times = [r[method]["seconds"] for r in recs]
    return [
        method,
        len(free),
        len(recs) - len(free),
        f"{statistics.fmean(gaps):.4f}" if gaps else "–",
        f"{max(gaps):.4f}" if gaps else "–",
        f"{min(gaps):.1e}" if gaps else "–",
        ms(statistics.median(times)),
    ]


def share(x: float) -> str:
    """A share of FREE_SAMPLES samples; none found reads as below one sample.

    Args:
        x: The share.

    Returns:
        The text.
    """
    return f"{x:.2g}" if x > 0 else f"< {1 / FREE_SAMPLES:.0e}"


def report_gap(res: dict, cfg: dict) -> str:
    """The gap part's tables.

    Args:
        res: The part's results (what its run returned).
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The part's markdown.
    """
    out = [
        "## Optimality gap (docs/algorithm.md §12)",
        "",
        f"Fields: the paper's P and S fields with n = {res['divisions']} divisions per axis on the case space "
        f"[-L_max, L_max]^d of each manipulator; real targets; problem k solved with seed = k; "
        f"multi-module with k = {res['k']}. Gap = method error − optimal error (normalised D) over the "
        "method's collision-free answers; 'colliding' counts the others.",
        "",
    ]
    head = [
        "case",
        f"free configs (share of {FREE_SAMPLES} random)",
        "problems",
        "optimum: status",
        "optimal error max",
        "exhaustive wall time median / max (ms)",
        "CPU time median / max (ms)",
        "nodes median / max",
    ]
    rows = []
    for c in res["cases"].values():
        recs = c["problems"]
        times = [r["seconds"] for r in recs]
        cpu = [r["cpu_seconds"] for r in recs]
        nodes = [r["nodes"] for r in recs]
        status = ", ".join(f"{s} {sum(r['status'] == s for r in recs)}" for s in sorted({r["status"] for r in recs}))
        rows.append(
            [
                f"{c['dim']} N={c['n']} {c['field']}-field",
                share(c["free"]),
                len(recs),
                status,
                f"{max(r['optimum'] for r in recs):.1e}",
                f"{ms(statistics.median(times))} / {ms(max(times))}",
                f"{ms(statistics.median(cpu))} / {ms(max(cpu))}",
                f"{statistics.median(nodes):.0f} / {max(nodes)}",
            ]
        )
    out += [md_table(head, rows), ""]
    head = [
        "case",
        "method",
        "collision-free answers",
        "colliding",
        "mean gap",
        "max gap",
        "least gap (≥ -1e-12: none beats the optimum)",
        "median time (ms)",
    ]
    rows = []
    for c in res["cases"].values():
        for method in res["methods"]:
            rows.append([f"{c['dim']} N={c['n']} {c['field']}-field", *gap_row(c["problems"], method)])
    out += [
        md_table(head, rows),
        "",
        "### Worst case inside the size limit",
        "",
        "The last module's area covers the whole case space and one far corner cell is occupied, so every "
        "prefix is free, every complete configuration collides and no node is cut; the search then proves "
        "infeasibility and solves again without obstacles (three runs).",
        "",
    ]
    head = [
        "manipulator",
        "status",
        "nodes",
        "full tree (nodes)",
        "wall time median / max (ms)",
        "CPU time median (ms)",
    ]
    rows = [
        [
            f"{w['dim']} N={w['n']}",
            w["status"],
            w["nodes"],
            w["full_tree"],
            f"{ms(statistics.median(w['seconds']))} / {ms(max(w['seconds']))}",
            ms(statistics.median(w["cpu_seconds"])),
        ]
        for w in res["worst"]
    ]
    out.append(md_table(head, rows))
    return "\n".join(out)


PARTS = {"gap": (run_gap, report_gap, None)}
