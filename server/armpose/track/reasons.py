"""Why a frame has no chosen posture, in words: which keypoint was missing, or which ray
missed which sphere and by how much (issue 12: every NO_CANDIDATE frame says why)."""

from __future__ import annotations

import numpy as np

from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.scene.rays import intersect_rays
from armpose.solver.solution import BatchSolution


def _mm(x: float) -> str:
    return f"{1000 * x:.0f} mm"


def frame_reasons(inp: BatchInput, solution: BatchSolution, chosen: np.ndarray, options: SolveOptions) -> list[str]:
    """(N,) one line per frame without a chosen candidate, "" for the others."""
    out = [""] * inp.n
    errors = {e.frame: e for e in solution.errors}
    bad = np.flatnonzero(chosen < 0)
    if bad.size == 0:
        return out
    cam = inp.camera
    metres_per_px = 2.0 / (cam.fx_px + cam.fy_px)
    d_e = cam.pixels_to_rays(inp.elbow_px[bad])
    d_w = cam.pixels_to_rays(inp.wrist_px[bad])
    shoulder, l1, l2 = inp.shoulder_in_camera_m[bad], inp.upper_arm_m[bad], inp.forearm_m[bad]
    elbow_hits = intersect_rays(d_e, shoulder, l1)
    for k, i in enumerate(bad):
        status = FrameStatus(int(solution.status[i]))
        if status == FrameStatus.INVALID_INPUT:
            out[i] = f"INVALID_INPUT: {errors[i]}" if i in errors else "INVALID_INPUT"
            continue
        if status == FrameStatus.LOW_CONFIDENCE:
            parts = [f"{name} confidence {c:.2f} < {options.min_confidence:g}" if c > 0 else f"{name} absent"
                     for name, c in (("elbow", inp.elbow_confidence[i]), ("wrist", inp.wrist_confidence[i]))
                     if c < options.min_confidence]
            out[i] = "LOW_CONFIDENCE: " + ", ".join(parts)
            continue
        tol = options.miss_tolerance_sigmas * options.pixel_sigma_px * shoulder[k, 2] * metres_per_px
        if elbow_hits.missed[k] and elbow_hits.miss_m[k] > 0:
            out[i] = (f"{status.name}: the elbow ray misses the upper-arm sphere (l1 {_mm(l1[k])}) by "
                      f"{_mm(elbow_hits.miss_m[k])} (tolerance {_mm(tol)})")
            continue
        if not (elbow_hits.near_valid[k] or elbow_hits.far_valid[k]):
            out[i] = f"{status.name}: both elbow roots are behind the camera"
            continue
        misses = []
        for name, lam, valid in (("near", elbow_hits.near[k], elbow_hits.near_valid[k]),
                                 ("far", elbow_hits.far[k], elbow_hits.far_valid[k])):
            if not valid:
                continue
            elbow = lam * d_e[k]
            wrist_hits = intersect_rays(d_w[k], elbow, l2[k])
            if wrist_hits.missed[0]:
                misses.append(f"{name} elbow by {_mm(float(wrist_hits.miss_m[0]))}")
            elif not (wrist_hits.near_valid[0] or wrist_hits.far_valid[0]):
                misses.append(f"{name} elbow: roots behind the camera")
        detail = ("the wrist ray misses the forearm sphere (l2 " + _mm(l2[k]) + ") of the " + " and of the ".join(misses)
                  + f" (tolerance {_mm(tol)})") if misses else "every candidate was eliminated"
        out[i] = f"{status.name}: {detail}"
    return out
