"""The batch solver: N frames at once (SPEC §4–§7).

Pipeline per frame: rays through the elbow and wrist pixels → elbow roots on the
sphere (shoulder, l1) → for each, wrist roots on the sphere (elbow, l2) → four slots
(elbow root × wrist root) → joint angles of every IK branch → limits, comfort,
geometry → ranking. Validation, placeholders for skipped frames, rays and rotations are
prepared here in numpy; the rest is the compiled kernel :func:`armpose.kernel.solve_frames`.
:mod:`armpose.reference` computes the same per frame through Pinocchio; tests hold the
two to 1e-9.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from armpose import kernel
from armpose.errors import InvalidInputError
from armpose.flags import FrameStatus
from armpose.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.solution import BatchSolution

MIRROR_LATERAL = np.diag([-1.0, 1.0, 1.0])
# The left arm's own torso frame is the body frame turned by π about y (SPEC §2).
LEFT_ARM_FROM_BODY = np.diag([-1.0, 1.0, -1.0])


def camera_to_arm_rotations(inp: BatchInput, spec: ArmModelSpec) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (N, 3, 3) from camera axes to the arm's torso axes and to DH base axes.

    For the left arm the base rotation includes the sagittal mirror, so the right-arm
    model (and its limits) serves both arms.
    """
    return _arm_rotations(inp.R_camera_body, inp.side, spec)


def _arm_rotations(R_camera_body: np.ndarray, side: str, spec: ArmModelSpec) -> tuple[np.ndarray, np.ndarray]:
    """:func:`camera_to_arm_rotations` of (K, 3, 3) body rotations in the camera."""
    body_from_camera = np.swapaxes(R_camera_body, 1, 2)
    base_from_torso = spec.R_torso_base.T
    if side == "left":
        return LEFT_ARM_FROM_BODY @ body_from_camera, base_from_torso @ MIRROR_LATERAL @ body_from_camera
    return body_from_camera, base_from_torso @ body_from_camera


_DEFAULT_THREADS = min(os.cpu_count() or 1, 4)
# With the kernel, 4096–65536 measured alike on 2 cores (within noise); 8192 keeps the
# fixed cost of a chunk (≈ 50 µs of Python and numpy calls) under 1 % and still splits
# mid-size batches over the threads.
CHUNK_FRAMES = 8192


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
        threads: worker threads over chunks of :data:`CHUNK_FRAMES` frames (the kernel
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


def _f64(a) -> np.ndarray:
    """``a`` as a C-contiguous, writable float64 array (copied only if needed), so that the
    kernel is compiled for one signature (numba types read-only arrays apart)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()


def _solve_chunk(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, default_q3: np.ndarray | None,
                 out: BatchSolution, start: int) -> list[InvalidInputError]:
    """Solve one chunk into frames ``start:start+N`` of ``out``; return its input errors
    (frame indices of the whole batch). Prepares the rays and rotations in numpy, then
    :func:`armpose.kernel.solve_frames` does the rest."""
    errors = [InvalidInputError(e.field, e.reason, frame=e.frame + start) for e in inp.validate()]
    n = inp.n
    low_conf = (inp.elbow_confidence < options.min_confidence) | (inp.wrist_confidence < options.min_confidence)
    shoulder, l1, l2, elbow_px, wrist_px = (inp.shoulder_in_camera_m, inp.upper_arm_m, inp.forearm_m,
                                            inp.elbow_px, inp.wrist_px)
    pre_status = np.zeros(n, np.int8)  # 0: solve; else the frame's status, and no candidate
    if errors or low_conf.any():  # harmless placeholders, so that nothing below meets NaN or zero
        bad = np.zeros(n, bool)
        bad[[e.frame - start for e in errors]] = True
        skip = bad | low_conf
        shoulder = np.where(skip[:, None], np.array([0.0, 0.0, 1.0]), shoulder)
        l1, l2 = np.where(skip, 0.5, l1), np.where(skip, 0.5, l2)
        elbow_px, wrist_px = np.where(skip[:, None], 0.0, elbow_px), np.where(skip[:, None], 0.0, wrist_px)
        pre_status[low_conf] = FrameStatus.LOW_CONFIDENCE
        pre_status[bad] = FrameStatus.INVALID_INPUT
    camera = inp.camera
    rays = camera.pixels_to_rays(np.concatenate((elbow_px, wrist_px)))  # one call: (2N, 3)
    rot = inp.R_camera_body
    if n > 1 and bool(np.all(rot == rot[:1])):  # usually one rotation for all: the kernel reads row 0
        rot = rot[:1]
    torso_from_cam, base_from_cam = _arm_rotations(rot, inp.side, spec)
    kernel.solve_frames(
        start, _f64(rays[:n]), _f64(rays[n:]), _f64(shoulder), _f64(l1), _f64(l2), _f64(torso_from_cam),
        _f64(base_from_cam), np.empty(0) if default_q3 is None else _f64(default_q3), pre_status,
        _f64(spec.theta_offset_rad), _f64(spec.lower_rad), _f64(spec.upper_rad), _f64(spec.comfort_q_rad),
        2.0 / float(camera.fx_px + camera.fy_px), float(options.pixel_sigma_px), float(options.limit_margin_sigmas),
        float(options.miss_tolerance_sigmas), bool(options.keep_wrist_misses), float(options.double_root_tol_m),
        float(options.straight_arm_tol_rad), float(options.weight_limit), float(options.weight_comfort),
        float(options.weight_geometry),
        out.status, out.valid, out.elbow_in_camera_m, out.wrist_in_camera_m, out.elbow_in_torso_m,
        out.wrist_in_torso_m, out.joint_angles_rad, out.ik_branch, out.limit_distance_rad, out.flags,
        out.elbow_miss_m, out.wrist_miss_m, out.elbow_incidence, out.wrist_incidence, out.cost,
        out.total_cost, out.plausible, out.order, out.count)
    return errors
