"""What a solve returns: the answer and the steps that led to it (Table 1, Fig. 4)."""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass, fields, replace
from typing import Any, cast, overload

import numpy as np
import numpy.typing as npt

from . import _convert as cv
from . import _core
from .errors import DahmWarning, InvalidInputError
from .options import METHODS, named_in

# The values of Solution.status and what they mean (docs/algorithm.md §6).
STATUSES = {
    "ok": "the answer is collision-free (or there are no obstacles)",
    "collides": "the answer collides: inverse kinematics only, the GA's best, or refine found no collision-free one",
    "no-escape": "the paper's loop: the same module kept colliding and escaping stepped back past the base (collides)",
    "loop-limit": "the paper's loop ran max_loops passes (collides)",
    "infeasible": "exhaustive proved that no configuration is collision-free",
}


#: Where a goal chosen toward a start came from (the core's list,
#: docs/algorithm.md §17.6): "method", the named method's own answer; or,
#: among answers as good as it, "toward-target" (the search toward the
#: target's last configuration), "start", "put-back" (the answer with
#: modules put back in their start states), "held-base" (the answer with
#: base modules held in their start states) or "short-tail" (the start with
#: only its last modules moved).
GOAL_ORIGINS: tuple[str, ...] = tuple(_core.GOAL_ORIGINS)
METHOD_ANSWER, TOWARD_TARGET = GOAL_ORIGINS[:2]

#: What `Solution.method` may say: one of `dahm.METHODS`, or a goal's origin
#: other than the method's answer.
ANSWERED_BY: tuple[str, ...] = (*METHODS, *GOAL_ORIGINS[1:])


def goal_method(origin: str, method: str) -> str:
    """The `Solution.method` of a goal chosen toward a start: `method` for
    its own answer, else the goal's origin (one of `GOAL_ORIGINS`)."""
    return method if origin == METHOD_ANSWER else origin


def _same(a: object, b: object) -> bool:
    """Field equality: arrays element by element (shape and values), floats
    with NaN equal to NaN (an unset error is NaN; in arrays too), the rest
    with ``==``."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind == b.dtype.kind == "f"))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


@dataclass(frozen=True, eq=False)
class TraceStep:
    """One step of the online algorithm [3.2] and the configuration after it.

    Items can also be read as ``step["m_col"]``. Two steps are equal when all
    four items are (the configurations element by element). The
    configuration is read-only.

    Attributes:
        step: "inverse-kinematics", "first-collision", "escaping" or
            "reconfiguration".
        m_col: The colliding module (0-based), or None where it does not apply.
        m_pos: The posterior module escaping re-chose (0-based), or None.
        config: The configuration after the step, (N,) int64.
    """

    step: str
    m_col: int | None
    m_pos: int | None
    config: npt.NDArray[np.int64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", cv.held(self.config, "config", "i", 1))
        if not isinstance(self.step, str) or self.step not in _core.STEP_KINDS:
            raise InvalidInputError(f"step must be one of {', '.join(_core.STEP_KINDS)}, got {cv.shown(self.step)}")
        for name in ("m_col", "m_pos"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, cv.as_int(value, name, 0, len(self.config)))

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickles as its fields, so that a copy is built (and read-only) as the original was."""
        return TraceStep, tuple(getattr(self, name) for name in _STEP_FIELDS)

    def __getitem__(self, key: str) -> Any:
        if key not in _STEP_FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TraceStep):
            return NotImplemented
        return all(_same(getattr(self, name), getattr(other, name)) for name in _STEP_FIELDS)

    def to_dict(self) -> dict[str, Any]:
        """The step as a dict.

        Returns:
            ``step``, ``m_col``, ``m_pos`` (str, int or None) and ``config`` (a
            new int64 array).
        """
        return {name: np.array(self.config) if name == "config" else getattr(self, name) for name in _STEP_FIELDS}


# The four fields, in order: one list for pickling, items and to_dict.
_STEP_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(TraceStep))


class _TraceColumns:
    """A core solve's trace as its four arrays (step kind codes, m_col and
    m_pos with -1 for None, the configurations), until it is first read."""

    __slots__ = ("kinds", "m_col", "m_pos", "configs")

    def __init__(self, columns: tuple[npt.NDArray[Any], ...]) -> None:
        # Read-only, so that the steps' configurations (rows of `configs`) are.
        self.kinds, self.m_col, self.m_pos, self.configs = map(cv.read_only, columns)

    @classmethod
    def of(cls, steps: list[TraceStep], n_modules: int) -> _TraceColumns:
        """The columns of a list of steps (configurations of ``n_modules``)."""
        codes = {name: code for code, name in enumerate(_core.STEP_KINDS)}
        configs = np.array([s.config for s in steps], dtype=np.int64).reshape(len(steps), n_modules)
        return cls(
            (
                np.array([codes[s.step] for s in steps], dtype=np.uint8),
                np.array([-1 if s.m_col is None else s.m_col for s in steps], dtype=np.int64),
                np.array([-1 if s.m_pos is None else s.m_pos for s in steps], dtype=np.int64),
                configs,
            )
        )

    def columns(self) -> tuple[npt.NDArray[Any], ...]:
        """The four arrays."""
        return self.kinds, self.m_col, self.m_pos, self.configs

    def steps(self) -> tuple[TraceStep, ...]:
        """The steps; each configuration is its own row of one array."""
        names = _core.STEP_KINDS
        return tuple(
            TraceStep(names[k], None if c < 0 else c, None if p < 0 else p, row)
            for k, c, p, row in zip(self.kinds.tolist(), self.m_col.tolist(), self.m_pos.tolist(), self.configs)
        )

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as the four arrays: the steps are still made on first read."""
        return (_TraceColumns, (self.columns(),))


class _TraceField:
    """`Solution.trace`, a tuple of steps. A core solution hands over the
    trace's four arrays and the tuple is made on first read, so a solve whose
    trace is never read (a loop-limit run keeps thousands of steps) costs no
    step objects. Any other trace is copied into a tuple of checked
    `TraceStep` objects: a caller's later edits to its list do not show."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name, self.slot = name, "_" + name

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> tuple[()]: ...

    @overload
    def __get__(self, obj: object, owner: type | None = None) -> tuple[TraceStep, ...]: ...

    def __get__(self, obj: object, owner: type | None = None) -> tuple[TraceStep, ...]:
        if obj is None:
            return ()  # the field's default: no steps (a new list for each solution)
        held = obj.__dict__
        # A solution pickled before traces were held this way keeps "trace".
        value = held.get(self.slot, held.get(self.name, _MISSING))
        if value is _MISSING:
            raise AttributeError(f"{type(obj).__name__!r} object has no attribute {self.name!r}")
        if isinstance(value, _TraceColumns):
            with _FIRST_READ:
                # Another thread may have made the tuple meanwhile: all readers get one tuple.
                value = held[self.slot]
                if isinstance(value, _TraceColumns):
                    value = held[self.slot] = value.steps()
        return cast("tuple[TraceStep, ...]", value)

    def __set__(self, obj: object, value: Any) -> None:
        if not isinstance(value, _TraceColumns):
            steps = tuple(cv.as_sequence(value, "trace"))
            for k, step in enumerate(steps):
                if not isinstance(step, TraceStep):
                    raise InvalidInputError(f"trace[{k}] must be a dahm.TraceStep, got {type(step).__name__}")
            value = steps
        obj.__dict__[self.slot] = value

    @staticmethod
    def held(obj: object) -> tuple[TraceStep, ...] | _TraceColumns:
        """The trace as held: the list, or the columns not yet read."""
        value = obj.__dict__.get("_trace")
        if isinstance(value, _TraceColumns):
            return value
        return cast("Solution", obj).trace

    @staticmethod
    def length(obj: object) -> int:
        """The number of steps, without making them."""
        value = _TraceField.held(obj)
        return len(value.kinds) if isinstance(value, _TraceColumns) else len(value)


_MISSING = object()
_FIRST_READ = threading.Lock()


@dataclass(frozen=True, eq=False, repr=False)
class Solution:
    """An answer of `dahm.solve` (docs/algorithm.md §6.10).

    Two solutions are equal (``==``) when they hold the same answer: every
    field but ``online_seconds`` agrees, arrays and trace element by element,
    so the same problem solved twice with the same seed compares equal (and
    ``batch[i]`` of `dahm.solve_batch` equals its single solve). Solutions
    are not hashable (they hold arrays); they pickle. Their arrays are
    read-only (``config.copy()`` for one to edit). These fields are the one
    list of answer fields: `dahm.Batch` keeps a column for each
    (`dahm.batch.COLUMNS`).

    Attributes:
        config: One 0-based configuration index per module, (N,) int64.
        end_frame: Its end frame, (d+1, d+1), in the manipulator's length units.
        error: The normalised distance D from the end frame to the target
            (lengths divided by L_min).
        collision_free: Whether no module collides with the obstacles; an
            answer that is not is "unacceptable" [2.4].
        status: One of ``STATUSES`` (docs/algorithm.md §6.9); "ok" only for a
            collision-free answer (and, when the solve avoided it, one that
            does not meet itself).
        loops: The passes of the loop (first-collision checks).
        online_seconds: The time of the solve, in seconds.
        trace: The steps, a tuple of `TraceStep` objects (empty with
            ``trace=False``; the solution's own copy of any sequence given);
            a solve's steps are made when ``trace`` is first read.
        method: The method that produced the answer: one of
            `dahm.METHODS`, or for a goal chosen toward a start (a plan's
            or track's to a frame, a solve's with ``start``) that is not the
            method's own answer, what chose it among answers as good as the
            method's (docs/algorithm.md §17.6): "toward-target", "start",
            "put-back", "held-base" or "short-tail" (`GOAL_ORIGINS`).
        position_error: The distance between the end and target origins, in
            length units (D's position part, unnormalised).
        angle_error: The rotation angle between the end and target frames, in
            radians.
        reached: None unless ``solve`` was given a ``tol``; then whether the
            answer is collision-free and within it.
        evaluations: The candidate end frames the method evaluated.
        target: The target the method steered to: the one given, or its
            projection onto the nearest rigid transform when it was only
            near-rigid (docs/algorithm.md §1.1).
        warnings: What is suspicious about the problem, one sentence each (also
            issued as `dahm.DahmWarning` by `dahm.solve`); an answer that meets
            itself while ``self_collision`` was off says which modules meet.
        self_collision_free: Whether no two modules of the answer meet
            (docs/algorithm.md §16), reported whatever the option.
        switches_from_start: With ``solve(..., start=...)``: the modules
            whose state differs from the start (each switches at least once
            on the way; a plan may switch some more than once); else None.

    Raises:
        InvalidInputError: when the parts contradict each other (a hand-built
            or edited solution), naming the field: an array not of its kind
            (``config`` integers, ``end_frame`` and ``target`` real and of
            one (d+1, d+1) shape), a trace item not a `TraceStep` of the
            config's modules, an error or time not a number >= 0 (inf
            allowed), a count not an int >= 0, a method not in
            `dahm.METHODS` (or a goal's origin), warnings not strings, a status
            not in ``STATUSES``, "ok" for an answer that collides with the
            obstacles, another status for one that is free of both kinds of
            collision, or ``reached`` True with a status other than "ok".
    """

    config: npt.NDArray[np.int64]
    end_frame: npt.NDArray[np.float64]
    error: float
    collision_free: bool
    status: str
    loops: int
    online_seconds: float
    trace: tuple[TraceStep, ...] = _TraceField()  # type: ignore[assignment]
    method: str = "paper"
    position_error: float = float("nan")
    angle_error: float = float("nan")
    reached: bool | None = None
    evaluations: int = 0
    target: np.ndarray | None = None
    warnings: tuple[str, ...] = ()
    self_collision_free: bool = True
    switches_from_start: int | None = None

    def __post_init__(self) -> None:
        # The arrays read-only (views of read-only arrays, not copies): a
        # changed config would leave end_frame, error and status describing
        # another answer.
        object.__setattr__(self, "config", cv.held(self.config, "config", "i", 1))
        object.__setattr__(self, "end_frame", cv.held(self.end_frame, "end_frame", "f", 2))
        if self.target is not None:
            object.__setattr__(self, "target", cv.held(self.target, "target", "f", 2))
        self._check_flags()
        self._check_fields()

    def _check_fields(self) -> None:
        """Refuses measures, counts, names and shapes no solve gives (a
        hand-built or edited solution), naming the field: a repr, a view or a
        picture of one would fail on it or show it unsaid."""
        frame = self.end_frame.shape
        if frame not in ((3, 3), (4, 4)):
            raise InvalidInputError(f"end_frame must be a 3x3 (2D) or 4x4 (3D) frame, got shape {frame}")
        if not np.isfinite(self.end_frame).all():
            raise InvalidInputError("end_frame has non-finite entries")
        if self.target is not None and self.target.shape != frame:
            raise InvalidInputError(f"target must have the end frame's shape {frame}, got {self.target.shape}")
        # An unset position or angle error (a hand-built solution's default) is NaN.
        for name, unset in (("error", False), ("position_error", True), ("angle_error", True)):
            object.__setattr__(self, name, measure(getattr(self, name), name, unset))
        object.__setattr__(self, "online_seconds", measure(self.online_seconds, "online_seconds", False))
        for name in ("loops", "evaluations"):
            object.__setattr__(self, name, cv.as_int(getattr(self, name), name))
        n = len(self.config)
        if n == 0:
            raise InvalidInputError("config must hold one configuration per module, got none")
        if self.switches_from_start is not None:
            object.__setattr__(
                self, "switches_from_start", cv.as_int(self.switches_from_start, "switches_from_start", 0, n + 1)
            )
        if not isinstance(self.method, str) or self.method not in ANSWERED_BY:
            raise InvalidInputError(f"method must be one of {', '.join(ANSWERED_BY)}, got {cv.shown(self.method)}")
        if not isinstance(self.warnings, (tuple, list)) or not all(isinstance(w, str) for w in self.warnings):
            raise InvalidInputError(f"warnings must be a tuple of str, got {cv.shown(self.warnings)}")
        object.__setattr__(self, "warnings", tuple(self.warnings))
        held = _TraceField.held(self)
        if isinstance(held, _TraceColumns):
            if held.configs.shape[1:] != (n,):
                raise InvalidInputError(f"trace configurations have {held.configs.shape[1:]} modules, config {n}")
            return
        for k, step in enumerate(held):
            if len(step.config) != n:
                raise InvalidInputError(f"trace[{k}].config has {len(step.config)} modules, config has {n}")

    def _check_flags(self) -> None:
        """Refuses a status or verdicts no solve gives together (a hand-built
        or edited solution): "ok" is for a collision-free answer, any other
        status for one that collides (with the obstacles, or with itself when
        the solve avoided that); ``reached`` is True only for an "ok" one."""
        if self.status not in STATUSES:
            raise InvalidInputError(f"status must be one of {', '.join(STATUSES)}, got {cv.shown(self.status)}")
        for name in ("collision_free", "self_collision_free"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise InvalidInputError(f"{name} must be True or False, got {cv.shown(getattr(self, name))}")
        if self.reached is not None and not isinstance(self.reached, (bool, np.bool_)):
            raise InvalidInputError(f"reached must be True, False or None, got {cv.shown(self.reached)}")
        ok = self.status == "ok"
        if ok and not self.collision_free:
            raise InvalidInputError("status 'ok' is for a collision-free answer, but collision_free is False")
        if not ok and self.collision_free and self.self_collision_free:
            raise InvalidInputError(
                f"status {self.status!r} is for an answer that collides, but collision_free and "
                "self_collision_free are both True"
            )
        if self.reached and not ok:
            raise InvalidInputError(f"reached is True only for an 'ok' answer, got status {self.status!r}")

    @classmethod
    def from_core(cls, s: _core.Solution, method: str) -> Solution:
        """The Python view of a core solution.

        Args:
            s: The solution of the Rust core.
            method: The name of the method that produced it.

        Returns:
            A new Solution holding the core's arrays (its trace as the core's
            four columns until first read).
        """
        return cls(
            config=s.config,
            end_frame=s.end_frame,
            error=s.error,
            collision_free=s.collision_free,
            status=s.status,
            loops=s.loops,
            online_seconds=s.online_seconds,
            trace=_TraceColumns(s.trace_columns),  # type: ignore[arg-type]
            method=method,
            position_error=s.position_error,
            angle_error=s.angle_error,
            reached=s.reached,
            evaluations=s.evaluations,
            target=s.target,
            warnings=tuple(named_in(w) for w in s.warnings),
            self_collision_free=s.self_collision_free,
        )

    def _fields(self) -> dict[str, Any]:
        """Every field by name; the trace as held (its columns until first read)."""
        return {f.name: _TraceField.held(self) if f.name == "trace" else getattr(self, f.name) for f in fields(self)}

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickles as its fields (an unread trace as its four arrays)."""
        return _solution, (self._fields(),)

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
            f"error={self.error:.4g}, loops={self.loops}, config={config}, trace=<{_TraceField.length(self)} steps>)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain Python and NumPy values.

        ``Solution(**d)`` of the dict with ``trace`` mapped back through
        ``TraceStep(**step)`` rebuilds an equal solution.

        Returns:
            The fields by name: floats, ints, bools, str, None; ``config``,
            ``end_frame`` and ``target`` as new arrays; ``trace`` as a list of
            ``TraceStep.to_dict()``; ``warnings`` as a tuple of str.
        """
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


def measure(value: Any, name: str, unset: bool = False) -> float:
    """A distance, angle or time: a real number >= 0, inf allowed (NaN too when `unset`)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{name} must be a number, got {cv.shown(value)}")
    v = float(value)
    if math.isnan(v) and unset:
        return v
    if not v >= 0:
        raise InvalidInputError(f"{name} must be >= 0 (or inf), got {cv.shown(value)}")
    return v


def _solution(values: dict[str, Any]) -> Solution:
    """The solution of `Solution._fields` (unpickling)."""
    return Solution(**values)


def issue_warnings(sol: Solution, where: str = "", stacklevel: int = 3) -> None:
    """Issues each sentence of ``sol.warnings`` as a `DahmWarning` (what
    `dahm.solve`, `dahm.plan` and `dahm.track` do with their answers).

    Args:
        sol: The answer.
        where: Put before each sentence (a track's "targets[k]: ").
        stacklevel: As `warnings.warn`'s; the default points at the caller
            of the function that calls this one.
    """
    for message in sol.warnings:
        warnings.warn(where + message, DahmWarning, stacklevel=stacklevel)


def from_start(sol: Solution, start: npt.NDArray[np.int64]) -> Solution:
    """`sol` with ``switches_from_start``: its modules that differ from `start`."""
    return replace(sol, switches_from_start=int(np.count_nonzero(sol.config != start)))
