"""The paper's robustness study (§2.5, §4.3, fig. 7a), reproduced on a synthetic scene.

Set-up, with the paper's proportions: a 720×576 camera (the paper's PAL camcorder) with
f = 1000 px and the shoulder 3 m away, so a 0.30 m upper arm and a 0.27 m forearm are
at most 100 and 90 px long in the image, and a 9 cm thick arm is 30 px thick. The
shoulder is known exactly (as in the paper's §2.5); the elbow and wrist pixels get
noise uniform in direction with a magnitude uniform in [0, A] (``synthetic.add_noise``,
kind ``"uniform"``), A = 1 … 64 px.

Reference: for each posture, the noise-free solution's candidate nearest the true
posture. With noise the same branch is followed: the noisy candidate nearest (elbow and
wrist together) to the noise-free reference. The error is the absolute difference per
camera axis (X right, Y down, Z depth) of the elbow and of the wrist [mm], averaged
over postures and trials. The solver runs with ``pixel_sigma_px = A``, so a noisy ray
that misses its sphere by a graze keeps its Δ = 0 fallback, as the paper proposes.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armpose.solver.batch import solve_batch
from armpose.camera import Camera
from armpose.solver.flags import CandidateFlag
from armpose.solver.inputs import SolveOptions
from armpose.evaluation.metrics import LineFit, fit_line, nearest_slot, take_slot
from armpose.model.spec import ArmModelSpec
from armpose.synthetic import Scene, add_noise, random_postures, yaw_rotation

DEFAULT_AMPLITUDES_PX = (1, 2, 4, 8, 12, 16, 24, 32, 40, 48, 56, 64)
INCIDENCE_BINS = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
JOINTS = ("elbow", "wrist")
AXES = ("X", "Y", "Z")


def paper_scene(spec: ArmModelSpec) -> Scene:
    """The fig. 7 scene: ~100 px segments, ~30 px arm thickness, person facing the camera."""
    camera = Camera(fx_px=1000.0, fy_px=1000.0, cx_px=360.0, cy_px=288.0, width_px=720, height_px=576)
    return Scene(camera=camera, shoulder_in_camera_m=np.array([-0.15, -0.05, 3.0]),
                 R_camera_body=yaw_rotation(0.0), upper_arm_m=0.30, forearm_m=0.27)


@dataclass
class RobustnessResult:
    """Errors of the study.

    Attributes:
        amplitudes_px: (A,) noise amplitudes [px].
        abs_error_mm: (A, P·T, 2, 3) |error| per trial, joint (elbow, wrist), axis [mm];
            NaN where the followed branch has no candidate.
        incidence: (P·T, 2) noise-free incidence of the elbow and wrist rays (|cos|).
        missed_fraction: (A,) fraction of trials whose followed candidate used a Δ<0 fallback.
        lost_fraction: (A,) fraction of trials with no candidate at all.
        n_postures, n_trials: sizes.
        segment_px: (2,) longest image length of the upper arm and forearm [px].
    """

    amplitudes_px: np.ndarray
    abs_error_mm: np.ndarray
    incidence: np.ndarray
    missed_fraction: np.ndarray
    lost_fraction: np.ndarray
    n_postures: int
    n_trials: int
    segment_px: np.ndarray
    fits: dict[tuple[str, str], LineFit] = field(default_factory=dict)

    def mean_abs_mm(self) -> np.ndarray:
        """(A, 2, 3) mean |error| per amplitude, joint and axis [mm]."""
        return np.nanmean(self.abs_error_mm, axis=1)

    def median_abs_mm(self) -> np.ndarray:
        """(A, 2, 3) median |error| [mm]."""
        return np.nanmedian(self.abs_error_mm, axis=1)

    def incidence_table(self, max_amplitude_px: float = 16.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Error per pixel of noise by noise-free incidence bin, amplitudes ≤ ``max_amplitude_px``.

        Returns:
            counts (B, 2), mean (B, 2, 3) and median (B, 2, 3) of |error| / A [mm/px],
            bins :data:`INCIDENCE_BINS`, each joint binned by its own ray's incidence.
        """
        pick = self.amplitudes_px <= max_amplitude_px
        per_px = self.abs_error_mm[pick] / self.amplitudes_px[pick, None, None, None]   # (a, M, 2, 3)
        edges = np.asarray(INCIDENCE_BINS)
        nb = len(edges) - 1
        counts, mean, median = np.zeros((nb, 2), int), np.full((nb, 2, 3), np.nan), np.full((nb, 2, 3), np.nan)
        for j in range(2):
            which = np.clip(np.digitize(self.incidence[:, j], edges) - 1, 0, nb - 1)
            for b in range(nb):
                sel = per_px[:, which == b, j, :].reshape(-1, 3)
                sel = sel[np.isfinite(sel).all(axis=1)]
                counts[b, j] = len(sel)
                if len(sel):
                    mean[b, j], median[b, j] = sel.mean(axis=0), np.median(sel, axis=0)
        return counts, mean, median


def run_robustness(spec: ArmModelSpec, n_postures: int = 300, n_trials: int = 20,
                   amplitudes_px=DEFAULT_AMPLITUDES_PX, seed: int = 0, progress: bool = True) -> RobustnessResult:
    """Run the study: ``n_postures`` random postures within the limits × ``n_trials`` noise draws."""
    from tqdm import tqdm

    rng = np.random.default_rng(seed)
    scene = paper_scene(spec)
    q = random_postures(rng, spec, n_postures, margin_rad=0.05)
    elbow_true, wrist_true = scene.points_in_camera(spec, q)
    elbow_px, wrist_px = scene.camera.project(elbow_true), scene.camera.project(wrist_true)

    clean = solve_batch(spec, scene.batch_input(elbow_px, wrist_px), SolveOptions())
    ref_slot = nearest_slot(clean, elbow_true, wrist_true)
    keep = ref_slot >= 0
    ref_elbow = np.repeat(take_slot(clean.elbow_in_camera_m, ref_slot)[keep], n_trials, axis=0)
    ref_wrist = np.repeat(take_slot(clean.wrist_in_camera_m, ref_slot)[keep], n_trials, axis=0)
    incidence = np.stack([take_slot(clean.elbow_incidence, ref_slot)[keep],
                          take_slot(clean.wrist_incidence, ref_slot)[keep]], axis=1).repeat(n_trials, axis=0)
    e_px = np.repeat(elbow_px[keep], n_trials, axis=0)
    w_px = np.repeat(wrist_px[keep], n_trials, axis=0)

    amplitudes = np.asarray(amplitudes_px, dtype=float)
    errors = np.full((len(amplitudes), len(e_px), 2, 3), np.nan)
    missed, lost = np.zeros(len(amplitudes)), np.zeros(len(amplitudes))
    missed_bits = np.uint32(CandidateFlag.ELBOW_RAY_MISSED | CandidateFlag.WRIST_RAY_MISSED)
    for a, amp in enumerate(tqdm(amplitudes, desc="robustness (noise amplitudes)", disable=not progress)):
        noisy = solve_batch(spec, scene.batch_input(add_noise(rng, e_px, amp, "uniform"),
                                                    add_noise(rng, w_px, amp, "uniform")),
                            SolveOptions(pixel_sigma_px=float(amp)))
        slot = nearest_slot(noisy, ref_elbow, ref_wrist)
        errors[a, :, 0] = np.abs(take_slot(noisy.elbow_in_camera_m, slot) - ref_elbow) * 1e3
        errors[a, :, 1] = np.abs(take_slot(noisy.wrist_in_camera_m, slot) - ref_wrist) * 1e3
        found = slot >= 0
        flags = noisy.flags[np.arange(len(slot)), np.maximum(slot, 0)]
        missed[a] = float(np.mean(found & ((flags & missed_bits) != 0)))
        lost[a] = float(np.mean(~found))

    longest = np.array([spec_len * scene.camera.fx_px / scene.shoulder_in_camera_m[2]
                        for spec_len in (scene.upper_arm_m, scene.forearm_m)])
    result = RobustnessResult(amplitudes_px=amplitudes, abs_error_mm=errors, incidence=incidence,
                              missed_fraction=missed, lost_fraction=lost, n_postures=int(keep.sum()),
                              n_trials=n_trials, segment_px=longest)
    means = result.mean_abs_mm()
    for j, joint in enumerate(JOINTS):
        for k, axis in enumerate(AXES):
            result.fits[(joint, axis)] = fit_line(amplitudes, means[:, j, k])
    return result


def write_csv(result: RobustnessResult, path: Path) -> None:
    """One row per amplitude, joint and axis: mean, median, 95th percentile of |error| [mm]."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["amplitude_px", "joint", "axis", "mean_abs_mm", "median_abs_mm", "p95_abs_mm",
                    "n", "missed_fraction", "lost_fraction"])
        for a, amp in enumerate(result.amplitudes_px):
            for j, joint in enumerate(JOINTS):
                for k, axis in enumerate(AXES):
                    e = result.abs_error_mm[a, :, j, k]
                    e = e[np.isfinite(e)]
                    w.writerow([f"{amp:g}", joint, axis, f"{e.mean():.3f}", f"{np.median(e):.3f}",
                                f"{np.percentile(e, 95):.3f}", len(e), f"{result.missed_fraction[a]:.4f}",
                                f"{result.lost_fraction[a]:.4f}"])


def markdown(result: RobustnessResult) -> str:
    """The study as markdown: the error table, the line fits and the incidence table."""
    means = result.mean_abs_mm()
    lines = ["| noise A [px] | elbow X | elbow Y | elbow Z | wrist X | wrist Y | wrist Z | Δ<0 fallback | no candidate |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for a, amp in enumerate(result.amplitudes_px):
        cells = " | ".join(f"{means[a, j, k]:.1f}" for j in range(2) for k in range(3))
        lines.append(f"| {amp:g} | {cells} | {100 * result.missed_fraction[a]:.1f}% | "
                     f"{100 * result.lost_fraction[a]:.2f}% |")
    lines += ["", "Mean |error| [mm] per camera axis (X right, Y down, Z depth).", "",
              "| joint | axis | slope [mm/px] | intercept [mm] | R² (line, A = 1…64 px) |",
              "|---|---|---:|---:|---:|"]
    for (joint, axis), fit in result.fits.items():
        lines.append(f"| {joint} | {axis} | {fit.slope:.2f} | {fit.intercept:.1f} | {fit.r2:.4f} |")
    counts, mean, median = result.incidence_table()
    lines += ["", "Error per pixel of noise [mm/px] by the ray's noise-free incidence on its sphere "
              "(|cos| between ray and normal; 0 = tangent), pooled over A ≤ 16 px "
              "(median, mean in brackets):", "",
              "| incidence | elbow n | elbow X | elbow Y | elbow Z | wrist n | wrist X | wrist Y | wrist Z |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    edges = INCIDENCE_BINS
    for b in range(len(edges) - 1):
        cells = []
        for j in range(2):
            cells.append(str(counts[b, j]))
            cells += [f"{median[b, j, k]:.2f} ({mean[b, j, k]:.2f})" for k in range(3)]
        lines.append(f"| [{edges[b]:.2f}, {edges[b + 1]:.2f}) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
