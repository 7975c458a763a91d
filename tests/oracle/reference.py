"""The independent oracle: one frame at a time, in plain Python and through Pinocchio.

It recomputes what :mod:`armpose.solver` computes in closed form, sharing none of its
code: the roots come from the paper's quadratic (eq. 6) in scalar arithmetic, the frame in
which θ3 and θ4 are read is Pinocchio's placement of joint 3 (not the closed form), every
branch is checked by Pinocchio's forward kinematics, angles are wrapped with ``math.fmod``,
limits come from the Pinocchio model's position limits, the costs are written out again
from SPEC §7, and the reported 3D points are Pinocchio's FK of the chosen angles mapped
back to the camera. Tests hold the solver to it at 1e-9. It is slow (≈ 10⁴ frames/s).
"""

from __future__ import annotations

import math

import numpy as np

from armpose.model.kinematics import ArmModel
from armpose.solver.flags import CandidateFlag as F
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.solution import ROOTS, Candidate, FrameSolution

BRANCH_PICKS = ((0, 0, 0, 0), (0, 0, 1, 1), (1, 1, 1, 0), (1, 1, 0, 1))  # SPEC §6: flipped joints per branch


def roots(d: np.ndarray, centre: np.ndarray, radius: float, tol: float):
    """Roots of a λ² + b λ + c = 0 (paper eq. 6) → (list of (λ, double, missed, miss_m), incidence)."""
    a = float(d @ d)
    b = -2.0 * float(d @ centre)
    c = float(centre @ centre) - radius * radius
    disc = b * b - 4.0 * a * c
    half_chord2 = disc / (4.0 * a)            # = r² − (distance of the centre from the ray)²
    p = math.sqrt(max(float(centre @ centre) - (b * b) / (4.0 * a), 0.0))
    if half_chord2 < 0 and p - radius > tol:
        return [(-b / (2 * a), False, True, p - radius)], 0.0
    if half_chord2 < tol * tol:
        return [(-b / (2 * a), True, False, 0.0)], 0.0
    s = math.sqrt(disc)
    return [((-b - s) / (2 * a), False, False, 0.0), ((-b + s) / (2 * a), False, False, 0.0)], \
        math.sqrt(half_chord2) / radius


def wrap(x: float, lower: float) -> float:
    """x modulo 2π in [lower, lower + 2π)."""
    y = math.fmod(x - lower, 2 * math.pi)
    return (y + 2 * math.pi if y < 0 else y) + lower


def limit_distance(q: float, lower: float, upper: float) -> float:
    """How far the wrapped q lies outside [lower, upper], the shorter way round."""
    return 0.0 if q <= upper else min(q - upper, lower + 2 * math.pi - q)


def comfort(q: np.ndarray, spec, lower: np.ndarray, upper: np.ndarray) -> float:
    """SPEC §7: RMS over joints of the wrapped distance to the comfort posture / range."""
    terms = []
    for j in range(4):
        d = math.remainder(q[j] - spec.comfort_q_rad[j], 2 * math.pi)
        terms.append((d / (upper[j] - lower[j])) ** 2)
    return math.sqrt(sum(terms) / 4)


def arm_rotations(inp: BatchInput, index: int, spec) -> tuple[np.ndarray, np.ndarray]:
    """(R_torso_camera, R_base_camera) written out from SPEC §2."""
    R_body_camera = inp.R_camera_body[index].T
    if inp.side == "left":  # the left torso is the body turned by π about y; mirrored onto the right model
        R_torso_camera = np.diag([-1.0, 1.0, -1.0]) @ R_body_camera
        return R_torso_camera, spec.R_torso_base.T @ (np.diag([1.0, 1.0, -1.0]) @ R_torso_camera)
    return R_body_camera, spec.R_torso_base.T @ R_body_camera


def solve_frame(kinematics: ArmModel, inp: BatchInput, index: int, options: SolveOptions = SolveOptions()
                ) -> FrameSolution:
    """Candidates of frame ``index`` of ``inp``, best first, computed through Pinocchio."""
    spec = kinematics.spec
    errors = [e for e in inp.validate() if e.frame == index]
    if errors:
        return FrameSolution(index, FrameStatus.INVALID_INPUT, [], errors[0])
    if min(inp.elbow_confidence[index], inp.wrist_confidence[index]) < options.min_confidence:
        return FrameSolution(index, FrameStatus.LOW_CONFIDENCE, [])
    shoulder = inp.shoulder_in_camera_m[index]
    l1, l2 = float(inp.upper_arm_m[index]), float(inp.forearm_m[index])
    arm = kinematics.arm(l1, l2)
    cam = inp.camera
    d_elbow = cam.pixels_to_rays(inp.elbow_px[index])
    d_wrist = cam.pixels_to_rays(inp.wrist_px[index])
    metres_per_px = shoulder[2] / (0.5 * (cam.fx_px + cam.fy_px))
    sigma_m = options.pixel_sigma_px * metres_per_px
    miss_tol = max(options.miss_tolerance_sigmas * sigma_m, options.double_root_tol_m)
    R_torso_camera, R_base_camera = arm_rotations(inp, index, spec)
    base_joint3 = arm.model.getJointId(spec.joints[2].name)

    candidates = []
    elbow_roots, elbow_inc = roots(d_elbow, shoulder, l1, options.double_root_tol_m)
    for e_index, (lam_e, e_double, e_missed, e_miss) in enumerate(elbow_roots):
        if lam_e <= 0:
            continue
        elbow = lam_e * d_elbow
        wrist_roots, wrist_inc = roots(d_wrist, elbow, l2, options.double_root_tol_m)
        for w_index, (lam_w, w_double, w_missed, w_miss) in enumerate(wrist_roots):
            beyond = w_missed and w_miss > miss_tol  # SPEC §4.3: dropped unless kept
            if lam_w <= 0 or (beyond and not options.keep_wrist_misses):
                continue
            wrist = lam_w * d_wrist
            u = R_base_camera @ (elbow - shoulder)
            u /= np.linalg.norm(u)
            f = R_base_camera @ (wrist - elbow)
            f /= max(np.linalg.norm(f), 1e-300)
            values, straight, singular, sin_polar, sin_flexion = joint_values_pinocchio(arm, base_joint3, u, f, options)
            # Soft margins (SPEC §7): angular noise of each segment, θ1 / θ3 poorly determined near singularity.
            m1 = options.limit_margin_sigmas * sigma_m / l1
            m2 = options.limit_margin_sigmas * sigma_m / l2
            margins = (m1 / max(sin_polar, 0.05), m1, (m1 + m2) / max(sin_flexion, 0.05), m1 + m2)
            best = None
            for branch, pick in enumerate(BRANCH_PICKS):
                q = values[np.arange(4), pick]
                dist = np.array([limit_distance(q[j], arm.lower[j], arm.upper[j]) for j in range(4)])
                within = all(dist[j] <= margins[j] for j in range(4))
                limit, comf = float(dist.sum()), comfort(q, spec, arm.lower, arm.upper)
                key = options.weight_limit * limit + options.weight_comfort * comf + (0.0 if within else 1e6)
                if best is None or key < best[0]:
                    best = (key, branch, q, dist, limit, comf, within)
            _, branch, q, dist, limit, comf, within = best
            # Pinocchio FK of the chosen angles. A Δ<0 fallback point lies on the ray, short
            # of the sphere (paper §2.5): FK with the segment's actual length reproduces it.
            fk_arm = arm if not (e_missed or w_missed) else kinematics.arm(
                float(np.linalg.norm(elbow - shoulder)), float(np.linalg.norm(wrist - elbow)))
            elbow_torso, wrist_torso = fk_arm.elbow_wrist_in_torso(q)
            if inp.side == "left":  # the model is the right arm: undo the sagittal mirror
                elbow_torso, wrist_torso = elbow_torso * [1, 1, -1], wrist_torso * [1, 1, -1]
            geometry = (e_miss + w_miss) / miss_tol + 0.05 * ((1 - elbow_inc) + (1 - wrist_inc))
            gross = e_miss > miss_tol or w_miss > miss_tol
            flags = (F.ELBOW_DOUBLE_ROOT * e_double | F.WRIST_DOUBLE_ROOT * w_double | F.ELBOW_RAY_MISSED * e_missed
                     | F.WRIST_RAY_MISSED * w_missed | F.STRAIGHT_ARM * straight | F.SHOULDER_SINGULAR * singular
                     | F.OUTSIDE_LIMITS * (not within) | F.GROSS_MISS * gross
                     | F.LOW_INCIDENCE * (min(elbow_inc, wrist_inc) < 0.1) | F.WRIST_MISS_KEPT * beyond)
            total = options.weight_limit * limit + options.weight_comfort * comf + options.weight_geometry * geometry
            R_camera_torso = R_torso_camera.T
            candidates.append(Candidate(
                slot=2 * e_index + w_index, elbow_root=ROOTS[e_index], wrist_root=ROOTS[w_index],
                elbow_in_camera_m=R_camera_torso @ elbow_torso + shoulder,
                wrist_in_camera_m=R_camera_torso @ wrist_torso + shoulder,
                elbow_in_torso_m=elbow_torso, wrist_in_torso_m=wrist_torso,
                joint_angles_rad=q, ik_branch=branch, limit_distance_rad=dist, flags=int(flags),
                elbow_miss_m=e_miss, wrist_miss_m=w_miss, elbow_incidence=elbow_inc, wrist_incidence=wrist_inc,
                cost={"limit": limit, "comfort": comf, "geometry": geometry, "motion": 0.0, "total": total},
                plausible=bool(within and not gross)))
    candidates.sort(key=lambda c: c.cost["total"])
    status = FrameStatus.OK if candidates else FrameStatus.NO_CANDIDATE
    return FrameSolution(index, status, candidates)


def joint_values_pinocchio(arm, joint3: int, u: np.ndarray, f: np.ndarray, options: SolveOptions):
    """Both values of each joint (4, 2) [rad], reading θ3, θ4 in Pinocchio's frame of joint 3
    at θ3 = 0; every branch is checked to reach the same points by Pinocchio's FK.

    Returns (values, straight, shoulder singular, sin θ2, sin θ4)."""
    spec = arm.spec
    offset, lower, upper = spec.theta_offset_rad, arm.lower, arm.upper
    s2 = math.hypot(u[0], u[1])
    singular = s2 < 1e-12
    theta1 = 0.5 * (lower[0] + upper[0]) + offset[0] if singular else math.atan2(-u[1], -u[0])
    theta2 = math.atan2(s2, u[2])
    probe = np.array([theta1 - offset[0], theta2 - offset[1], -offset[2], 0.0])
    arm.forward(probe)
    base_R_joint3 = (arm.data.oMf[arm.base_id].inverse() * arm.data.oMi[joint3]).rotation
    f3 = base_R_joint3.T @ f
    sin4 = math.hypot(f3[0], f3[1])
    theta4 = math.atan2(sin4, f3[2])
    theta3 = 0.5 * (lower[2] + upper[2]) + offset[2] if theta4 < 1e-9 else math.atan2(-f3[1], -f3[0])
    first = np.array([theta1, theta2, theta3, theta4]) - offset
    flipped = np.array([theta1 + math.pi, -theta2, theta3 + math.pi, -theta4]) - offset
    values = np.array([[wrap(first[j], lower[j]), wrap(flipped[j], lower[j])] for j in range(4)])
    e0, w0 = arm.elbow_wrist_in_torso(values[:, 0])
    for pick in BRANCH_PICKS:
        e, w = arm.elbow_wrist_in_torso(values[np.arange(4), pick])
        assert np.allclose(e, e0, atol=1e-9) and np.allclose(w, w0, atol=1e-9), "IK branches disagree"
    return values, theta4 < options.straight_arm_tol_rad, singular, s2, sin4
