"""Checks that the files of the Rust core depend on each other in one
direction: no circle of `crate::` (or `super::`) paths between files
(test code excluded), and each file uses only those above it in
docs/algorithm.md §9's table or in its own row (a file is in the row that
names it, else in its directory's; `lib.rs` aside). Prints each circle,
each file out of order and each file the table misses or names in vain;
exits 1 if there is one.

    python scripts/check_layers.py [crates/dahm-core/src]
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from _graph import cycles
from check_panics import report, sources

PATH = re.compile(r"\b(crate|super)((?:::[a-z_][a-z0-9_]*)+)")
CHILD = re.compile(r"^\s*(?:pub(?:\(crate\))? )?use ([a-z_][a-z0-9_]*)::", re.M)


def module_of(src: Path, file: Path) -> tuple[str, ...]:
    parts = file.relative_to(src).with_suffix("").parts
    if parts[-1] in ("mod", "lib"):
        parts = parts[:-1]
    return tuple(parts)


def resolve(modules: dict[tuple[str, ...], Path], here: tuple[str, ...], kind: str, names: list[str]) -> Path | None:
    base = () if kind == "crate" else here[:-1]
    path = base + tuple(names)
    for k in range(len(path), len(base), -1):
        if path[:k] in modules:
            return modules[path[:k]]
    return None


def edges(src: Path) -> dict[Path, set[Path]]:
    code = {f: c for f, (_, c) in sources(src).items()}
    files = sorted(code)
    modules = {module_of(src, f): f for f in files}
    graph: dict[Path, set[Path]] = {f: set() for f in files}
    for f in files:
        here = module_of(src, f)
        # `use crate::a::{b, c}` and plain paths `crate::a::b::c`.
        for kind, rest in PATH.findall(code[f]):
            target = resolve(modules, here, kind, rest.strip(":").split("::"))
            if target is not None and target != f:
                graph[f].add(target)
        # A parent's paths into its own child modules (`use child::Item`).
        for name in CHILD.findall(code[f]):
            child = modules.get(here + (name,))
            if child is not None:
                graph[f].add(child)
    return graph


def rows(doc: Path) -> dict[str, int]:
    """The files and directories of §9's table, each with its row."""
    text = doc.read_text()
    start = text.index("\n## 9.")
    section = text[start : text.index("\n## ", start + 1)]
    table = [line.split("|") for line in section.splitlines() if line.startswith("| ")]
    return {name: r for r, cells in enumerate(table) for name in re.findall(r"`([^`]+)`", cells[2])}


def out_of_order(src: Path, graph: dict[Path, set[Path]], listed: dict[str, int]) -> list[str]:
    """What breaks §9's order: files it misses, names it has in vain, uses of a file listed below."""
    row: dict[Path, int] = {}
    problems = []
    for f in sorted(graph):
        name = str(f.relative_to(src))
        dirs = [d for d in listed if d.endswith("/") and name.startswith(d)]
        if name in listed:
            row[f] = listed[name]
        elif dirs:
            row[f] = listed[max(dirs, key=len)]
        elif name != "lib.rs":
            problems.append(f"{name} is in no row of docs/algorithm.md §9")
    names = {str(f.relative_to(src)) for f in graph}
    problems += [
        f"docs/algorithm.md §9 names {n}, no file of the core"
        for n in listed
        if not any(m.startswith(n) for m in names)
    ]
    for f in sorted(row):
        for t in sorted(graph[f]):
            if t in row and row[t] > row[f]:
                problems.append(
                    f"{f.relative_to(src)} uses {t.relative_to(src)}, listed below it in docs/algorithm.md §9"
                )
    return problems


def main() -> int:
    root = Path(__file__).parent.parent
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "crates/dahm-core/src"
    graph = edges(src)
    problems = []
    for component in cycles(graph):
        problems.append(f"files that depend on each other: {', '.join(str(f.relative_to(src)) for f in component)}")
        for f in component:
            inside = sorted(str(g.relative_to(src)) for g in graph[f] if g in component)
            problems.append(f"  {f.relative_to(src)} -> {', '.join(inside)}")
    problems += out_of_order(src, graph, rows(root / "docs/algorithm.md"))
    return report(
        problems, f"layers: {len(graph)} files, no circle of dependencies, in the order of docs/algorithm.md §9"
    )


if __name__ == "__main__":
    sys.exit(main())
