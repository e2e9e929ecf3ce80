"""What a solve returns: the answer and the steps that led to it (Table 1, Fig. 4)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def pose_errors(end_frame: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """(position error, angle error): the distance between the two origins
    (length units) and the rotation angle between the two frames (radians)."""
    from . import _core

    dim = end_frame.shape[0] - 1
    rotations = [np.array(g, dtype=np.float64) for g in (end_frame, target)]
    for g in rotations:
        g[:dim, dim] = 0.0
    angle = _core.distance(dim, rotations[0], rotations[1], 1.0)
    return float(np.linalg.norm(end_frame[:dim, dim] - target[:dim, dim])), float(angle)


@dataclass(frozen=True)
class TraceStep:
    """One step of the online algorithm [3.2] and the configuration after it.

    ``step`` is "inverse-kinematics", "first-collision", "escaping" or
    "reconfiguration"; ``m_col`` / ``m_pos`` are 0-based module indices or
    None where they do not apply. Items can also be read as ``step["m_col"]``.
    """

    step: str
    m_col: int | None
    m_pos: int | None
    config: np.ndarray

    def __getitem__(self, key: str):
        if key not in ("step", "m_col", "m_pos", "config"):
            raise KeyError(key)
        return getattr(self, key)


@dataclass(frozen=True)
class Solution:
    """An answer of ``dahm.solve`` (docs/algorithm.md §6).

    ``error`` is the normalised distance D from the end frame to the target;
    ``position_error`` (length units) and ``angle_error`` (radians) are its
    two parts, unnormalised. An answer that is not ``collision_free`` is
    "unacceptable" [2.4]. ``reached`` is None unless ``solve`` was given a
    ``tol``; then it says whether the answer is collision-free and within it.
    ``evaluations`` counts the candidate end frames the method evaluated.
    ``target`` is the target the method steered to: the one given, or its
    projection onto the nearest rigid transform when it was only near-rigid
    (docs/algorithm.md §1.1). ``warnings`` says what is suspicious about
    the problem (also emitted as ``dahm.DahmWarning`` by ``dahm.solve``).
    """

    config: np.ndarray
    end_frame: np.ndarray
    error: float
    collision_free: bool
    status: str
    loops: int
    online_seconds: float
    trace: list[TraceStep] = field(default_factory=list)
    method: str = "paper"
    position_error: float = float("nan")
    angle_error: float = float("nan")
    reached: bool | None = None
    evaluations: int = 0
    target: np.ndarray | None = None
    warnings: tuple[str, ...] = ()

    @classmethod
    def from_core(cls, s, method: str) -> Solution:
        """The Python view of a core solution."""
        return cls(
            config=s.config,
            end_frame=s.end_frame,
            error=s.error,
            collision_free=s.collision_free,
            status=s.status,
            loops=s.loops,
            online_seconds=s.online_seconds,
            trace=[TraceStep(*row) for row in s.trace],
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
        return self.collision_free
