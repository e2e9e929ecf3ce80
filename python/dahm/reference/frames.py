"""Frames, their composition and distance [App. A], projection onto SO(d) [App. B].

docs/algorithm.md §1. A frame is a homogeneous matrix ``g = [[R, b], [0, 1]]``
(float64, (3, 3) in 2D and (4, 4) in 3D); ``g1 ∘ g2`` is the matrix product.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInputError

#: Below this the two smallest singular values make the polar projection ambiguous (docs/algorithm.md §1).
POLAR_TOLERANCE = 1e-12


def identity(dim: int) -> np.ndarray:
    """The base frame of a ``dim``-dimensional manipulator.

    Args:
        dim: 2 or 3.

    Returns:
        The (dim+1, dim+1) identity.
    """
    return np.eye(dim + 1)


def compose(frames: Iterable[np.ndarray]) -> np.ndarray:
    """``g(1) ∘ g(2) ∘ … ∘ g(n)``, multiplied left to right, starting from the identity.

    Args:
        frames: Homogeneous matrices of one dimension (at least one).

    Returns:
        Their product.

    Raises:
        InvalidInputError: for no frames.
    """
    frames = list(frames)
    if not frames:
        raise InvalidInputError("compose needs at least one frame")
    product = np.eye(frames[0].shape[0])
    for g in frames:
        product = product @ g
    return product


def rotation_angle(R: npt.ArrayLike) -> float:
    """θ ∈ [0, π], the norm of the rotation vector of R (docs/algorithm.md §1).

    2D: ``|atan2(r10, r00)|``. 3D: ``atan2(√((r21-r12)² + (r02-r20)² + (r10-r01)²),
    r00 + r11 + r22 - 1)``, well conditioned near 0.

    Args:
        R: A 2x2 or 3x3 rotation.

    Returns:
        θ in radians.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape == (2, 2):
        return abs(math.atan2(R[1, 0], R[0, 0]))
    if R.shape == (3, 3):
        s = math.sqrt((R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2)
        c = R[0, 0] + R[1, 1] + R[2, 2] - 1.0
        return math.atan2(s, c)
    raise InvalidInputError(f"a rotation must be 2x2 or 3x3, got shape {R.shape}")


def _check_frame(g, name: str) -> np.ndarray:
    g = np.asarray(g, dtype=np.float64)
    if g.shape not in ((3, 3), (4, 4)):
        raise InvalidInputError(f"{name} must be a (3, 3) or (4, 4) frame, got shape {g.shape}")
    return g


def distance(g1: npt.ArrayLike, g2: npt.ArrayLike, L: float = 0.1) -> float:
    """``D(g1, g2) = sqrt(|b1 - b2|² + L² θ²)``, θ the rotation angle of ``R1ᵀ R2`` (A.2).

    Plain (not normalised): lengths are taken as they are.

    Args:
        g1: A rigid frame.
        g2: A rigid frame of the same dimension.
        L: The length weighting the angle.

    Returns:
        D.
    """
    return scaled_distance(g1, g2, L=L, length_unit=1.0)


def scaled_distance(g1: npt.ArrayLike, g2: npt.ArrayLike, L: float, length_unit: float) -> float:
    """D with translations divided by ``length_unit`` (L is not divided) [2.4].

    ``sqrt(|b1 - b2|² / length_unit² + L² θ²)``; with ``length_unit = L_min`` this is
    the normalised distance every solver compares (docs/algorithm.md §6).

    Args:
        g1: A rigid frame.
        g2: A rigid frame of the same dimension.
        L: The length weighting the angle.
        length_unit: The length translations are divided by.

    Returns:
        D.
    """
    g1 = _check_frame(g1, "g1")
    g2 = _check_frame(g2, "g2")
    if g1.shape != g2.shape:
        raise InvalidInputError(f"frames of different dimension: {g1.shape} and {g2.shape}")
    d = g1.shape[0] - 1
    R1, b1 = g1[:d, :d], g1[:d, d]
    R2, b2 = g2[:d, :d], g2[:d, d]
    theta = rotation_angle(R1.T @ R2)
    squared_translation = float(np.sum((b1 - b2) ** 2)) / (length_unit * length_unit)
    return math.sqrt(squared_translation + L * L * theta * theta)


def polar(M: npt.ArrayLike) -> np.ndarray:
    """The rotation closest to M, ``M (MᵀM)^(-1/2)`` (B.3), taken in SO(d) (docs/algorithm.md §1).

    ``U diag(1, …, 1, s) Vᵀ`` from the SVD ``M = U Σ Vᵀ``, ``s = sign(det(U Vᵀ))``
    multiplying the column of U of the smallest singular value. Raises InvalidInputError when
    the two smallest singular values are both below 1e-12 (not unique).

    Args:
        M: A square matrix (2x2 or larger).

    Returns:
        The rotation.
    """
    M = np.asarray(M, dtype=np.float64)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.shape[0] < 2:
        raise InvalidInputError(f"polar needs a square matrix of size >= 2, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise InvalidInputError("polar needs a finite matrix")
    U, sigma, Vt = np.linalg.svd(M)  # sigma descending: the last is the smallest
    if sigma[-1] < POLAR_TOLERANCE and sigma[-2] < POLAR_TOLERANCE:
        raise InvalidInputError("the polar projection is not unique (two singular values below 1e-12)")
    s = 1.0 if np.linalg.det(U @ Vt) >= 0.0 else -1.0
    signs = np.ones(M.shape[0])
    signs[-1] = s
    return (U * signs) @ Vt


def frame(R: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """``[[R, b], [0, 1]]``.

    Args:
        R: A d x d rotation.
        b: A translation of d numbers.

    Returns:
        The (d+1, d+1) frame.
    """
    R = np.asarray(R, dtype=np.float64)
    d = R.shape[0]
    g = np.eye(d + 1)
    g[:d, :d] = R
    g[:d, d] = np.asarray(b, dtype=np.float64)
    return g
