"""Checks that the modules of the Python package depend on each other in one
direction: no circle of imports between the modules of python/dahm, and
imports at the top of modules. An import inside a function is allowed only
for an optional heavy dependency (`LAZY`: matplotlib, Pillow (which comes
with it), tqdm, plotly, Dask's distributed, and the package's own `dahm.plot`, `dahm.bench` and
`dahm.viewer` (whose drawing modules import plotly), which need them).
Imports under ``if TYPE_CHECKING:`` count like any other. Prints each circle
and misplaced import found and exits 1 if there is one.

    python scripts/check_imports.py [python/dahm]
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

# scripts/_graph.py, beside this file, however this file is run or loaded (tests load it by path).
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _graph import cycles  # noqa: E402

# What may be imported inside a function: optional dependencies, by top-level name, and the package's
# modules that use them.
LAZY = ("matplotlib", "mpl_toolkits", "PIL", "tqdm", "plotly", "distributed")
LAZY_MODULES = ("plot", "bench", "viewer")


def module_name(root: Path, file: Path) -> str:
    """The dotted name of a file of the package rooted at `root`."""
    parts = (root.name, *file.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(node: ast.Import | ast.ImportFrom, here: str, is_package: bool, modules: set[str]) -> list[str]:
    """The package's modules an import statement names."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        if node.level:
            base = here.split(".") if is_package else here.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            parent = ".".join(base + ([node.module] if node.module else []))
        else:
            parent = node.module or ""
        # `from x import y` names x.y when y is a module, else x.
        names = [f"{parent}.{a.name}" if f"{parent}.{a.name}" in modules else parent for a in node.names]
    found = []
    for name in names:
        # `import a.b.c` imports the longest prefix that is one of the package's modules.
        parts = name.split(".")
        for k in range(len(parts), 0, -1):
            if ".".join(parts[:k]) in modules:
                found.append(".".join(parts[:k]))
                break
    return found


def in_function(tree: ast.Module) -> set[ast.AST]:
    """The import statements inside a function body."""
    inner: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            inner.update(n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom)))
    return inner


def check(root: Path) -> list[str]:
    """Every problem found in the package at `root`, one line each."""
    files = {module_name(root, f): f for f in sorted(root.rglob("*.py"))}
    # Compiled extensions are modules too (known by their stubs), though they import nothing of the package.
    modules = set(files) | {module_name(root, f) for f in root.rglob("*.pyi")}
    edges: dict[str, set[str]] = {name: set() for name in modules}  # module -> the modules it imports
    problems = []
    for name, file in files.items():
        tree = ast.parse(file.read_text(), str(file))
        lazy = in_function(tree)
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            targets = imported(node, name, file.name == "__init__.py", modules)
            if node in lazy:
                top = [a.name.split(".")[0] for a in node.names] if isinstance(node, ast.Import) else []
                if isinstance(node, ast.ImportFrom) and not node.level:
                    top = [(node.module or "").split(".")[0]]
                allowed = all(t.split(".")[1] in LAZY_MODULES for t in targets if "." in t) and (
                    bool(targets) or all(t in LAZY for t in top)
                )
                if not allowed:
                    problems.append(f"{file}:{node.lineno}: import inside a function (only {', '.join(LAZY)} may be)")
                continue
            edges[name].update(t for t in targets if t != name)
    # Circles: the strongly connected components of more than one module.
    problems += ["import circle: " + " <-> ".join(component) for component in cycles(edges)]
    return problems


def main(argv: list[str]) -> int:
    root = Path(argv[0] if argv else Path(__file__).parent.parent / "python" / "dahm")
    problems = check(root)
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
