"""Cost of a candidate, its IK branch and the plausible verdict (SPEC §7), compiled stages.

The cost has parts, returned with every candidate so a caller can see why it ranks
where it does:

- ``limit``: sum over joints of how far the joint is outside its limits [rad] (0 inside);
- ``comfort``: RMS over joints of the wrapped distance to the comfort posture divided
  by the joint's range (0 at the comfort posture, about 0.5 at the far side);
- ``geometry``: ray miss distances divided by the miss tolerance, plus
  ``0.05 · (1 − incidence)`` per ray so near-tangent, poorly determined depths rank lower;
- ``motion``: joint velocity/acceleration against their limits (sequences only; 0 here).

``total = w_limit · limit + w_comfort · comfort + w_geometry · geometry + motion``.
Of a candidate's four IK branches the one with the lowest ``w_limit · limit + w_comfort ·
comfort`` is kept, preferring branches within the soft limit margins (that scale with the
pixel noise). A candidate is plausible when every joint is within its margin and no ray
misses beyond the tolerance.

:func:`posture_cost` is the only place that scores a joint vector by itself: a posture
prior replaces ``comfort`` there.
"""

from __future__ import annotations

import math

from armpose.jit import stage
from armpose.solver.angles import angle_difference
from armpose.solver.joints import PICK_BITS
from armpose.solver.numeric import maximum, minimum

INCIDENCE_WEIGHT = 0.05
MARGIN_FLOOR = 0.05       # sin θ below which a poorly determined angle's margin stops growing
OUTSIDE_PENALTY = 1e6     # added to the key of a branch beyond its soft margins


@stage
def angular_margins(m1: float, m2: float, sin_polar: float, sin_flexion: float) -> tuple:
    """Soft limit margins of the four joints [rad] from the angular noise of the upper arm
    (``m1``) and the forearm (``m2``): θ1 is poorly determined when the upper arm is near
    base z (÷ sin θ2), θ3 when the arm is nearly straight (÷ sin θ4)."""
    both = m1 + m2
    return m1 / maximum(sin_polar, MARGIN_FLOOR), m1, both / maximum(sin_flexion, MARGIN_FLOOR), both


@stage
def posture_cost(q0: float, q1: float, q2: float, q3: float, model) -> float:
    """``comfort`` of the joint vector q [rad]: RMS of the wrapped distances to the comfort
    posture ``model[3]``, each divided by the joint's range ``model[2] − model[1]``."""
    c0 = angle_difference(q0, model[3, 0]) * (1.0 / (model[2, 0] - model[1, 0]))
    c1 = angle_difference(q1, model[3, 1]) * (1.0 / (model[2, 1] - model[1, 1]))
    c2 = angle_difference(q2, model[3, 2]) * (1.0 / (model[2, 2] - model[1, 2]))
    c3 = angle_difference(q3, model[3, 3]) * (1.0 / (model[2, 3] - model[1, 3]))
    return math.sqrt(0.25 * (c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3))


@stage
def branch(bits: int, pairs: tuple) -> tuple:
    """Joint values and limit distances (q0..q3, d0..d3) of the branch whose flipped joints
    are ``bits``; ``pairs`` = (q, q_flipped, d, d_flipped) of each joint, joint-major."""
    out_q = (pairs[1] if bits & 1 else pairs[0], pairs[5] if bits & 2 else pairs[4],
             pairs[9] if bits & 4 else pairs[8], pairs[13] if bits & 8 else pairs[12])
    out_d = (pairs[3] if bits & 1 else pairs[2], pairs[7] if bits & 2 else pairs[6],
             pairs[11] if bits & 4 else pairs[10], pairs[15] if bits & 8 else pairs[14])
    return out_q + out_d


@stage
def branch_parts(b: tuple, margins: tuple, model) -> tuple:
    """(limit [rad], comfort, within) of one branch ``b`` = :func:`branch`'s tuple."""
    limit = b[4] + b[5] + b[6] + b[7]
    within = b[4] <= margins[0] and b[5] <= margins[1] and b[6] <= margins[2] and b[7] <= margins[3]
    return limit, posture_cost(b[0], b[1], b[2], b[3], model), within


@stage
def choose_branch(pairs: tuple, margins: tuple, model, weight_limit: float, weight_comfort: float) -> tuple:
    """The IK branch to keep: the lowest ``w_limit · limit + w_comfort · comfort``, a branch
    beyond its soft margins only when all are (ties to the lowest branch index).

    Returns (branch index, its :func:`branch` tuple, limit, comfort, within).
    """
    b0, b1, b2, b3 = (branch(PICK_BITS[0], pairs), branch(PICK_BITS[1], pairs),
                      branch(PICK_BITS[2], pairs), branch(PICK_BITS[3], pairs))
    p0, p1, p2, p3 = (branch_parts(b0, margins, model), branch_parts(b1, margins, model),
                      branch_parts(b2, margins, model), branch_parts(b3, margins, model))
    key0 = weight_limit * p0[0] + weight_comfort * p0[1] + OUTSIDE_PENALTY * (not p0[2])
    key1 = weight_limit * p1[0] + weight_comfort * p1[1] + OUTSIDE_PENALTY * (not p1[2])
    key2 = weight_limit * p2[0] + weight_comfort * p2[1] + OUTSIDE_PENALTY * (not p2[2])
    key3 = weight_limit * p3[0] + weight_comfort * p3[1] + OUTSIDE_PENALTY * (not p3[2])
    # A tournament, as np.argmin over the four would pick: the first minimum.
    later = minimum(key2, key3) < minimum(key0, key1)
    if later:
        if key3 < key2:
            return 3, b3, p3[0], p3[1], p3[2]
        return 2, b2, p2[0], p2[1], p2[2]
    if key1 < key0:
        return 1, b1, p1[0], p1[1], p1[2]
    return 0, b0, p0[0], p0[1], p0[2]


@stage
def geometry_cost(elbow_miss_m: float, wrist_miss_m: float, elbow_incidence: float, wrist_incidence: float,
                  miss_tolerance_m: float) -> float:
    """``geometry`` part of the cost (dimensionless)."""
    return ((elbow_miss_m + wrist_miss_m) / miss_tolerance_m
            + INCIDENCE_WEIGHT * ((1.0 - elbow_incidence) + (1.0 - wrist_incidence)))
