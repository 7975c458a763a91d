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
    """Apply per-frame rotations (N, 3, 3) to a component triple of (N, ...) arrays."""
    r = rotations[0] if shared else rotations[:, :, :, None, None]  # scalars, or (N, 1, 1) columns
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
    (frame indices of the whole batch). Arrays are kept per component."""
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
    # Shapes: per frame (N, 1, 1); per elbow root (N, 2, 1); per slot (N, 2, 2), where
    # slot = 2 · elbow root + wrist root. Broadcasting does the rest, so the shoulder
    # joints are computed once per elbow root.
    col = lambda a: a.reshape(n, 1, 1)  # noqa: E731
    d_elbow = camera.pixels_to_rays(elbow_px)
    d_wrist = camera.pixels_to_rays(wrist_px)
    shoulder3 = tuple(col(shoulder[:, i]) for i in range(3))
    l1c, l2c = col(l1), col(l2)
    # Noise scales at the shoulder's depth: one pixel is `metres_per_px` metres there.
    metres_per_px = shoulder3[2] * (2.0 / (camera.fx + camera.fy))
    sigma_m = options.pixel_sigma_px * metres_per_px
    miss_tol = np.maximum(options.miss_tolerance_sigmas * sigma_m, options.double_root_tol_m)
    tol = options.double_root_tol_m

    ray_e = tuple(col(d_elbow[:, i]) for i in range(3))
    ray_w = tuple(col(d_wrist[:, i]) for i in range(3))
    eh = ray_sphere.intersect(ray_e, shoulder3, l1c, tol)                       # (N, 1, 1)
    lam_e = np.concatenate([eh.near, eh.far], axis=1)                           # (N, 2, 1)
    elbow_cam = tuple(lam_e * r for r in ray_e)
    wh = ray_sphere.intersect(ray_w, elbow_cam, l2c, tol)                       # (N, 2, 1)
    lam_w = np.concatenate([wh.near, wh.far], axis=2)                           # (N, 2, 2)
    wrist_cam = tuple(lam_w * r for r in ray_w)
    elbow_valid = np.concatenate([eh.near_valid, eh.far_valid], axis=1)
    wrist_valid = np.concatenate([wh.near_valid, wh.far_valid], axis=2)
    valid = elbow_valid & wrist_valid & ~(wh.missed & (wh.miss_m > miss_tol))  # SPEC §4.3
    valid &= ~col(skip)
    elbow_miss, wrist_miss = eh.miss_m, wh.miss_m
    elbow_inc, wrist_inc = eh.incidence, wh.incidence

    # Segments in camera axes, then in torso and DH base axes.
    upper = tuple(e - s for e, s in zip(elbow_cam, shoulder3))                  # (N, 2, 1)
    fore = tuple(w - e for w, e in zip(wrist_cam, elbow_cam))                   # (N, 2, 2)
    torso_from_cam, base_from_cam = camera_to_arm_rotations(inp, spec)
    shared = bool(np.all(inp.rotation_camera_body == inp.rotation_camera_body[:1]))
    elbow_torso = _rotate(torso_from_cam, upper, shared)
    wrist_torso = tuple(e + f for e, f in zip(elbow_torso, _rotate(torso_from_cam, fore, shared)))
    u = _normalise(_rotate(base_from_cam, upper, shared))
    f = _normalise(_rotate(base_from_cam, fore, shared))  # a Δ<0 fallback changes the length: keep the direction
    q3_default = None if default_q3 is None else col(np.asarray(default_q3, dtype=float))
    inv = joint_values(u, f, spec.theta_offset_rad, spec.lower_rad, spec.upper_rad,
                       options.straight_arm_tol_rad, q3_default)

    margins = angular_margins(options.pixel_sigma_px * metres_per_px / l1c,
                              options.pixel_sigma_px * metres_per_px / l2c, inv, options.limit_margin_sigmas)
    branch, q, limit_dist, limit_cost, comfort_cost, within = choose_branches(
        inv, spec.lower_rad, spec.upper_rad, spec.comfort_q_rad, margins,
        options.weight_limit, options.weight_comfort)
    geometry = geometry_cost(elbow_miss, wrist_miss, elbow_inc, wrist_inc, miss_tol)
    gross = (elbow_miss > miss_tol) | (wrist_miss > miss_tol)
    plausible = within & ~gross & valid

    bits = (
        (eh.double, F.ELBOW_DOUBLE_ROOT),
        (wh.double, F.WRIST_DOUBLE_ROOT),
        (eh.missed, F.ELBOW_RAY_MISSED),
        (wh.missed, F.WRIST_RAY_MISSED),
        (inv.straight, F.STRAIGHT_ARM),
        (inv.shoulder_singular, F.SHOULDER_SINGULAR),
        (~within, F.OUTSIDE_LIMITS),
        (gross, F.GROSS_MISS),
        ((elbow_inc < 0.1) | (wrist_inc < 0.1), F.LOW_INCIDENCE),
    )
    flags = np.zeros((n, 2, 2), np.uint32)
    for mask, bit in bits:
        flags |= mask.astype(np.uint32) << np.uint32(int(bit).bit_length() - 1)
    flags *= valid

    total = (options.weight_limit * limit_cost + options.weight_comfort * comfort_cost
             + options.weight_geometry * geometry)
    slots = lambda a: a.reshape(n, SLOTS)  # noqa: E731
    valid4 = slots(valid)
    order = np.argsort(np.where(valid4, slots(total), np.inf), axis=1, kind="stable").astype(np.int8)
    count = valid4.sum(axis=1).astype(np.int8)
    order[np.arange(SLOTS)[None, :] >= count[:, None]] = -1
    status = np.full(n, FrameStatus.OK, np.int8)
    status[count == 0] = FrameStatus.NO_CANDIDATE
    status[low_conf] = FrameStatus.LOW_CONFIDENCE
    status[bad] = FrameStatus.INVALID_INPUT

    rows = slice(start, start + n)
    keep = valid.astype(float)  # invalid slots hold zeros
    for name, value in (("elbow_in_camera_m", elbow_cam), ("wrist_in_camera_m", wrist_cam),
                        ("elbow_in_torso_m", elbow_torso), ("wrist_in_torso_m", wrist_torso),
                        ("joint_angles_rad", q), ("limit_distance_rad", limit_dist),
                        ("cost", (limit_cost, comfort_cost, geometry, 0.0))):
        dest = getattr(out, name)[rows]
        for i, component in enumerate(value):
            np.multiply(component, keep, out=dest[..., i].reshape(n, 2, 2))
    for name, value in (("elbow_miss_m", elbow_miss), ("wrist_miss_m", wrist_miss),
                        ("elbow_incidence", elbow_inc), ("wrist_incidence", wrist_inc), ("total_cost", total)):
        np.multiply(value, keep, out=getattr(out, name)[rows].reshape(n, 2, 2))
    out.ik_branch[rows] = slots(branch * valid)
    out.flags[rows] = slots(flags)
    out.valid[rows] = valid4
    out.plausible[rows] = slots(plausible)
    out.order[rows] = order
    out.count[rows] = count
    out.status[rows] = status
    return errors


def _normalise(v: tuple) -> tuple:
    """Unit vector of a component triple (zero stays zero)."""
    inv = 1.0 / np.maximum(np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 1e-300)
    return v[0] * inv, v[1] * inv, v[2] * inv
