"""Seeded synthetic sequences with known truth, and the metrics of SPEC §11.

Shared by the tests and ``benchmarks/disambiguation.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from armpose.solver.batch import solve_batch
from armpose.solver.inputs import SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.solver.solution import BatchSolution
from armpose.synthetic import Scene, add_noise, gesture_sequence, random_scene


@dataclass
class SyntheticSequence:
    """One recording: truth, noisy keypoints and the solver's candidates.

    Attributes:
        scene: camera and person.
        timestamps_s: (T,) [s].
        q_true: (T, 4) true joint angles [rad].
        elbow_true, wrist_true: (T, 3) true points, camera frame [m].
        solution: the solver's output on the noisy keypoints.
        true_slot: (T,) valid slot nearest the truth (-1 when no slot is valid).
        slot_error_m: (T, 4) mean of elbow and wrist distance to the truth per slot [m].
    """

    scene: Scene
    timestamps_s: np.ndarray
    q_true: np.ndarray
    elbow_true: np.ndarray
    wrist_true: np.ndarray
    solution: BatchSolution
    true_slot: np.ndarray
    slot_error_m: np.ndarray


def solve_sequence(spec: ArmModelSpec, scene: Scene, timestamps_s: np.ndarray, q: np.ndarray, sigma_px: float,
                   rng: np.random.Generator, options: SolveOptions | None = None,
                   covariance: bool = True) -> SyntheticSequence:
    """Project a joint trajectory, add Gaussian pixel noise σ [px], solve (telling the solver
    ``pixel_sigma_px = σ``, keeping wrist misses as the sequence decoders want, with
    covariances unless ``covariance`` is False), label the truth."""
    elbow, wrist = scene.points_in_camera(spec, q)
    elbow_px = add_noise(rng, scene.camera.project(elbow), sigma_px)
    wrist_px = add_noise(rng, scene.camera.project(wrist), sigma_px)
    opts = options or SolveOptions(pixel_sigma_px=sigma_px, keep_wrist_misses=True)
    inp = scene.batch_input(elbow_px, wrist_px)
    sol = solve_batch(spec, inp, replace(opts, covariance=covariance))
    err = 0.5 * (np.linalg.norm(sol.elbow_in_camera_m - elbow[:, None], axis=-1)
                 + np.linalg.norm(sol.wrist_in_camera_m - wrist[:, None], axis=-1))
    masked = np.where(sol.valid, err, np.inf)
    true_slot = np.where(sol.valid.any(axis=1), np.argmin(masked, axis=1), -1)
    return SyntheticSequence(scene, timestamps_s, q, elbow, wrist, sol, true_slot, err)


def gesture_recording(spec: ArmModelSpec, seed: int, n_frames: int = 100, fps: float = 30.0, sigma_px: float = 0.0,
                      jitter_timestamps: bool = False, covariance: bool = True) -> SyntheticSequence:
    """A seeded gesture sequence (synthetic.gesture_sequence) in a random scene."""
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    t, q = gesture_sequence(rng, spec, n_frames, fps, jitter_timestamps=jitter_timestamps)
    return solve_sequence(spec, scene, t, q, sigma_px, rng, covariance=covariance)


def score(seq: SyntheticSequence, slots: np.ndarray, recall_tol_m: float = 0.05) -> dict[str, float]:
    """Top-1 accuracy, recall and mean 3D error [mm] of a slot choice on one sequence.

    top1: fraction of frames whose chosen slot is the true slot (frames without a valid
    slot count as wrong). recall: fraction of frames where some candidate lies within
    ``recall_tol_m`` of the truth (independent of the decoder). error_mm: mean over
    frames with a choice of the chosen candidate's mean elbow/wrist error.
    """
    n = len(slots)
    chosen = slots >= 0
    top1 = float(np.mean((slots == seq.true_slot) & chosen))
    best = np.where(seq.solution.valid, seq.slot_error_m, np.inf).min(axis=1)
    recall = float(np.mean(best < recall_tol_m))
    idx = np.flatnonzero(chosen)
    err = seq.slot_error_m[idx, slots[idx]] if idx.size else np.array([np.nan])
    return {"top1": top1, "recall": recall, "error_mm": float(np.mean(err) * 1e3), "frames": n}


RUN_CLASSES = ((1, 2), (3, 9), (10, None))  # lengths of runs of consecutive wrong frames


def wrong_runs(seq: SyntheticSequence, slots: np.ndarray) -> dict[str, float]:
    """Where a decoder's top-1 misses fall: the fraction of all frames that are wrong inside
    runs of 1–2, 3–9 and ≥ 10 consecutive wrong frames (keys ``runs_1_2``, ``runs_3_9``,
    ``runs_10_``). Short runs are near-tangent flicker, long ones a whole stretch between
    crossings on the wrong branch."""
    wrong = np.concatenate([[False], slots != seq.true_slot, [False]])
    edges = np.flatnonzero(np.diff(wrong.astype(np.int8)))
    lengths = edges[1::2] - edges[::2]
    out = {}
    for lo, hi in RUN_CLASSES:
        keep = (lengths >= lo) & (lengths <= (hi if hi is not None else lengths.max(initial=0)))
        out[f"runs_{lo}_{hi if hi is not None else ''}"] = float(lengths[keep].sum() / max(len(slots), 1))
    return out

