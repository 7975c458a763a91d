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

from armpose.inverse import BRANCH_INDEX, BRANCH_PICK, InverseResult, angle_difference, limit_distance, per_joint

INCIDENCE_WEIGHT = 0.05
COST_PARTS = ("limit", "comfort", "geometry", "motion")
_MARGIN_FLOOR = 0.05  # sin θ below which a poorly determined angle's margin stops growing


def angular_margins(sigma_seg1_rad, sigma_seg2_rad, inv: InverseResult, sigmas: float) -> np.ndarray:
    """Soft limit margins (4, S...) of the four joints [rad], from the angular noise of each
    segment's direction (σ_seg = pixel σ / segment length in pixels).

    The azimuth θ1 is poorly determined when the upper arm is near base z (÷ sin θ2),
    the humeral rotation θ3 when the arm is nearly straight (÷ sin θ4).
    """
    m1 = sigmas * np.asarray(sigma_seg1_rad, dtype=float)
    m2 = sigmas * np.asarray(sigma_seg2_rad, dtype=float)
    both = m1 + m2
    margins = np.empty((4,) + inv.sin_polar.shape)
    np.divide(m1, np.maximum(inv.sin_polar, _MARGIN_FLOOR), out=margins[0])
    margins[1] = m1
    np.divide(both, np.maximum(inv.sin_flexion, _MARGIN_FLOOR), out=margins[2])
    margins[3] = both
    return margins


def choose_branches(inv: InverseResult, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                    margins, weight_limit: float, weight_comfort: float):
    """Pick, per candidate, the IK branch with the lowest limit + comfort cost, preferring
    branches within the soft margins (``margins``: (4, S...), or (4,) for all) [rad].

    Returns:
        branch (S...) int, q (4, S...), limit_dist (4, S...) [rad], limit (S...),
        comfort (S...), within (S...) bool. Joint-major, like :class:`InverseResult`.
    """
    values = inv.values                                                    # (2, 4, S...)
    ndim = values.ndim - 1
    lo, hi = per_joint(lower, ndim), per_joint(upper, ndim)
    dist = limit_distance(values, lo, hi)
    comfort_sq = angle_difference(values, per_joint(comfort_q, ndim))
    comfort_sq *= per_joint(1.0 / (upper - lower), ndim)
    np.square(comfort_sq, out=comfort_sq)
    margins = np.asarray(margins, dtype=float)
    inside = dist <= (margins if margins.ndim == ndim else per_joint(margins, ndim))
    limits, comforts, withins = [], [], []
    for pick in BRANCH_PICK:  # sums of views: no (4, 4, S) copies
        limits.append(dist[pick[0], 0] + dist[pick[1], 1] + dist[pick[2], 2] + dist[pick[3], 3])
        comforts.append(np.sqrt(0.25 * (comfort_sq[pick[0], 0] + comfort_sq[pick[1], 1]
                                        + comfort_sq[pick[2], 2] + comfort_sq[pick[3], 3])))
        withins.append(inside[pick[0], 0] & inside[pick[1], 1] & inside[pick[2], 2] & inside[pick[3], 3])
    keys = [weight_limit * limit + weight_comfort * comfort + 1e6 * ~within
            for limit, comfort, within in zip(limits, comforts, withins)]
    branch = _argmin4(keys)
    # Joint j of the chosen branch is entry BRANCH_INDEX[branch, j] of values.reshape(8, M):
    # one flat gather (np.take_along_axis costs more in Python than in C on small batches).
    shape = branch.shape
    m = branch.size
    columns = np.arange(m)
    rows = BRANCH_INDEX[branch.ravel()].T                                  # (4, M)
    q = values.reshape(8, m)[rows, columns].reshape((4,) + shape)
    limit_dist = dist.reshape(8, m)[rows, columns].reshape((4,) + shape)
    limit = limit_dist[0] + limit_dist[1] + limit_dist[2] + limit_dist[3]
    chosen = branch.ravel(), columns
    within = np.array(withins).reshape(4, m)[chosen].reshape(shape)
    comfort = np.array(comforts).reshape(4, m)[chosen].reshape(shape)
    return branch, q, limit_dist, limit, comfort, within


def _argmin4(keys: list) -> np.ndarray:
    """``np.argmin(np.stack(keys), axis=0)`` for four arrays, ties to the lowest index, as
    a tournament of elementwise comparisons (argmin over a short leading axis is ~10×
    slower)."""
    first = (keys[1] < keys[0]).astype(np.int8)
    second = (keys[3] < keys[2]).astype(np.int8) + np.int8(2)
    later = np.minimum(keys[2], keys[3]) < np.minimum(keys[0], keys[1])
    return first + later * (second - first)


def geometry_cost(elbow_miss_m, wrist_miss_m, elbow_incidence, wrist_incidence, miss_tolerance_m):
    """Geometry part of the cost (dimensionless), shapes broadcast."""
    return ((elbow_miss_m + wrist_miss_m) / miss_tolerance_m
            + INCIDENCE_WEIGHT * ((1.0 - elbow_incidence) + (1.0 - wrist_incidence)))
