"""Standard deviations of a candidate's four joint angles from its point covariance.

The noise-aware limit margins of :mod:`armpose.prior.rerank` are a number of standard
deviations of each joint angle. They come from the (6, 6) covariance of the elbow and
the wrist (armpose.prior.scene_noise.joint_covariance), turned into the model's torso
frame and pushed through the posture IK to first order: ``σ_q² = diag(G C Gᵀ)``, G (4, 6)
the central finite differences of :func:`armpose.solver.posture.joint_angles` (branch 0;
the other branches flip signs or add π, the same |derivative|). Near the singularities —
θ1 with the upper arm along the DH base axis, θ3 with a straight elbow — G grows without
bound and so does the margin: the joint is then undetermined, not beyond its limit.
The correlation of the elbow and the wrist (the wrist is solved from the elbow) is kept,
so the forearm's direction is not charged with the elbow's error twice.
"""

from __future__ import annotations

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.solver.angles import angle_differences
from armpose.solver.posture import joint_angles

STEP_M = 1e-4  # finite-difference step of the points [m]: ≪ the segments, ≫ round-off


def angle_jacobian(spec: ArmModelSpec, elbow_m: np.ndarray, wrist_m: np.ndarray, step_m: float = STEP_M) -> np.ndarray:
    """∂q/∂(elbow, wrist) (..., 4, 6) [rad/m] of branch 0, points (..., 3) in the model's
    (right-arm) torso frame [m], origin at the shoulder."""
    points = np.concatenate([elbow_m, wrist_m], axis=-1)
    cols = []
    for i in range(6):
        h = np.zeros(6)
        h[i] = step_m
        plus = joint_angles(spec, (points + h)[..., :3], (points + h)[..., 3:]).branches[..., 0, :]
        minus = joint_angles(spec, (points - h)[..., :3], (points - h)[..., 3:]).branches[..., 0, :]
        cols.append(angle_differences(plus, minus) / (2 * step_m))
    return np.stack(cols, axis=-1)


def angle_sigmas(spec: ArmModelSpec, elbow_m: np.ndarray, wrist_m: np.ndarray, cov_torso_m2: np.ndarray) -> np.ndarray:
    """Standard deviations (..., 4) [rad] of the joint angles of the posture with the
    points (..., 3) (model torso frame, origin at the shoulder) whose joint covariance
    (..., 6, 6) [m²] is in that frame too."""
    g = angle_jacobian(spec, elbow_m, wrist_m)
    var = np.einsum("...ik,...kl,...il->...i", g, cov_torso_m2, g)
    return np.sqrt(np.maximum(np.nan_to_num(var, nan=0.0), 0.0))


def to_torso(cov_camera_m2: np.ndarray, R_torso_camera: np.ndarray, mirror: np.ndarray) -> np.ndarray:
    """A (..., 6, 6) covariance of two camera-frame points in the model's torso frame:
    each point by ``diag(mirror) · R_torso_camera`` (R (..., 3, 3), broadcast)."""
    m = mirror[:, None] * R_torso_camera                                   # (..., 3, 3)
    zero = np.zeros_like(m)
    block = np.concatenate([np.concatenate([m, zero], axis=-1), np.concatenate([zero, m], axis=-1)], axis=-2)
    return block @ cov_camera_m2 @ np.swapaxes(block, -1, -2)
