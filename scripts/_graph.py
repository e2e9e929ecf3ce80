"""Graph helpers shared by the layering checks (scripts/check_imports.py)."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TypeVar

N = TypeVar("N")


def cycles(graph: Mapping[N, set[N]]) -> list[list[N]]:
    """The strongly connected components of more than one node (Tarjan), each
    sorted, in the order found: every node of a circle of edges is in one.
    `graph` maps each node to the nodes it points to (every one a key);
    nodes must sort (visits go in sorted order, so the answer is stable)."""
    index: dict[N, int] = {}
    low: dict[N, int] = {}
    stack: list[N] = []
    on_stack: set[N] = set()
    found: list[list[N]] = []

    def visit(v: N) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    # A chain of imports as deep as the graph is large recurses that deep.
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph) + 100))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found
