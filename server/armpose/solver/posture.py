"""Joint angles of a posture given as 3D points in the arm's torso frame (the inverse
model on its own, without a camera), vectorised through the kernel's own stages."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.solver.arrays import posture_joints
from armpose.solver.frames import to_model_torso
from armpose.solver.kernel import f64, model_array


@dataclass
class PostureAngles:
    """Result of :func:`joint_angles`. Shapes (..., 4) and (...,).

    Attributes:
        q: joint angles of the best branch [rad].
        ik_branch: which branch (armpose.solver.joints).
        limit_distance_rad: per joint, how far outside the limits [rad].
        within_limits: every joint inside its limits (margin ``margin_rad``).
        straight_arm: θ3 unobservable (θ4 below the straight-arm tolerance).
        branches: (..., 4, 4) the joint vectors of all four branches [rad].
    """

    q: np.ndarray
    ik_branch: np.ndarray
    limit_distance_rad: np.ndarray
    within_limits: np.ndarray
    straight_arm: np.ndarray
    branches: np.ndarray


def joint_angles(spec: ArmModelSpec, elbow_in_torso_m: np.ndarray, wrist_in_torso_m: np.ndarray,
                 side: str = "right", margin_rad: float = 0.0, straight_tol_rad: float = 1e-3) -> PostureAngles:
    """Angles of the posture with elbow and wrist (..., 3) in the arm's torso frame
    (origin at the shoulder, x lateral, y up, z = x × y) [m]; the branch is chosen as the
    solver's ranking does (limits within ``margin_rad`` [rad], then comfort)."""
    elbow = to_model_torso(np.asarray(elbow_in_torso_m, dtype=float), side)
    wrist = to_model_torso(np.asarray(wrist_in_torso_m, dtype=float), side)
    shape = np.broadcast_shapes(elbow.shape, wrist.shape)[:-1]
    e, w = (f64(np.broadcast_to(a, shape + (3,)).reshape(-1, 3)) for a in (elbow, wrist))
    n = e.shape[0]
    q, dist, branches = np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4, 4))
    branch, within, straight = np.empty(n, np.int8), np.empty(n, bool), np.empty(n, bool)
    posture_joints(e, w, f64(spec.R_torso_base.T[None]), model_array(spec), float(margin_rad),
                   float(straight_tol_rad), q, branch, dist, within, straight, branches)
    return PostureAngles(q=q.reshape(shape + (4,)), ik_branch=branch.reshape(shape),
                         limit_distance_rad=dist.reshape(shape + (4,)), within_limits=within.reshape(shape),
                         straight_arm=straight.reshape(shape), branches=branches.reshape(shape + (4, 4)))
