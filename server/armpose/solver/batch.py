"""The batch solver: N frames at once (SPEC §4–§7).

Pipeline per frame: rays through the elbow and wrist pixels → elbow roots on the
sphere (shoulder, l1) → for each, wrist roots on the sphere (elbow, l2) → four slots
(elbow root × wrist root) → joint angles of every IK branch → limits, comfort,
geometry → ranking. Validation, placeholders for skipped frames, rays and rotations are
prepared here in numpy; the rest is the compiled kernel :func:`armpose.solver.kernel.solve_frames`.
The per-frame Pinocchio oracle (tests/oracle) computes the same independently; tests hold
the two to 1e-9.
"""

from __future__ import annotations

import numpy as np

from armpose.errors import InvalidInputError
from armpose.model.spec import ArmModelSpec
from armpose.solver import kernel
from armpose.solver.kernel import f64, kernel_rotations
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.solution import BatchSolution
from armpose.solver.threads import CHUNK_FRAMES, over_chunks
from armpose.solver.uncertainty import propagate

__all__ = ["CHUNK_FRAMES", "solve_batch"]

def solve_batch(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
                default_q3: np.ndarray | None = None, threads: int | None = None) -> BatchSolution:
    """Solve N frames; bad frames are reported in ``errors`` and get no candidate.

    Args:
        spec: the arm model.
        inp: the frames (validated here, per frame).
        options: noise level, tolerances, cost weights; ``options.covariance`` also fills
            each candidate's 3D covariance (armpose.solver.uncertainty).
        default_q3: (N,) humeral rotation to use where it is unobservable (straight arm),
            e.g. the previous frame's [rad]; default: the middle of its range.
        threads: worker threads over chunks of :data:`~armpose.solver.threads.CHUNK_FRAMES`
            frames (the kernel releases the GIL); default: ``os.cpu_count()``, at most 4.
    """
    n = inp.n
    out = BatchSolution.allocate(n)
    q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)

    def run(a: int, b: int) -> list[InvalidInputError]:
        part = inp if (a, b) == (0, n) else inp.slice(a, b)
        return _solve_chunk(spec, part, options, None if q3 is None else q3[a:b], out, a)

    out.errors = [e for errors in over_chunks(n, run, threads) for e in errors]
    if options.covariance:  # SPEC §10: first-order propagation of pixel_sigma_px
        out.elbow_covariance_m2, out.wrist_covariance_m2 = propagate(spec, inp, options, out, default_q3,
                                                                     threads=threads)
    return out


def _solve_chunk(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, default_q3: np.ndarray | None,
                 out: BatchSolution, start: int) -> list[InvalidInputError]:
    """Solve one chunk into frames ``start:start+N`` of ``out``; return its input errors
    (frame indices of the whole batch). Prepares the rays and rotations in numpy, then
    :func:`armpose.solver.kernel.solve_frames` does the rest."""
    errors = [InvalidInputError(e.field, e.reason, frame=e.frame + start) for e in inp.validate()]
    n = inp.n
    low_conf = (inp.elbow_confidence < options.min_confidence) | (inp.wrist_confidence < options.min_confidence)
    pre_status = np.zeros(n, np.int8)  # 0: solve; else the frame's status, and no candidate
    skip = None
    if errors or low_conf.any():
        bad = np.zeros(n, bool)
        bad[[e.frame - start for e in errors]] = True
        skip = bad | low_conf
        pre_status[low_conf] = FrameStatus.LOW_CONFIDENCE
        pre_status[bad] = FrameStatus.INVALID_INPUT
    shoulder, l1, l2, elbow_px, wrist_px = inp.placeholders(skip)
    rays = inp.camera.pixels_to_rays(np.concatenate((elbow_px, wrist_px)))  # one call: (2N, 3)
    kernel.solve_frames(start, f64(rays[:n]), f64(rays[n:]), f64(shoulder), f64(l1), f64(l2),
                        *kernel_rotations(inp.R_camera_body, inp.side, spec),
                        np.empty(0) if default_q3 is None else f64(default_q3),
                        pre_status, kernel.model_array(spec), kernel.params_array(inp.camera, options), out.arrays())
    return errors
