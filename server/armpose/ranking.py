"""Cost of a candidate and the plausible/implausible verdict (SPEC §7).

The cost has parts, returned with every candidate so a caller can see why it ranks
where it does:

- ``limit``: sum over joints of how far the joint is outside its limits [rad] (0 inside);
- ``comfort``: RMS over joints of the wrapped distance to the comfort posture divided
  by the joint's range (0 at the comfort posture, about 0.5 at the far side);
- ``geometry``: ray miss distances divided by the miss tolerance, plus
  ``0.05 · (1 − incidence)`` per ray so near-tangent, poorly determined depths rank lower;
- ``motion``: joint velocity/acceleration against their limits (sequences only; 0 here).

``total = w_limit · limit + w_comfort · comfort + w_geometry · geometry + motion``.
A candidate is plausible when every joint is within its limits up to a soft margin that
scales with the pixel noise, and no ray misses beyond the tolerance.
"""

from __future__ import annotations

import numpy as np

from armpose.inverse import BRANCH_PICK, InverseResult, angle_difference, limit_distance

INCIDENCE_WEIGHT = 0.05
COST_PARTS = ("limit", "comfort", "geometry", "motion")


def angular_margins(sigma_seg1_rad: np.ndarray, sigma_seg2_rad: np.ndarray, inv: InverseResult,
                    sigmas: float) -> np.ndarray:
    """Soft limit margins (..., 4) [rad] from the angular noise of each segment's direction.

    The azimuth θ1 is poorly determined when the upper arm is near base z (÷ sin θ2),
    the humeral rotation θ3 when the arm is nearly straight (÷ sin θ4).
    """
    floor = 0.05
    polar = inv.values[..., 1, 0]
    m1 = np.broadcast_to(sigmas * sigma_seg1_rad, polar.shape)
    m2 = np.broadcast_to(sigmas * sigma_seg2_rad, polar.shape)
    return np.stack([
        m1 / np.maximum(np.abs(np.sin(polar)), floor),
        m1,
        (m1 + m2) / np.maximum(np.sin(inv.elbow_flexion_rad), floor),
        m1 + m2,
    ], axis=-1)


def choose_branches(inv: InverseResult, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                    margins: np.ndarray, weight_limit: float, weight_comfort: float):
    """Pick, per candidate, the IK branch with the lowest limit + comfort cost, preferring
    branches within the soft margins.

    Returns:
        branch (...,) int, q (..., 4), limit_dist (..., 4) [rad], limit (...,), comfort (...,),
        within (...,) bool.
    """
    dist = limit_distance(inv.values, lower, upper)                       # (..., 4, 2)
    span = (upper - lower)[:, None]
    comfort_terms = (angle_difference(inv.values, comfort_q[:, None]) / span) ** 2
    joints = np.arange(4)
    dist_b = dist[..., joints, BRANCH_PICK]                               # (..., 4 br, 4 j)
    comfort_b = np.sqrt(comfort_terms[..., joints, BRANCH_PICK].mean(axis=-1))
    limit_b = dist_b.sum(axis=-1)
    within_b = np.all(dist_b <= margins[..., None, :], axis=-1)
    key = weight_limit * limit_b + weight_comfort * comfort_b + np.where(within_b, 0.0, 1e6)
    branch = np.argmin(key, axis=-1)
    take = branch[..., None]
    q = inv.branch(branch)
    limit_dist = np.take_along_axis(dist_b, take[..., None], axis=-2)[..., 0, :]
    return (branch, q, limit_dist, np.take_along_axis(limit_b, take, -1)[..., 0],
            np.take_along_axis(comfort_b, take, -1)[..., 0], np.take_along_axis(within_b, take, -1)[..., 0])


def geometry_cost(elbow_miss_m: np.ndarray, wrist_miss_m: np.ndarray, elbow_incidence: np.ndarray,
                  wrist_incidence: np.ndarray, miss_tolerance_m: np.ndarray) -> np.ndarray:
    """Geometry part of the cost (dimensionless), shapes broadcast."""
    return ((elbow_miss_m + wrist_miss_m) / miss_tolerance_m
            + INCIDENCE_WEIGHT * ((1.0 - elbow_incidence) + (1.0 - wrist_incidence)))
