"""Switching plans (docs/algorithm.md §17): connected pairs, arbitrary pairs,
completeness against the exact components of small switch graphs, and
parallel steps; every plan re-checked by dense sampling."""

from __future__ import annotations

import statistics
from collections import Counter
from typing import Any

import numpy as np

import dahm
from dahm.cli import field_size
from dahm.plan import check_plan, components

from .common import DIMS, FIELDS, TABLE2_SEEDS, case_name, grid, manipulator, md_table, ms, progress

WALK = 30  # free switches of a connected pair's random walk
DENSE = 400  # samples per step of the dense re-check
PLAN_SEEDS = {("2D", "P"): 401, ("2D", "S"): 402, ("3D", "P"): 403, ("3D", "S"): 404}
# The goals of issue 17 (grid mode, one thread).
TIME_GOALS = {"2D": 0.050, "3D": 0.200}
SWITCH_GOAL = 1.5


def walk(m, g, start: np.ndarray, steps: int, rng: np.random.Generator) -> np.ndarray | None:
    """A goal `steps` free switches from `start`, each keeping a clearance of
    one grid cell (so a plan exists), or None when the walk gets stuck.

    Args:
        m: The manipulator.
        g: The grid.
        start: The start configuration.
        steps: Free switches to make.
        rng: The draws.

    Returns:
        The goal.
    """
    config = start.copy()
    made = 0
    for _ in range(200 * steps):
        i = int(rng.integers(m.n_modules))
        j = int(rng.integers(m.module_configs[i]))
        if j == config[i]:
            continue
        goal = config.copy()
        goal[i] = j
        if dahm.first_collision(m, goal, g) is not None:
            continue
        p = dahm.plan(m, config, goal, g, limit=2)
        if p.status == "ok" and p.clearances[0] >= g.cell_size:
            config = goal
            made += 1
            if made == steps:
                return config
    return None


def free_starts(m, g, count: int, seed: int) -> np.ndarray:
    """Real targets' configurations that also miss themselves (a plan's start must).

    Args:
        m: The manipulator.
        g: The grid.
        count: How many.
        seed: The seed of the real targets.

    Returns:
        (count, N) configurations.
    """
    _, configs = dahm.real_targets(m, g, count, seed)
    apart = dahm.evaluate(m, np.eye(m.dim + 1), configs).self_collision_free
    return configs[apart]


def connected_pairs(m, g, count: int, seed: int) -> tuple[list, int]:
    """Pairs whose goal is a full walk from the start: starts are drawn (real
    targets that miss themselves) until `count` of them can make the walk;
    also how many were drawn."""
    rng = np.random.default_rng(seed)
    pairs, drawn = [], 0
    for batch in range(20):
        for start in free_starts(m, g, 2 * count, seed + 7919 * batch):
            drawn += 1
            goal = walk(m, g, start, WALK, rng)
            if goal is not None:
                pairs.append((start, goal))
                if len(pairs) == count:
                    return pairs, drawn
    return pairs, drawn


def rec(p: dahm.Plan, differ: int, dense: Any) -> dict:
    """A plan as a record."""
    return dict(
        status=p.status,
        proven=p.proven,
        switches=p.n_switches,
        steps=p.n_steps,
        differ=differ,
        seconds=p.online_seconds,
        checks=p.checks,
        strategy=p.strategy,
        dense=None if dense is None else [dense.step, dense.s, dense.module, dense.other],
    )


def strategy_counts(records: list[dict]) -> str:
    """How many of the plans `records` each strategy found, most first (ties by name)."""
    counts = Counter(r["strategy"] for r in records)
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def run_pairs(cfg) -> dict:
    """Connected pairs and arbitrary pairs on the paper's four cases.

    Args:
        cfg: The run's settings.

    Returns:
        The results, JSON-ready.
    """
    out = {}
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            count = cfg["targets"]
            pairs, drawn = connected_pairs(m, g, count, TABLE2_SEEDS[(dim, field)])
            frames, _ = dahm.real_targets(m, g, count, PLAN_SEEDS[(dim, field)])
            connected, parallel, arbitrary = [], [], []
            for k, (start, goal) in enumerate(progress(pairs, f"plan {dim}-{field}")):
                differ = int(np.sum(start != goal))
                p = dahm.plan(m, start, goal, g)
                connected.append(rec(p, differ, check_plan(m, p, g, samples=DENSE)))
                p3 = dahm.plan(m, start, goal, g, parallel=3)
                parallel.append(rec(p3, differ, check_plan(m, p3, g, samples=DENSE)))
                answer = dahm.solve(m, frames[k], g, method="refine", seed=k)
                if answer.status == "ok":
                    pa = dahm.plan(m, start, answer.config, g)
                    arbitrary.append(rec(pa, int(np.sum(start != answer.config)), check_plan(m, pa, g, samples=DENSE)))
            out[f"{dim}-{field}"] = dict(
                dim=dim, field=field, drawn=drawn, connected=connected, parallel=parallel, arbitrary=arbitrary
            )
    return out


def run_completeness(cfg) -> dict:
    """Small chains in fields scaled to them: the planner against the exact
    components of their switch graphs.

    Args:
        cfg: The run's settings.

    Returns:
        The results, JSON-ready.
    """
    out = {}
    n_modules = 4 if cfg["targets"] <= 10 else 5
    pairs = 50 if cfg["targets"] <= 10 else 300
    for dim in DIMS:
        m = dahm.Manipulator.vgt(n_modules) if dim == "2D" else dahm.Manipulator.rps(n_modules)
        for field in FIELDS:
            make = dahm.ObstacleGrid.p_field if field == "P" else dahm.ObstacleGrid.s_field
            # The P-field at the paper's cell size (as `dahm solve` builds it); the S-field's fence
            # brought within reach (its inner face at 0.84 of the reach bound).
            n, h = field_size(m) if field == "P" else (40, 1.4 * m.reach)
            g = make(dim=m.dim, n=n, half_size=h)
            labels = components(m, g)
            free = np.flatnonzero(labels >= 0)
            sizes = np.array(m.module_configs)
            rng = np.random.default_rng(7)
            agree, found, proven, disagree = 0, 0, 0, []
            for _ in range(pairs):
                a, b = (int(x) for x in rng.choice(free, 2))
                ca, cb = (np.array(np.unravel_index(x, sizes)) for x in (a, b))
                p = dahm.plan(m, ca, cb, g, limit=10**7)
                same = labels[a] == labels[b]
                ok = (p.status == "ok") if same else (p.status == "no-plan" and bool(p.proven))
                agree += ok
                found += p.status == "ok"
                proven += p.status == "no-plan" and bool(p.proven)
                if not ok:
                    disagree.append([a, b])
            out[f"{dim}-{field}"] = dict(
                dim=dim,
                field=field,
                n_modules=n_modules,
                free=int(len(free)),
                components=int(len(np.unique(labels[free]))),
                pairs=pairs,
                agree=agree,
                found=found,
                proven=proven,
                disagree=disagree,
            )
    return out


def run(cfg) -> dict:
    """The part: pairs and completeness."""
    return dict(pairs=run_pairs(cfg), completeness=run_completeness(cfg))


def report(res: dict, cfg) -> str:
    """The part's page."""
    rows, goals = [], []
    for case in res["pairs"].values():
        label = case_name(case["dim"], case["field"])
        c = case["connected"]
        ok = [r for r in c if r["status"] == "ok"]
        ratio = statistics.median(r["switches"] / r["differ"] for r in ok if r["differ"]) if ok else float("nan")
        differ = statistics.median(r["differ"] for r in c) if c else float("nan")
        t = statistics.median(r["seconds"] for r in c)
        steps1 = statistics.median(r["steps"] for r in ok) if ok else float("nan")
        steps3 = statistics.median(r["steps"] for r in case["parallel"] if r["status"] == "ok")
        dense = sum(r["dense"] is not None for r in c + case["parallel"] + case["arbitrary"])
        a = case["arbitrary"]
        rows.append(
            [
                label,
                f"{len(ok)}/{len(c)} ({case['drawn']} starts drawn)",
                f"{ratio:.2f}",
                ms(t),
                f"{steps1:g} / {steps3:g}",
                strategy_counts(ok),
                f"{sum(r['status'] == 'ok' for r in a)} / {sum(bool(r['proven']) for r in a)} / "
                f"{sum(r['status'] != 'ok' and not r['proven'] for r in a)} of {len(a)}",
                dense,
            ]
        )
        goal_t = TIME_GOALS[case["dim"]]
        goals.append(
            f"- {label}: plans found for {len(ok)} of {len(c)} connected pairs (goal all: "
            f"{'met' if len(ok) == len(c) else 'NOT met'}); median switches {ratio:.2f}× the modules that differ "
            f"(median {differ:g} differ) "
            f"(goal ≤ {SWITCH_GOAL}: {'met' if ratio <= SWITCH_GOAL else 'NOT met'}); median time {ms(t)} ms "
            f"(goal ≤ {goal_t * 1e3:g} ms: {'met' if t <= goal_t else 'NOT met'}); "
            f"dense re-checks that found a collision: {dense} (goal 0)."
        )
    comp_rows = [
        [
            case_name(c["dim"], c["field"]),
            c["n_modules"],
            c["free"],
            c["components"],
            f"{c['agree']}/{c['pairs']}",
            c["found"],
            c["proven"],
        ]
        for c in res["completeness"].values()
    ]
    return "\n\n".join(
        [
            "## Plans",
            f"{cfg['targets']} problems per case. Connected pairs: the start a real target's configuration, the "
            f"goal {WALK} free switches away by a random walk whose every switch keeps one grid cell of "
            "clearance. Arbitrary pairs: the same start, the goal refine's answer to an independent real "
            "target. Every plan re-checked by dense sampling of its steps "
            f"({DENSE} instants each, the ordinary tests). Times are the core's planning times.",
            md_table(
                [
                    "case",
                    "connected found (starts drawn to make the walks)",
                    "median switches / differing",
                    "median time (ms)",
                    "median steps parallel 1 / 3",
                    "strategies",
                    "arbitrary: found / proven none / undecided",
                    "dense collisions",
                ],
                rows,
            ),
            "Goals (issue 17):",
            "\n".join(goals),
            "### Completeness on small chains",
            "The exact components of the switch graph (every switch between free configurations tested), "
            "against the planner on random pairs of free configurations: it must find a plan within a "
            "component and prove there is none across components.",
            md_table(
                ["case", "modules", "free configurations", "components", "agree", "found", "proven none"], comp_rows
            ),
        ]
    )


PARTS = {"plan": (run, report, None)}
