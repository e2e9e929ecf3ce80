"""What a solve returns: the answer and the steps that led to it (Table 1, Fig. 4)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
    """An answer of ``dahm.solve`` (SPEC 6).

    ``error`` is the normalised distance D from the end frame to the target;
    an answer that is not ``collision_free`` is "unacceptable" [2.4].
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

    @property
    def acceptable(self) -> bool:
        return self.collision_free
