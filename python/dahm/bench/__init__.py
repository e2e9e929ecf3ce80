"""The benchmark runner behind `dahm bench`: the paper's Table 2, Figures 9
and 10, speed against the plain-Python reference, and the methods beyond the
paper. It ships inside the package and writes only under its output folder.

    dahm bench [--quick] [--out DIR] [--parts table2,fig9,...] [--targets N]
    python -m dahm.bench ...                      # the same

Writes into DIR (default: a new folder `dahm-bench-<time>` in the current
directory): summary.md (everything), one markdown file per part, the
figures as PNG and raw.json (every sample). Needs matplotlib and tqdm
(`pip install 'dahm[bench]'`).

Every target is a real target (docs/algorithm.md §8) drawn by
`dahm.real_targets` with a seed named per case; problem k (0-based) of a case
is solved with `seed=k` by every method, so each number can be re-run alone
with `dahm.solve(..., seed=k)`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from ..cli import _integer
from . import batch, beyond, exact, gap, paper, plans, selfcollision, tracks
from .common import FULL, QUICK, machine, need

# The modules holding parts, in report order; each has PARTS = {name: (run, report, plot)}:
# run(cfg) -> results, report(results, cfg) -> markdown, plot(results, path) or None.
PART_MODULES = (paper, beyond, gap, exact, batch, selfcollision, plans, tracks)


def parts() -> dict:
    """Every part by name: (run, report, plot).

    Returns:
        The parts by name.
    """
    found: dict = {}
    for module in PART_MODULES:
        found.update(module.PARTS)
    return found


def default_out() -> Path:
    """A new folder in the current directory, never inside the package.

    Returns:
        The folder's path (not yet made).
    """
    return Path.cwd() / time.strftime("dahm-bench-%Y%m%d-%H%M%S")


def parse(argv: list[str] | None) -> argparse.Namespace:
    """The options of `python -m dahm.bench`.

    Args:
        argv: The arguments.

    Returns:
        The parsed options, ``parts`` as a checked list.
    """
    known = parts()
    p = argparse.ArgumentParser(prog="dahm bench", description=__doc__.split("\n\n")[0])
    add_arguments(p, tuple(known))
    args = p.parse_args(argv)
    args.parts = check_parts(args.parts, tuple(known), p.error)
    return args


def add_arguments(p: argparse.ArgumentParser, names: tuple[str, ...]) -> None:
    """The options of `dahm bench`, shared with the CLI.

    Args:
        p: The parser to add them to.
        names: The parts' names (the default of ``--parts``).
    """
    p.add_argument(
        "--quick", action="store_true", help="about 10 targets per case, fewer points (a few minutes on 2 cores)"
    )
    p.add_argument(
        "--out", type=out_folder, default=None, help="output folder (default: a new dahm-bench-<time> folder here)"
    )
    p.add_argument("--parts", default=",".join(names), help=f"comma-separated subset of {','.join(names)}")
    p.add_argument(
        "--targets", type=_integer("--targets", 1), default=None, help="targets per case (overrides the default)"
    )


def out_folder(text: str) -> str:
    """The argparse type of ``--out``: a new or existing folder, in a folder
    that exists (a typo in its parent is an error, not a tree of new folders).

    Args:
        text: The option's value.

    Returns:
        The value.

    Raises:
        argparse.ArgumentTypeError: naming what is wrong.
    """
    if not text:
        raise argparse.ArgumentTypeError("an empty folder name; give one such as dahm-bench")
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder; give a new or existing folder such as dahm-bench")
    parent = Path(text).parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"folder {str(parent)!r} does not exist")
    return text


def check_parts(value: str, names: tuple[str, ...], error) -> list[str]:
    """The parts named in ``--parts``, checked.

    Args:
        value: The comma-separated names.
        names: The known parts.
        error: Called with a message for no part, an unknown part or one
            named twice (the parser's ``error``, which exits 2).

    Returns:
        The chosen parts, in the order given.
    """
    chosen = [s.strip() for s in value.split(",") if s.strip()]
    if not chosen:  # an empty run would write a summary of nothing and succeed
        error(f"argument --parts: no part given: choose from {', '.join(names)}")
    bad = [s for s in chosen if s not in names]
    if bad:
        error(f"argument --parts: unknown part(s) {', '.join(bad)}: choose from {', '.join(names)}")
    twice = sorted({s for s in chosen if chosen.count(s) > 1}, key=chosen.index)
    if twice:
        error(f"argument --parts: {', '.join(twice)} named more than once (each part runs once)")
    return chosen


def run(args: argparse.Namespace, command: str) -> int:
    """Runs the chosen parts and writes the reports under args.out.

    Args:
        args: The parsed options (quick, out, parts, targets).
        command: The command line, for the summary.

    Returns:
        0.

    Raises:
        DahmError: without matplotlib or tqdm.
    """
    need("tqdm")
    matplotlib = need("matplotlib")
    matplotlib.use("Agg")
    known = parts()
    cfg = dict(QUICK if args.quick else FULL)
    if args.targets is not None:
        cfg["targets"] = cfg["fig9_targets"] = args.targets
    out = Path(args.out) if args.out is not None else default_out()
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    t0 = time.perf_counter()
    raw, sections, durations = {}, [], {}
    for part in args.parts:
        t = time.perf_counter()
        run_part, report, plot = known[part]
        raw[part] = run_part(cfg)
        durations[part] = time.perf_counter() - t
        text = report(raw[part], cfg)
        (out / f"{part}.md").write_text(text + "\n")
        sections.append(text)
        print(f"{part}: {durations[part]:.1f} s", file=sys.stderr)
        if plot is not None:
            plot(raw[part], out / f"{part}.png")
            sections.append(f"![{part}]({part}.png)")
    total = time.perf_counter() - t0
    settings = {k: list(v) if isinstance(v, tuple) else v for k, v in cfg.items()}
    head = [
        "# dahm: benchmark results" + (" (quick run)" if args.quick else ""),
        "",
        f"Command: `{command.strip()}`; started {time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(started))}; "
        f"took {total:.1f} s ({', '.join(f'{k} {v:.1f} s' for k, v in durations.items())}).",
        "",
        machine(),
        "",
        f"Settings: {json.dumps(settings)}",
    ]
    (out / "summary.md").write_text("\n\n".join(["\n".join(head), *sections]) + "\n")
    with open(out / "raw.json", "w") as f:
        json.dump(dict(settings=settings, seconds=durations, results=raw), f, default=str)
    print(f"wrote {out}/summary.md ({total:.1f} s)", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m dahm.bench`.

    Args:
        argv: The arguments (default ``sys.argv[1:]``).

    Returns:
        The exit status.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    return run(parse(argv), "dahm bench " + " ".join(argv))
