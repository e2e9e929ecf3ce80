"""Throughput of many problems (docs/algorithm.md §14): the paper method on
the four Table 2 cases as a Python loop of `dahm.solve`, as `solve_batch` on
1 and 2 threads, and (when `distributed` is installed) on a Dask
`LocalCluster` of 2 single-thread workers.

Sizes follow the run's `targets` (100 full, 10 quick): 10·targets problems
per case for the local rates, 1000·targets for the Dask batch (2D, P-field);
below 100 targets (quick) one run each and 100·targets for Dask, a smoke run
of a few seconds. Runs alternate so that the machine's load hits every
variant alike; each rate is the median of the runs.
"""

from __future__ import annotations

import os
import pickle
import statistics
import time
from typing import Any

import numpy as np

import dahm
from dahm.batch import executor_chunk_size

from .common import DIMS, FIELDS, ITERATIONS, MAX_LOOPS, TABLE2_SEEDS, WEIGHT, case_name, grid, manipulator, md_table

REPEATS = 7  # runs per variant (1 below FULL_TARGETS)
DASK_REPEATS = 2
FULL_TARGETS = 100
DASK_SEED = 301
OPTIONS: dict[str, Any] = dict(method="paper", iterations=ITERATIONS, weight=WEIGHT, max_loops=MAX_LOOPS)


def _seconds(run) -> float:
    t = time.perf_counter()
    run()
    return time.perf_counter() - t


def _timed(run) -> tuple[float, float]:
    """(wall, CPU) seconds of `run()`; CPU time is the whole process's, every thread included."""
    t, c = time.perf_counter(), time.process_time()
    run()
    return time.perf_counter() - t, time.process_time() - c


def _loop(m, frames, g, trace=False):
    return [dahm.solve(m, f, g, seed=k, trace=trace, **OPTIONS) for k, f in enumerate(frames)]


def run_batch(cfg) -> dict:
    """Throughput of `dahm.solve_batch`: threads, chunking, a Python loop of `dahm.solve`, and Dask.

    Args:
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The results, JSON-ready (raw.json keeps them).
    """
    n = 10 * cfg["targets"]
    full = cfg["targets"] >= FULL_TARGETS
    repeats = REPEATS if full else 1
    out: dict = dict(cases={}, n=n, repeats=repeats)
    for dim in DIMS:
        m = manipulator(dim)
        for field in FIELDS:
            g = grid(dim, field)
            frames, _ = dahm.real_targets(m, g, n, TABLE2_SEEDS[(dim, field)])
            runs = dict(
                loop_trace=lambda: _loop(m, frames, g, trace=True),
                loop=lambda: _loop(m, frames, g),
                batch1=lambda: dahm.solve_batch(m, frames, g, threads=1, **OPTIONS),
                batch2=lambda: dahm.solve_batch(m, frames, g, threads=2, **OPTIONS),
            )
            times: dict = {name: [] for name in runs}
            for _ in range(repeats):
                for name, run in runs.items():
                    times[name].append(_timed(run))
            # The answers agree (the batch is the loop, solved elsewhere).
            same = bool(
                np.array_equal(
                    np.array([s.config for s in _loop(m, frames[:50], g)]),
                    dahm.solve_batch(m, frames[:50], g, threads=2, **OPTIONS).configs,
                )
            )
            out["cases"][f"{dim}-{field}"] = dict(dim=dim, field=field, times=times, same=same, load=os.getloadavg()[0])
    out["dask"] = run_dask((1000 if full else 100) * cfg["targets"], DASK_REPEATS if full else 1)
    return out


def run_dask(n: int, repeats: int) -> dict | None:
    """A 2D P-field batch of `n` targets locally on 2 threads and on a
    LocalCluster of 2 single-thread worker processes, alternately.

    Args:
        n: The number of targets.
        repeats: Runs of each.

    Returns:
        Local and remote wall times, start-up, load, whether the answers agree,
        chunking and pickle sizes; None without distributed.
    """
    try:
        import distributed
    except ImportError:
        return None
    m, g = manipulator("2D"), grid("2D", "P")
    frames, _ = dahm.real_targets(m, g, n, DASK_SEED)
    t = time.perf_counter()
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        startup = time.perf_counter() - t
        ex = client.get_executor()
        client.submit(sum, [1]).result()  # the workers are up
        local, remote = [], []
        for _ in range(repeats):
            local.append(n / _seconds(lambda: dahm.solve_batch(m, frames, g, threads=2, **OPTIONS)))
            t = time.perf_counter()
            b = dahm.solve_batch(m, frames, g, executor=ex, threads=1, **OPTIONS)
            remote.append(n / (time.perf_counter() - t))
        chunks = -(-n // executor_chunk_size(n))
        solve_seconds = float(b.online_seconds.sum())
        same = bool(np.array_equal(b.configs, dahm.solve_batch(m, frames, g, threads=2, **OPTIONS).configs))
    chunk = executor_chunk_size(n)
    sizes = dict(
        manipulator=len(pickle.dumps(m)),
        grid=len(pickle.dumps(g)),
        targets_per_chunk=chunk * (m.dim + 1) ** 2 * 8,
        answers_per_chunk=chunk * (m.n_modules * 8 + 8 * 7),
        rebuild_seconds=statistics.median(_seconds(lambda: pickle.loads(pickle.dumps((m, g)))) for _ in range(21)),
    )
    return dict(
        n=n,
        repeats=repeats,
        local=local,
        remote=remote,
        startup=startup,
        load=os.getloadavg()[0],
        solve_seconds=solve_seconds,
        same=same,
        chunk=chunk,
        chunks=chunks,
        sizes=sizes,
    )


def report_batch(res: dict, cfg) -> str:
    """The batch part's tables.

    Args:
        res: The part's results (what its run returned).
        cfg: The run's settings (`FULL` or `QUICK`, with ``--targets``).

    Returns:
        The part's markdown.
    """
    n = res["n"]
    med = statistics.median
    rows = []
    for c in res["cases"].values():
        wall = {k: n / med(w for w, _ in v) for k, v in c["times"].items()}
        cpu = {k: med(cp for _, cp in v) / n * 1e3 for k, v in c["times"].items()}
        rows.append(
            [
                case_name(c["dim"], c["field"]),
                f"{wall['loop_trace']:.0f}",
                f"{wall['loop']:.0f}",
                f"{wall['batch1']:.0f}",
                f"{wall['batch2']:.0f}",
                f"{wall['batch1'] / wall['loop']:.2f}×",
                f"{wall['batch1'] / wall['loop_trace']:.2f}×",
                f"{wall['batch2'] / wall['batch1']:.2f}×",
                " / ".join(f"{cpu[k]:.3f}" for k in ("loop_trace", "loop", "batch1", "batch2")),
                f"{c['load']:.1f}",
                "yes" if c["same"] else "**no**",
            ]
        )
    text = [
        "## Throughput of many problems (solve_batch)",
        "",
        f"The paper method (W = {WEIGHT}, N_itr = {ITERATIONS}, max_loops = {MAX_LOOPS}) on {n} real "
        f"targets per case, problem k with seed k, the batch without traces. Rates in problems per second of "
        f"wall time, median of {res['repeats']} alternating runs; "
        "loop = `dahm.solve` per target, with its default trace "
        "or with `trace=False`. CPU time is the process's (all threads) per problem, in ms; load = the "
        "1-minute load average after the case (the machine has "
        f"{os.cpu_count()} cores, shared).",
        "",
        md_table(
            [
                "case",
                "loop (trace)",
                "loop (no trace)",
                "batch, 1 thread",
                "batch, 2 threads",
                "1 thread / loop",
                "1 thread / loop (trace)",
                "2 threads / 1 thread",
                "CPU ms: loop (trace) / loop / batch 1 / batch 2",
                "load",
                "same answers",
            ],
            rows,
        ),
    ]
    d = res["dask"]
    if d is None:
        text += ["", "Dask: `distributed` is not installed (`pip install 'dahm[dask]'`), so no cluster run."]
    else:
        lo, re_ = med(d["local"]), med(d["remote"])
        s = d["sizes"]
        text += [
            "",
            f"Dask `LocalCluster`, 2 worker processes of 1 thread, {d['n']} targets (2D, P-field) in chunks of "
            f"{d['chunk']}, against the local batch on 2 threads (median of {d['repeats']} alternating runs; cluster "
            f"start-up {d['startup']:.1f} s, not counted; load {d['load']:.1f}):",
            "",
            md_table(
                ["local, 2 threads", "Dask, 2 workers", "Dask / local", "same answers"],
                [[f"{lo:.0f}/s", f"{re_:.0f}/s", f"{re_ / lo:.0%}", "yes" if d["same"] else "**no**"]],
            ),
            "",
            f"Each chunk ships the pickled manipulator ({s['manipulator']} B), grid ({s['grid']} B) and its targets "
            f"({s['targets_per_chunk']} B) and brings back its answers (~{s['answers_per_chunk']} B) for each of "
            f"{d['chunks']} chunks; unpickling the manipulator and grid (rebuilding their tables) takes "
            f"{s['rebuild_seconds'] * 1e3:.2f} ms a chunk. The problems' own solve time adds up to "
            f"{d['solve_seconds']:.2f} s, so the wall time beyond {d['solve_seconds'] / 2:.2f} s (two workers) "
            f"is scheduling, transfer, rebuilding and the client's reassembly.",
        ]
    return "\n".join(text)


PARTS = {"batch": (run_batch, report_batch, None)}
