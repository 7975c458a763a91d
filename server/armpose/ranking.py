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
    """Soft limit margins of the four joints [rad] (arrays broadcastable to the
    candidates), from the angular noise of each segment's direction (σ_seg = pixel σ /
    segment length in pixels).

    The azimuth θ1 is poorly determined when the upper arm is near base z (÷ sin θ2),
    the humeral rotation θ3 when the arm is nearly straight (÷ sin θ4).
    """
    m1 = sigmas * np.asarray(sigma_seg1_rad, dtype=float)
    m2 = sigmas * np.asarray(sigma_seg2_rad, dtype=float)
    both = m1 + m2
    return (m1 / np.maximum(inv.sin_polar, _MARGIN_FLOOR), m1,
            both / np.maximum(inv.sin_flexion, _MARGIN_FLOOR), both)


def choose_branches(inv: InverseResult, lower: np.ndarray, upper: np.ndarray, comfort_q: np.ndarray,
                    margins, weight_limit: float, weight_comfort: float):
    """Pick, per candidate, the IK branch with the lowest limit + comfort cost, preferring
    branches within the soft margins (``margins``: four broadcastable arrays, or a
    scalar for all) [rad].

    Returns:
        branch (S...) int, q (4 joints of S...), limit_dist (4 of S...) [rad], limit (S...),
        comfort (S...), within (S...) bool. Joint-major: ``q[j]`` is joint j.
    """
    if not isinstance(margins, tuple):  # one margin for every joint
        margins = (margins,) * 4
    dist, comfort_sq, inside = [], [], []
    for j, pair in enumerate(inv.values):
        d = limit_distance(pair, lower[j], upper[j])
        c = angle_difference(pair, comfort_q[j])
        c *= 1.0 / (upper[j] - lower[j])
        np.square(c, out=c)
        dist.append(d)
        comfort_sq.append(c)
        inside.append(d <= margins[j])
    keys, comforts = [], []
    for pick in BRANCH_PICK:  # broadcasting sums: the shoulder joints enter once per elbow root
        limit = dist[0][pick[0]] + dist[1][pick[1]] + dist[2][pick[2]] + dist[3][pick[3]]
        comfort = np.sqrt(0.25 * (comfort_sq[0][pick[0]] + comfort_sq[1][pick[1]]
                                  + comfort_sq[2][pick[2]] + comfort_sq[3][pick[3]]))
        within = inside[0][pick[0]] & inside[1][pick[1]] & inside[2][pick[2]] & inside[3][pick[3]]
        keys.append(weight_limit * limit + weight_comfort * comfort + 1e6 * ~within)
        comforts.append(comfort)
    branch = _argmin4(keys)
    flips = [BRANCH_PICK[branch, j] == 1 for j in range(4)]
    q = [inv.joint(j, flips[j]) for j in range(4)]
    limit_dist = [np.where(flips[j], dist[j][1], dist[j][0]) for j in range(4)]
    # The chosen branch's parts, recomputed from its joints (cheaper than gathering).
    limit = limit_dist[0] + limit_dist[1] + limit_dist[2] + limit_dist[3]
    within = (limit_dist[0] <= margins[0]) & (limit_dist[1] <= margins[1]) \
        & (limit_dist[2] <= margins[2]) & (limit_dist[3] <= margins[3])
    return branch, q, limit_dist, limit, np.choose(branch, comforts), within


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
