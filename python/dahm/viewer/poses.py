"""The chain at one instant (a *pose*: every module in a state, or some of
them half-way through a switch) and what each of its modules meets, as the
Rust core tests it. Nothing here needs plotly.

A module in a state is drawn from its own tables (`Manipulator.module_frames`,
`Module.corners`), a pose during a switch from the core's chain at that
instant of the step (`instant`, the chain its dense check tests). What the
modules meet is asked of that chain too: every module against the obstacles
(not only the first collision), and the pairs of modules that meet.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInputError
from ..model import Manipulator
from .style import ROLES

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]


def check_solution(m: Manipulator, sol: Any, name: str) -> None:
    """Refuses a solution made for a manipulator of another dimension (its end
    frame's shape) or module count, naming the argument (`dahm.view`'s and
    `dahm.plot`'s pictures of it would be of another chain)."""
    shape = np.shape(sol.end_frame)
    if shape != (m.dim + 1, m.dim + 1):
        raise InvalidInputError(
            f"{name} is a solution for a {shape[0] - 1}D manipulator (its end frame has shape {shape}), m is {m.dim}D"
        )
    if np.shape(sol.config) != (m.n_modules,):
        raise InvalidInputError(f"{name} is a solution for {np.size(sol.config)} modules, m has {m.n_modules}")


class Tables:
    """Each distinct module's end frames and corners, read once."""

    def __init__(self, m: Manipulator) -> None:
        self.m = m
        self._frames: dict[int, _F64] = {}
        self._corners: dict[int, list[_F64]] = {}

    def frame(self, i: int, j: int) -> _F64:
        """Module i's end frame in configuration j, in its base frame."""
        mod = self.m.modules[i]
        table = self._frames.get(id(mod))
        if table is None:
            table = self._frames[id(mod)] = mod.frames
        frame: _F64 = table[j]
        return frame

    def corners(self, i: int, j: int) -> _F64:
        """Module i's corners in configuration j, in its base frame."""
        mod = self.m.modules[i]
        table = self._corners.get(id(mod))
        if table is None:
            table = self._corners[id(mod)] = mod.corners
        return table[j]


@dataclass(frozen=True, eq=False)
class Pose:
    """The chain at one instant.

    Attributes:
        frames: (N+1, d+1, d+1): each module's base frame, then the end
            frame, in the manipulator's base frame.
        corners: N arrays (K_i, d): each module's corners, in the
            manipulator's base frame.
        local: The same corners in each module's own base frame.
        states: Each module's state as shown: ``"3"``, or ``"3→5"`` during a switch.
        config: The configuration, when every module is in a state (else None).
        moving: The modules during a switch.
        step: The pose as the core takes it: a configuration, the switches
            ``(module, to)`` of a step from it (none for a configuration)
            and the instant.
    """

    frames: _F64
    corners: list[_F64]
    local: list[_F64]
    states: list[str]
    config: _I64 | None
    moving: frozenset[int]
    step: tuple[_I64, list[tuple[int, int]], float]


def _placed(corners: _F64, g: _F64) -> _F64:
    """Points of a module's base frame `g`, in the manipulator's base frame."""
    d = g.shape[0] - 1
    out: _F64 = corners @ g[:d, :d].T + g[:d, d]
    return out


def at_config(m: Manipulator, config: _I64, tables: Tables, moves: Mapping[int, tuple[int, int]] | None = None) -> Pose:
    """The pose of a configuration (every module in its state).

    Args:
        m: The manipulator.
        config: The configuration (checked: an index out of range is an
            `InvalidInputError` of `module_frames`).
        tables: The manipulator's tables.
        moves: Modules shown as switching, ``{module: (from, to)}`` (the
            pose is still the configuration's: a switch's start or end).

    Returns:
        The pose.
    """
    frames = m.module_frames(config)
    cfg = [int(j) for j in config]
    moves = moves or {}
    local = [tables.corners(i, j) for i, j in enumerate(cfg)]
    corners = [_placed(c, g) for c, g in zip(local, frames)]
    states = [f"{moves[i][0]}→{moves[i][1]}" if i in moves else str(j) for i, j in enumerate(cfg)]
    config = np.array(config, dtype=np.int64)
    return Pose(frames, corners, local, states, config, frozenset(moves), (config, [], 0.0))


def in_switch(m: Manipulator, config: _I64, moves: Mapping[int, tuple[int, int]], s: float, tables: Tables) -> Pose:
    """The pose at instant `s` of a switch from `config`.

    Args:
        m: The manipulator.
        config: The configuration the switch starts from.
        moves: The modules that switch, ``{module: (from, to)}``.
        s: The instant, 0 (the start) to 1 (the end).
        tables: The manipulator's tables.

    Returns:
        The pose; at s = 0 and s = 1 exactly the configurations' own.
    """
    if s <= 0.0:
        return at_config(m, config, tables, moves)
    if s >= 1.0:
        after = np.array(config, dtype=np.int64)
        for i, (_, b) in moves.items():
            after[i] = b
        return at_config(m, after, tables, moves)
    start = np.ascontiguousarray(config, dtype=np.int64)
    step = (start, [(i, b) for i, (_, b) in moves.items()], s)
    frames, local, _, _ = m._core.instant(None, False, *step)
    corners = [_placed(c, g) for c, g in zip(local, frames)]
    states = [f"{moves[i][0]}→{moves[i][1]}" if i in moves else str(j) for i, j in enumerate(config)]
    return Pose(frames, corners, local, states, None, frozenset(moves), step)


@dataclass(frozen=True)
class Contacts:
    """What each module of a pose meets.

    Attributes:
        obstacle: Per module, whether it meets an obstacle.
        meets: Per module, the modules of the chain it meets (ascending).
    """

    obstacle: tuple[bool, ...]
    meets: tuple[tuple[int, ...], ...]

    def collides(self, i: int) -> bool:
        """Whether module i meets anything."""
        return self.obstacle[i] or bool(self.meets[i])


def contacts(m: Manipulator, pose: Pose, view: object, itself: bool) -> Contacts:
    """What each module of a pose meets, as the core tests it.

    Args:
        m: The manipulator.
        pose: The pose.
        view: The obstacles as the core takes them (`core_view`), or None.
        itself: Whether to find the modules that meet each other.

    Returns:
        The contacts.
    """
    _, _, hit, pairs = m._core.instant(view, itself, *pose.step)  # type: ignore[arg-type]
    meets: list[list[int]] = [[] for _ in range(m.n_modules)]
    for k, i in pairs:
        meets[k].append(i)
        meets[i].append(k)
    return Contacts(tuple(hit), tuple(tuple(sorted(x)) for x in meets))


def roles(n: int, found: Contacts, marks: Mapping[int, str]) -> list[str]:
    """Each module's role: the first of `ROLES` it has.

    Args:
        n: The number of modules.
        found: What they meet.
        marks: Roles given by the step shown (``first-collision``,
            ``escaping``, ``switching``), by module.

    Returns:
        One role per module.
    """
    out = []
    for i in range(n):
        has = {marks[i]} if i in marks else set()
        if found.obstacle[i]:
            has.add("obstacle")
        if found.meets[i]:
            has.add("self")
        out.append(next((r for r in ROLES if r in has), "free"))
    return out


def _modules_text(ks: Sequence[int]) -> str:
    if len(ks) == 1:
        return f"module {ks[0]}"
    return "modules " + ", ".join(str(k) for k in ks[:-1]) + f" and {ks[-1]}"


def hover(i: int, pose: Pose, found: Contacts, marks: Mapping[int, str], test: str) -> str:
    """The hover text of module i: its index, its state, what it meets.

    Args:
        i: The module (0-based).
        pose: The pose.
        found: What the modules meet.
        marks: Roles given by the step shown.
        test: The collision test ("grid" or "exact"), named with an obstacle.

    Returns:
        Lines joined by ``<br>``.
    """
    met = []
    if found.obstacle[i]:
        met.append(f"an obstacle ({test} test)")
    if found.meets[i]:
        met.append(_modules_text(found.meets[i]))
    lines = [f"<b>module {i}</b>", f"state {pose.states[i]}", "collides: " + (" and ".join(met) if met else "no")]
    mark = marks.get(i)
    if mark == "first-collision":
        lines.append("first collision (m_col)")
    elif mark == "escaping":
        lines.append("escaping (m_pos)")
    elif mark == "switching":
        lines.append("switching")
    return "<br>".join(lines)
