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


CHUNK_FRAMES = 8192  # keeps a chunk's temporaries in cache


def _rotate(rotations: np.ndarray, vectors: np.ndarray, shared: bool) -> np.ndarray:
    """Apply per-frame rotations (N, 3, 3) to vectors (N, K, 3); one matmul when shared."""
    if shared:
        return vectors @ rotations[0].T
    return np.einsum("nij,nkj->nki", rotations, vectors)


def solve_batch(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
                default_q3: np.ndarray | None = None, threads: int | None = None) -> BatchSolution:
    """Solve N frames; bad frames are reported in ``errors`` and get no candidate.

    Args:
        spec: the arm model.
        inp: the frames (validated here, per frame).
        options: noise level, tolerances, cost weights.
        default_q3: (N,) humeral rotation to use where it is unobservable (straight arm),
            e.g. the previous frame's [rad]; default: the middle of its range.
        threads: worker threads over chunks of :data:`CHUNK_FRAMES` frames (numpy
            releases the GIL); default: one per core, at most 2 … ``os.cpu_count()``.
    """
    n = inp.n
    if n <= CHUNK_FRAMES:
        return _solve_chunk(spec, inp, options, default_q3)
    bounds = [(a, min(a + CHUNK_FRAMES, n)) for a in range(0, n, CHUNK_FRAMES)]
    q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)
    work = [(inp.slice(a, b), None if q3 is None else q3[a:b]) for a, b in bounds]
    workers = threads or min(os.cpu_count() or 1, 4)
    out: BatchSolution | None = None
    errors: list = []

    def run(index: int) -> None:
        nonlocal out
        part = _solve_chunk(spec, work[index][0], options, work[index][1])
        a, b = bounds[index]
        if out is None:  # first chunk allocates the full arrays (main thread, see below)
            raise RuntimeError("output not allocated")
        part.copy_into(out, a, b)
        errors.extend(InvalidInputError(e.field, e.reason, frame=e.frame + a) for e in part.errors)

    first = _solve_chunk(spec, work[0][0], options, work[0][1])
    out = BatchSolution.empty_like(first, n)
    first.copy_into(out, *bounds[0])
    errors.extend(first.errors)
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(run, range(1, len(work))))
    else:
        for i in range(1, len(work)):
            run(i)
    out.errors = sorted(errors, key=lambda e: e.frame)
    return out


def _solve_chunk(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions,
                 default_q3: np.ndarray | None) -> BatchSolution:
    errors = inp.validate()
    n = inp.n
    bad = np.zeros(n, bool)
    bad[[e.frame for e in errors]] = True
    low_conf = ~bad & ((inp.elbow_confidence < options.min_confidence)
                       | (inp.wrist_confidence < options.min_confidence))
    skip = bad | low_conf
    shoulder = np.where(skip[:, None], np.array([0.0, 0.0, 1.0]), inp.shoulder_in_camera_m)
    l1 = np.where(skip, 0.5, inp.upper_arm_m)
    l2 = np.where(skip, 0.5, inp.forearm_m)
    elbow_px = np.where(skip[:, None], 0.0, inp.elbow_px)
    wrist_px = np.where(skip[:, None], 0.0, inp.wrist_px)
    camera = inp.camera

    d_elbow = camera.pixels_to_rays(elbow_px)
    d_wrist = camera.pixels_to_rays(wrist_px)
    # Noise scales at the shoulder's depth: one pixel is `metres_per_px` metres there.
    f_mean = 0.5 * (camera.fx + camera.fy)
    metres_per_px = shoulder[:, 2] / f_mean
    sigma_m = options.pixel_sigma_px * metres_per_px
    miss_tol = np.maximum(options.miss_tolerance_sigmas * sigma_m, options.double_root_tol_m)

    elbow_hits = ray_sphere.intersect(d_elbow, shoulder, l1, options.double_root_tol_m)
    elbows = elbow_hits.lam[:, :, None] * d_elbow[:, None, :]                      # (N, 2, 3)
    wrist_hits = ray_sphere.intersect(np.repeat(d_wrist, 2, axis=0), elbows.reshape(-1, 3),
                                      np.repeat(l2, 2), options.double_root_tol_m)
    wrists = wrist_hits.lam.reshape(n, 2, 2)[..., None] * d_wrist[:, None, None, :]  # (N, 2, 2, 3)

    e_slot, w_slot = ELBOW_OF_SLOT, WRIST_OF_SLOT
    wrist_valid = wrist_hits.valid.reshape(n, 2, 2)
    wrist_missed = wrist_hits.missed.reshape(n, 2)[:, e_slot]
    wrist_miss = wrist_hits.miss_m.reshape(n, 2)[:, e_slot]
    valid = elbow_hits.valid[:, e_slot] & wrist_valid[:, e_slot, w_slot]
    valid &= ~(wrist_missed & (wrist_miss > miss_tol[:, None]))  # SPEC §4.3: eliminated branch
    valid &= ~skip[:, None]

    elbow_cam = elbows[:, e_slot]                                                   # (N, 4, 3)
    wrist_cam = wrists[:, e_slot, w_slot]
    elbow_miss = elbow_hits.miss_m[:, None].repeat(SLOTS, 1)
    elbow_inc = elbow_hits.incidence[:, None].repeat(SLOTS, 1)
    wrist_inc = wrist_hits.incidence.reshape(n, 2)[:, e_slot]

    torso_from_cam, base_from_cam = camera_to_arm_rotations(inp, spec)
    upper = elbow_cam - shoulder[:, None, :]
    fore = wrist_cam - elbow_cam
    shared = bool(np.all(inp.rotation_camera_body == inp.rotation_camera_body[:1]))
    elbow_torso = _rotate(torso_from_cam, upper, shared)
    wrist_torso = elbow_torso + _rotate(torso_from_cam, fore, shared)
    u = _rotate(base_from_cam, upper, shared) / l1[:, None, None]
    f = _rotate(base_from_cam, fore, shared) / l2[:, None, None]
    # A Δ<0 fallback makes a segment longer than its length (by the miss): use its direction.
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    f /= np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-300)
    q3_default = None if default_q3 is None else np.asarray(default_q3, dtype=float)[:, None]
    inv = joint_values(u, f, spec.theta_offset_rad, spec.lower_rad, spec.upper_rad,
                       options.straight_arm_tol_rad, q3_default)

    sigma_seg1 = options.pixel_sigma_px * metres_per_px / l1
    sigma_seg2 = options.pixel_sigma_px * metres_per_px / l2
    margins = angular_margins(sigma_seg1[:, None], sigma_seg2[:, None], inv, options.limit_margin_sigmas)
    branch, q, limit_dist, limit_cost, comfort_cost, within = choose_branches(
        inv, spec.lower_rad, spec.upper_rad, spec.comfort_q_rad, margins,
        options.weight_limit, options.weight_comfort)
    geometry = geometry_cost(elbow_miss, wrist_miss, elbow_inc, wrist_inc, miss_tol[:, None])
    gross = (elbow_miss > miss_tol[:, None]) | (wrist_miss > miss_tol[:, None])
    plausible = within & ~gross & valid

    flags = np.zeros((n, SLOTS), np.uint32)
    low_inc = (elbow_inc < 0.1) | (wrist_inc < 0.1)
    for mask, bit in (
        (elbow_hits.double[:, None], F.ELBOW_DOUBLE_ROOT),
        (wrist_hits.double.reshape(n, 2)[:, e_slot], F.WRIST_DOUBLE_ROOT),
        (elbow_hits.missed[:, None], F.ELBOW_RAY_MISSED),
        (wrist_missed, F.WRIST_RAY_MISSED),
        (inv.straight, F.STRAIGHT_ARM),
        (inv.shoulder_singular, F.SHOULDER_SINGULAR),
        (~within, F.OUTSIDE_LIMITS),
        (gross, F.GROSS_MISS),
        (low_inc, F.LOW_INCIDENCE),
    ):
        flags |= np.where(mask, np.uint32(bit), np.uint32(0))

    cost = np.stack([limit_cost, comfort_cost, geometry, np.zeros_like(geometry)], axis=-1)
    total = (options.weight_limit * limit_cost + options.weight_comfort * comfort_cost
             + options.weight_geometry * geometry)
    keep = valid[..., None]
    sort_key = np.where(valid, total, np.inf)
    order = np.argsort(sort_key, axis=1, kind="stable").astype(np.int8)
    count = valid.sum(axis=1).astype(np.int8)
    order = np.where(np.arange(SLOTS)[None, :] < count[:, None], order, np.int8(-1))
    status = np.full(n, FrameStatus.OK, np.int8)
    status[count == 0] = FrameStatus.NO_CANDIDATE
    status[low_conf] = FrameStatus.LOW_CONFIDENCE
    status[bad] = FrameStatus.INVALID_INPUT
    zero = lambda a: np.where(keep if a.ndim == 3 else valid, a, 0)  # noqa: E731
    return BatchSolution(
        status=status, valid=valid,
        elbow_in_camera_m=zero(elbow_cam), wrist_in_camera_m=zero(wrist_cam),
        elbow_in_torso_m=zero(elbow_torso), wrist_in_torso_m=zero(wrist_torso),
        joint_angles_rad=zero(q), ik_branch=np.where(valid, branch, 0).astype(np.int8),
        limit_distance_rad=zero(limit_dist), flags=np.where(valid, flags, np.uint32(0)),
        elbow_miss_m=zero(elbow_miss), wrist_miss_m=zero(wrist_miss),
        elbow_incidence=zero(elbow_inc), wrist_incidence=zero(wrist_inc),
        cost=zero(cost), total_cost=zero(total), plausible=plausible, order=order, count=count,
        errors=errors,
    )
