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

from armpose.inverse import BRANCH_INDEX, InverseResult, angle_difference, limit_distance

INCIDENCE_WEIGHT = 0.05
COST_PARTS = ("limit", "comfort", "geometry", "motion")
_MARGIN_FLOOR = 0.05  # sin θ below which a poorly determined angle's margin stops growing


def angular_margins(sigma_seg1_rad, sigma_seg2_rad, inv: InverseResult, sigmas: float) -> np.ndarray:
    """Soft limit margins (..., 4) of the four joints [rad], from the angular noise of each
    segment's direction (σ_seg = pixel σ / segment length in pixels).

    The azimuth θ1 is poorly determined when the upper arm is near base z (÷ sin θ2),
    the humeral rotation θ3 when the arm is nearly straight (÷ sin θ4).
    """
    m1 = sigmas * np.asarray(sigma_seg1_rad, dtype=float)
    m2 = sigmas * np.asarray(sigma_seg2_rad, dtype=float)
    both = m1 + m2
    shape = inv.sin_polar.shape
    return np.stack([m1 / np.maximum(inv.sin_polar, _MARGIN_FLOOR), np.broadcast_to(m1, shape),
                     both / np.maximum(inv.sin_flexion, _MARGIN_FLOOR), np.broadcast_to(both, shape)], axis=-1)


def choose_branches(inv: InverseResult, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                    margins, weight_limit: float, weight_comfort: float):
    """Pick, per candidate, the IK branch with the lowest limit + comfort cost, preferring
    branches within the soft margins (``margins``: (..., 4) or a scalar) [rad].

    Returns:
        branch (...,) int, q (..., 4), limit_dist (..., 4) [rad], limit (...,), comfort (...,),
        within (...,) bool.
    """
    values = inv.values                                                    # (..., 2, 4)
    dist = limit_distance(values, lower, upper)
    comfort_sq = (angle_difference(values, comfort_q) * (1.0 / (upper - lower))) ** 2
    inside = dist <= np.asarray(margins, dtype=float)[..., None, :]
    flat = values.shape[:-2] + (8,)
    dist_b = dist.reshape(flat)[..., BRANCH_INDEX]                          # (..., 4 branches, 4 joints)
    limit_b = dist_b.sum(axis=-1)
    comfort_b = np.sqrt(comfort_sq.reshape(flat)[..., BRANCH_INDEX].mean(axis=-1))
    within_b = inside.reshape(flat)[..., BRANCH_INDEX].all(axis=-1)
    key = weight_limit * limit_b + weight_comfort * comfort_b + 1e6 * ~within_b
    branch = np.argmin(key, axis=-1)
    take = branch[..., None]
    q = np.take_along_axis(values.reshape(flat)[..., BRANCH_INDEX], take[..., None], axis=-2)[..., 0, :]
    limit_dist = np.take_along_axis(dist_b, take[..., None], axis=-2)[..., 0, :]
    pick = lambda a: np.take_along_axis(a, take, axis=-1)[..., 0]  # noqa: E731
    return branch, q, limit_dist, pick(limit_b), pick(comfort_b), pick(within_b)


def geometry_cost(elbow_miss_m, wrist_miss_m, elbow_incidence, wrist_incidence, miss_tolerance_m):
    """Geometry part of the cost (dimensionless), shapes broadcast."""
    return ((elbow_miss_m + wrist_miss_m) / miss_tolerance_m
            + INCIDENCE_WEIGHT * ((1.0 - elbow_incidence) + (1.0 - wrist_incidence)))
