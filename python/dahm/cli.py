"""The `dahm` command: `dahm solve` (the main job), `dahm info`, `dahm bench`."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .api import MEANS, METHODS, distance, real_targets, solve
from .errors import DahmError
from .model import Manipulator
from .obstacles import ObstacleGrid
from .solution import Solution


def _manipulator(kind: str, n: int) -> Manipulator:
    return Manipulator.vgt(n) if kind == "vgt" else Manipulator.rps(n)


def _grid(field: str, m: Manipulator, n: int | None) -> ObstacleGrid | None:
    if field == "none":
        return None
    divisions = n if n is not None else 4 * m.n_modules
    make = ObstacleGrid.p_field if field == "p" else ObstacleGrid.s_field
    return make(dim=m.dim, n=divisions, half_size=m.l_max)


def _pose(values: list[float], dim: int) -> np.ndarray:
    """2D: x y θ; 3D: x y z and a rotation vector rx ry rz (radians)."""
    want = 3 if dim == 2 else 6
    if len(values) != want:
        raise DahmError(f"--target takes {want} numbers for a {dim}D manipulator, got {len(values)}")
    g = np.eye(dim + 1)
    if dim == 2:
        x, y, t = values
        g[:2, :2] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
        g[:2, 2] = x, y
    else:
        w = np.array(values[3:])
        t = float(np.linalg.norm(w))
        k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / (t if t else 1.0)
        g[:3, :3] = np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k
        g[:3, 3] = values[:3]
    return g


def _row(label: str, config: np.ndarray) -> str:
    return f"{label:<34}" + " ".join(f"{j + 1:>2}" for j in config)


def print_steps(sol: Solution, limit: int) -> None:
    """The step table of the paper's Table 1 (configurations printed j + 1)."""
    n = len(sol.config)
    print(f"{'step (module:)':<34}" + " ".join(f"{i + 1:>2}" for i in range(n)))
    rows = []
    for k, s in enumerate(sol.trace, 1):
        detail = ""
        if s.step == "first-collision":
            detail = f" (m_col {s.m_col + 1})" if s.m_col is not None else " (none)"
        elif s.step == "escaping" and s.m_pos is not None:
            detail = f" (m_pos {s.m_pos + 1})"
        rows.append(_row(f"{k}- {s.step}{detail}", s.config))
    if len(rows) > limit:
        head, tail = rows[: limit - 4], rows[-4:]
        rows = head + [f"... {len(rows) - len(head) - len(tail)} steps not shown (--steps to see more)"] + tail
    print("\n".join(rows))


def cmd_solve(args: argparse.Namespace) -> int:
    if args.scene is not None:
        from .scene import cli_solve

        return cli_solve(args.scene, args.plot, args.steps)
    m = _manipulator(args.manipulator, args.modules)
    grid = _grid(args.field, m, args.divisions)
    if args.target is not None:
        target = _pose(args.target, m.dim)
        origin = "given"
    else:
        frames, configs = real_targets(m, grid, 1, args.seed)
        target = frames[0]
        origin = f"real target, seed {args.seed}: configuration {' '.join(str(j + 1) for j in configs[0])}"
    sol = solve(
        m, target, grid, method=args.method, iterations=args.iterations, weight=args.weight,
        seed=args.seed, mean=args.mean, max_loops=args.max_loops,
    )
    field = {"p": "P-field", "s": "S-field", "none": "no obstacles"}[args.field]
    print(f"dahm solve: {m.n_modules}-module {args.manipulator.upper()} manipulator, {field}, method {args.method}")
    print(f"target ({origin}):")
    print(np.array2string(target, precision=4, suppress_small=True))
    print()
    print_steps(sol, args.steps)
    print()
    verdict = "collision-free" if sol.collision_free else "UNACCEPTABLE (collides)"
    print(f"status {sol.status}; {verdict}; error {sol.error:.4f} (normalised D); "
          f"loops {sol.loops}; online time {sol.online_seconds * 1e3:.3f} ms")
    if args.plot:
        from .plot import draw_steps

        draw_steps(m, sol, grid, target, path=args.plot)
        print(f"wrote {args.plot}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    for kind in ("vgt", "rps"):
        m = _manipulator(kind, args.modules)
        mod = m.modules[0]
        print(f"{m.n_modules}-module {'VGT (2D)' if kind == 'vgt' else '3-RPS (3D)'} manipulator: "
              f"L_min = {m.l_min:.6g}, L_max = {m.l_max:.6g}, {m.n_configs} configurations")
        axes = "x y" if m.dim == 2 else "x y z"
        print(f"  module configurations (j + 1; end origin {axes}; rotation angle; radius):")
        for j in range(mod.n_configs):
            g = mod.frames[j]
            rotation = g.copy()
            rotation[:-1, -1] = 0.0
            angle = np.degrees(distance(np.eye(m.dim + 1), rotation, L=1.0))
            origin = " ".join(f"{v:+.5f}" for v in g[:-1, -1])
            print(f"    {j + 1}: {origin}   {angle:7.3f} deg   R = {mod.radii[j]:.5f}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """The benchmark runner shipped in the package (dahm.bench)."""
    from . import bench

    args.parts = bench.check_parts(args.parts, tuple(bench.parts()), args.error)
    return bench.run(args, "dahm bench " + " ".join(args.argv))


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dahm", description="Obstacle avoidance for discretely actuated hyper-redundant manipulators.")
    sub = p.add_subparsers(dest="command")
    s = sub.add_parser("solve", help="solve one problem (default: the paper's VGT in the S-field, a seeded real target)")
    s.add_argument("scene", nargs="?", help="a TOML scene file (docs/howto/obstacles.md); the other options then come from it")
    s.add_argument("--manipulator", choices=("vgt", "rps"), default="vgt")
    s.add_argument("--modules", type=int, default=20, help="number of modules (default 20)")
    s.add_argument("--field", choices=("p", "s", "none"), default="s")
    s.add_argument("--divisions", type=int, default=None, help="grid divisions per axis (default 4 x modules)")
    s.add_argument("--seed", type=int, default=7, help="seed of the target and of the solver (default 7, a problem that needs six escapes)")
    s.add_argument("--target", type=float, nargs="+", metavar="V", help="explicit target: x y theta (2D) or x y z rx ry rz (3D)")
    s.add_argument("--method", choices=METHODS, default="paper")
    s.add_argument("--mean", choices=MEANS, default="module-means")
    s.add_argument("--iterations", type=int, default=10)
    s.add_argument("--weight", type=float, default=0.5)
    s.add_argument("--max-loops", type=int, default=1000)
    s.add_argument("--steps", type=int, default=40, help="most steps of the table to print")
    s.add_argument("--plot", metavar="PNG", help="draw the steps like the paper's Figure 4 (needs matplotlib)")
    s.set_defaults(run=cmd_solve)
    i = sub.add_parser("info", help="print the paper's two manipulators")
    i.add_argument("--modules", type=int, default=20)
    i.set_defaults(run=cmd_info)
    b = sub.add_parser("bench", help="the paper's Table 2 and Figures 9-10, speed, and the methods beyond the paper")
    from . import bench

    bench.add_arguments(b, tuple(bench.parts()))
    b.set_defaults(error=b.error)
    b.set_defaults(run=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = parser()
    commands = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help")):
        argv = ["solve", *argv]  # `dahm` alone, or with solve's options, solves
    args = p.parse_args(argv)
    args.argv = argv[1:]
    try:
        return args.run(args)
    except DahmError as e:
        print(f"dahm: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
