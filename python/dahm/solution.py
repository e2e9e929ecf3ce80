"""What a solve returns: the answer and the steps that led to it (Table 1, Fig. 4)."""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, overload

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from . import _core

# The values of Solution.status and what they mean (docs/algorithm.md §6).
STATUSES = {
    "ok": "the answer is collision-free (or there are no obstacles)",
    "collides": "the answer collides: inverse kinematics only, the GA's best, or refine found no collision-free one",
    "no-escape": "the paper's loop: the same module kept colliding and escaping stepped back past the base (collides)",
    "loop-limit": "the paper's loop ran max_loops passes (collides)",
    "infeasible": "exhaustive proved that no configuration is collision-free",
}


def pose_errors(end_frame: npt.NDArray[np.float64], target: npt.NDArray[np.float64]) -> tuple[float, float]:
    """(position error, angle error): the distance between the two origins
    (length units) and the rotation angle between the two frames (radians)."""
    from . import _core

    dim = end_frame.shape[0] - 1
    rotations = [np.array(g, dtype=np.float64) for g in (end_frame, target)]
    for g in rotations:
        g[:dim, dim] = 0.0
    angle = _core.distance(dim, rotations[0], rotations[1], 1.0)
    return float(np.linalg.norm(end_frame[:dim, dim] - target[:dim, dim])), float(angle)


def _same(a: object, b: object) -> bool:
    """Field equality: arrays element by element (shape and values), floats
    with NaN equal to NaN (an unset error is NaN), the rest with ``==``."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


@dataclass(frozen=True, eq=False)
class TraceStep:
    """One step of the online algorithm [3.2] and the configuration after it.

    ``step`` is "inverse-kinematics", "first-collision", "escaping" or
    "reconfiguration"; ``m_col`` / ``m_pos`` are 0-based module indices or
    None where they do not apply. Items can also be read as ``step["m_col"]``.
    Two steps are equal when all four items are (the configurations element
    by element).
    """

    step: str
    m_col: int | None
    m_pos: int | None
    config: npt.NDArray[np.int64]

    def __getitem__(self, key: str) -> Any:
        if key not in ("step", "m_col", "m_pos", "config"):
            raise KeyError(key)
        return getattr(self, key)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TraceStep):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def to_dict(self) -> dict[str, Any]:
        """The step as a dict: ``step``, ``m_col``, ``m_pos`` (str, int or None)
        and ``config`` (a new int64 array)."""
        return {"step": self.step, "m_col": self.m_col, "m_pos": self.m_pos, "config": np.array(self.config)}


class Trace(Sequence[TraceStep]):
    """The steps of a solve, held as the core's four columns and read as a
    sequence of `TraceStep` (a new step, with its own configuration array,
    on each access): keeping a loop-limit run's thousands of steps costs
    four arrays, not thousands of objects.

    ``len``, indexing (negative too; a slice gives a list), iteration and
    ``==`` (with any sequence of steps, e.g. a list) behave as for a list
    of steps; it pickles as one.
    """

    __slots__ = ("_kinds", "_m_col", "_m_pos", "_configs")

    def __init__(
        self,
        kinds: npt.NDArray[np.uint8],
        m_col: npt.NDArray[np.int64],
        m_pos: npt.NDArray[np.int64],
        configs: npt.NDArray[np.int64],
    ) -> None:
        self._kinds, self._m_col, self._m_pos, self._configs = kinds, m_col, m_pos, configs

    def __len__(self) -> int:
        return len(self._kinds)

    @overload
    def __getitem__(self, i: int) -> TraceStep: ...

    @overload
    def __getitem__(self, i: slice) -> list[TraceStep]: ...

    def __getitem__(self, i: int | slice) -> TraceStep | list[TraceStep]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        k = len(self)
        i = operator.index(i)
        if not -k <= i < k:
            raise IndexError(f"trace index {i} out of range for {k} steps")
        i %= k
        from . import _core

        m_col, m_pos = int(self._m_col[i]), int(self._m_pos[i])
        return TraceStep(
            _core.STEP_KINDS[self._kinds[i]],
            None if m_col < 0 else m_col,
            None if m_pos < 0 else m_pos,
            self._configs[i].copy(),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, str | bytes):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return repr(list(self))

    def __reduce__(self) -> tuple[Any, ...]:
        return (list, (list(self),))


@dataclass(frozen=True, eq=False, repr=False)
class Solution:
    """An answer of ``dahm.solve`` (docs/algorithm.md §6).

        ``config`` holds one 0-based configuration index per module and
        ``end_frame`` its end frame, in the manipulator's length units.
        ``error`` is the normalised distance D from the end frame to the target
        (lengths divided by L_min); ``position_error`` (length units) and
        ``angle_error`` (radians) are its two parts, unnormalised. An answer
        that is not ``collision_free`` is "unacceptable" [2.4]. ``status`` is one
        of ``STATUSES`` (docs/algorithm.md §6.9); "ok" only for a collision-free
        answer. ``loops`` counts the passes of the loop (first-collision checks),
        ``online_seconds`` the time of the solve, ``evaluations`` the candidate
        end frames the method evaluated. ``reached`` is None unless ``solve`` was
        given a ``tol``; then it says whether the answer is collision-free and
        within it. ``trace`` holds the steps, a sequence of `TraceStep` (a
    `Trace` read from the core's arrays, or a list; empty with
    ``trace=False``).
        ``target`` is the target the method steered to: the one given, or its
        projection onto the nearest rigid transform when it was only near-rigid
        (docs/algorithm.md §1.1). ``warnings`` says what is suspicious about
        the problem (also emitted as ``dahm.DahmWarning`` by ``dahm.solve``).

        Two solutions are equal (``==``) when they hold the same answer: every
        field but ``online_seconds`` agrees, arrays and trace element by element,
        so the same problem solved twice with the same seed compares equal.
        Solutions are not hashable (they hold arrays); they pickle.
    """

    config: npt.NDArray[np.int64]
    end_frame: npt.NDArray[np.float64]
    error: float
    collision_free: bool
    status: str
    loops: int
    online_seconds: float
    trace: Sequence[TraceStep] = field(default_factory=list)
    method: str = "paper"
    position_error: float = float("nan")
    angle_error: float = float("nan")
    reached: bool | None = None
    evaluations: int = 0
    target: np.ndarray | None = None
    warnings: tuple[str, ...] = ()

    @classmethod
    def from_core(cls, s: _core.Solution, method: str) -> Solution:
        """The Python view of a core solution.

        Parameters: s, the solution of the Rust core; method, the name of
        the method that produced it.
        Returns: a new Solution holding the core's arrays.
        """
        return cls(
            config=s.config,
            end_frame=s.end_frame,
            error=s.error,
            collision_free=s.collision_free,
            status=s.status,
            loops=s.loops,
            online_seconds=s.online_seconds,
            trace=Trace(*s.trace_columns),
            method=method,
            position_error=s.position_error,
            angle_error=s.angle_error,
            reached=s.reached,
            evaluations=s.evaluations,
            target=s.target,
            warnings=tuple(s.warnings),
        )

    @property
    def acceptable(self) -> bool:
        """Whether the answer is collision-free (the paper's "acceptable")."""
        return self.collision_free

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Solution):
            return NotImplemented
        return all(
            _same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self) if f.name != "online_seconds"
        )

    def __repr__(self) -> str:
        config = np.array2string(np.asarray(self.config), threshold=24, edgeitems=6, max_line_width=10**6)
        return (
            f"Solution(method={self.method!r}, status={self.status!r}, collision_free={self.collision_free}, "
            f"error={self.error:.4g}, loops={self.loops}, config={config}, trace=<{len(self.trace)} steps>)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain Python and NumPy values: floats, ints, bools,
        str, None; ``config`` and ``end_frame`` as new arrays; ``trace`` as a
        list of ``TraceStep.to_dict()``. ``Solution(**d)`` of the dict with
        ``trace`` mapped back through ``TraceStep(**step)`` rebuilds an equal
        solution."""
        d: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "trace":
                value = [step.to_dict() for step in value]
            elif isinstance(value, np.ndarray):
                value = np.array(value)
            elif isinstance(value, np.generic):
                value = value.item()
            d[f.name] = value
        return d
