"""Checks that the files of the Rust core depend on each other in one
direction: no circle of `crate::` (or `super::`) paths between files
(test code excluded). Prints each circle found and exits 1 if there is one.

    python scripts/check_layers.py [crates/dahm-core/src]
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

PATH = re.compile(r"\b(crate|super)((?:::[a-z_][a-z0-9_]*)+)")
CHILD = re.compile(r"^\s*(?:pub(?:\(crate\))? )?use ([a-z_][a-z0-9_]*)::", re.M)


def module_of(src: Path, file: Path) -> tuple[str, ...]:
    parts = file.relative_to(src).with_suffix("").parts
    if parts[-1] in ("mod", "lib"):
        parts = parts[:-1]
    return tuple(parts)


def code_of(file: Path) -> str:
    """The file without comments and without its test module."""
    text = file.read_text()
    text = text.split("\n#[cfg(test)]")[0]
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def resolve(modules: dict[tuple[str, ...], Path], here: tuple[str, ...], kind: str, names: list[str]) -> Path | None:
    base = () if kind == "crate" else here[:-1]
    path = base + tuple(names)
    for k in range(len(path), len(base), -1):
        if path[:k] in modules:
            return modules[path[:k]]
    return None


def edges(src: Path) -> dict[Path, set[Path]]:
    files = [f for f in src.rglob("*.rs") if f.name != "tests.rs"]
    modules = {module_of(src, f): f for f in files}
    graph: dict[Path, set[Path]] = {f: set() for f in files}
    for f in files:
        here = module_of(src, f)
        code = code_of(f)
        # `use crate::a::{b, c}` and plain paths `crate::a::b::c`.
        for kind, rest in PATH.findall(code):
            target = resolve(modules, here, kind, rest.strip(":").split("::"))
            if target is not None and target != f:
                graph[f].add(target)
        # A parent's paths into its own child modules (`use child::Item`).
        for name in CHILD.findall(code):
            child = modules.get(here + (name,))
            if child is not None:
                graph[f].add(child)
    return graph


def cycles(graph: dict[Path, set[Path]]) -> list[list[Path]]:
    """One circle per strongly connected component of more than one file (Tarjan)."""
    index: dict[Path, int] = {}
    low: dict[Path, int] = {}
    stack: list[Path] = []
    on: set[Path] = set()
    found: list[list[Path]] = []

    def visit(v: Path) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def main() -> int:
    src = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent.parent / "crates/dahm-core/src")
    graph = edges(src)
    found = cycles(graph)
    for component in found:
        names = [str(f.relative_to(src)) for f in component]
        print(f"files that depend on each other: {', '.join(names)}")
        for f in component:
            inside = sorted(str(g.relative_to(src)) for g in graph[f] if g in component)
            print(f"  {f.relative_to(src)} -> {', '.join(inside)}")
    if found:
        return 1
    print(f"layers: {len(graph)} files, no circle of dependencies")
    return 0


if __name__ == "__main__":
    sys.exit(main())
