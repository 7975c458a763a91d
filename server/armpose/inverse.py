"""Inverse model: joint angles of an elbow/wrist pair, with all four branches (SPEC §6).

Convention:
    ``u`` and ``f`` are the unit upper-arm and forearm directions in DH frame 0.
    ``θ2 = atan2(|u_xy|, u_z) ∈ [0, π]``, ``θ1 = atan2(−u_y, −u_x)``; the forearm in frame 3
    taken at θ3 = 0 is ``f3 = (Rz(θ1)·Ry(−θ2))ᵀ f`` and ``θ4 = atan2(|f3_xy|, f3_z)``,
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

Everything works component-wise on arrays of any (common) shape: the batch path calls
it on (N, 4) arrays, the per-frame path on scalars' arrays of shape (1,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
INV_TWO_PI = 1.0 / TWO_PI
# BRANCH_PICK[b, j] = 0: branch b takes joint j's first value, 1: its flipped value.
BRANCH_PICK = np.array([[0, 0, 0, 0], [0, 0, 1, 1], [1, 1, 1, 0], [1, 1, 0, 1]])


def wrap(x: np.ndarray, lower: float) -> np.ndarray:
    """Angles modulo 2π represented in ``[lower, lower + 2π)`` [rad] (floor, not np.mod:
    several times faster and equal up to rounding). In-place ops: one temporary."""
    turns = np.subtract(x, lower)
    turns *= INV_TWO_PI
    np.floor(turns, out=turns)
    turns *= TWO_PI
    return np.subtract(x, turns, out=turns)


def angle_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed ``a − b`` wrapped into ``[−π, π)`` [rad]."""
    d = np.subtract(a, b)
    turns = d + np.pi
    turns *= INV_TWO_PI
    np.floor(turns, out=turns)
    turns *= TWO_PI
    d -= turns
    return d


@dataclass
class InverseResult:
    """Both values of every joint, per point pair.

    Each joint has its own array so that the shoulder joints, which depend on the
    upper arm only, can be computed once per elbow root and broadcast against the
    wrist roots (shape S1, e.g. (N, 2, 1), against S, e.g. (N, 2, 2)).

    Attributes:
        values: four arrays ``(2, S_j...)``; ``values[j][p]`` is joint j's value for
            pick p (0 first, 1 flipped) [rad], wrapped into ``[lower_j, lower_j + 2π)``.
        sin_polar: (S1...) ``sin θ2 = |u_xy| ≥ 0``.
        sin_flexion: (S...) ``sin θ4 = |f3_xy| ≥ 0``.
        elbow_flexion_rad: (S...) unsigned θ4 [rad].
        straight: (S...) θ4 below the straight-arm tolerance: θ3 is poorly determined
            (and chosen, not measured, below 1e-9 rad).
        shoulder_singular: (S1...) upper arm along base z: θ1 was chosen, not measured.
    """

    values: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    sin_polar: np.ndarray
    sin_flexion: np.ndarray
    elbow_flexion_rad: np.ndarray
    straight: np.ndarray
    shoulder_singular: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """The common (broadcast) shape S of a joint vector's entries."""
        return np.broadcast_shapes(*(v.shape[1:] for v in self.values))

    def joint(self, j: int, flipped) -> np.ndarray:
        """Joint j's value where ``flipped`` (bool, broadcastable) picks the flipped one."""
        return np.where(flipped, self.values[j][1], self.values[j][0])

    def branch(self, index) -> np.ndarray:
        """Joint vectors (S..., 4) of the branch chosen per entry (index: ints, broadcastable)."""
        index = np.broadcast_to(np.asarray(index), self.shape)
        return np.stack([self.joint(j, BRANCH_PICK[index, j]) for j in range(4)], axis=-1)


def _components(v):
    if isinstance(v, tuple):
        return v
    v = np.asarray(v, dtype=float)
    return v[..., 0], v[..., 1], v[..., 2]


def _pair(theta: np.ndarray, flipped: np.ndarray, offset: float, lower: float) -> np.ndarray:
    """(2, ...) both values of one joint as q = θ − offset, wrapped from ``lower``."""
    pair = np.empty((2,) + np.shape(theta))
    pair[0] = theta
    pair[1] = flipped
    pair -= offset
    return wrap(pair, lower)


def joint_values(u, f, offset: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 straight_tol_rad: float = 1e-3, default_q3: np.ndarray | float | None = None) -> InverseResult:
    """Both values of every joint for unit directions ``u``, ``f`` in DH frame 0.

    ``u`` and ``f`` are (..., 3) arrays or tuples of three component arrays; their
    shapes need only broadcast (``u`` may be per elbow, ``f`` per slot).
    ``default_q3`` [rad] replaces θ3 where it is numerically undefined (straight arm to
    1e-9 rad); default: the middle of its range. θ1 is likewise taken at the middle of its
    range when the upper arm lies along base z.
    """
    ux, uy, uz = _components(u)
    fx, fy, fz = _components(f)
    s2 = np.sqrt(ux * ux + uy * uy)
    theta2 = np.arctan2(s2, uz)
    theta1 = np.arctan2(-uy, -ux)
    singular = s2 < 1e-12
    inv_s2 = 1.0 / np.maximum(s2, 1e-300)
    c1, s1 = -ux * inv_s2, -uy * inv_s2
    if singular.any():
        mid1 = 0.5 * (lower[0] + upper[0]) + offset[0]
        theta1 = np.where(singular, mid1, theta1)
        c1 = np.where(singular, np.cos(mid1), c1)
        s1 = np.where(singular, np.sin(mid1), s1)
    # f3 = (Rz(θ1) Ry(−θ2))ᵀ f, using c2 = u_z, s2 = |u_xy| (θ2 ∈ [0, π]).
    a = c1 * fx + s1 * fy
    f3x = a * uz + s2 * fz
    f3y = c1 * fy - s1 * fx
    f3z = uz * fz - a * s2
    sin4 = np.sqrt(f3x * f3x + f3y * f3y)
    theta4 = np.arctan2(sin4, f3z)
    theta3 = np.arctan2(-f3y, -f3x)
    undefined = theta4 < 1e-9
    if undefined.any():
        q3 = 0.5 * (lower[2] + upper[2]) if default_q3 is None else default_q3
        theta3 = np.where(undefined, q3 + offset[2], theta3)
    values = (_pair(theta1, theta1 + np.pi, offset[0], lower[0]), _pair(theta2, -theta2, offset[1], lower[1]),
              _pair(theta3, theta3 + np.pi, offset[2], lower[2]), _pair(theta4, -theta4, offset[3], lower[3]))
    return InverseResult(values=values, sin_polar=s2, sin_flexion=sin4, elbow_flexion_rad=theta4,
                         straight=theta4 < straight_tol_rad, shoulder_singular=singular)


def limit_distance(values: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """How far wrapped angles (in ``[lower, lower+2π)``) are outside ``[lower, upper]``,
    going the shorter way round [rad]; 0 inside."""
    above = np.subtract(values, upper)
    np.minimum(above, np.subtract(lower + TWO_PI, values), out=above)
    return np.maximum(above, 0.0, out=above)
