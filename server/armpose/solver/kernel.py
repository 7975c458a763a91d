"""The compiled solve of N frames after the rays (SPEC §4–§7), and the array entry points
that posture, motion and uncertainty share with it.

Why compiled: the numpy pipeline it replaced was bounded by numpy's per-call overhead
and its temporaries (≈ 0.5 M frames/s on 1 thread); scalar loops per frame without
temporaries, releasing the GIL for :func:`armpose.solver.batch.solve_batch`'s threads,
run ≈ 1 M frames/s per thread (``benchmarks/solver.py``). First call: seconds to compile,
≈ 0.15 s to load from numba's cache (``__pycache__``, see :mod:`armpose.jit`).

Per frame (:func:`solve_frames`): elbow roots on the sphere (shoulder, l1)
(:func:`~armpose.solver.ray_sphere.intersect`) → per elbow root the shoulder joints
(:func:`~armpose.solver.joints.shoulder_joints`) and the wrist roots on the sphere
(elbow, l2) → per slot (elbow root × wrist root) the elbow joints
(:func:`~armpose.solver.joints.elbow_joints`), the branch choice
(:func:`~armpose.solver.ranking.choose_branch`), geometry cost and flags
(:func:`candidate_flags`) → slots ordered by total cost.

Arrays: ``model`` (4, 4) = rows θ offset, lower, upper limit, comfort posture [rad]
(:func:`model_array`); ``params`` = the scalars of :data:`PARAMS`.
"""

from __future__ import annotations

import operator

import numpy as np

from armpose.jit import jit, stage
from armpose.solver import joints, ranking
from armpose.solver.flags import CandidateFlag, FrameStatus
from armpose.solver.frames import arm_rotations
from armpose.solver.numeric import before, maximum
from armpose.solver.ray_sphere import intersect

# Kernel scalars, in this order in ``params`` (see params_array).
PARAMS = ("metres_per_px_per_depth", "pixel_sigma_px", "limit_margin_sigmas", "miss_tolerance_sigmas",
          "keep_wrist_misses", "double_root_tol_m", "straight_arm_tol_rad", "weight_limit", "weight_comfort",
          "weight_geometry")
LOW_INCIDENCE = 0.1  # incidence below which LOW_INCIDENCE is set
# Flag bits and statuses as plain ints (numba compiles ints, not enum members).
_ELBOW_DOUBLE_ROOT, _WRIST_DOUBLE_ROOT = int(CandidateFlag.ELBOW_DOUBLE_ROOT), int(CandidateFlag.WRIST_DOUBLE_ROOT)
_ELBOW_RAY_MISSED, _WRIST_RAY_MISSED = int(CandidateFlag.ELBOW_RAY_MISSED), int(CandidateFlag.WRIST_RAY_MISSED)
_STRAIGHT_ARM, _SHOULDER_SINGULAR = int(CandidateFlag.STRAIGHT_ARM), int(CandidateFlag.SHOULDER_SINGULAR)
_OUTSIDE_LIMITS, _GROSS_MISS = int(CandidateFlag.OUTSIDE_LIMITS), int(CandidateFlag.GROSS_MISS)
_LOW_INCIDENCE, _WRIST_MISS_KEPT = int(CandidateFlag.LOW_INCIDENCE), int(CandidateFlag.WRIST_MISS_KEPT)
_OK, _NO_CANDIDATE = int(FrameStatus.OK), int(FrameStatus.NO_CANDIDATE)


def f64(a) -> np.ndarray:
    """``a`` as a C-contiguous, writable float64 array (copied only if needed), so that the
    kernel is compiled for one signature (numba types read-only arrays apart)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()


def kernel_rotations(R_camera_body: np.ndarray, side: str, spec) -> tuple[np.ndarray, np.ndarray]:
    """``(R_torso_camera, R_base_camera)`` of (N, 3, 3) body rotations as :func:`solve_frames`
    reads them: (1, 3, 3) when every frame shares one rotation (usually), else (N, 3, 3)."""
    rot = R_camera_body
    if rot.shape[0] > 1 and bool(np.all(rot == rot[:1])):
        rot = rot[:1]
    return tuple(f64(r) for r in arm_rotations(rot, side, spec.R_torso_base))


_MODEL_ARRAYS: dict[int, tuple] = {}  # id(spec) -> (spec, array): a single-frame call should not rebuild it
_OPTION_VALUES = operator.attrgetter(*PARAMS[1:])


def model_array(spec) -> np.ndarray:
    """(4, 4) θ offsets, lower and upper limits, comfort posture of an
    :class:`~armpose.model.spec.ArmModelSpec` [rad], one row each (read-only, cached)."""
    cached = _MODEL_ARRAYS.get(id(spec))
    if cached is None or cached[0] is not spec:
        array = np.ascontiguousarray(np.stack([spec.theta_offset_rad, spec.lower_rad, spec.upper_rad,
                                               spec.comfort_q_rad]), dtype=np.float64)
        if len(_MODEL_ARRAYS) > 16:
            _MODEL_ARRAYS.clear()
        cached = _MODEL_ARRAYS[id(spec)] = (spec, array)
    return cached[1]


def params_array(camera, options) -> np.ndarray:
    """:data:`PARAMS` of a camera and :class:`~armpose.solver.inputs.SolveOptions`."""
    return np.array((2.0 / float(camera.fx_px + camera.fy_px),) + _OPTION_VALUES(options), dtype=np.float64)


@stage
def miss_tolerance(shoulder_depth_m: float, params) -> tuple:
    """(σ at the shoulder's depth [m], the miss tolerance [m]) from ``params``."""
    sigma_m = params[1] * (shoulder_depth_m * params[0])
    return sigma_m, maximum(params[3] * sigma_m, params[5])


@stage
def candidate_flags(e_double: bool, w_double: bool, e_missed: bool, w_missed: bool, straight: bool,
                    singular: bool, within: bool, gross: bool, low_incidence: bool, kept: bool) -> int:
    """The :class:`~armpose.solver.flags.CandidateFlag` bits of a valid slot."""
    bits = 0
    bits |= _ELBOW_DOUBLE_ROOT if e_double else 0
    bits |= _WRIST_DOUBLE_ROOT if w_double else 0
    bits |= _ELBOW_RAY_MISSED if e_missed else 0
    bits |= _WRIST_RAY_MISSED if w_missed else 0
    bits |= _STRAIGHT_ARM if straight else 0
    bits |= _SHOULDER_SINGULAR if singular else 0
    bits |= 0 if within else _OUTSIDE_LIMITS
    bits |= _GROSS_MISS if gross else 0
    bits |= _LOW_INCIDENCE if low_incidence else 0
    bits |= _WRIST_MISS_KEPT if kept else 0
    return bits


@stage
def write3(out, row: int, k: int, x: float, y: float, z: float, keep: float) -> None:
    """``out[row, k] = (x, y, z) · keep`` (invalid slots hold zeros)."""
    out[row, k, 0] = x * keep
    out[row, k, 1] = y * keep
    out[row, k, 2] = z * keep


@stage
def write4(out, row: int, k: int, v: tuple, first: int, keep: float) -> None:
    """``out[row, k] = v[first:first + 4] · keep``."""
    for j in range(4):
        out[row, k, j] = v[first + j] * keep


@stage
def order_slots(total_cost, valid, order, count, row: int, n_valid: int) -> None:
    """``order[row]``: the valid slots by total cost, stable (as ``np.argsort(kind="stable")``
    with invalid slots as +inf), padded with −1; ``count[row] = n_valid``."""
    for k in range(4):
        key = total_cost[row, k] if valid[row, k] else np.inf
        rank = 0
        for j in range(4):
            other = total_cost[row, j] if valid[row, j] else np.inf
            if before(other, key) or (j < k and not before(key, other)):
                rank += 1
        order[row, rank] = k
    for p in range(n_valid, 4):
        order[row, p] = -1
    count[row] = n_valid


@jit()
def solve_frames(start: int, ray_e: np.ndarray, ray_w: np.ndarray, shoulder: np.ndarray, upper_arm: np.ndarray,
                 forearm: np.ndarray, R_torso_camera: np.ndarray, R_base_camera: np.ndarray,
                 default_q3: np.ndarray, pre_status: np.ndarray, model: np.ndarray, params: np.ndarray,
                 out: tuple) -> None:
    """Solve n frames into rows ``start:start+n`` of the :class:`~armpose.solver.solution.BatchSolution`
    arrays ``out`` (its fields in order, :meth:`~armpose.solver.solution.BatchSolution.arrays`;
    every entry of those rows is written).

    Args:
        start: first output row.
        ray_e, ray_w: (n, 3) rays through the elbow and wrist pixels, camera frame (z = 1).
        shoulder: (n, 3) shoulder centres, camera frame [m]; upper_arm, forearm: (n,) l1, l2 [m].
            Skipped frames carry harmless placeholders (see ``pre_status``).
        R_torso_camera, R_base_camera: (n, 3, 3), or (1, 3, 3) shared by every frame: camera
            axes expressed in the arm's torso axes and in DH base axes
            (:func:`armpose.solver.frames.arm_rotations`).
        default_q3: (n,) humeral rotation where θ3 is undefined [rad], or (0,): the middle
            of its range.
        pre_status: (n,) int8, 0 = solve, else the frame's status (INVALID_INPUT,
            LOW_CONFIDENCE): no valid slot.
        model, params: :func:`model_array`, :func:`params_array`.
    """
    (status, valid, elbow_in_camera_m, wrist_in_camera_m, elbow_in_torso_m, wrist_in_torso_m, joint_angles_rad,
     ik_branch, limit_distance_rad, flags, elbow_miss_m, wrist_miss_m, elbow_incidence, wrist_incidence, cost,
     total_cost, plausible, order, count) = out
    keep_wrist_misses, double_tol, straight_tol = params[4] != 0.0, params[5], params[6]
    weight_limit, weight_comfort, weight_geometry = params[7], params[8], params[9]
    shared = R_torso_camera.shape[0] == 1
    has_q3 = default_q3.shape[0] > 0
    theta1_singular = 0.5 * (model[1, 0] + model[2, 0]) + model[0, 0]
    mid3 = 0.5 * (model[1, 2] + model[2, 2])
    for i in range(ray_e.shape[0]):
        row = start + i
        solve = pre_status[i] == 0
        r = 0 if shared else i
        sx, sy, sz = shoulder[i, 0], shoulder[i, 1], shoulder[i, 2]
        l1, l2 = upper_arm[i], forearm[i]
        dex, dey, dez = ray_e[i, 0], ray_e[i, 1], ray_e[i, 2]
        dwx, dwy, dwz = ray_w[i, 0], ray_w[i, 1], ray_w[i, 2]
        sigma_m, miss_tol = miss_tolerance(sz, params)
        m1 = params[2] * (sigma_m / l1)
        m2 = params[2] * (sigma_m / l2)
        theta3_undefined = (default_q3[i] if has_q3 else mid3) + model[0, 2]

        e_near, e_far, e_near_ok, e_far_ok, e_double, e_missed, e_miss, e_inc = intersect(
            dex, dey, dez, sx, sy, sz, l1, double_tol)
        n_valid = 0
        for e in range(2):
            lam_e = e_near if e == 0 else e_far
            e_ok = e_near_ok if e == 0 else e_far_ok
            ex, ey, ez = lam_e * dex, lam_e * dey, lam_e * dez
            w_near, w_far, w_near_ok, w_far_ok, w_double, w_missed, w_miss, w_inc = intersect(
                dwx, dwy, dwz, ex, ey, ez, l2, double_tol)
            # Upper arm in torso axes, and the shoulder joints from its direction in base axes.
            etx, ety, etz = joints.rotate(R_torso_camera, r, ex - sx, ey - sy, ez - sz)
            ux, uy, uz = joints.unit(joints.rotate(R_base_camera, r, ex - sx, ey - sy, ez - sz))
            theta1, theta2, c1, s1, s2, singular = joints.shoulder_joints(ux, uy, uz, theta1_singular)
            shoulder_pairs = joints.shoulder_pairs(theta1, theta2, model)

            for w in range(2):
                k = 2 * e + w
                lam_w = w_near if w == 0 else w_far
                w_ok = w_near_ok if w == 0 else w_far_ok
                beyond = w_missed and w_miss > miss_tol  # SPEC §4.3: the paper drops the slot
                ok = solve and e_ok and w_ok and (keep_wrist_misses or not beyond)
                keep = 1.0 if ok else 0.0
                wx, wy, wz = lam_w * dwx, lam_w * dwy, lam_w * dwz
                ftx, fty, ftz = joints.rotate(R_torso_camera, r, wx - ex, wy - ey, wz - ez)
                fx, fy, fz = joints.unit(joints.rotate(R_base_camera, r, wx - ex, wy - ey, wz - ez))
                theta3, theta4, sin4 = joints.elbow_joints(fx, fy, fz, c1, s1, s2, uz, theta3_undefined)
                pairs = shoulder_pairs + joints.elbow_pairs(theta3, theta4, model)
                margins = ranking.angular_margins(m1, m2, s2, sin4)
                best, q, limit, comfort, within = ranking.choose_branch(pairs, margins, model, weight_limit,
                                                                        weight_comfort)
                geometry = ranking.geometry_cost(e_miss, w_miss, e_inc, w_inc, miss_tol)
                gross = e_miss > miss_tol or w_miss > miss_tol
                total = weight_limit * limit + weight_comfort * comfort + weight_geometry * geometry
                if ok:
                    n_valid += 1
                flags[row, k] = candidate_flags(
                    e_double, w_double, e_missed, w_missed, theta4 < straight_tol, singular, within, gross,
                    e_inc < LOW_INCIDENCE or w_inc < LOW_INCIDENCE, beyond) if ok else 0

                write3(elbow_in_camera_m, row, k, ex, ey, ez, keep)
                write3(wrist_in_camera_m, row, k, wx, wy, wz, keep)
                write3(elbow_in_torso_m, row, k, etx, ety, etz, keep)
                write3(wrist_in_torso_m, row, k, etx + ftx, ety + fty, etz + ftz, keep)
                write4(joint_angles_rad, row, k, q, 0, keep)
                write4(limit_distance_rad, row, k, q, 4, keep)
                write4(cost, row, k, (limit, comfort, geometry, 0.0), 0, keep)
                elbow_miss_m[row, k] = e_miss * keep
                wrist_miss_m[row, k] = w_miss * keep
                elbow_incidence[row, k] = e_inc * keep
                wrist_incidence[row, k] = w_inc * keep
                total_cost[row, k] = total * keep
                ik_branch[row, k] = best if ok else 0
                valid[row, k] = ok
                plausible[row, k] = ok and within and not gross
        order_slots(total_cost, valid, order, count, row, n_valid)
        status[row] = pre_status[i] if not solve else (_OK if n_valid > 0 else _NO_CANDIDATE)
