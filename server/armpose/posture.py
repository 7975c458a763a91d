"""Joint angles of a posture given as 3D points in the arm's torso frame (the inverse
model on its own, without a camera), vectorised."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.inverse import joint_values
from armpose.model.spec import ArmModelSpec
from armpose.ranking import choose_branches

# Arm's torso frame of the left arm → mirrored right-arm torso frame (SPEC §2).
LEFT_TO_MODEL = np.array([1.0, 1.0, -1.0])


@dataclass
class PostureAngles:
    """Result of :func:`joint_angles`. Shapes (..., 4) and (...,).

    Attributes:
        q: joint angles of the best branch [rad].
        ik_branch: which branch (armpose.inverse).
        limit_distance_rad: per joint, how far outside the limits [rad].
        within_limits: every joint inside its limits (margin ``margin_rad``).
        straight_arm: θ3 unobservable (θ4 below the straight-arm tolerance).
    """

    q: np.ndarray
    ik_branch: np.ndarray
    limit_distance_rad: np.ndarray
    within_limits: np.ndarray
    straight_arm: np.ndarray


def joint_angles(spec: ArmModelSpec, elbow_in_torso_m: np.ndarray, wrist_in_torso_m: np.ndarray,
                 side: str = "right", margin_rad: float = 0.0) -> PostureAngles:
    """Angles of the posture with elbow and wrist (..., 3) in the arm's torso frame
    (origin at the shoulder, x lateral, y up, z = x × y) [m]."""
    elbow = np.asarray(elbow_in_torso_m, dtype=float)
    wrist = np.asarray(wrist_in_torso_m, dtype=float)
    if side == "left":
        elbow, wrist = elbow * LEFT_TO_MODEL, wrist * LEFT_TO_MODEL
    base_from_torso = spec.R_torso_base.T
    u = elbow @ base_from_torso.T
    f = (wrist - elbow) @ base_from_torso.T
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    f = f / np.linalg.norm(f, axis=-1, keepdims=True)
    inv = joint_values(u, f, spec.theta_offset_rad, spec.lower_rad, spec.upper_rad)
    margins = float(margin_rad)
    branch, q, dist, _, _, within = choose_branches(inv, spec.lower_rad, spec.upper_rad, spec.comfort_q_rad,
                                                    margins, 1.0, 1.0)
    return PostureAngles(q=np.stack(q, axis=-1), ik_branch=branch, limit_distance_rad=np.stack(dist, axis=-1), within_limits=within,
                         straight_arm=inv.straight)
