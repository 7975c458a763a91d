"""Compiled array entry points beside the solve: the inverse model on given points
(:mod:`armpose.solver.posture`, :mod:`armpose.motion`) and the root derivatives of every
slot (:mod:`armpose.solver.uncertainty`). They run the kernel's own stages, so there is
one implementation of each step.
"""

from __future__ import annotations

import numpy as np

from armpose.jit import jit
from armpose.solver import joints, ranking
from armpose.solver.joints import PICK_BITS
from armpose.solver.ray_sphere import intersect, root_gradients


@jit()
def posture_joints(elbow: np.ndarray, wrist: np.ndarray, R_base_torso: np.ndarray, model: np.ndarray,
                   margin_rad: float, straight_tol_rad: float, q_best: np.ndarray, branch: np.ndarray,
                   limit_distance_rad: np.ndarray, within: np.ndarray, straight: np.ndarray,
                   q_branches: np.ndarray) -> None:
    """Joint angles of postures given by their elbow and wrist (N, 3) in the (right-arm
    model's) torso frame, origin at the shoulder [m].

    Writes per posture: the branch the ranking keeps (``q_best`` (N, 4) [rad], ``branch``
    (N,), ``limit_distance_rad`` (N, 4), ``within`` the margin ``margin_rad`` on every
    joint), ``straight`` (θ4 below ``straight_tol_rad``) and all four branches
    ``q_branches`` (N, 4, 4) [rad]. θ1 and θ3 are chosen at mid-range where undefined.
    """
    theta1_singular = 0.5 * (model[1, 0] + model[2, 0]) + model[0, 0]
    theta3_undefined = 0.5 * (model[1, 2] + model[2, 2]) + model[0, 2]
    margins = (margin_rad, margin_rad, margin_rad, margin_rad)
    for i in range(elbow.shape[0]):
        ex, ey, ez = elbow[i, 0], elbow[i, 1], elbow[i, 2]
        ux, uy, uz = joints.unit(joints.rotate(R_base_torso, 0, ex, ey, ez))
        fx, fy, fz = joints.unit(joints.rotate(R_base_torso, 0, wrist[i, 0] - ex, wrist[i, 1] - ey,
                                                wrist[i, 2] - ez))
        theta1, theta2, c1, s1, s2, _ = joints.shoulder_joints(ux, uy, uz, theta1_singular)
        theta3, theta4, _ = joints.elbow_joints(fx, fy, fz, c1, s1, s2, uz, theta3_undefined)
        pairs = joints.shoulder_pairs(theta1, theta2, model) + joints.elbow_pairs(theta3, theta4, model)
        best, q, _, _, inside = ranking.choose_branch(pairs, margins, model, 1.0, 1.0)
        for j in range(4):
            q_best[i, j] = q[j]
            limit_distance_rad[i, j] = q[4 + j]
        branch[i] = best
        within[i] = inside
        straight[i] = theta4 < straight_tol_rad
        for b in range(4):
            picked = ranking.branch(PICK_BITS[b], pairs)
            for j in range(4):
                q_branches[i, b, j] = picked[j]


@jit()
def slot_jacobians(ray_e: np.ndarray, dray_e: np.ndarray, ray_w: np.ndarray, dray_w: np.ndarray,
                   shoulder: np.ndarray, upper_arm: np.ndarray, forearm: np.ndarray, double_tol_m: float,
                   jac_e: np.ndarray, jac_w: np.ndarray, double: np.ndarray) -> None:
    """Jacobians of every slot's elbow and wrist (camera frame) w.r.t. the pixels
    (elbow u, v, wrist u, v), by the chain rule through the roots (SPEC §10).

    Args:
        ray_e, ray_w: (N, 3) rays; dray_e, dray_w: (N, 3, 2) their derivatives ∂d/∂(u, v).
        shoulder: (N, 3) [m]; upper_arm, forearm: (N,) [m]; double_tol_m: as the solve's.
        jac_e, jac_w: (N, 4, 3, 4) out [m/px]; the elbow's wrist columns are zero.
        double: (N, 4) out: the slot has a double root (its derivative is infinite).
    """
    for i in range(ray_e.shape[0]):
        dex, dey, dez = ray_e[i, 0], ray_e[i, 1], ray_e[i, 2]
        dwx, dwy, dwz = ray_w[i, 0], ray_w[i, 1], ray_w[i, 2]
        sx, sy, sz = shoulder[i, 0], shoulder[i, 1], shoulder[i, 2]
        e_roots = intersect(dex, dey, dez, sx, sy, sz, upper_arm[i], double_tol_m)
        for e in range(2):
            lam_e = e_roots[0] if e == 0 else e_roots[1]
            ex, ey, ez = lam_e * dex, lam_e * dey, lam_e * dez
            ge = root_gradients(dex, dey, dez, sx, sy, sz, upper_arm[i], double_tol_m, e)
            w_roots = intersect(dwx, dwy, dwz, ex, ey, ez, forearm[i], double_tol_m)
            for w in range(2):
                k = 2 * e + w
                lam_w = w_roots[0] if w == 0 else w_roots[1]
                gw = root_gradients(dwx, dwy, dwz, ex, ey, ez, forearm[i], double_tol_m, w)
                double[i, k] = e_roots[4] or w_roots[4]
                for p in range(2):  # elbow pixel: δE = δλ_e d_e + λ_e δd_e, and the wrist through δC = δE
                    vx, vy, vz = dray_e[i, 0, p], dray_e[i, 1, p], dray_e[i, 2, p]
                    dlam = ge[0] * vx + ge[1] * vy + ge[2] * vz
                    dx, dy, dz = dlam * dex + lam_e * vx, dlam * dey + lam_e * vy, dlam * dez + lam_e * vz
                    jac_e[i, k, 0, p], jac_e[i, k, 1, p], jac_e[i, k, 2, p] = dx, dy, dz
                    jac_e[i, k, 0, 2 + p] = jac_e[i, k, 1, 2 + p] = jac_e[i, k, 2, 2 + p] = 0.0
                    dlam_w = gw[3] * dx + gw[4] * dy + gw[5] * dz
                    jac_w[i, k, 0, p], jac_w[i, k, 1, p], jac_w[i, k, 2, p] = dlam_w * dwx, dlam_w * dwy, dlam_w * dwz
                for p in range(2):  # wrist pixel: through its ray
                    vx, vy, vz = dray_w[i, 0, p], dray_w[i, 1, p], dray_w[i, 2, p]
                    dlam_w = gw[0] * vx + gw[1] * vy + gw[2] * vz
                    jac_w[i, k, 0, 2 + p] = dlam_w * dwx + lam_w * vx
                    jac_w[i, k, 1, 2 + p] = dlam_w * dwy + lam_w * vy
                    jac_w[i, k, 2, 2 + p] = dlam_w * dwz + lam_w * vz


@jit()
def covariances(jac: np.ndarray, scale: float, out: np.ndarray) -> None:
    """``out[i, k] = scale · J Jᵀ`` for Jacobians ``jac`` (N, K, 3, P) → (N, K, 3, 3)
    (numpy's batched matmul is slow on 3 × 4 matrices)."""
    for i in range(jac.shape[0]):
        for k in range(jac.shape[1]):
            for a in range(3):
                for b in range(a, 3):
                    acc = 0.0
                    for p in range(jac.shape[3]):
                        acc += jac[i, k, a, p] * jac[i, k, b, p]
                    out[i, k, a, b] = out[i, k, b, a] = scale * acc
