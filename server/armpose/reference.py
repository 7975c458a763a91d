"""The per-frame reference path: one frame at a time, through Pinocchio.

It recomputes what :mod:`armpose.batch` computes in closed form, independently where
it matters: the roots come from the paper's quadratic (eq. 6) in scalar arithmetic, the
frame in which θ3 and θ4 are read is Pinocchio's placement of joint 3 (not the closed
form), every branch is checked by Pinocchio's forward kinematics, limits come from the
Pinocchio model's position limits, and the reported 3D points are Pinocchio's FK of the
chosen angles mapped back to the camera. Only the cost formulas are shared
(:mod:`armpose.ranking`). Tests hold the two paths to 1e-9. It is slow (≈ 10⁴ frames/s)
and exists to check the fast path, and to serve single frames where speed is moot.
"""

from __future__ import annotations

import math

import numpy as np

from armpose.batch import camera_to_arm_rotations
from armpose.flags import CandidateFlag as F
from armpose.flags import FrameStatus
from armpose.inputs import BatchInput, SolveOptions
from armpose.inverse import InverseResult
from armpose.model.kinematics import ArmModel, wrap_into_limits
from armpose.ranking import angular_margins, choose_branches, geometry_cost
from armpose.solution import ROOTS, Candidate, FrameSolution


def _roots(d: np.ndarray, centre: np.ndarray, radius: float, tol: float):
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
    miss_tol = max(options.miss_tolerance_sigmas * options.pixel_sigma_px * metres_per_px, options.double_root_tol_m)
    torso_from_cam, base_from_cam = (r[index] for r in camera_to_arm_rotations(inp, spec))
    cam_from_torso = torso_from_cam.T
    base_joint3 = arm.model.getJointId(spec.joints[2].name)

    candidates = []
    elbow_roots, elbow_inc = _roots(d_elbow, shoulder, l1, options.double_root_tol_m)
    for e_index, (lam_e, e_double, e_missed, e_miss) in enumerate(elbow_roots):
        if lam_e <= 0:
            continue
        elbow = lam_e * d_elbow
        wrist_roots, wrist_inc = _roots(d_wrist, elbow, l2, options.double_root_tol_m)
        for w_index, (lam_w, w_double, w_missed, w_miss) in enumerate(wrist_roots):
            beyond = w_missed and w_miss > miss_tol  # SPEC §4.3: dropped unless kept
            if lam_w <= 0 or (beyond and not options.keep_wrist_misses):
                continue
            wrist = lam_w * d_wrist
            u = base_from_cam @ (elbow - shoulder)
            u /= np.linalg.norm(u)
            f = base_from_cam @ (wrist - elbow)
            f /= max(np.linalg.norm(f), 1e-300)
            values, straight, singular, flexion, sin_polar, sin_flexion = _joint_values_pinocchio(
                arm, base_joint3, u, f, options)
            one = lambda x: np.array([x], dtype=float)  # noqa: E731
            inv = InverseResult(values=tuple(values[j][:, None] for j in range(4)), sin_polar=one(sin_polar), sin_flexion=one(sin_flexion),
                                elbow_flexion_rad=one(flexion), straight=np.array([straight]),
                                shoulder_singular=np.array([singular]))
            s1 = options.pixel_sigma_px * metres_per_px / l1
            s2 = options.pixel_sigma_px * metres_per_px / l2
            margins = angular_margins(s1, s2, inv, options.limit_margin_sigmas)
            branch, q, dist, limit, comfort, within = choose_branches(
                inv, arm.lower, arm.upper, spec.comfort_q_rad, margins, options.weight_limit, options.weight_comfort)
            q = np.array([qj[0] for qj in q])
            dist = np.array([dj[0] for dj in dist])
            # Pinocchio FK of the chosen angles. A Δ<0 fallback point lies on the ray, short
            # of the sphere (paper §2.5): FK with the segment's actual length reproduces it.
            fk_arm = arm if not (e_missed or w_missed) else kinematics.arm(
                float(np.linalg.norm(elbow - shoulder)), float(np.linalg.norm(wrist - elbow)))
            elbow_torso, wrist_torso = fk_arm.elbow_wrist_in_torso(q)
            if inp.side == "left":  # the model is the right arm: undo the sagittal mirror
                elbow_torso, wrist_torso = elbow_torso * [1, 1, -1], wrist_torso * [1, 1, -1]
            geometry = float(geometry_cost(e_miss, w_miss, elbow_inc, wrist_inc, miss_tol))
            gross = e_miss > miss_tol or w_miss > miss_tol
            flags = (F.ELBOW_DOUBLE_ROOT * e_double | F.WRIST_DOUBLE_ROOT * w_double | F.ELBOW_RAY_MISSED * e_missed
                     | F.WRIST_RAY_MISSED * w_missed | F.STRAIGHT_ARM * straight | F.SHOULDER_SINGULAR * singular
                     | F.OUTSIDE_LIMITS * (not within[0]) | F.GROSS_MISS * gross
                     | F.LOW_INCIDENCE * (min(elbow_inc, wrist_inc) < 0.1) | F.WRIST_MISS_KEPT * beyond)
            total = options.weight_limit * limit[0] + options.weight_comfort * comfort[0] + options.weight_geometry * geometry
            slot = 2 * e_index + w_index
            candidates.append(Candidate(
                slot=slot, elbow_root=ROOTS[e_index], wrist_root=ROOTS[w_index],
                elbow_in_camera_m=cam_from_torso @ elbow_torso + shoulder,
                wrist_in_camera_m=cam_from_torso @ wrist_torso + shoulder,
                elbow_in_torso_m=elbow_torso, wrist_in_torso_m=wrist_torso,
                joint_angles_rad=q, ik_branch=int(branch[0]), limit_distance_rad=dist, flags=int(flags),
                elbow_miss_m=e_miss, wrist_miss_m=w_miss, elbow_incidence=elbow_inc, wrist_incidence=wrist_inc,
                cost={"limit": float(limit[0]), "comfort": float(comfort[0]), "geometry": geometry, "motion": 0.0,
                      "total": float(total)},
                plausible=bool(within[0] and not gross)))
    candidates.sort(key=lambda c: c.cost["total"])
    status = FrameStatus.OK if candidates else FrameStatus.NO_CANDIDATE
    return FrameSolution(index, status, candidates)


def _joint_values_pinocchio(arm, joint3: int, u: np.ndarray, f: np.ndarray, options: SolveOptions):
    """Both values of each joint, reading θ3, θ4 in Pinocchio's frame of joint 3 at θ3 = 0."""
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
    values = wrap_into_limits(np.stack([first, flipped], axis=-1).T, lower).T  # (4, 2)
    for pick in ((0, 0, 0, 0), (0, 0, 1, 1), (1, 1, 1, 0), (1, 1, 0, 1)):  # every branch reaches the same points
        q = values[np.arange(4), pick]
        e, w = arm.elbow_wrist_in_torso(q)
        e0, w0 = arm.elbow_wrist_in_torso(values[:, 0])
        assert np.allclose(e, e0, atol=1e-9) and np.allclose(w, w0, atol=1e-9), "IK branches disagree"
    return values, theta4 < options.straight_arm_tol_rad, singular, theta4, s2, sin4
