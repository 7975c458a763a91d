"""Re-rank the solver's candidates with the real-motion posture prior, noise-aware limits
and a geometry cost that matches the observation model (issue 11, item 3).

Applied after :func:`armpose.solver.batch.solve_batch` (solved with ``covariance=True``), it
returns a new :class:`~armpose.solver.solution.BatchSolution` with the same candidates and:

- joint angles re-chosen among the IK branches by the noise-aware limit distance alone;
- cost parts, still four and still returned with every candidate:

  - ``limit``: Σ_j max(0, d_j − m_j) [rad]: how far joint j is beyond its limit (d_j)
    *beyond the noise margin* m_j = ``limit_margin_sigmas`` × the joint angle's standard
    deviation, propagated to first order from the candidate's (elbow, wrist) covariance
    with every input's noise (armpose.prior.scene_noise, armpose.prior.angle_noise; near
    the θ1 / θ3 singularities it grows without bound, so an undetermined joint is never
    "beyond" its limit). A near-straight elbow that noise bends 5° "past 0°" (flexion
    355°) is inside a margin of that size: it costs 0 and stays plausible;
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
- covariances replaced by the total ones (pixel noise, keypoint offsets, lengths, shoulder).

:func:`plausibility` returns every quantity the verdict is made of (per-joint margins and
excesses, misses in σ_miss) for diagnostics (benchmarks/rerank_diagnostics.py).

Decode such a solution with :func:`decoder_weights` (the unary cost is ``total``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.prior.collision import BodyObstacles, collision_cost
from armpose.prior.density import PosturePrior, directions
from armpose.prior.angle_noise import angle_sigmas, to_torso
from armpose.prior.scene_noise import SceneUncertainty, joint_covariance
from armpose.solver.angles import limit_distances
from armpose.solver.frames import MIRROR_LEFT, to_model_torso
from armpose.solver.kernel import kernel_rotations
from armpose.solver.posture import joint_angles
from armpose.sequence.costs import DecoderWeights
from armpose.sequence.points import PointMotionModel
from armpose.solver.solution import BatchSolution
from armpose.solver.uncertainty import point_jacobians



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


def decoder_weights(base: DecoderWeights | None = None, motion: PointMotionModel | None = None) -> DecoderWeights:
    """Decoder weights for a re-ranked solution: the point-space Viterbi
    (armpose.sequence.points) with ``motion`` (default ``PointMotionModel()``; the
    real-motion benchmark passes ``armpose.realmotion.priors.fit_motion(exclude_source=…)``),
    its unary the re-ranked ``total_cost``. On real motion the joint-space decoder lost to
    the single-frame ranking on some sources (docs/REAL_MOTION.md, "Decoders"); its weights
    here are still those tuned for it (unary linear in the re-ranked parts, survivor process
    noise 0.01 of the acceleration limits, Kalman weight 0.3; seed 1000), used with
    ``replace(decoder_weights(), points=None)``."""
    w = base or DecoderWeights()
    return replace(w, limit=1.0, comfort=1.0, comfort_squared=0.0, geometry=1.0, kept_miss=0.0,
                   process_accel_fraction=0.01, kalman=0.3, points=motion or PointMotionModel())


def plausibility(spec: ArmModelSpec, solution: BatchSolution, inp: BatchInput, options: SolveOptions,
                 ropts: PriorRankingOptions = PriorRankingOptions()) -> dict[str, np.ndarray]:
    """What :func:`rerank` judges a candidate's plausibility by (``solution`` as solved, covariance on).

    Returns a dict of (N, 4, ...) arrays: ``elbow_cov_m2``, ``wrist_cov_m2`` (..., 3, 3) the
    total covariances [m²]; ``branch``, ``q_rad`` (..., 4), ``dist_rad`` (..., 4) the chosen IK
    branch, its angles and limit distances; ``margin_rad`` (..., 4) each joint's noise
    margin; ``over_rad`` (..., 4) = max(0, dist − margin); ``excess_rad`` their sum;
    ``within``; ``elbow_sigma_m``, ``wrist_sigma_m`` the σ_miss of each ray [m] and
    ``elbow_miss_sigmas``, ``wrist_miss_sigmas`` the misses in those units.
    """
    if solution.elbow_covariance_m2 is None or solution.wrist_covariance_m2 is None:
        raise ValueError("rerank needs a solution solved with SolveOptions(covariance=True)")
    u = ropts.uncertainty
    valid = solution.valid
    focal = 0.5 * (inp.camera.fx_px + inp.camera.fy_px)
    l1, l2 = inp.upper_arm_m[:, None], inp.forearm_m[:, None]
    jac_e, jac_w = point_jacobians(spec, inp, options, solution)
    cov = joint_covariance(jac_e, jac_w, solution.elbow_in_camera_m, solution.wrist_in_camera_m,
                           inp.shoulder_in_camera_m[:, None], l1, l2, options.pixel_sigma_px, focal, u)
    cov[~valid] = 0.0
    # Each joint angle's std from the points' covariance in the model's torso frame.
    R_torso_camera, _ = kernel_rotations(inp.R_camera_body, inp.side, spec)
    mirror = MIRROR_LEFT if inp.side == "left" else np.ones(3)
    elbow_t = to_model_torso(solution.elbow_in_torso_m, inp.side)
    wrist_t = to_model_torso(solution.wrist_in_torso_m, inp.side)
    safe_e = np.where(valid[..., None], elbow_t, [0.0, -0.3, 0.0])
    safe_w = np.where(valid[..., None], wrist_t, [0.0, -0.55, 0.0])
    sig_q = angle_sigmas(spec, safe_e, safe_w, to_torso(cov, R_torso_camera[:, None], mirror))
    up_dir, fore_dir = directions(solution.elbow_in_torso_m, solution.wrist_in_torso_m, inp.side)
    safe_u = np.where(valid[..., None], up_dir, [0.0, -1.0, 0.0])
    safe_f = np.where(valid[..., None], fore_dir, [0.0, -1.0, 0.0])
    out = _branches(spec, safe_e, safe_w, np.minimum(ropts.limit_margin_sigmas * sig_q, np.pi))
    # Geometry: misses against the keypoint noise at the joint's depth.
    base_var = u.elbow_offset_m**2 + u.upper_arm_m**2 + u.shoulder_m**2
    s_e = np.sqrt((options.pixel_sigma_px * solution.elbow_in_camera_m[..., 2] / focal) ** 2 + base_var)
    s_w = np.sqrt((options.pixel_sigma_px * solution.wrist_in_camera_m[..., 2] / focal) ** 2 + base_var
                  + u.forearm_m**2)
    out.update(elbow_cov_m2=cov[..., :3, :3].copy(), wrist_cov_m2=cov[..., 3:, 3:].copy(), sigma_q_rad=sig_q,
               elbow_sigma_m=s_e, wrist_sigma_m=s_w,
               elbow_miss_sigmas=solution.elbow_miss_m / s_e, wrist_miss_sigmas=solution.wrist_miss_m / s_w,
               up_dir=safe_u, fore_dir=safe_f, elbow_model_torso_m=elbow_t, wrist_model_torso_m=wrist_t)
    return out


def rerank(spec: ArmModelSpec, solution: BatchSolution, inp: BatchInput, options: SolveOptions,
           prior: PosturePrior, ropts: PriorRankingOptions = PriorRankingOptions(),
           parts: dict[str, np.ndarray] | None = None) -> BatchSolution:
    """The candidates of ``solution`` (solved from ``inp`` with ``options``, covariance on)
    re-ranked as described in the module doc. Weights are folded into the parts' sum only.
    ``parts``: :func:`plausibility` of the same arguments when already computed (it does not
    depend on the prior, so re-ranking with another prior need not redo it)."""
    valid = solution.valid
    p = parts if parts is not None else plausibility(spec, solution, inp, options, ropts)
    excess = p["excess_rad"]
    prior_cost = prior.cost(p["up_dir"], p["fore_dir"])
    if ropts.obstacles is not None:
        prior_cost = prior_cost + collision_cost(p["elbow_model_torso_m"], p["wrist_model_torso_m"], ropts.obstacles)
    prior_cost = np.where(valid, prior_cost, 0.0)
    geometry = 0.5 * p["elbow_miss_sigmas"] ** 2 + 0.5 * p["wrist_miss_sigmas"] ** 2
    total = ropts.weight_limit * excess + ropts.weight_prior * prior_cost + ropts.weight_geometry * geometry
    total = np.where(valid, total, np.inf)
    tol = ropts.miss_tolerance_sigmas
    plausible = valid & p["within"] & (p["elbow_miss_sigmas"] <= tol) & (p["wrist_miss_sigmas"] <= tol)
    order = np.argsort(total, axis=1, kind="stable").astype(np.int8)
    order = np.where(np.take_along_axis(valid, order.astype(np.intp), axis=1), order, -1).astype(np.int8)
    cost = np.stack([np.where(valid, excess, 0.0), prior_cost, np.where(valid, geometry, 0.0),
                     np.zeros_like(prior_cost)], axis=-1)
    return replace(solution, joint_angles_rad=np.where(valid[..., None], p["q_rad"], 0.0),
                   ik_branch=np.where(valid, p["branch"], 0).astype(np.int8),
                   limit_distance_rad=np.where(valid[..., None], p["dist_rad"], 0.0),
                   cost=cost, total_cost=np.where(valid, total, 0.0), plausible=plausible, order=order,
                   count=valid.sum(axis=1).astype(np.int8), elbow_covariance_m2=p["elbow_cov_m2"],
                   wrist_covariance_m2=p["wrist_cov_m2"])


def _branches(spec: ArmModelSpec, elbow_in_model_torso: np.ndarray, wrist_in_model_torso: np.ndarray,
              margins_rad: np.ndarray) -> dict[str, np.ndarray]:
    """The IK branch with the least limit distance beyond the per-joint ``margins_rad``
    (..., 4) [rad]; its angles, limit distances, margins and excess (see :func:`plausibility`)."""
    branches = joint_angles(spec, elbow_in_model_torso, wrist_in_model_torso, side="right").branches
    dist = limit_distances(branches, spec.lower_rad, spec.upper_rad)         # (..., 4 branches, 4 joints)
    over = np.maximum(dist - margins_rad[..., None, :], 0.0)
    key = over.sum(-1) + 1e-3 * dist.sum(-1)          # beyond the margins first, then plain distance
    branch = np.argmin(key, axis=-1)
    take = lambda a: np.take_along_axis(a, branch[..., None, None], axis=-2)[..., 0, :]  # noqa: E731
    excess = take(over).sum(-1)
    return {"branch": branch, "q_rad": take(branches), "dist_rad": take(dist), "margin_rad": margins_rad,
            "over_rad": take(over), "excess_rad": excess, "within": excess <= 0.0}
