"""Modules and their offline tables [3.1] (docs/algorithm.md §2 and §3).

A module knows, for each of its configurations j (0-based; the paper prints j + 1):
its end frame ``g_j`` in its base frame, its corner points, its centre
``C_j = b_j / 2`` and radius ``R_j`` (largest distance from C_j to a corner), and its
mean frame [App. B]: ``b_m`` = mean of b_j, ``M`` = mean of R_j,
``g_mean = (b_m, polar(M))``.

Configurations are numbered in mixed radix with the FIRST actuator most
significant: ``j = ((s_1 · n_2) + s_2) · n_3 + s_3 …``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..errors import GeometryError, InvalidInputError
from .frames import frame, polar

#: Newton settings of the 3-RPS forward kinematics (docs/algorithm.md §2).
NEWTON_STEP_TOLERANCE = 1e-15
NEWTON_MAX_STEPS = 50
NEWTON_RESIDUAL_TOLERANCE = 1e-12  # times b²


def _frozen(array: npt.ArrayLike) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.setflags(write=False)
    return array


def _positive_length(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise InvalidInputError(f"{name} must be a positive finite length, got {value}")
    return value


def actuator_states(states, name: str) -> tuple[float, ...]:
    """The discrete states of one actuator, sorted ascending (a copy).

    Any number of states (at least one); duplicate or non-positive lengths are an error.
    A single number is taken as a one-state actuator.

    Args:
        states: A number or a sequence of lengths.
        name: The actuator's name in errors.

    Returns:
        The sorted states.

    Raises:
        InvalidInputError: for no, duplicate or non-positive states.
    """
    if np.ndim(states) == 0:
        states = [states]
    values = [_positive_length(s, f"{name} state") for s in list(states)]
    if not values:
        raise InvalidInputError(f"{name} needs at least one state")
    values.sort()
    for lower, upper in zip(values, values[1:]):
        if lower == upper:
            raise InvalidInputError(f"{name} has the duplicate state {lower}")
    return tuple(values)


def mixed_radix_digits(j: int, radices) -> list[int]:
    """State indices (s_1, s_2, …) of configuration j, the first actuator most significant.

    Args:
        j: The configuration.
        radices: The number of states of each actuator.

    Returns:
        The state index of each actuator.
    """
    digits = []
    for n in reversed(list(radices)):
        digits.append(j % n)
        j //= n
    return list(reversed(digits))


def _left_intersection(P, rP: float, Q, rQ: float, what: str) -> np.ndarray:
    """The point at distance rP from P and rQ from Q on the left of P→Q (counter-clockwise).

    Circle intersection: ``a = (rP² - rQ² + d²) / (2d)``, ``h² = rP² - a²``; h² <= 0
    means the triangle cannot close.
    """
    P = np.asarray(P, dtype=np.float64)
    Q = np.asarray(Q, dtype=np.float64)
    d = math.hypot(Q[0] - P[0], Q[1] - P[1])
    if d == 0.0:
        raise GeometryError(f"{what}: the two circle centres coincide")
    a = (rP * rP - rQ * rQ + d * d) / (2.0 * d)
    h2 = rP * rP - a * a
    if not h2 > 0.0:
        raise GeometryError(f"{what}: the lengths cannot close a triangle")
    u = (Q - P) / d
    left = np.array([-u[1], u[0]])
    return P + a * u + math.sqrt(h2) * left


def vgt_configuration(w: float, ad: float, ac: float, bc: float):
    """End frame and corners A, B, C, D of a VGT module [1], [4.1.1] (docs/algorithm.md §2).

    Base frame: origin at the midpoint of AB, x along A→B. C on the left of A→B,
    D on the left of A→C; end frame: origin at the midpoint of CD, x along D→C.

    Args:
        w: The link length (AB and CD).
        ad: The length of AD.
        ac: The length of AC.
        bc: The length of BC.

    Returns:
        (end frame (3, 3), corners (4, 2)).

    Raises:
        GeometryError: for lengths that cannot close a triangle.
    """
    A = np.array([-w / 2.0, 0.0])
    B = np.array([w / 2.0, 0.0])
    C = _left_intersection(A, ac, B, bc, f"VGT (AC={ac}, BC={bc})")
    D = _left_intersection(A, ad, C, w, f"VGT (AD={ad}, AC={ac})")
    x = (C - D) / math.hypot(C[0] - D[0], C[1] - D[1])
    y = np.array([-x[1], x[0]])
    origin = (C + D) / 2.0
    g = frame(np.column_stack([x, y]), origin)
    return g, np.array([A, B, C, D])


def rps_configuration(a: float, b: float, legs):
    """End frame and corners A1..A3, B1..B3 of a 3-RPS module [4.1.2], Fig. 8 (docs/algorithm.md §2).

    ``B_i = (a + l_i cos θ_i)·r_i + l_i sin θ_i·z``; Newton on
    ``f = |B_i - B_k|² - 3b²`` for (1,2), (2,3), (3,1), started at θ = (π/2,)*3.

    Args:
        a: The base circumradius.
        b: The plate circumradius.
        legs: The three leg lengths.

    Returns:
        (end frame (4, 4), corners (6, 3)).

    Raises:
        GeometryError: when Newton's method fails or leaves the plate below the base.
    """
    phis = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
    radial = [np.array([math.cos(p), math.sin(p), 0.0]) for p in phis]
    z_axis = np.array([0.0, 0.0, 1.0])
    corners_base = [a * r for r in radial]
    pairs = ((0, 1), (1, 2), (2, 0))

    def plate(theta):
        return [
            (a + legs[i] * math.cos(theta[i])) * radial[i] + legs[i] * math.sin(theta[i]) * z_axis for i in range(3)
        ]

    def residuals(B):
        return np.array([float(np.dot(B[i] - B[k], B[i] - B[k])) - 3.0 * b * b for i, k in pairs])

    def jacobian(theta, B):
        dB = [legs[i] * (-math.sin(theta[i]) * radial[i] + math.cos(theta[i]) * z_axis) for i in range(3)]
        J = np.zeros((3, 3))
        for row, (i, k) in enumerate(pairs):
            J[row, i] = 2.0 * float(np.dot(B[i] - B[k], dB[i]))
            J[row, k] = -2.0 * float(np.dot(B[i] - B[k], dB[k]))
        return J

    what = f"3-RPS (legs {tuple(legs)})"
    theta = np.array([math.pi / 2.0] * 3)
    for _ in range(NEWTON_MAX_STEPS):
        B = plate(theta)
        f = residuals(B)
        J = jacobian(theta, B)
        try:
            delta = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:
            raise GeometryError(f"{what}: singular Jacobian in Newton's method") from None
        theta = theta + delta
        if np.max(np.abs(delta)) <= NEWTON_STEP_TOLERANCE:
            break
    B = plate(theta)
    f = residuals(B)
    if not np.max(np.abs(f)) <= NEWTON_RESIDUAL_TOLERANCE * b * b:
        raise GeometryError(f"{what}: Newton's method did not converge")
    if not all(math.sin(t) > 0.0 for t in theta):
        raise GeometryError(f"{what}: Newton's method left the assembly above the base")

    centroid = (B[0] + B[1] + B[2]) / 3.0
    normal = np.cross(B[1] - B[0], B[2] - B[0])
    z = normal / np.linalg.norm(normal)
    x = (B[0] - centroid) / np.linalg.norm(B[0] - centroid)
    y = np.cross(z, x)
    g = frame(np.column_stack([x, y, z]), centroid)
    return g, np.array(corners_base + B)


class Module:
    """One module: its offline tables [3.1 (1), (2), (4)].

    Args:
        frames: (J, d+1, d+1) end frames.
        corners: J arrays (K_j, d) of corner points.
        kind: "vgt", "rps" or "table".
        actuators: The sorted state lists of the actuators, or None.

    Attributes:
        dim: 2 or 3.
        n_configs: J.
        frames: (J, d+1, d+1) end frames.
        corners: A list of J arrays (K_j, d).
        centers: (J, d) module-area centres.
        radii: (J,) module-area radii.
        mean_frame: g_mean.
        mean_rotation: M, the unprojected mean rotation.
        mean_translation: b_m, the mean translation.
        mean_unprojected: [[M, b_m], [0, 1]].
        kind: "vgt", "rps" or "table".
        actuators: The sorted state lists (or None).
    """

    def __init__(
        self,
        frames: npt.ArrayLike,
        corners: Sequence[npt.ArrayLike],
        *,
        kind: str = "table",
        actuators: Sequence[Sequence[float]] | None = None,
    ) -> None:
        frames = np.array(frames, dtype=np.float64)
        if frames.ndim != 3 or frames.shape[1] != frames.shape[2] or frames.shape[1] not in (3, 4):
            raise InvalidInputError(f"frames must have shape (J, 3, 3) or (J, 4, 4), got {frames.shape}")
        n_configs = frames.shape[0]
        if n_configs < 1:
            raise InvalidInputError("a module needs at least one configuration")
        if not np.all(np.isfinite(frames)):
            raise InvalidInputError("frames must be finite")
        d = frames.shape[1] - 1
        bottom = np.zeros(d + 1)
        bottom[d] = 1.0
        if not np.all(frames[:, d, :] == bottom):
            raise InvalidInputError("every frame must have the bottom row [0, …, 0, 1]")
        corners = list(corners)
        if len(corners) != n_configs:
            raise InvalidInputError(f"{n_configs} frames but {len(corners)} corner arrays")
        corner_arrays = []
        for j, points in enumerate(corners):
            points = np.array(points, dtype=np.float64)
            if points.ndim != 2 or points.shape[1] != d or points.shape[0] < 1:
                raise InvalidInputError(f"corners[{j}] must have shape (K, {d}) with K >= 1, got {points.shape}")
            if not np.all(np.isfinite(points)):
                raise InvalidInputError(f"corners[{j}] must be finite")
            points.setflags(write=False)
            corner_arrays.append(points)

        self.kind = kind
        self.actuators = actuators
        self.dim = d
        self.n_configs = int(n_configs)
        self.frames = _frozen(frames)
        self.corners = corner_arrays
        # [3.1 (4)]: C_j = g_j ∘ [0, …, 0, 0.5]ᵀ = b_j / 2; R_j = max_k |Corner_jk - C_j|.
        self.centers = _frozen(frames[:, :d, d] / 2.0)
        self.radii = _frozen(
            [max(float(np.linalg.norm(p - self.centers[j])) for p in corner_arrays[j]) for j in range(n_configs)]
        )
        # [App. B] (B.1)-(B.3): the module's own workspace mean.
        self.mean_translation = _frozen(frames[:, :d, d].sum(axis=0) / n_configs)
        self.mean_rotation = _frozen(frames[:, :d, :d].sum(axis=0) / n_configs)
        self.mean_unprojected = _frozen(frame(self.mean_rotation, self.mean_translation))
        self.mean_frame = _frozen(frame(polar(self.mean_rotation), self.mean_translation))

    def __repr__(self) -> str:
        return f"Module(kind={self.kind!r}, dim={self.dim}, n_configs={self.n_configs})"

    @classmethod
    def from_table(cls, frames: npt.ArrayLike, corners: Sequence[npt.ArrayLike]) -> Module:
        """A module given directly: one end frame per configuration and its corners (docs/algorithm.md §2).

        Args:
            frames: (J, d+1, d+1) end frames.
            corners: J arrays (K_j, d).

        Returns:
            The module.
        """
        return cls(frames, corners, kind="table")

    @classmethod
    def vgt(
        cls,
        link: float = 1 / 20,
        ad: Sequence[float] | float = (1 / 20, 1.5 / 20),
        ac: Sequence[float] | float = (1 / 20, 1.5 / 20),
        bc: Sequence[float] | float = (1 / 20, 1.5 / 20),
    ) -> Module:
        """A planar VGT module [1], [4.1.1]; actuators AD, AC, BC in that order.

        Args:
            link: The length of AB and CD.
            ad: The states of AD.
            ac: The states of AC.
            bc: The states of BC.

        Returns:
            The module.
        """
        w = _positive_length(link, "link")
        states = (actuator_states(ad, "ad"), actuator_states(ac, "ac"), actuator_states(bc, "bc"))
        radices = [len(s) for s in states]
        frames, corners = [], []
        for j in range(math.prod(radices)):
            s_ad, s_ac, s_bc = mixed_radix_digits(j, radices)
            g, points = vgt_configuration(w, states[0][s_ad], states[1][s_ac], states[2][s_bc])
            frames.append(g)
            corners.append(points)
        return cls(np.array(frames), corners, kind="vgt", actuators=states)

    @classmethod
    def rps(
        cls, a: float = 1 / 20, b: float = 1 / 20, legs: Sequence[Sequence[float] | float] = ((1 / 20, 1.5 / 20),) * 3
    ) -> Module:
        """A spatial 3-RPS module [4.1.2], Fig. 8; actuators legs 1, 2, 3 in that order.

        Args:
            a: The base circumradius.
            b: The plate circumradius.
            legs: The states of legs 1, 2 and 3.

        Returns:
            The module.
        """
        a = _positive_length(a, "a")
        b = _positive_length(b, "b")
        legs = list(legs)
        if len(legs) != 3:
            raise InvalidInputError(f"a 3-RPS module has three legs, got {len(legs)}")
        states = tuple(actuator_states(leg, f"leg {i + 1}") for i, leg in enumerate(legs))
        radices = [len(s) for s in states]
        frames, corners = [], []
        for j in range(math.prod(radices)):
            digits = mixed_radix_digits(j, radices)
            lengths = [states[i][digits[i]] for i in range(3)]
            g, points = rps_configuration(a, b, lengths)
            frames.append(g)
            corners.append(points)
        return cls(np.array(frames), corners, kind="rps", actuators=states)
