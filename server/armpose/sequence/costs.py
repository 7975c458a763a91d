"""Costs of the sequence decoders: per candidate (unary) and per transition (motion).

Every cost is dimensionless. For a path through the candidates ``s_0, s_1, …``:

- unary: ``w_limit · limit + w_comfort · comfort + w_geometry · geometry`` (the solver's
  cost parts, armpose.solver.ranking);
- velocity, per consecutive pair (i, j), per joint, with ``q̇ = ω Δq / Δt``:
  ``q̇² / (v̄² / w_velocity + σ_q̇²)`` plus ``w_over · max(0, (|q̇| − 3 σ_q̇) / v̄ − 1)²``
  beyond the limit;
- acceleration, per triple (i, j, k): the same with ``q̈ = 2 (q̇_jk − q̇_ij) / (Δt_ij + Δt_jk)``
  against ā and ``w_acceleration`` (second order).

``σ_q̇``, ``σ_q̈`` are the standard deviations that keypoint noise alone gives the finite
differences: each candidate's joint noise ``σ_q = √tr Σ_elbow / l1 + √tr Σ_wrist / l2``
[rad] comes from its propagated covariance (:mod:`armpose.solver.uncertainty`) when the solve
was asked for it (``SolveOptions(covariance=True)``), else it is 0 and the terms are
plain ratios to the limits. Without it, noise near ray tangency (where depth is poorly
determined) reads as fast motion and misleads the decoder.

With the default weights the quadratic parts are weak (``w = 0.01``): smoothness is
mostly carried by the survivor Kalman filters (:mod:`armpose.sequence.kalman`), whose
process noise is a fraction of the same acceleration limits, and the limit terms act as
a hinge against physically impossible jumps (a branch switch away from a crossing).

``Δq`` is the wrapped difference between the nearest IK-branch representations
(:mod:`armpose.sequence.joint_space`), ``ω`` the observability weights (θ1 counts as
``sin θ2``, θ3 as ``sin θ4``) so that a straight arm or an upper arm along base z, where
those angles are chosen rather than measured, costs nothing to "move". ``v̄``, ``ā`` are
the model's per-joint limits (``velocity_limit_rad_s``, ``acceleration_limit_rad_s2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.sequence import kernels
from armpose.sequence.joint_space import BRANCH_SIGNS, aligned_difference, observability, sum_last
from armpose.sequence.points import PointMotionModel
from armpose.solver.solution import BatchSolution


@dataclass(frozen=True)
class DecoderWeights:
    """Weights of the decoder's cost terms (dimensionless).

    The defaults were tuned on seeds 1000–1029 of ``benchmarks/disambiguation.py``
    (``--seed 1000 --sequences 30``), never on the reported seeds 0–99 (docs/SEQUENCES.md).

    Attributes:
        limit, comfort, geometry: weights of the solver's cost parts (unary).
        velocity, acceleration: inverse prior variance, in units of the squared limit.
        over_limit: weight of the hinge beyond the velocity/acceleration limit.
        missing_sigma_rad: joint noise assumed where a covariance is NaN (double root) [rad].
        kalman: weight of the survivor Kalman filters' negative log-likelihood
            (:mod:`armpose.sequence.kalman`; 0 = plain second-order Viterbi).
        process_accel_fraction: the filters' acceleration std as a fraction of each
            joint's acceleration limit (white noise over a 1/30 s correlation time).
        min_sigma_rad: floor of the joint measurement noise [rad].
        kept_miss: weight of the squared miss, in tolerances, of a kept wrist miss
            (``SolveOptions(keep_wrist_misses=True)``, flag WRIST_MISS_KEPT); 4.5 is the
            Gaussian negative log-likelihood of the miss when the tolerance is 3 σ.
        points: None (default): the joint-space Viterbi above. A motion model: ``viterbi``
            and :class:`~armpose.sequence.OnlineDecoder` run the point-space Viterbi
            (:mod:`armpose.sequence.points`) instead, whose unary is the solution's
            ``total_cost`` (the weights above are then unused). The real-motion decoder
            (armpose.prior.decoder_weights): joint angles of real arms sit near the
            singularities (straight elbow, hanging arm) where joint-space motion misleads.
    """

    limit: float = 100.0
    comfort: float = 0.0
    comfort_squared: float = 20.0
    geometry: float = 0.0
    velocity: float = 0.01
    acceleration: float = 0.01
    over_limit: float = 100.0
    missing_sigma_rad: float = 0.2
    kalman: float = 1.0
    process_accel_fraction: float = 0.03
    min_sigma_rad: float = 0.01
    kept_miss: float = 4.5
    points: PointMotionModel | None = None


@dataclass
class FrameCandidates:
    """What the decoders need of one frame that has candidates.

    Attributes:
        index: frame number in the sequence.
        t_s: timestamp [s].
        valid: (4,) bool per slot.
        q: (4, 4) joint vectors per slot [rad].
        unary: (4,) unary cost per slot (inf where invalid).
        elbow, wrist: (4, 3) points in the camera frame [m] (for the greedy baseline).
        flags: (4,) candidate flags.
        sigma_q: (4,) joint-angle noise per slot from the covariances [rad] (0 without).
    """

    index: int
    t_s: float
    valid: np.ndarray
    q: np.ndarray
    unary: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    flags: np.ndarray
    sigma_q: np.ndarray


def frames_with_candidates(solution: BatchSolution, timestamps_s: np.ndarray, weights: DecoderWeights,
                           first_index: int = 0) -> list[FrameCandidates]:
    """The frames that have at least one valid slot, with their unary costs."""
    unary = unary_costs(solution, weights)
    sigma_q = joint_noise(solution, weights.missing_sigma_rad)
    out = []
    for i in np.flatnonzero(solution.valid.any(axis=1)):
        out.append(FrameCandidates(
            index=first_index + int(i), t_s=float(timestamps_s[i]), valid=solution.valid[i].copy(),
            q=solution.joint_angles_rad[i].copy(), unary=unary[i].copy(),
            elbow=solution.elbow_in_camera_m[i].copy(), wrist=solution.wrist_in_camera_m[i].copy(),
            flags=solution.flags[i].copy(), sigma_q=sigma_q[i]))
    return out


@dataclass
class CandidateArrays:
    """The same as a list of :class:`FrameCandidates`, as arrays over the M frames that
    have candidates (what the Viterbi decoder consumes, without per-frame objects).

    Attributes:
        index: (M,) frame numbers; t_s: (M,) timestamps [s]; valid: (M, 4);
        q: (M, 4, 4) [rad]; unary: (M, 4) (inf where invalid); sigma_q: (M, 4) [rad].
    """

    index: np.ndarray
    t_s: np.ndarray
    valid: np.ndarray
    q: np.ndarray
    unary: np.ndarray
    sigma_q: np.ndarray

    def __len__(self) -> int:
        return int(self.index.shape[0])


def unary_costs(solution: BatchSolution, weights: DecoderWeights) -> np.ndarray:
    """(N, 4) unary cost per candidate (inf where invalid)."""
    comfort, geometry = solution.cost[..., 1], solution.cost[..., 2]
    unary = (weights.limit * solution.cost[..., 0] + weights.comfort * comfort
             + weights.comfort_squared * comfort**2 + weights.geometry * geometry)
    kept = solution.wrist_miss_kept
    if kept.any():  # a wrist miss beyond the tolerance: its geometry cost is the miss in tolerances
        unary = unary + np.where(kept, weights.kept_miss * geometry**2, 0.0)
    return np.where(solution.valid, unary, np.inf)


def candidate_arrays(solution: BatchSolution, timestamps_s: np.ndarray, weights: DecoderWeights,
                     first_index: int = 0) -> CandidateArrays:
    """The frames that have at least one valid slot, as :class:`CandidateArrays`."""
    rows = np.flatnonzero(solution.valid.any(axis=1))
    return CandidateArrays(
        index=rows + first_index, t_s=np.asarray(timestamps_s, dtype=float)[rows], valid=solution.valid[rows],
        q=solution.joint_angles_rad[rows], unary=unary_costs(solution, weights)[rows],
        sigma_q=joint_noise(solution, weights.missing_sigma_rad)[rows])


def joint_noise(solution: BatchSolution, missing_sigma_rad: float = 0.2) -> np.ndarray:
    """(N, 4) joint-angle noise per candidate, ``√tr Σ_e / l1 + √tr Σ_w / l2`` [rad] (0 without
    covariances, ``missing_sigma_rad`` where they are NaN)."""
    if solution.elbow_covariance_m2 is None or solution.wrist_covariance_m2 is None:
        return np.zeros(solution.valid.shape)
    # √Σ x² over the last axis: np.linalg.norm(x, axis=-1)'s own formula, without its overhead.
    l1 = np.maximum(np.sqrt(np.add.reduce(solution.elbow_in_torso_m ** 2, axis=-1)), 1e-6)
    forearm = solution.wrist_in_torso_m - solution.elbow_in_torso_m
    l2 = np.maximum(np.sqrt(np.add.reduce(forearm ** 2, axis=-1)), 1e-6)
    tr_e = np.trace(solution.elbow_covariance_m2, axis1=-2, axis2=-1)
    tr_w = np.trace(solution.wrist_covariance_m2, axis1=-2, axis2=-1)
    s = np.sqrt(np.maximum(tr_e, 0)) / l1 + np.sqrt(np.maximum(tr_w, 0)) / l2
    return np.where(np.isfinite(s), s, missing_sigma_rad)


class MotionCost:
    """Velocity and acceleration costs between candidates of successive frames."""

    def __init__(self, spec: ArmModelSpec, weights: DecoderWeights):
        self.offset = spec.theta_offset_rad
        self.v_max = spec.velocity_limit_rad_s
        self.a_max = spec.acceleration_limit_rad_s2
        self.w = weights
        # Prior variances of _cost, for the kernels (same expression, so the same values).
        self._v_prior = self.v_max**2 / max(weights.velocity, 1e-12)
        self._a_prior = self.a_max**2 / max(weights.acceleration, 1e-12)

    def _cost(self, value: np.ndarray, noise_var: np.ndarray, limit: np.ndarray, weight: float) -> np.ndarray:
        prior_var = limit**2 / max(weight, 1e-12)
        over = np.maximum((np.abs(value) - 3.0 * np.sqrt(noise_var)) / limit - 1.0, 0.0)
        return sum_last(value**2 / (prior_var + noise_var)) + self.w.over_limit * sum_last(over**2)

    def step(self, a: FrameCandidates, b: FrameCandidates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Velocities between every slot of a and of b.

        Returns:
            cost (4, 4) [a slot, b slot], weighted velocity (4, 4, 4) [rad/s] in a's
            representation, and the branch index (4, 4) used for alignment.
        """
        dt = max(b.t_s - a.t_s, 1e-6)
        weight = np.minimum(observability(a.q, self.offset)[:, None, :], observability(b.q, self.offset)[None, :, :])
        diff, branch = aligned_difference(b.q[None, :, :], a.q[:, None, :], self.offset, weight)
        vel = weight * diff / dt
        noise = ((a.sigma_q[:, None] ** 2 + b.sigma_q[None, :] ** 2) / dt**2)[..., None]
        return self._cost(vel, noise, self.v_max, self.w.velocity), vel, branch

    def steps(self, q: np.ndarray, sigma_q: np.ndarray, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`step` for every consecutive pair of P + 1 frames at once.

        Args:
            q: (P + 1, 4, 4) joint vectors per frame and slot; sigma_q: (P + 1, 4); t_s: (P + 1,).

        Returns:
            cost (P, 4, 4), weighted velocity (P, 4, 4, 4) and branch index (P, 4, 4).
        """
        dt = np.maximum(t_s[1:] - t_s[:-1], 1e-6)[:, None, None]                  # (P, 1, 1)
        obs = observability(q, self.offset)                                        # (P + 1, 4, 4)
        weight = np.minimum(obs[:-1, :, None, :], obs[1:, None, :, :])
        diff, branch = aligned_difference(q[1:, None, :, :], q[:-1, :, None, :], self.offset, weight)
        vel = weight * diff / dt[..., None]
        noise = ((sigma_q[:-1, :, None] ** 2 + sigma_q[1:, None, :] ** 2) / dt**2)[..., None]
        return self._cost(vel, noise, self.v_max, self.w.velocity), vel, branch

    def block_costs(self, q: np.ndarray, obs: np.ndarray, sigma_q: np.ndarray, t_s: np.ndarray,
                    finite: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration costs of T consecutive frames in one compiled pass.

        The same values, bit for bit, as :meth:`steps` (masked to inf where a slot of the
        pair is not ``finite``) and :meth:`accelerations`, without their (T, 4, 4, 4, 4)
        temporaries (:func:`armpose.sequence.kernels.motion_costs`).

        Args:
            q: (T, 4, 4) joint vectors [rad]; obs: (T, 4, 4) ``observability(q, offset)``;
            sigma_q: (T, 4) [rad]; t_s: (T,) [s]; finite: (T, 4) slots with a finite unary.

        Returns:
            velocity cost (T − 1, 4, 4) and acceleration cost (max(T − 2, 0), 4, 4, 4).
        """
        c = np.ascontiguousarray   # the layouts and dtypes the kernel is compiled for
        return kernels.motion_costs(c(q, float), c(obs, float), c(sigma_q, float), c(t_s, float), c(finite, bool),
                                    c(self.offset, float), c(self._v_prior, float), c(self.v_max, float),
                                    c(self._a_prior, float), c(self.a_max, float), float(self.w.over_limit))

    def accelerations(self, sigma_q: np.ndarray, t_s: np.ndarray, vel: np.ndarray, branch: np.ndarray) -> np.ndarray:
        """:meth:`acceleration` for every triple of P + 2 frames at once.

        Args:
            sigma_q: (P + 2, 4); t_s: (P + 2,); vel, branch: :meth:`steps` results (P + 1 pairs).

        Returns:
            cost (P, 4, 4, 4) [slot i, slot j, slot k] at each middle frame.
        """
        h = np.maximum(t_s[1:] - t_s[:-1], 1e-6)
        h1, h2 = h[:-1], h[1:]
        v_ij, v_jk = vel[:-1], vel[1:]
        signs = BRANCH_SIGNS[branch[:-1]]                                          # (P, i, j, 4)
        v_jk_in_i = signs[:, :, :, None, :] * v_jk[:, None, :, :, :]               # (P, i, j, k, 4)
        acc = 2.0 * (v_jk_in_i - v_ij[:, :, :, None, :]) / (h1 + h2)[:, None, None, None, None]
        ci, ck = 2.0 / ((h1 + h2) * h1), 2.0 / ((h1 + h2) * h2)
        ci, ck = ci[:, None, None, None], ck[:, None, None, None]
        noise = ((ci * sigma_q[:-2, :, None, None]) ** 2 + ((ci + ck) * sigma_q[1:-1, None, :, None]) ** 2
                 + (ck * sigma_q[2:, None, None, :]) ** 2)[..., None]
        return self._cost(acc, noise, self.a_max, self.w.acceleration)

    def acceleration(self, frames: tuple[FrameCandidates, FrameCandidates, FrameCandidates],
                     prev: tuple, cur: tuple) -> np.ndarray:
        """Cost (4, 4, 4) [slot i, slot j, slot k] of the acceleration at the middle frame.

        ``prev``/``cur`` are :meth:`step` results for (i, j) and (j, k).
        """
        fi, fj, fk = frames
        h1, h2 = max(fj.t_s - fi.t_s, 1e-6), max(fk.t_s - fj.t_s, 1e-6)
        _, v_ij, e_ij = prev
        _, v_jk, _ = cur
        signs = BRANCH_SIGNS[e_ij]                                    # (4 i, 4 j, 4)
        v_jk_in_i = signs[:, :, None, :] * v_jk[None, :, :, :]       # (i, j, k, 4)
        acc = 2.0 * (v_jk_in_i - v_ij[:, :, None, :]) / (h1 + h2)
        ci, ck = 2.0 / ((h1 + h2) * h1), 2.0 / ((h1 + h2) * h2)
        noise = ((ci * fi.sigma_q[:, None, None]) ** 2 + ((ci + ck) * fj.sigma_q[None, :, None]) ** 2
                 + (ck * fk.sigma_q[None, None, :]) ** 2)[..., None]
        return self._cost(acc, noise, self.a_max, self.w.acceleration)
