"""Scene estimation on synthetic whole-body scenes: the arms solved with the scene
ESTIMATED from the 2D keypoints (armpose.track.run_track) against the same keypoints
solved with the TRUE scene (shoulders, lengths, torso rotation), both decoded by Viterbi.

Scenes (armpose.scene.synthetic, seeded): a person 2–3 m away turning ±30° about the
vertical, gesture-like motion of both arms, Gaussian keypoint noise σ, 2 % label swaps;
the scale hint is the shoulder width (true + N(0, 1 cm)) or the body height
(torso / 0.28 × (1 + N(0, 5 %)) + N(0, 2 cm): a person's torso is not exactly 0.28 of their
height).

    python benchmarks/scene_estimation.py [--scenes 6] [--frames 300] [--sigmas 2,5]

Prints per σ and hint: mean elbow and wrist error [mm] (estimated / given, and their
ratio; target ≤ 1.3 at σ 5), mean |length error| [mm] (target ≤ 10), the estimated
errors after the best single scale about the camera centre (what is left once the
monocular scale is right), mean torso rotation error [deg] (target ≤ 10), shoulder
error [mm], frames whose swap decisions are all right.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from armpose.api import ArmPose
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.scene import SceneHints
from armpose.scene.synthetic import synthetic_body_track
from armpose.sequence import decode
from armpose.track import TrackOptions, run_track


ANTHROPOMETRIC_SD = 0.05


def _errors(solution, chosen, truth, side):
    rows = np.arange(solution.n)
    e = np.linalg.norm(solution.elbow_in_camera_m[rows, chosen] - truth.points_in_camera_m[f"{side}_elbow"], axis=1)
    w = np.linalg.norm(solution.wrist_in_camera_m[rows, chosen] - truth.points_in_camera_m[f"{side}_wrist"], axis=1)
    ok = chosen >= 0
    return e[ok], w[ok]


def _scale_aligned(arm, truth, side: str) -> np.ndarray:
    """(M,) elbow and wrist errors [m] after the one scale about the camera centre that
    fits the sequence best (monocular scale is the hint's; this shows the rest)."""
    elbow, wrist, _ = arm.chosen_points()
    est = np.concatenate([elbow, wrist])
    true = np.concatenate([truth.points_in_camera_m[f"{side}_elbow"], truth.points_in_camera_m[f"{side}_wrist"]])
    ok = np.isfinite(est).all(1)
    s = float(np.sum(est[ok] * true[ok]) / np.sum(est[ok] * est[ok]))
    return np.linalg.norm(s * est[ok] - true[ok], axis=1)


def run_one(seed: int, sigma: float, hint: str, frames: int, solver: ArmPose) -> dict:
    rng = np.random.default_rng(seed)
    track, truth = synthetic_body_track(rng, solver.spec, n_frames=frames, sigma_px=sigma, swap_rate=0.02,
                                        depth_m=rng.uniform(2.0, 3.0))
    tpl = truth.template
    # A tape measure's errors: 1 cm on the shoulder joint-centre width; 2 cm on the height,
    # and the person's torso/height ratio off the anthropometric 0.28 by N(0, 5 %).
    ratio_error = 1.0 + ANTHROPOMETRIC_SD * rng.standard_normal()
    width_error = 0.01 * rng.standard_normal()
    hints = {"width exact": SceneHints(shoulder_width_m=tpl.shoulder_width_m),
             "width ±1 cm": SceneHints(shoulder_width_m=tpl.shoulder_width_m + width_error),
             "height": SceneHints(height_m=tpl.torso_height_m / 0.28 * ratio_error + 0.02 * rng.standard_normal())}[hint]
    # The comfort ranking on both sides of the comparison: the synthetic gestures are drawn
    # around the comfort posture (armpose.synthetic), and the given-scene rows below decode
    # the solver's own (comfort) ranking; run_track's default (adapted) is for real motion.
    result = run_track(track, truth.camera, TrackOptions(hints=hints, pixel_sigma_px=max(sigma, 1.0), ranking="comfort"))
    out = {"est_e": [], "est_w": [], "giv_e": [], "giv_w": [], "len": [], "shoulder": [], "aligned": []}
    options = SolveOptions(pixel_sigma_px=max(sigma, 1.0), keep_wrist_misses=True, covariance=True)
    fixed = result.scene.track  # the same corrected keypoints for both
    for k, side in enumerate(("right", "left")):
        arm = result.arms[side]
        e, w = _errors(arm.solution, arm.chosen, truth, side)
        out["est_e"].append(e)
        out["est_w"].append(w)
        out["aligned"].append(_scale_aligned(arm, truth, side))
        inp = BatchInput.build(truth.camera, np.nan_to_num(fixed.point(f"{side}_elbow")),
                               np.nan_to_num(fixed.point(f"{side}_wrist")), truth.shoulder_in_camera_m[side],
                               tpl.upper_arm_m[k], tpl.forearm_m[k], R_camera_body=truth.R_camera_body, side=side)
        sol = solver.solve_arrays(inp, options)
        e, w = _errors(sol, decode(solver.spec, sol, result.timestamps_s, "viterbi"), truth, side)
        out["giv_e"].append(e)
        out["giv_w"].append(w)
        lengths = result.scene.lengths[side]
        out["len"] += [abs(lengths.upper_arm_m - tpl.upper_arm_m[k]), abs(lengths.forearm_m - tpl.forearm_m[k])]
        out["shoulder"].append(np.linalg.norm(result.scene.shoulder_in_camera_m[side] - truth.shoulder_in_camera_m[side],
                                              axis=1))
    cos = (np.einsum("nij,nij->n", result.scene.R_camera_body, truth.R_camera_body) - 1) / 2
    out["torso"] = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    out["swaps"] = (int(result.scene.swapped.any(1).sum()), int(truth.swapped.any(1).sum()),
                    int((result.scene.swapped == truth.swapped).all(1).sum()), frames)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", type=int, default=6)
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--sigmas", default="2,5")
    args = p.parse_args(argv)
    solver = ArmPose()
    t0 = time.perf_counter()
    head = ("σ px", "hint", "elbow est/given mm", "ratio", "wrist est/given mm", "ratio", "abs length err mm mean/max",
            "scale-aligned e+w mm", "torso ° mean/p95", "shoulder mm mean", "swap frames right")
    rows = []
    for sigma in (float(s) for s in args.sigmas.split(",")):
        for hint in ("width exact", "width ±1 cm", "height"):
            parts = [run_one(seed, sigma, hint, args.frames, solver) for seed in range(args.scenes)]
            cat = lambda key: np.concatenate([x for p in parts for x in (p[key] if isinstance(p[key], list) else [p[key]])])  # noqa: E731
            ee, ge, ew, gw = (float(np.mean(cat(k))) for k in ("est_e", "giv_e", "est_w", "giv_w"))
            lens = np.array([v for p in parts for v in p["len"]]) * 1000
            torso = cat("torso")
            swaps = np.array([p["swaps"] for p in parts]).sum(0)
            rows.append([f"{sigma:g}", hint, f"{1000 * ee:.0f}/{1000 * ge:.0f}", f"{ee / ge:.2f}",
                         f"{1000 * ew:.0f}/{1000 * gw:.0f}", f"{ew / gw:.2f}", f"{lens.mean():.1f}/{lens.max():.1f}",
                         f"{1000 * np.mean(cat('aligned')):.0f}", f"{torso.mean():.1f}/{np.percentile(torso, 95):.1f}", f"{1000 * np.mean(cat('shoulder')):.0f}",
                         f"{100 * swaps[2] / swaps[3]:.1f}% ({swaps[0]} found, {swaps[1]} true)"])
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    for r in [list(head)] + rows:
        print(" | ".join(c.rjust(w) for c, w in zip(r, widths)))
    print(f"({time.perf_counter() - t0:.0f} s, {args.scenes} scenes × {args.frames} frames per row, both arms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
