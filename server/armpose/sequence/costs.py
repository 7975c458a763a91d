"""Costs of the sequence decoders: per candidate (unary) and per transition (motion).

Every cost is dimensionless. For a path through the candidates ``s_0, s_1, …``:

- unary: ``w_limit · limit + w_comfort · comfort + w_geometry · geometry`` (the solver's
  cost parts, armpose.ranking);
- velocity, per consecutive pair (i, j): ``w_velocity · Σ_k (ω_k Δq_k / (Δt · v̄_k))²``
  plus ``w_over · Σ_k max(0, |ω_k q̇_k| / v̄_k − 1)²`` beyond the limit;
- acceleration, per triple (i, j, k): the same with ``q̈ = 2 (q̇_jk − q̇_ij) / (Δt_ij + Δt_jk)``
  against ā (second order).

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
from armpose.sequence.joint_space import BRANCH_SIGNS, aligned_difference, observability
from armpose.solution import BatchSolution


@dataclass(frozen=True)
class DecoderWeights:
    """Weights of the decoder's cost terms (dimensionless).

    The defaults were tuned on seeds 1000–1039 of ``benchmarks/disambiguation.py``
    (``--seed 1000 --sequences 40``), never on the reported seeds 0–99.
    """

    limit: float = 10.0
    comfort: float = 1.0
    geometry: float = 0.0
    velocity: float = 20.0
    acceleration: float = 20.0
    over_limit: float = 100.0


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
    """

    index: int
    t_s: float
    valid: np.ndarray
    q: np.ndarray
    unary: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    flags: np.ndarray


def frames_with_candidates(solution: BatchSolution, timestamps_s: np.ndarray, weights: DecoderWeights,
                           first_index: int = 0) -> list[FrameCandidates]:
    """The frames that have at least one valid slot, with their unary costs."""
    unary = (weights.limit * solution.cost[..., 0] + weights.comfort * solution.cost[..., 1]
             + weights.geometry * solution.cost[..., 2])
    unary = np.where(solution.valid, unary, np.inf)
    out = []
    for i in np.flatnonzero(solution.valid.any(axis=1)):
        out.append(FrameCandidates(
            index=first_index + int(i), t_s=float(timestamps_s[i]), valid=solution.valid[i].copy(),
            q=solution.joint_angles_rad[i].copy(), unary=unary[i].copy(),
            elbow=solution.elbow_in_camera_m[i].copy(), wrist=solution.wrist_in_camera_m[i].copy(),
            flags=solution.flags[i].copy()))
    return out


class MotionCost:
    """Velocity and acceleration costs between candidates of successive frames."""

    def __init__(self, spec: ArmModelSpec, weights: DecoderWeights):
        self.offset = spec.theta_offset_rad
        self.v_max = spec.velocity_limit_rad_s
        self.a_max = spec.acceleration_limit_rad_s2
        self.w = weights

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
        ratio = np.abs(vel) / self.v_max
        cost = (self.w.velocity * (ratio**2).sum(-1)
                + self.w.over_limit * (np.maximum(ratio - 1.0, 0.0) ** 2).sum(-1))
        return cost, vel, branch

    def acceleration(self, prev: tuple, cur: tuple, dt_prev: float, dt_cur: float) -> np.ndarray:
        """Cost (4, 4, 4) [slot i, slot j, slot k] of the acceleration at the middle frame.

        ``prev``/``cur`` are :meth:`step` results for (i, j) and (j, k).
        """
        _, v_ij, e_ij = prev
        _, v_jk, _ = cur
        signs = BRANCH_SIGNS[e_ij]                                    # (4 i, 4 j, 4)
        v_jk_in_i = signs[:, :, None, :] * v_jk[None, :, :, :]       # (i, j, k, 4)
        acc = 2.0 * (v_jk_in_i - v_ij[:, :, None, :]) / max(dt_prev + dt_cur, 1e-6)
        ratio = np.abs(acc) / self.a_max
        return (self.w.acceleration * (ratio**2).sum(-1)
                + self.w.over_limit * (np.maximum(ratio - 1.0, 0.0) ** 2).sum(-1))
