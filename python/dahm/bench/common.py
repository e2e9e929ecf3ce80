"""Settings and helpers shared by the benchmark parts: the paper's cases,
records and summaries of solutions, markdown formatting, the machine."""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from collections import Counter
from typing import Any, cast

import numpy as np

import dahm

# ---------------------------------------------------------------- settings

N_MODULES = 20
DIVISIONS = 80  # 4·N [4.1]
HALF_SIZE = 1.5  # L_max of the paper's manipulators
WEIGHT = 0.5
ITERATIONS = 10
MAX_LOOPS = 1000  # the default of dahm.solve, used for Table 2 and Figure 10
SPEED_MAX_LOOPS = 100  # both sides of the speed comparison

# Seeds of the real targets, one per case ("a seed names a sample").
TABLE2_SEEDS = {("2D", "P"): 201, ("2D", "S"): 202, ("3D", "P"): 203, ("3D", "S"): 204}
FIG9_SEEDS = {"2D": 91, "3D": 92}  # real targets without obstacles

FULL = dict(
    targets=100,
    fig9_targets=100,
    iterations=(0, 1, 2, 5, 10, 15, 20, 25, 30),
    speed_targets=10,
    offline_repeats=21,
    restarts=(1, 2, 4, 8, 16),
)
QUICK: dict[str, Any] = dict(
    targets=10, fig9_targets=10, iterations=(0, 2, 10, 30), speed_targets=3, offline_repeats=5, restarts=(1, 4)
)
RESTART_SEED_STRIDE = 1000  # restart r of problem k is solved with seed k + 1000·r (r = 0: the Table 2 run)

# Table 2 of the paper: offline, online, total CPU time (s), error, unacceptable answers.
PAPER_TABLE2 = {
    ("2D", "P", "paper"): (0.0034, 0.0950, 0.0984, 0.0537, 0),
    ("2D", "P", "ga"): (0.0036, 2.5970, 2.6006, 0.1217, 0),
    ("2D", "S", "paper"): (0.0069, 0.2039, 0.2108, 0.0632, 0),
    ("2D", "S", "ga"): (0.0077, 2.6802, 2.6879, 0.2464, 0),
    ("3D", "P", "paper"): (0.1717, 0.2109, 0.3827, 0.0603, 0),
    ("3D", "P", "ga"): (0.1706, 7.3702, 7.5408, 0.3725, 1),
    ("3D", "S", "paper"): (0.4375, 0.8287, 1.2662, 0.1321, 0),
    ("3D", "S", "ga"): (0.4214, 7.4037, 7.8252, 0.6579, 3),
}

FIG9_METHODS = (  # (label, method, mean)
    ("Su-M module-means", "suthakorn", "module-means"),
    ("Su-M workspace-mean", "suthakorn", "workspace-mean"),
    ("Tw-M module-means", "two-by-two", "module-means"),
    ("Tw-M workspace-mean", "two-by-two", "workspace-mean"),
    ("It-M module-means", "iteration", "module-means"),
    ("It-M workspace-mean", "iteration", "workspace-mean"),
    ("GA-M", "ga", "module-means"),
)

DIMS = ("2D", "3D")
FIELDS = ("P", "S")


# ---------------------------------------------------------------- helpers


def need(module: str):
    """An optional dependency of the bench, imported.

    Args:
        module: Its name.

    Returns:
        The module.

    Raises:
        DahmError: when it is not installed.
    """
    try:
        return __import__(module)
    except ImportError:
        raise dahm.DahmError(f"dahm bench needs {module}: pip install 'dahm[bench]' (matplotlib, tqdm)") from None


def progress(iterable, desc: str, total: int | None = None):
    """A tqdm bar over `iterable`, shown only on a terminal.

    Args:
        iterable: What to iterate.
        desc: The bar's label.
        total: The number of items, if `iterable` has no length.

    Returns:
        The wrapped iterable.
    """
    from tqdm import tqdm

    # Progress bars only on a terminal: a log or a pipe gets none.
    return tqdm(
        iterable,
        desc=desc,
        total=total,
        file=sys.stderr,
        leave=True,  # the last frame (100 %) stays
        dynamic_ncols=True,
        mininterval=1.0,
        disable=not sys.stderr.isatty(),
    )


def manipulator(dim: str):
    """The paper's manipulator of a case.

    Args:
        dim: "2D" (20 VGT modules) or "3D" (20 3-RPS modules).

    Returns:
        The manipulator.
    """
    return dahm.Manipulator.vgt(N_MODULES) if dim == "2D" else dahm.Manipulator.rps(N_MODULES)


def grid(dim: str, field: str | None):
    """The paper's field of a case.

    Args:
        dim: "2D" or "3D".
        field: "P", "S" or None.

    Returns:
        The grid (n = 80, h = 1.5), or None.
    """
    if field is None:
        return None
    make = dahm.ObstacleGrid.p_field if field == "P" else dahm.ObstacleGrid.s_field
    return make(dim=2 if dim == "2D" else 3, n=DIVISIONS, half_size=HALF_SIZE)


def case_name(dim: str, field: str | None = None) -> str:
    """The name of a case in the reports.

    Args:
        dim: "2D" or "3D".
        field: "P", "S" or None.

    Returns:
        E.g. "2D VGT, S-field".
    """
    robot = "2D VGT" if dim == "2D" else "3D 3-RPS"
    return robot if field is None else f"{robot}, {field}-field"


def record(sol: dahm.Solution, k: int) -> dict:
    """One solution as a record of the raw results.

    Args:
        sol: The solution.
        k: The problem's index (its seed).

    Returns:
        k, error, collision_free, status, loops, online_seconds (and the cycle of a loop-limit run).
    """
    rec = dict(
        k=k,
        error=sol.error,
        collision_free=sol.collision_free,
        status=sol.status,
        loops=sol.loops,
        online_seconds=sol.online_seconds,
    )
    if sol.status == "loop-limit":
        rec["cycle"] = cycle_of(sol)
    return rec


def cycle_of(sol: dahm.Solution, last: int = 50) -> dict:
    """The m_col / m_pos values (1-based, as the paper prints them) of the last
    `last` escaping steps of a run that hit the loop limit.

    Args:
        sol: A loop-limit solution with its trace.
        last: How many escaping steps to look at.

    Returns:
        ``{"m_col": [...], "m_pos": [...]}``, sorted.
    """
    esc = [s for s in sol.trace if s.step == "escaping"][-last:]
    # Escaping steps always name both modules.
    return dict(
        m_col=sorted({cast(int, s.m_col) + 1 for s in esc}), m_pos=sorted({cast(int, s.m_pos) + 1 for s in esc})
    )


def summary(recs: list[dict]) -> dict:
    """The statistics of a case's records.

    Args:
        recs: Records made by `record`.

    Returns:
        Counts, mean errors (of the acceptable answers, with their standard error, and of all), times and statuses.
    """
    acc = [r["error"] for r in recs if r["collision_free"]]
    times = [r["online_seconds"] for r in recs]
    return dict(
        n=len(recs),
        n_acc=len(acc),
        unacceptable=len(recs) - len(acc),
        error=statistics.fmean(acc) if acc else float("nan"),
        error_se=statistics.stdev(acc) / len(acc) ** 0.5 if len(acc) > 1 else float("nan"),
        error_all=statistics.fmean(r["error"] for r in recs) if recs else float("nan"),
        time=statistics.fmean(times) if times else float("nan"),
        time_median=statistics.median(times) if times else float("nan"),
        time_ok=statistics.fmean([r["online_seconds"] for r in recs if r["status"] == "ok"] or [float("nan")]),
        status=dict(Counter(r["status"] for r in recs)),
        loops=statistics.fmean(r["loops"] for r in recs) if recs else float("nan"),
    )


def md_table(headers: list[str], rows: list[list]) -> str:
    """A markdown table.

    Args:
        headers: The column names.
        rows: The rows, one value per column.

    Returns:
        The table's text.
    """
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def status_cell(statuses: dict[str, int]) -> str:
    """The paper loop's statuses as one table cell, "ok / no-escape / loop-limit".

    Args:
        statuses: Counts by status (a `summary`'s "status").

    Returns:
        The three counts, 0 for a status not counted.
    """
    return " / ".join(str(statuses.get(name, 0)) for name in ("ok", "no-escape", "loop-limit"))


def ms(seconds: float) -> str:
    """Milliseconds, three significant digits.

    Args:
        seconds: A time, or NaN.

    Returns:
        The text ("–" for NaN).
    """
    if seconds != seconds:
        return "–"
    v = seconds * 1e3
    return f"{v:.3g}" if v >= 1e-3 else f"{v:.2e}"


def num(x: float, digits: int = 4) -> str:
    """A number with `digits` decimals, or "–" for NaN.

    Args:
        x: The number.
        digits: Decimals.

    Returns:
        The text.
    """
    return "–" if x != x else f"{x:.{digits}f}"


def timed_offline(dim: str, field: str | None, repeats: int) -> dict:
    """Wall time of the offline part [3.1]: the manipulator's tables (module
    frames, centres, radii, mean frames; built once for equal modules) and the
    obstacle grid. Median and first of `repeats` builds.

    Args:
        dim: "2D" or "3D".
        field: "P", "S" or None.
        repeats: The number of builds.

    Returns:
        ``{"median", "first", "n"}`` in seconds.
    """
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        manipulator(dim)
        grid(dim, field)
        samples.append(time.perf_counter() - t)
    return dict(median=statistics.median(samples), first=samples[0], n=repeats)


def machine() -> str:
    """The machine the bench ran on, as markdown bullets.

    Returns:
        Platform, Python, NumPy and dahm versions, CPU count and model.
    """
    lines = [
        f"- {platform.platform()}, Python {platform.python_version()}, NumPy {np.__version__}, dahm {dahm.__version__}",
        f"- CPUs: {os.cpu_count()} (`os.cpu_count()`)",
    ]
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
        lines.append(f"- CPU model: {model}")
    except (OSError, StopIteration):
        pass
    return "\n".join(lines)
