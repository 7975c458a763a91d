"""Re-rank the solver's candidates with the real-motion posture prior, noise-aware limits
and a geometry cost that matches the observation model (issue 11, item 3).

Applied after :func:`armpose.solver.batch.solve_batch` (solved with ``covariance=True``), it
returns a new :class:`~armpose.solver.solution.BatchSolution` with the same candidates and:

- joint angles re-chosen among the IK branches by the noise-aware limit distance alone;
- cost parts, still four and still returned with every candidate:

  - ``limit``: Σ_j max(0, d_j − m_j) [rad]: how far joint j is beyond its limit (d_j)
    *beyond the noise margin* m_j = ``limit_margin_sigmas`` × the joint's angular std
    from the candidate's total covariance (armpose.prior.scene_noise; θ1 and θ3 divided
    by the sine of the angle that makes them unobservable, as in armpose.solver.ranking.angular_margins). A
    near-straight elbow that noise bends 15° "past 0°" (flexion 345°) is 15° from its
    limit, inside a margin of that size: it costs 0 and stays plausible;
  - ``comfort`` holds the **prior** cost instead: ``log p_max − log p(u, f)`` [nats]
    (armpose.prior.density), plus a fixed cost where the elbow or the wrist would be
    inside the trunk or the head (armpose.prior.collision);
  - ``geometry``: ½ (miss / σ_miss)² per ray, the Gaussian negative log-likelihood of a
    ray passing ``miss`` metres outside its sphere when the keypoint is off by σ_miss =
    √((σ Z / f)² + offset² + σ_length² + σ_shoulder²) at the joint's depth Z;
  - ``motion``: 0 (the sequence decoders add theirs);

- ``total = w_limit · limit + w_prior · prior + w_geometry · geometry``; ``order`` sorted by it;
- ``plausible``: every joint within its margin and each ray's miss below
  ``miss_tolerance_sigmas`` σ_miss;
- covariances replaced by the total ones (pixel noise, keypoint offset, lengths, shoulder).

Decode such a solution with :func:`decoder_weights` (the unary cost is ``total``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.prior.collision import BodyObstacles, collision_cost
from armpose.prior.density import PosturePrior, directions, to_model_torso
from armpose.prior.scene_noise import SceneUncertainty, total_covariances
from armpose.solver.angles import limit_distances
from armpose.solver.posture import joint_angles
from armpose.solver.ranking import MARGIN_FLOOR
from armpose.sequence.costs import DecoderWeights
from armpose.solver.solution import BatchSolution

SIGMA_SEG_CAP_RAD = 0.1  # an angular std beyond this (near tangency) no longer widens the margin


@dataclass(frozen=True)
class PriorRankingOptions:
    """Weights and tolerances of :func:`rerank` (dimensionless unless stated).

    Attributes:
        weight_limit: per radian beyond the noise margin.
        weight_prior: per nat of the prior cost.
        weight_geometry: of the misses' negative log-likelihood.
        limit_margin_sigmas: joint-limit margin in angular standard deviations.
        miss_tolerance_sigmas: a miss beyond this many σ_miss is implausible.
        uncertainty: the inputs' uncertainties (armpose.prior.scene_noise).
        obstacles: the trunk and head a candidate may not enter (armpose.prior.collision);
            None: no such cost.
    """

    weight_limit: float = 10.0
    weight_prior: float = 1.0
    weight_geometry: float = 1.0
    limit_margin_sigmas: float = 3.0
    miss_tolerance_sigmas: float = 3.0
    uncertainty: SceneUncertainty = field(default_factory=SceneUncertainty)
    obstacles: BodyObstacles | None = field(default_factory=BodyObstacles)


def decoder_weights(base: DecoderWeights | None = None) -> DecoderWeights:
    """Decoder weights for a re-ranked solution: the unary cost is linear in its parts
    (limit excess × 1, prior nats × 1, geometry NLL × 1), and the survivor filters' motion model
    (``process_accel_fraction`` 0.01, ``kalman`` 0.3) tuned on the real-motion tuning
    split (camera setups and noise of seed 1000, never the reported seed 0; a 2 × 2 grid
    and four neighbours, docs/REAL_MOTION.md)."""
    w = base or DecoderWeights()
    return replace(w, limit=1.0, comfort=1.0, comfort_squared=0.0, geometry=1.0, kept_miss=0.0,
                   process_accel_fraction=0.01, kalman=0.3)


def rerank(spec: ArmModelSpec, solution: BatchSolution, inp: BatchInput, options: SolveOptions,
           prior: PosturePrior, ropts: PriorRankingOptions = PriorRankingOptions()) -> BatchSolution:
    """The candidates of ``solution`` (solved from ``inp`` with ``options``, covariance on)
    re-ranked as described in the module doc. Weights are folded into the parts' sum only."""
    if solution.elbow_covariance_m2 is None or solution.wrist_covariance_m2 is None:
        raise ValueError("rerank needs a solution solved with SolveOptions(covariance=True)")
    u = ropts.uncertainty
    valid = solution.valid
    focal = 0.5 * (inp.camera.fx_px + inp.camera.fy_px)
    l1 = inp.upper_arm_m[:, None]
    cov_e, cov_w = total_covariances(
        np.nan_to_num(solution.elbow_covariance_m2), np.nan_to_num(solution.wrist_covariance_m2),
        solution.elbow_in_camera_m, solution.wrist_in_camera_m, solution.elbow_incidence, solution.wrist_incidence,
        l1, options.pixel_sigma_px, focal, u)
    cov_e[~valid], cov_w[~valid] = 0.0, 0.0
    # Angular noise of each segment's direction [rad], capped near tangency.
    tr_e = np.trace(cov_e, axis1=-2, axis2=-1)
    tr_w = np.trace(cov_w, axis1=-2, axis2=-1)
    l2 = inp.forearm_m[:, None]
    sig1 = np.minimum(np.sqrt(np.maximum(tr_e, 0)) / l1, SIGMA_SEG_CAP_RAD)
    sig2 = np.minimum(np.sqrt(np.maximum(tr_e + tr_w, 0)) / l2, SIGMA_SEG_CAP_RAD)
    up_dir, fore_dir = directions(solution.elbow_in_torso_m, solution.wrist_in_torso_m, inp.side)
    safe_u = np.where(valid[..., None], up_dir, [0.0, -1.0, 0.0])
    safe_f = np.where(valid[..., None], fore_dir, [0.0, -1.0, 0.0])
    branch, q, dist, excess, within = noise_aware_branches(spec, safe_u, safe_u + safe_f, sig1, sig2,
                                                           ropts.limit_margin_sigmas)
    prior_cost = prior.cost(safe_u, safe_f)
    if ropts.obstacles is not None:
        prior_cost = prior_cost + collision_cost(to_model_torso(solution.elbow_in_torso_m, inp.side),
                                                 to_model_torso(solution.wrist_in_torso_m, inp.side), ropts.obstacles)
    prior_cost = np.where(valid, prior_cost, 0.0)
    # Geometry: misses against the keypoint noise at the joint's depth.
    base_var = u.keypoint_offset_m**2 + u.upper_arm_m**2 + u.shoulder_m**2
    s_e = np.sqrt((options.pixel_sigma_px * solution.elbow_in_camera_m[..., 2] / focal) ** 2 + base_var)
    s_w = np.sqrt((options.pixel_sigma_px * solution.wrist_in_camera_m[..., 2] / focal) ** 2 + base_var
                  + u.forearm_m**2)
    geometry = 0.5 * (solution.elbow_miss_m / s_e) ** 2 + 0.5 * (solution.wrist_miss_m / s_w) ** 2
    total = ropts.weight_limit * excess + ropts.weight_prior * prior_cost + ropts.weight_geometry * geometry
    total = np.where(valid, total, np.inf)
    plausible = valid & within & (solution.elbow_miss_m <= ropts.miss_tolerance_sigmas * s_e) \
        & (solution.wrist_miss_m <= ropts.miss_tolerance_sigmas * s_w)
    order = np.argsort(total, axis=1, kind="stable").astype(np.int8)
    order = np.where(np.take_along_axis(valid, order.astype(np.intp), axis=1), order, -1).astype(np.int8)
    cost = np.stack([np.where(valid, excess, 0.0), prior_cost, np.where(valid, geometry, 0.0),
                     np.zeros_like(prior_cost)], axis=-1)
    return replace(solution, joint_angles_rad=np.where(valid[..., None], q, 0.0),
                   ik_branch=np.where(valid, branch, 0).astype(np.int8),
                   limit_distance_rad=np.where(valid[..., None], dist, 0.0),
                   cost=cost, total_cost=np.where(valid, total, 0.0), plausible=plausible, order=order,
                   count=valid.sum(axis=1).astype(np.int8), elbow_covariance_m2=cov_e, wrist_covariance_m2=cov_w)


def noise_aware_branches(spec: ArmModelSpec, elbow_in_model_torso: np.ndarray, wrist_in_model_torso: np.ndarray,
                         sigma_upper_rad: np.ndarray, sigma_fore_rad: np.ndarray, sigmas: float):
    """IK branch per posture chosen by the limit distance beyond noise margins.

    Args:
        elbow_in_model_torso, wrist_in_model_torso: (..., 3) points in the model's torso
            frame (any scale: only directions matter).
        sigma_upper_rad, sigma_fore_rad: (...) angular std of each segment's direction [rad].
        sigmas: margin in standard deviations.

    Returns:
        branch (...), q (..., 4) [rad], limit distance (..., 4) [rad], excess (...) =
        Σ_j max(0, d_j − m_j) [rad], within (...) every d_j ≤ m_j. Margins as the solver's
        ``ranking.angular_margins``: m1 / sin θ2, m1, (m1 + m2) / sin θ4, m1 + m2
        (sines floored at ``MARGIN_FLOOR``).
    """
    angles = joint_angles(spec, elbow_in_model_torso, wrist_in_model_torso, side="right")
    branches = angles.branches                                               # (..., 4 branches, 4 joints)
    dist = limit_distances(branches, spec.lower_rad, spec.upper_rad)
    theta = branches[..., 0, :] + spec.theta_offset_rad
    sin_polar = np.maximum(np.abs(np.sin(theta[..., 1])), MARGIN_FLOOR)
    sin_flexion = np.maximum(np.abs(np.sin(theta[..., 3])), MARGIN_FLOOR)
    m1, m2 = sigmas * np.asarray(sigma_upper_rad), sigmas * np.asarray(sigma_fore_rad)
    margins = np.stack([m1 / sin_polar, m1, (m1 + m2) / sin_flexion, m1 + m2], axis=-1)[..., None, :]
    over = np.maximum(dist - margins, 0.0)
    key = over.sum(-1) + 1e-3 * dist.sum(-1)          # beyond the margins first, then plain distance
    branch = np.argmin(key, axis=-1)
    take = lambda a: np.take_along_axis(a, branch[..., None, None], axis=-2)[..., 0, :]  # noqa: E731
    excess = take(over).sum(-1)
    return branch, take(branches), take(dist), excess, excess <= 0.0
