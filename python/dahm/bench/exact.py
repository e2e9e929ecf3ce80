"""What the paper's bounding-box test costs (docs/algorithm.md §13): the
paper's four cases with their fields given as shapes (boxes), solved with
the grid test and with exact collision; how many configurations the grid
rejects are exactly free; the time per collision query in each mode; and the
time to rasterise shapes on a 256³ grid (128³ in the quick run).

The fields as shapes: every run of occupied cells along the last axis is one
box, inset by 1e-6 of a cell so that the conservative grid of the boxes is
the paper's field cell for cell (a box that filled its cells exactly would
touch, and so occupy, the neighbouring ones). Grid-mode answers on these
shapes are therefore the paper's Table 2 answers.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

import dahm

from .common import (
    DIMS,
    FIELDS,
    ITERATIONS,
    MAX_LOOPS,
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
)

INSET = 1e-6  # of a cell
QUERY_CONFIGS = dict(full=2000, quick=300)
RASTER_N = dict(full=256, quick=128)  # the quick (CI) run rasterises 128³


def field_shapes(g: dahm.ObstacleGrid) -> list[dahm.Box]:
    """The occupied cells of a field as boxes: one per run along the last axis.

    Args:
        g: The grid.

    Returns:
        The boxes.
    """
    occ, h, d = g.occupancy, g.half_size, g.cell_size
    shapes = []
    if g.dim == 3:
        # The fields are extruded along x: boxes of the yz section spanning x.
        assert all(np.array_equal(occ[0], occ[i]) for i in range(occ.shape[0]))
        section = occ[0]
    else:
        section = occ
    for i, column in enumerate(section):
        padded = np.concatenate([[False], column, [False]])
        starts = np.flatnonzero(~padded[:-1] & padded[1:])
        ends = np.flatnonzero(padded[:-1] & ~padded[1:])
        for a, b in zip(starts, ends):
            lo = np.array([-h + i * d, -h + a * d])
            hi = np.array([-h + (i + 1) * d, -h + b * d])
            if g.dim == 3:
                lo, hi = np.array([-h, *lo]), np.array([h, *hi])
            centre, half = (lo + hi) / 2, (hi - lo) / 2 - INSET * d
            pose = np.eye(g.dim + 1)
            pose[: g.dim, g.dim] = centre
            shapes.append(dahm.Box(half, pose))
    return shapes


def cases(n: int):
    """(dim, field, m, paper grid, Obstacles of boxes, real targets).

    Args:
        n: Real targets per case.

    Yields:
        One tuple per case.
    """
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            obs = dahm.Obstacles(field_shapes(g), n=g.n, half_size=g.half_size)
            if not np.array_equal(obs.grid.occupancy, g.occupancy):
                raise dahm.DahmError(f"{case_name(dim, field)}: the boxes do not rasterise to the field")
            frames, _ = dahm.real_targets(m, g, n, TABLE2_SEEDS[(dim, field)])
            yield dim, field, m, g, obs, frames


def methods() -> list[str]:
    """The obstacle-avoiding methods compared: the paper's, and refine when the core has it.

    Returns:
        The methods' names.
    """
    return [x for x in ("paper", "refine") if x in dahm.METHODS]


def _query_times(m, obs, configs) -> dict:
    """Median time of one first-collision query (a Python call scanning the
    chain from the base) in each mode, and the modules scanned per query."""
    out: dict[str, Any] = {}
    for mode in ("grid", "exact"):
        samples, scanned = [], 0
        for config in configs:
            t = time.perf_counter()
            hit = obs.first_collision(m, config, collision=mode)
            samples.append(time.perf_counter() - t)
            scanned += m.n_modules if hit is None else hit + 1
        out[mode] = dict(median=statistics.median(samples), modules=scanned / len(configs))
    # The cost of a call that does no collision work: an empty grid's scan of one module.
    one = dahm.Manipulator([m.modules[0]])
    empty = dahm.ObstacleGrid.empty(m.dim, 2, 1.0)
    samples = []
    for _ in range(len(configs)):
        t = time.perf_counter()
        empty.first_collision(one, [0])
        samples.append(time.perf_counter() - t)
    out["call_overhead"] = statistics.median(samples)
    return out


def _rejections(m, obs, configs) -> dict:
    """Of configurations (and module placements) the grid test rejects, how
    many are exactly free."""
    grid_hits = exact_free = modules_rejected = modules_free = 0
    for config in configs:
        g = obs.first_collision(m, config)
        if g is None:
            continue
        grid_hits += 1
        e = obs.first_collision(m, config, collision="exact")
        exact_free += e is None
        # The first grid-colliding module itself: is its body free?
        prefix = dahm.Manipulator(list(m.modules[: g + 1]))
        modules_rejected += 1
        modules_free += obs.first_collision(prefix, config[: g + 1], collision="exact") is None
    return dict(
        configs=len(configs),
        grid_rejects=grid_hits,
        exactly_free=exact_free,
        modules_rejected=modules_rejected,
        modules_free=modules_free,
    )


def run_exact(cfg) -> dict:
    """Grid against exact collision on the paper's fields given as boxes, and the cost of building scenes.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    n = cfg["targets"]
    out = {}
    rng = np.random.default_rng(13)
    for dim, field, m, g, obs, frames in cases(n):
        configs = rng.integers(0, 8, size=(QUERY_CONFIGS[_size(cfg)], m.n_modules))
        res = dict(
            dim=dim,
            field=field,
            boxes=len(obs.shapes),
            rejections=_rejections(m, obs, configs),
            queries=_query_times(m, obs, configs),
            solves={},
        )
        for method in methods():
            for mode in ("grid", "exact"):
                recs = []
                for k in progress(range(n), f"exact {case_name(dim, field)} {method} {mode}"):
                    sol = dahm.solve(
                        m,
                        frames[k],
                        obs,
                        method=method,
                        iterations=ITERATIONS,
                        weight=WEIGHT,
                        seed=k,
                        max_loops=MAX_LOOPS,
                        collision=mode,
                    )
                    rec = record(sol, k)
                    rec["exactly_free"] = obs.first_collision(m, sol.config, collision="exact") is None
                    if mode == "grid":
                        same = dahm.solve(
                            m,
                            frames[k],
                            g,
                            method=method,
                            iterations=ITERATIONS,
                            weight=WEIGHT,
                            seed=k,
                            max_loops=MAX_LOOPS,
                        )
                        rec["same_as_paper_grid"] = bool(np.array_equal(same.config, sol.config))
                    recs.append(rec)
                res["solves"][f"{method}/{mode}"] = recs
        out[f"{dim}-{field}"] = res
    out["raster"] = run_raster(RASTER_N[_size(cfg)])
    return out


def _size(cfg) -> str:
    """ "quick" for the quick run (10 targets or fewer per case), else "full"."""
    return "quick" if cfg["targets"] <= 10 else "full"


def run_raster(n: int) -> dict:
    """Wall time to build an n³ scene (rasterise, summed-area table, BVH) of a
    rotated box, a ball, a capsule and a 1280-triangle mesh (an icosphere),
    each alone and all four; median of 3.

    Args:
        n: Cells per axis.

    Returns:
        Median seconds per scene.
    """
    Ball, Box, Capsule, Mesh, Obstacles = dahm.Ball, dahm.Box, dahm.Capsule, dahm.Mesh, dahm.Obstacles
    pose = np.eye(4)
    c, s = np.cos(0.5), np.sin(0.5)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = [0.2, -0.3, 0.1]
    v, t = icosphere(3)
    mesh_pose = np.eye(4)
    mesh_pose[:3, 3] = [-0.4, 0.4, -0.2]
    shapes = {
        "rotated box": Box([0.4, 0.2, 0.3], pose),
        "ball": Ball(0.35, [0.3, 0.3, 0.3]),
        "capsule": Capsule([-0.6, -0.5, 0.0], [0.5, -0.4, 0.6], 0.1),
        f"mesh ({len(t)} triangles)": Mesh(v * 0.35, t, mesh_pose),
    }
    out = {}
    for name, shape in [*shapes.items(), ("all four", None)]:
        items = list(shapes.values()) if shape is None else [shape]
        samples = []
        for _ in range(3):
            t0 = time.perf_counter()
            obs = Obstacles(items, n=n, half_size=1.0)
            samples.append(time.perf_counter() - t0)
        out[name] = dict(n=n, median=statistics.median(samples), occupied=int(obs.grid.occupancy.sum()))
    return out


def icosphere(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit sphere mesh: an icosahedron subdivided `levels` times.

    Args:
        levels: Subdivisions.

    Returns:
        (vertices (V, 3), triangles (T, 3)).
    """
    p = (1 + 5**0.5) / 2
    v = [
        (-1, p, 0),
        (1, p, 0),
        (-1, -p, 0),
        (1, -p, 0),
        (0, -1, p),
        (0, 1, p),
        (0, -1, -p),
        (0, 1, -p),
        (p, 0, -1),
        (p, 0, 1),
        (-p, 0, -1),
        (-p, 0, 1),
    ]
    f = [
        (0, 11, 5),
        (0, 5, 1),
        (0, 1, 7),
        (0, 7, 10),
        (0, 10, 11),
        (1, 5, 9),
        (5, 11, 4),
        (11, 10, 2),
        (10, 7, 6),
        (7, 1, 8),
        (3, 9, 4),
        (3, 4, 2),
        (3, 2, 6),
        (3, 6, 8),
        (3, 8, 9),
        (4, 9, 5),
        (2, 4, 11),
        (6, 2, 10),
        (8, 6, 7),
        (9, 8, 1),
    ]
    verts = [np.array(x, float) / np.linalg.norm(x) for x in v]
    for _ in range(levels):
        mid: dict = {}

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                mid[key] = len(verts) - 1
            return mid[key]

        f = [
            t
            for a, b, c in f
            for t in (
                (a, middle(a, b), middle(c, a)),
                (b, middle(b, c), middle(a, b)),
                (c, middle(c, a), middle(b, c)),
                (middle(a, b), middle(b, c), middle(c, a)),
            )
        ]
    return np.array(verts), np.array(f)


def report_exact(res: dict) -> str:
    """The exact part's tables.

    Args:
        res: The part's results (what its run returned).

    Returns:
        The part's markdown.
    """
    lines = [
        "## Exact collision: what the bounding-box test costs",
        "",
        "The paper's fields as boxes (one per run of cells, inset by 1e-6 of a cell, so that their conservative "
        "grid is the field itself), the Table 2 real targets and seeds. *grid*: the paper's module-area test; "
        "*exact*: a module collides when the convex hull of its corners meets a box. Unacceptable = not exactly "
        "collision-free in the mode's own sense; *exactly free* counts answers whose bodies miss every box.",
        "",
    ]
    head = [
        "case",
        "random configs",
        "grid rejects",
        "of which exactly free",
        "first grid-colliding module: exactly free",
    ]
    rows = []
    cases_ = [k for k in res if k != "raster"]
    for key in cases_:
        r = res[key]["rejections"]
        rows.append(
            [
                case_name(res[key]["dim"], res[key]["field"]),
                r["configs"],
                r["grid_rejects"],
                f"{r['exactly_free']} ({100 * r['exactly_free'] / max(1, r['grid_rejects']):.0f}%)",
                f"{r['modules_free']} of {r['modules_rejected']} "
                f"({100 * r['modules_free'] / max(1, r['modules_rejected']):.0f}%)",
            ]
        )
    lines += [md_table(head, rows), ""]
    head = [
        "case",
        "method / collision",
        "n",
        "error mean ± s.e. (n acc.)",
        "unacceptable",
        "exactly free",
        "ok / no-escape / loop-limit",
        "time median (ms)",
        "grid answers = ObstacleGrid answers",
    ]
    rows = []
    for key in cases_:
        for name, recs in res[key]["solves"].items():
            s = summary(recs)
            same = [r["same_as_paper_grid"] for r in recs if "same_as_paper_grid" in r]
            st = s["status"]
            rows.append(
                [
                    case_name(res[key]["dim"], res[key]["field"]),
                    name,
                    s["n"],
                    f"{num(s['error'])} ± {num(s['error_se'])} ({s['n_acc']})",
                    s["unacceptable"],
                    sum(r["exactly_free"] for r in recs),
                    status_cell(st),
                    ms(s["time_median"]),
                    f"{sum(same)} of {len(same)}" if same else "–",
                ]
            )
    lines += [md_table(head, rows), ""]
    head = [
        "case",
        "boxes",
        "grid query median (µs)",
        "exact query median (µs)",
        "ratio exact / grid",
        "modules scanned per query (grid / exact)",
        "Python call overhead (µs)",
    ]
    rows = []
    for key in cases_:
        q = res[key]["queries"]
        rows.append(
            [
                case_name(res[key]["dim"], res[key]["field"]),
                res[key]["boxes"],
                f"{q['grid']['median'] * 1e6:.2f}",
                f"{q['exact']['median'] * 1e6:.2f}",
                f"{q['exact']['median'] / q['grid']['median']:.1f}",
                f"{q['grid']['modules']:.1f} / {q['exact']['modules']:.1f}",
                f"{q['call_overhead'] * 1e6:.2f}",
            ]
        )
    lines += [
        "Time per first-collision query (`Obstacles.first_collision`, one Python call, random configurations; "
        "the overhead column is the same call on a one-module, empty grid).",
        "",
        md_table(head, rows),
        "",
    ]
    n = next(iter(res["raster"].values()))["n"]
    head = ["shapes", f"build {n}³ (s, median of 3)", "occupied cells"]
    rows = [[k, f"{v['median']:.3f}", v["occupied"]] for k, v in res["raster"].items()]
    lines += [
        f"Conservative rasterisation on a {n}³ grid (`dahm.Obstacles(shapes, n={n})`, "
        "including the summed-area table).",
        "",
        md_table(head, rows),
    ]
    return "\n".join(lines)


PARTS = {"exact": (run_exact, lambda res, cfg: report_exact(res), None)}
