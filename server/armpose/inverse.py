"""Inverse model: joint angles of an elbow/wrist pair, with all four branches (SPEC §6).

Convention:
    ``u`` and ``f`` are the unit upper-arm and forearm directions in DH frame 0.
    ``θ2 = atan2(|u_xy|, u_z) ∈ [0, π]``, ``θ1 = atan2(−u_y, −u_x)``; the forearm in frame 3
    taken at θ3 = 0 is ``f3 = Rz(θ1)·Ry(−θ2))ᵀ f`` and ``θ4 = atan2(|f3_xy|, f3_z)``,
    ``θ3 = atan2(−f3_y, −f3_x)``. The four branches that reach the same points are

    ====== ========== ======= ========== =======
    branch θ1         θ2      θ3         θ4
    ====== ========== ======= ========== =======
    0      θ1         θ2      θ3         θ4
    1      θ1         θ2      θ3 + π     −θ4
    2      θ1 + π     −θ2     θ3 + π     θ4
    3      θ1 + π     −θ2     θ3         −θ4
    ====== ========== ======= ========== =======

    (the shoulder flip turns frame 3 by π about the upper arm, hence θ3 + π in branch 2).
    Joint variables are ``q = θ − offset`` wrapped into ``[lower, lower + 2π)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
# Columns of BRANCH_SIGNS pick, per branch and joint, the first (0) or flipped (1) value.
BRANCH_PICK = np.array([[0, 0, 0, 0], [0, 0, 1, 1], [1, 1, 1, 0], [1, 1, 0, 1]])


@dataclass
class InverseResult:
    """Per point pair, the two values each joint can take. Shapes (..., 4, 2) / (...,).

    Attributes:
        values: (..., 4, 2) ``q_j`` of joint j for pick 0 (first) and 1 (flipped) [rad],
            wrapped into ``[lower_j, lower_j + 2π)``.
        straight: (...,) θ4 below the straight-arm tolerance: θ3 was chosen, not measured.
        shoulder_singular: (...,) upper arm along base z: θ1 was chosen, not measured.
        elbow_flexion_rad: (...,) unsigned θ4 [rad].
    """

    values: np.ndarray
    straight: np.ndarray
    shoulder_singular: np.ndarray
    elbow_flexion_rad: np.ndarray

    def branch(self, index: np.ndarray) -> np.ndarray:
        """Joint vectors (..., 4) of the branch chosen per entry (index shape (...,))."""
        pick = BRANCH_PICK[index]  # (..., 4)
        return np.take_along_axis(self.values, pick[..., None], axis=-1)[..., 0]


def joint_values(u: np.ndarray, f: np.ndarray, offset: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, straight_tol_rad: float = 1e-3,
                 default_q3: np.ndarray | float | None = None) -> InverseResult:
    """Both values of every joint for unit directions u, f (..., 3) in DH frame 0.

    ``default_q3`` (rad, scalar or (...,)) replaces θ3 where it is numerically undefined
    (straight arm to 1e-9 rad); default: the middle of its range. θ1 is likewise taken at
    the middle of its range when the upper arm lies along base z.
    """
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    s2 = np.hypot(ux, uy)
    theta2 = np.arctan2(s2, uz)
    singular = s2 < 1e-12
    mid = 0.5 * (lower + upper)
    theta1 = np.where(singular, mid[0] + offset[0], np.arctan2(-uy, -ux))
    c1, s1 = np.cos(theta1), np.sin(theta1)
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    # f3 = (Rz(θ1) Ry(−θ2))ᵀ f, using c2 = u_z, s2 = |u_xy| (θ2 ∈ [0, π]).
    a = c1 * fx + s1 * fy
    f3x = a * uz + s2 * fz
    f3y = -s1 * fx + c1 * fy
    f3z = -a * s2 + uz * fz
    sin4 = np.hypot(f3x, f3y)
    theta4 = np.arctan2(sin4, f3z)
    undefined = theta4 < 1e-9
    q3_default = mid[2] if default_q3 is None else default_q3
    theta3 = np.where(undefined, q3_default + offset[2], np.arctan2(-f3y, -f3x))
    first = np.stack([theta1, theta2, theta3, theta4], axis=-1) - offset
    flipped = np.stack([theta1 + np.pi, -theta2, theta3 + np.pi, -theta4], axis=-1) - offset
    values = np.stack([first, flipped], axis=-1)
    lo = lower[:, None]
    values = np.mod(values - lo, TWO_PI) + lo
    return InverseResult(values=values, straight=theta4 < straight_tol_rad,
                         shoulder_singular=singular, elbow_flexion_rad=theta4)


def limit_distance(values: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How far angles (..., 4, P) wrapped into ``[lower, lower+2π)`` are outside
    ``[lower, upper]``, going the shorter way round [rad]; 0 inside."""
    lo, hi = lower[:, None], upper[:, None]
    above = values - hi
    return np.where(above > 0.0, np.minimum(above, lo + TWO_PI - values), 0.0)


def angle_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed ``a − b`` wrapped into ``[−π, π)`` [rad]."""
    return np.mod(a - b + np.pi, TWO_PI) - np.pi
