"""The vectorised solver: N frames at once, numpy only (SPEC §4–§7).

Pipeline per frame: rays through the elbow and wrist pixels → elbow roots on the
sphere (shoulder, l1) → for each, wrist roots on the sphere (elbow, l2) → four slots
(elbow root × wrist root) → joint angles of every IK branch → limits, comfort,
geometry → ranking. :mod:`armpose.reference` computes the same per frame through
Pinocchio; tests hold the two to 1e-9.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from armpose import ray_sphere
from armpose.flags import CandidateFlag as F
from armpose.errors import InvalidInputError
from armpose.flags import FrameStatus
from armpose.inputs import BatchInput, SolveOptions
from armpose.inverse import joint_values
from armpose.model.spec import ArmModelSpec
from armpose.ranking import angular_margins, choose_branches, geometry_cost
from armpose.solution import SLOTS, BatchSolution

MIRROR_LATERAL = np.diag([-1.0, 1.0, 1.0])
# The left arm's own torso frame is the body frame turned by π about y (SPEC §2).
LEFT_ARM_FROM_BODY = np.diag([-1.0, 1.0, -1.0])
ELBOW_OF_SLOT = np.array([0, 0, 1, 1])
WRIST_OF_SLOT = np.array([0, 1, 0, 1])


def camera_to_arm_rotations(inp: BatchInput, spec: ArmModelSpec) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (N, 3, 3) from camera axes to the arm's torso axes and to DH base axes.

    For the left arm the base rotation includes the sagittal mirror, so the right-arm
    model (and its limits) serves both arms.
    """
    body_from_camera = np.swapaxes(inp.rotation_camera_body, 1, 2)
    base_from_torso = spec.rotation_torso_base.T
    if inp.side == "left":
        return LEFT_ARM_FROM_BODY @ body_from_camera, base_from_torso @ MIRROR_LATERAL @ body_from_camera
    return body_from_camera, base_from_torso @ body_from_camera


_DEFAULT_THREADS = min(os.cpu_count() or 1, 4)
CHUNK_FRAMES = 8192  # measured best on 2 cores: small enough for cache, large enough to share the GIL


def _rotate(rotations: np.ndarray, v: tuple, shared: bool) -> tuple:
    """Apply per-frame rotations (N, 3, 3) to a component triple of (N, K) arrays."""
    r = rotations[0] if shared else rotations[:, :, :, None]  # scalars, or (N, 1) columns
    return tuple(r[i, 0] * v[0] + r[i, 1] * v[1] + r[i, 2] * v[2] for i in range(3)) if shared else \
        tuple(r[:, i, 0] * v[0] + r[:, i, 1] * v[1] + r[:, i, 2] * v[2] for i in range(3))


def solve_batch(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
                default_q3: np.ndarray | None = None, threads: int | None = None) -> BatchSolution:
    """Solve N frames; bad frames are reported in ``errors`` and get no candidate.

    Args:
        spec: the arm model.
        inp: the frames (validated here, per frame).
        options: noise level, tolerances, cost weights; ``options.covariance`` also fills
            each candidate's 3D covariance (armpose.uncertainty).
        default_q3: (N,) humeral rotation to use where it is unobservable (straight arm),
            e.g. the previous frame's [rad]; default: the middle of its range.
        threads: worker threads over chunks of :data:`CHUNK_FRAMES` frames (numpy
            releases the GIL); default: ``os.cpu_count()``, at most 4.
    """
    n = inp.n
    out = BatchSolution.allocate(n)
    bounds = [(a, min(a + CHUNK_FRAMES, n)) for a in range(0, n, CHUNK_FRAMES)] or [(0, 0)]
    q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)

    def run(bound: tuple[int, int]) -> list:
        a, b = bound
        part = inp if (a, b) == (0, n) else inp.slice(a, b)
        return _solve_chunk(spec, part, options, None if q3 is None else q3[a:b], out, a)

    workers = min(threads or _DEFAULT_THREADS, len(bounds))
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            chunk_errors = list(pool.map(run, bounds))
    else:
        chunk_errors = [run(bound) for bound in bounds]
    out.errors = [e for errors in chunk_errors for e in errors]
    if options.covariance:  # SPEC §10: first-order propagation of pixel_sigma_px
        from armpose.uncertainty import propagate  # it calls back here, without covariance

        out.elbow_covariance_m2, out.wrist_covariance_m2 = propagate(
            spec, inp, replace(options, covariance=False), out, default_q3)
    return out


def _solve_chunk(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, default_q3: np.ndarray | None,
                 out: BatchSolution, start: int) -> list[InvalidInputError]:
    """Solve one chunk into frames ``start:start+N`` of ``out``; return its input errors
    (frame indices of the whole batch). Arrays are kept per component, (N,) per frame or
    (N, 4) per slot."""
    errors = [InvalidInputError(e.field, e.reason, frame=e.frame + start) for e in inp.validate()]
    n = inp.n
    bad = np.zeros(n, bool)
    bad[[e.frame - start for e in errors]] = True
    low_conf = ~bad & ((inp.elbow_confidence < options.min_confidence)
                       | (inp.wrist_confidence < options.min_confidence))
    skip = bad | low_conf
    shoulder, l1, l2, elbow_px, wrist_px = (inp.shoulder_in_camera_m, inp.upper_arm_m, inp.forearm_m,
                                            inp.elbow_px, inp.wrist_px)
    if skip.any():  # harmless placeholders, so that nothing below meets NaN or zero
        shoulder = np.where(skip[:, None], np.array([0.0, 0.0, 1.0]), shoulder)
        l1, l2 = np.where(skip, 0.5, l1), np.where(skip, 0.5, l2)
        elbow_px, wrist_px = np.where(skip[:, None], 0.0, elbow_px), np.where(skip[:, None], 0.0, wrist_px)
    camera = inp.camera
    d_elbow = camera.pixels_to_rays(elbow_px)
    d_wrist = camera.pixels_to_rays(wrist_px)
    sx, sy, sz = shoulder[:, 0], shoulder[:, 1], shoulder[:, 2]
    # Noise scales at the shoulder's depth: one pixel is `metres_per_px` metres there.
    metres_per_px = sz * (2.0 / (camera.fx + camera.fy))
    sigma_m = options.pixel_sigma_px * metres_per_px
    miss_tol = np.maximum(options.miss_tolerance_sigmas * sigma_m, options.double_root_tol_m)[:, None]

    # Elbow roots (N,), then elbow points (N, 2): [near, far].
    eh = ray_sphere.intersect((d_elbow[:, 0], d_elbow[:, 1], d_elbow[:, 2]), (sx, sy, sz), l1,
                              options.double_root_tol_m)
    lam_e = np.array([eh.near, eh.far]).T  # (N, 2); np.array beats np.stack on small batches
    ex2, ey2, ez2 = lam_e * d_elbow[:, 0:1], lam_e * d_elbow[:, 1:2], lam_e * d_elbow[:, 2:3]
    # Wrist roots per elbow root (N, 2), then the four slots (N, 4): slot = 2·elbow + wrist.
    wx, wy, wz = d_wrist[:, 0:1], d_wrist[:, 1:2], d_wrist[:, 2:3]
    wh = ray_sphere.intersect((wx, wy, wz), (ex2, ey2, ez2), l2[:, None], options.double_root_tol_m)
    lam_w = _interleave(wh.near, wh.far)
    wrist_cam = (lam_w * wx, lam_w * wy, lam_w * wz)
    elbow_cam = tuple(np.repeat(c, 2, axis=1) for c in (ex2, ey2, ez2))
    wrist_missed = np.repeat(wh.missed, 2, axis=1)
    wrist_miss = np.repeat(wh.miss_m, 2, axis=1)
    wrist_valid = _interleave(wh.near_valid, wh.far_valid)
    elbow_valid = np.repeat(np.array([eh.near_valid, eh.far_valid]).T, 2, axis=1)
    valid = elbow_valid & wrist_valid & ~(wrist_missed & (wrist_miss > miss_tol))  # SPEC §4.3
    valid &= ~skip[:, None]
    elbow_miss = eh.miss_m[:, None]
    elbow_inc = eh.incidence[:, None]
    wrist_inc = np.repeat(wh.incidence, 2, axis=1)

    # Segments in camera axes, then in torso and DH base axes.
    upper = tuple(e - s[:, None] for e, s in zip(elbow_cam, (sx, sy, sz)))
    fore = tuple(w - e for w, e in zip(wrist_cam, elbow_cam))
    torso_from_cam, base_from_cam = camera_to_arm_rotations(inp, spec)
    shared = bool(np.all(inp.rotation_camera_body == inp.rotation_camera_body[:1]))
    elbow_torso = _rotate(torso_from_cam, upper, shared)
    wrist_torso = tuple(e + f for e, f in zip(elbow_torso, _rotate(torso_from_cam, fore, shared)))
    u = _normalise(_rotate(base_from_cam, upper, shared))
    f = _normalise(_rotate(base_from_cam, fore, shared))  # a Δ<0 fallback changes the length: keep the direction
    q3_default = None if default_q3 is None else np.asarray(default_q3, dtype=float)[:, None]
    inv = joint_values(u, f, spec.theta_offset_rad, spec.lower_rad, spec.upper_rad,
                       options.straight_arm_tol_rad, q3_default)

    sigma_seg1 = (options.pixel_sigma_px * metres_per_px / l1)[:, None]
    sigma_seg2 = (options.pixel_sigma_px * metres_per_px / l2)[:, None]
    margins = angular_margins(sigma_seg1, sigma_seg2, inv, options.limit_margin_sigmas)
    branch, q, limit_dist, limit_cost, comfort_cost, within = choose_branches(
        inv, spec.lower_rad, spec.upper_rad, spec.comfort_q_rad, margins,
        options.weight_limit, options.weight_comfort)
    geometry = geometry_cost(elbow_miss, wrist_miss, elbow_inc, wrist_inc, miss_tol)
    gross = (elbow_miss > miss_tol) | (wrist_miss > miss_tol)
    plausible = within & ~gross & valid

    bits = (
        (eh.double[:, None], F.ELBOW_DOUBLE_ROOT),
        (np.repeat(wh.double, 2, axis=1), F.WRIST_DOUBLE_ROOT),
        (eh.missed[:, None], F.ELBOW_RAY_MISSED),
        (wrist_missed, F.WRIST_RAY_MISSED),
        (inv.straight, F.STRAIGHT_ARM),
        (inv.shoulder_singular, F.SHOULDER_SINGULAR),
        (~within, F.OUTSIDE_LIMITS),
        (gross, F.GROSS_MISS),
        ((elbow_inc < 0.1) | (wrist_inc < 0.1), F.LOW_INCIDENCE),
    )
    flags = np.zeros((n, SLOTS), np.uint32)
    for mask, bit in bits:
        flags |= mask.astype(np.uint32) << np.uint32(int(bit).bit_length() - 1)
    flags *= valid

    total = (options.weight_limit * limit_cost + options.weight_comfort * comfort_cost
             + options.weight_geometry * geometry)
    order = np.argsort(np.where(valid, total, np.inf), axis=1, kind="stable").astype(np.int8)
    count = valid.sum(axis=1).astype(np.int8)
    order[np.arange(SLOTS)[None, :] >= count[:, None]] = -1
    status = np.full(n, FrameStatus.OK, np.int8)
    status[count == 0] = FrameStatus.NO_CANDIDATE
    status[low_conf] = FrameStatus.LOW_CONFIDENCE
    status[bad] = FrameStatus.INVALID_INPUT

    rows = slice(start, start + n)
    keep = valid.astype(float)  # invalid slots hold zeros
    for name, value in (("elbow_in_camera_m", elbow_cam), ("wrist_in_camera_m", wrist_cam),
                        ("elbow_in_torso_m", elbow_torso), ("wrist_in_torso_m", wrist_torso),
                        ("joint_angles_rad", tuple(q)), ("limit_distance_rad", tuple(limit_dist)),
                        ("cost", (limit_cost, comfort_cost, geometry, 0.0))):
        dest = getattr(out, name)[rows]
        for i in range(dest.shape[-1]):
            np.multiply(value[i] if isinstance(value, tuple) else value[..., i], keep, out=dest[..., i])
    for name, value in (("elbow_miss_m", elbow_miss), ("wrist_miss_m", wrist_miss),
                        ("elbow_incidence", elbow_inc), ("wrist_incidence", wrist_inc), ("total_cost", total)):
        np.multiply(value, keep, out=getattr(out, name)[rows])
    out.ik_branch[rows] = branch * valid
    out.flags[rows] = flags
    out.valid[rows] = valid
    out.plausible[rows] = plausible
    out.order[rows] = order
    out.count[rows] = count
    out.status[rows] = status
    return errors


def _interleave(near: np.ndarray, far: np.ndarray) -> np.ndarray:
    """(N, 2) near and far wrist roots per elbow root → (N, 4) slots (2·elbow + wrist)."""
    out = np.empty((near.shape[0], SLOTS), near.dtype)
    out[:, 0::2] = near
    out[:, 1::2] = far
    return out


def _normalise(v: tuple) -> tuple:
    """Unit vector of a component triple (zero stays zero)."""
    inv = 1.0 / np.maximum(np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 1e-300)
    return v[0] * inv, v[1] * inv, v[2] * inv
