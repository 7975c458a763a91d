"""Inverse kinematics: joint angles of an elbow/wrist pair, all four branches (SPEC §6),
as compiled stages.

Convention:
    ``u`` and ``f`` are the unit upper-arm and forearm directions in DH frame 0 (base).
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
    Joint variables are ``q = θ − offset`` wrapped into ``[lower, lower + 2π)``: each joint
    has a *first* value (branch 0's) and a *flipped* one; :data:`PICK_BITS` says which
    joints a branch takes flipped.

Singular cases are chosen, not measured: θ1 at the middle of its range when the upper
arm lies along base z (``|u_xy| < SINGULAR_SIN_POLAR``), θ3 at ``q3_undefined`` when
the arm is straight (θ4 < ``UNDEFINED_FLEXION``).
"""

from __future__ import annotations

import math

from armpose.jit import stage
from armpose.solver.angles import limit_distance, wrap
from armpose.solver.numeric import PI, TINY, maximum

# PICK_BITS[b]: bit j set = branch b takes joint j's flipped value (table above).
PICK_BITS = (0b0000, 0b1100, 0b0111, 0b1011)
SINGULAR_SIN_POLAR = 1e-12  # |u_xy| below which θ1 is chosen
UNDEFINED_FLEXION = 1e-9    # θ4 below which θ3 is chosen [rad]


@stage
def rotate(r, row: int, x: float, y: float, z: float) -> tuple:
    """``R · v`` for ``R = r[row]`` of a (K, 3, 3) rotation array."""
    return (r[row, 0, 0] * x + r[row, 0, 1] * y + r[row, 0, 2] * z,
            r[row, 1, 0] * x + r[row, 1, 1] * y + r[row, 1, 2] * z,
            r[row, 2, 0] * x + r[row, 2, 1] * y + r[row, 2, 2] * z)


@stage
def unit(v: tuple) -> tuple:
    """``v / |v|`` of a 3-tuple (a zero vector stays zero)."""
    x, y, z = v
    inv_norm = 1.0 / maximum(math.sqrt(x * x + y * y + z * z), TINY)
    return x * inv_norm, y * inv_norm, z * inv_norm


@stage
def shoulder_joints(ux: float, uy: float, uz: float, theta1_singular: float) -> tuple:
    """θ1, θ2 of the unit upper-arm direction ``u`` (base frame) [rad].

    Returns (θ1, θ2, cos θ1, sin θ1, sin θ2 = |u_xy|, singular); ``theta1_singular``
    [rad] is θ1 where it is undefined.
    """
    s2 = math.sqrt(ux * ux + uy * uy)
    theta2 = math.atan2(s2, uz)
    if s2 < SINGULAR_SIN_POLAR:
        return theta1_singular, theta2, math.cos(theta1_singular), math.sin(theta1_singular), s2, True
    inv_s2 = 1.0 / maximum(s2, TINY)
    return math.atan2(-uy, -ux), theta2, -ux * inv_s2, -uy * inv_s2, s2, False


@stage
def elbow_joints(fx: float, fy: float, fz: float, c1: float, s1: float, s2: float, uz: float,
                 theta3_undefined: float) -> tuple:
    """θ3, θ4 of the unit forearm direction ``f`` (base frame) given the shoulder joints
    (cos θ1, sin θ1, sin θ2, cos θ2 = u_z) [rad]; returns (θ3, θ4, sin θ4 = |f3_xy|)."""
    # f3 = (Rz(θ1) Ry(−θ2))ᵀ f, with c2 = u_z, s2 = |u_xy| (θ2 ∈ [0, π]).
    a = c1 * fx + s1 * fy
    f3x = a * uz + s2 * fz
    f3y = c1 * fy - s1 * fx
    f3z = uz * fz - a * s2
    sin4 = math.sqrt(f3x * f3x + f3y * f3y)
    theta4 = math.atan2(sin4, f3z)
    if theta4 < UNDEFINED_FLEXION:
        return theta3_undefined, theta4, sin4
    return math.atan2(-f3y, -f3x), theta4, sin4


@stage
def joint_pair(theta: float, flipped: float, offset: float, lower: float, upper: float) -> tuple:
    """One joint's first and flipped values ``q = θ − offset`` wrapped from ``lower``, and
    their limit distances [rad]: (q, q_flipped, d, d_flipped)."""
    v0 = wrap(theta - offset, lower)
    v1 = wrap(flipped - offset, lower)
    return v0, v1, limit_distance(v0, lower, upper), limit_distance(v1, lower, upper)


@stage
def shoulder_pairs(theta1: float, theta2: float, model) -> tuple:
    """:func:`joint_pair` of θ1 (flipped θ1 + π) and θ2 (flipped −θ2); ``model``: the (4, 4)
    array of :func:`armpose.solver.kernel.model_array`."""
    v00, v01, d00, d01 = joint_pair(theta1, theta1 + PI, model[0, 0], model[1, 0], model[2, 0])
    v10, v11, d10, d11 = joint_pair(theta2, -theta2, model[0, 1], model[1, 1], model[2, 1])
    return v00, v01, d00, d01, v10, v11, d10, d11


@stage
def elbow_pairs(theta3: float, theta4: float, model) -> tuple:
    """:func:`joint_pair` of θ3 (flipped θ3 + π) and θ4 (flipped −θ4)."""
    v20, v21, d20, d21 = joint_pair(theta3, theta3 + PI, model[0, 2], model[1, 2], model[2, 2])
    v30, v31, d30, d31 = joint_pair(theta4, -theta4, model[0, 3], model[1, 3], model[2, 3])
    return v20, v21, d20, d21, v30, v31, d30, d31
