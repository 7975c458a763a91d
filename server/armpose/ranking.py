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
_MARGIN_FLOOR = 0.05  # sin θ below which a poorly determined angle's margin stops growing


def angular_margins(sigma_seg1_rad, sigma_seg2_rad, inv: InverseResult, sigmas: float) -> tuple:
    """Soft limit margins of the four joints [rad], from the angular noise of each
    segment's direction (σ_seg = pixel σ / segment length in pixels).

    The azimuth θ1 is poorly determined when the upper arm is near base z (÷ sin θ2),
    the humeral rotation θ3 when the arm is nearly straight (÷ sin θ4).
    """
    m1 = sigmas * np.asarray(sigma_seg1_rad, dtype=float)
    m2 = sigmas * np.asarray(sigma_seg2_rad, dtype=float)
    both = m1 + m2
    return (m1 / np.maximum(inv.sin_polar, _MARGIN_FLOOR), np.broadcast_to(m1, inv.sin_polar.shape),
            both / np.maximum(inv.sin_flexion, _MARGIN_FLOOR), np.broadcast_to(both, inv.sin_polar.shape))


def choose_branches(inv: InverseResult, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                    margins: tuple, weight_limit: float, weight_comfort: float):
    """Pick, per candidate, the IK branch with the lowest limit + comfort cost, preferring
    branches within the soft margins.

    Returns:
        branch (...,) int, q (..., 4), limit_dist (..., 4) [rad], limit (...,), comfort (...,),
        within (...,) bool.
    """
    span = upper - lower
    dist, comfort_sq, inside = [], [], []
    for j in range(4):
        pair = (inv.first[j], inv.flipped[j])
        d = [limit_distance(v, lower[j], upper[j]) for v in pair]
        dist.append(d)
        comfort_sq.append([(angle_difference(v, comfort_q[j]) * (1.0 / span[j])) ** 2 for v in pair])
        inside.append([dk <= margins[j] for dk in d])
    limits, comforts, withins, keys = [], [], [], []
    for pick in BRANCH_PICK:
        limit = dist[0][pick[0]] + dist[1][pick[1]] + dist[2][pick[2]] + dist[3][pick[3]]
        comfort = np.sqrt(0.25 * (comfort_sq[0][pick[0]] + comfort_sq[1][pick[1]]
                                  + comfort_sq[2][pick[2]] + comfort_sq[3][pick[3]]))
        within = inside[0][pick[0]] & inside[1][pick[1]] & inside[2][pick[2]] & inside[3][pick[3]]
        limits.append(limit)
        comforts.append(comfort)
        withins.append(within)
        keys.append(weight_limit * limit + weight_comfort * comfort + 1e6 * ~within)
    branch = np.argmin(np.stack(keys, axis=-1), axis=-1)
    take = branch[..., None]

    def gather(values: list) -> np.ndarray:
        return np.take_along_axis(np.stack(values, axis=-1), take, axis=-1)[..., 0]

    flipped = [BRANCH_PICK[branch, j] == 1 for j in range(4)]
    q = np.stack([inv.pick(j, flipped[j]) for j in range(4)], axis=-1)
    limit_dist = np.stack([np.where(flipped[j], dist[j][1], dist[j][0]) for j in range(4)], axis=-1)
    return branch, q, limit_dist, gather(limits), gather(comforts), gather(withins)


def geometry_cost(elbow_miss_m, wrist_miss_m, elbow_incidence, wrist_incidence, miss_tolerance_m):
    """Geometry part of the cost (dimensionless), shapes broadcast."""
    return ((elbow_miss_m + wrist_miss_m) / miss_tolerance_m
            + INCIDENCE_WEIGHT * ((1.0 - elbow_incidence) + (1.0 - wrist_incidence)))
