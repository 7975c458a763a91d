"""Joint-space differences between candidates, modulo the inverse model's branches.

The same elbow/wrist pair has four joint vectors (armpose.solver.joints, branches 0–3). The
chosen branch of a candidate can change from one frame to the next without the arm
moving, so joint differences are taken between the *nearest* representations.

Convention:
    With θ = q + offset, the branches are ``E_e(θ) = S_e θ + c_e`` with
    ``S = diag(1, 1, 1, 1), diag(1, 1, 1, −1), diag(1, −1, 1, 1), diag(1, −1, 1, −1)``
    and ``c_e`` multiples of π; they form a group (``E_a ∘ E_b = E_{a xor b}``), so a
    difference aligned in frame i's representation, then j's, composes with ``S_e``.
"""

from __future__ import annotations

import numpy as np

from armpose.solver.angles import angle_differences as angle_difference

# Sign patterns of the four branch representations (per joint), see module docstring.
BRANCH_SIGNS = np.array([[1, 1, 1, 1], [1, 1, 1, -1], [1, -1, 1, 1], [1, -1, 1, -1]], dtype=float)
BRANCH_SHIFT = np.array([[0, 0, 0, 0], [0, 0, 1, 0], [1, 0, 1, 0], [1, 0, 0, 0]], dtype=float) * np.pi


def sum_last(x: np.ndarray) -> np.ndarray:
    """``x.sum(axis=-1)``, bit for bit, unrolled when the last axis has 4 entries (numpy
    reduces a short last axis as ``((x0 + x1) + x2) + x3`` but several times slower)."""
    if x.shape[-1] != 4:
        return x.sum(axis=-1)
    return ((x[..., 0] + x[..., 1]) + x[..., 2]) + x[..., 3]


def equivalents(q: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The four joint vectors (..., 4 branches, 4) that place the arm as q (..., 4) does [rad]."""
    theta = np.asarray(q, dtype=float)[..., None, :] + offset
    return BRANCH_SIGNS * theta + BRANCH_SHIFT - offset


def observability(q: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Per-joint weights (..., 4) in [0, 1]: ``|sin θ2|`` for θ1, ``|sin θ4|`` for θ3, 1 else.

    θ1 is unobservable when the upper arm lies along base z, θ3 when the arm is
    straight; their joint-space motion is then weighted as the points move.
    """
    theta = np.asarray(q, dtype=float) + offset
    out = np.ones(theta.shape)
    out[..., 0] = np.abs(np.sin(theta[..., 1]))
    out[..., 2] = np.abs(np.sin(theta[..., 3]))
    return out


def aligned_difference(q_to: np.ndarray, q_from: np.ndarray, offset: np.ndarray,
                       weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Smallest wrapped difference ``q_to − q_from`` over q_to's branches (shapes broadcast).

    Args:
        q_to, q_from: (..., 4) joint vectors [rad].
        offset: (4,) DH offsets [rad].
        weight: (..., 4) per-joint weights of the norm used to choose (default 1).

    Returns:
        diff (..., 4) [rad] in q_from's representation, and the branch index (...,) used.
    """
    cand = equivalents(q_to, offset)                                  # (..., 4, 4)
    diff = angle_difference(cand, np.asarray(q_from, dtype=float)[..., None, :])
    w = 1.0 if weight is None else np.asarray(weight)[..., None, :]
    e = np.argmin(sum_last((w * diff) ** 2), axis=-1)
    return np.take_along_axis(diff, e[..., None, None], axis=-2)[..., 0, :], e


def unwrap_branches(q: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """A continuous joint trajectory (T, 4) from per-frame vectors (T, 4) [rad].

    Each frame takes the branch nearest the previous frame; angles are unwrapped (no 2π
    jumps), starting from frame 0 as given.
    """
    q = np.asarray(q, dtype=float)
    out = np.empty_like(q)
    out[0] = q[0]
    for i in range(1, q.shape[0]):
        d, _ = aligned_difference(q[i], out[i - 1], offset)
        out[i] = out[i - 1] + d
    return out
