"""ArmPose against the iterative baseline on the same seeded synthetic sequences.

Per sequence (``synthetic.random_scene`` + ``synthetic.gesture_sequence``) and per
Gaussian pixel noise σ, the same noisy elbow and wrist pixels go to:

- ``ArmPose single-frame``: :func:`armpose.solver.batch.solve_batch` over the whole sequence
  (vectorised), best-ranked candidate of each frame;
- ``ArmPose 1 frame/call``: the same answers, timed with one ``solve_batch`` call per
  frame (what a streaming caller pays);
- ``ArmPose viterbi`` / ``ArmPose greedy``: ``armpose.sequence.decode`` when that module
  is importable (solve + decode timed together);
- ``iterative LM``: ``armpose.evaluation.iterative`` (warm start, comfort and random
  starts, see its docstring), frame after frame.

Metrics: elbow and wrist 3D error against the truth [mm] (mean, 95th percentile);
top-1 branch accuracy, where the true branch of a frame is the ArmPose candidate
nearest the true posture at that frame's noisy input, and a method is right when its
answer is that candidate (for the baseline: when the candidate nearest its answer is
the true one); frames/s; and the speed ratio to ``ArmPose single-frame`` in the same run.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from armpose.solver.batch import solve_batch
from armpose.evaluation import iterative as baseline_mod
from armpose.evaluation.metrics import error_summary, nearest_slot, take_slot
from armpose.solver.inputs import SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.synthetic import add_noise, gesture_sequence, random_scene

DEFAULT_SIGMAS_PX = (0.0, 1.0, 2.0, 5.0, 10.0)
REFERENCE_METHOD = "ArmPose single-frame"


@dataclass
class MethodStats:
    """Accumulated per-frame results of one method at one σ."""

    elbow_mm: list[np.ndarray] = field(default_factory=list)
    wrist_mm: list[np.ndarray] = field(default_factory=list)
    top1: list[np.ndarray] = field(default_factory=list)
    seconds: float = 0.0
    frames: int = 0

    def add(self, elbow_mm: np.ndarray, wrist_mm: np.ndarray, top1: np.ndarray, seconds: float) -> None:
        self.elbow_mm.append(elbow_mm)
        self.wrist_mm.append(wrist_mm)
        self.top1.append(top1)
        self.seconds += seconds
        self.frames += len(top1)

    def row(self) -> dict[str, float]:
        e_mean, e_p95 = error_summary(np.concatenate(self.elbow_mm))
        w_mean, w_p95 = error_summary(np.concatenate(self.wrist_mm))
        return {"elbow_mean_mm": e_mean, "elbow_p95_mm": e_p95, "wrist_mean_mm": w_mean,
                "wrist_p95_mm": w_p95, "top1": float(np.mean(np.concatenate(self.top1))),
                "frames_per_s": self.frames / self.seconds if self.seconds > 0 else float("inf"),
                "frames": self.frames}


@dataclass
class CompareResult:
    """Rows keyed by (method, σ), plus the settings of the run."""

    stats: dict[tuple[str, float], MethodStats]
    sigmas_px: tuple[float, ...]
    methods: list[str]
    n_sequences: int
    n_frames: int
    seed: int
    notes: list[str] = field(default_factory=list)

    def rows(self) -> list[dict]:
        """One dict per (σ, method), with the speed ratio to the reference at the same σ."""
        out = []
        for sigma in self.sigmas_px:
            ref = self.stats[(REFERENCE_METHOD, sigma)].row()["frames_per_s"]
            for m in self.methods:
                if (m, sigma) not in self.stats:
                    continue
                row = {"sigma_px": sigma, "method": m, **self.stats[(m, sigma)].row()}
                row["speed_vs_armpose"] = row["frames_per_s"] / ref
                out.append(row)
        return out


def sequence_decoders() -> tuple[dict, list[str]]:
    """``{name: decode}`` for the sequence decoder's methods when ``armpose.sequence`` exists."""
    try:
        from armpose.sequence import decode  # another engineer's module; optional here
    except ImportError as exc:
        return {}, [f"armpose.sequence not importable ({exc}); sequence decoders skipped"]
    return {"viterbi": decode, "greedy": decode}, []


def slots_from_decoded(result, n: int) -> np.ndarray:
    """(n,) chosen slot per frame from whatever ``decode`` returns (array, or an object
    with ``slots`` / ``slot`` / ``path`` / ``order``)."""
    if isinstance(result, np.ndarray) or isinstance(result, (list, tuple)):
        return np.asarray(result, dtype=int).reshape(n)
    for name in ("slots", "slot", "path", "chosen_slot", "best_slot", "states"):
        if hasattr(result, name):
            return np.asarray(getattr(result, name), dtype=int).reshape(n)
    if hasattr(result, "order"):
        return np.asarray(result.order)[:, 0].astype(int)
    raise TypeError(f"cannot read slots from decode() result of type {type(result).__name__}")


def run_compare(spec: ArmModelSpec, n_sequences: int = 8, n_frames: int = 120,
                sigmas_px=DEFAULT_SIGMAS_PX, seed: int = 0, progress: bool = True,
                baseline_settings=None, include_decoders: bool = True) -> CompareResult:
    """Run every method on the same seeded sequences and noise draws."""
    from tqdm import tqdm

    settings = baseline_settings or baseline_mod.LMSettings()
    decoders, notes = sequence_decoders() if include_decoders else ({}, [])
    methods = [REFERENCE_METHOD, "ArmPose 1 frame/call"] + [f"ArmPose {m}" for m in decoders] + ["iterative LM"]
    stats: dict[tuple[str, float], MethodStats] = {}
    sigmas = tuple(float(s) for s in sigmas_px)
    failed: set[str] = set()
    bar = tqdm(total=n_sequences * len(sigmas), desc="compare (sequences × σ)", disable=not progress)
    for s in range(n_sequences):
        rng = np.random.default_rng([seed, s])
        scene = random_scene(rng)
        times, q = gesture_sequence(rng, spec, n_frames)
        elbow_true, wrist_true = scene.points_in_camera(spec, q)
        e_clean, w_clean = scene.camera.project(elbow_true), scene.camera.project(wrist_true)
        for sigma in sigmas:
            noise_rng = np.random.default_rng([seed, s, int(round(sigma * 1000))])
            e_px, w_px = add_noise(noise_rng, e_clean, sigma), add_noise(noise_rng, w_clean, sigma)
            # Wrist misses kept, as the sequence decoders want (docs/SEQUENCES.md); they rank
            # last, and greedy ignores them.
            options = SolveOptions(pixel_sigma_px=max(sigma, 1.0), keep_wrist_misses=True)
            inp = scene.batch_input(e_px, w_px)

            t0 = time.perf_counter()
            sol = solve_batch(spec, inp, options)
            elapsed = time.perf_counter() - t0
            true_slot = nearest_slot(sol, elbow_true, wrist_true)

            def record(method: str, slot: np.ndarray, seconds: float, sol=sol, true_slot=true_slot) -> None:
                e = np.linalg.norm(take_slot(sol.elbow_in_camera_m, slot) - elbow_true, axis=1) * 1e3
                w = np.linalg.norm(take_slot(sol.wrist_in_camera_m, slot) - wrist_true, axis=1) * 1e3
                stats.setdefault((method, sigma), MethodStats()).add(e, w, (slot == true_slot) & (slot >= 0), seconds)

            best = sol.order[:, 0].astype(int)
            record(REFERENCE_METHOD, best, elapsed)

            t0 = time.perf_counter()
            for i in range(n_frames):
                one = scene.batch_input(e_px[i:i + 1], w_px[i:i + 1])
                solve_batch(spec, one, options)
            record("ArmPose 1 frame/call", best, time.perf_counter() - t0)

            for name, decode in decoders.items():
                method = f"ArmPose {name}"
                if method in failed:
                    continue
                try:
                    t0 = time.perf_counter()
                    sol_d = solve_batch(spec, inp, replace(options, covariance=True))  # the decoders weigh by it
                    slots = slots_from_decoded(decode(spec, sol_d, times, method=name), n_frames)
                    record(method, slots, time.perf_counter() - t0)
                except Exception as exc:  # noqa: BLE001 - an optional module under construction
                    failed.add(method)
                    notes.append(f"{method} skipped: {type(exc).__name__}: {exc}")

            base = baseline_mod.IterativeBaseline.from_scene(spec, scene, settings, seed=seed * 1000 + s)
            t0 = time.perf_counter()
            fit = base.fit_sequence(e_px, w_px)
            seconds = time.perf_counter() - t0
            e = np.linalg.norm(fit.elbow_in_camera_m - elbow_true, axis=1) * 1e3
            w = np.linalg.norm(fit.wrist_in_camera_m - wrist_true, axis=1) * 1e3
            branch = nearest_slot(sol, fit.elbow_in_camera_m, fit.wrist_in_camera_m)
            stats.setdefault(("iterative LM", sigma), MethodStats()).add(e, w, (branch == true_slot) & (branch >= 0),
                                                                         seconds)
            bar.update(1)
    bar.close()
    for m in failed:
        methods.remove(m)
        for sigma in sigmas:
            stats.pop((m, sigma), None)
    return CompareResult(stats=stats, sigmas_px=sigmas, methods=methods, n_sequences=n_sequences,
                         n_frames=n_frames, seed=seed, notes=notes)


COLUMNS = ["sigma_px", "method", "elbow_mean_mm", "elbow_p95_mm", "wrist_mean_mm", "wrist_p95_mm",
           "top1", "frames_per_s", "speed_vs_armpose", "frames"]


def write_csv(result: CompareResult, path: Path) -> None:
    """All rows of :meth:`CompareResult.rows` as CSV."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for row in result.rows():
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def markdown(result: CompareResult) -> str:
    """The comparison as a markdown table."""
    lines = ["| σ [px] | method | elbow mean [mm] | elbow p95 [mm] | wrist mean [mm] | wrist p95 [mm] "
             "| top-1 | frames/s | speed vs ArmPose |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result.rows():
        lines.append(f"| {r['sigma_px']:g} | {r['method']} | {r['elbow_mean_mm']:.1f} | {r['elbow_p95_mm']:.1f} | "
                     f"{r['wrist_mean_mm']:.1f} | {r['wrist_p95_mm']:.1f} | {100 * r['top1']:.1f}% | "
                     f"{r['frames_per_s']:,.0f} | {r['speed_vs_armpose']:.2g}× |")
    return "\n".join(lines) + "\n"
