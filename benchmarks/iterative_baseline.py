"""Tuning sweep of the iterative baseline (:mod:`armpose.evaluation.iterative`, the
Levenberg–Marquardt fit that ``armpose eval`` compares ArmPose with): accuracy and speed
for a few settings on seeded sequences (σ = 2 px).

    python benchmarks/iterative_baseline.py
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from armpose.evaluation.iterative import IterativeBaseline, LMSettings
from armpose.model.spec import load_model
from armpose.synthetic import add_noise, gesture_sequence, random_scene


def _tuning_sweep() -> None:
    """Print accuracy and speed for a few settings on seeded sequences (σ = 2 px)."""
    spec = load_model()
    grid = {
        "default": LMSettings(),
        "no prior": replace(LMSettings(), prior_weight=0.0),
        "prior 10": replace(LMSettings(), prior_weight=10.0),
        "no temporal": replace(LMSettings(), temporal_weight=0.0),
        "temporal 1000": replace(LMSettings(), temporal_weight=1000.0),
        "0 random starts": replace(LMSettings(), random_starts=0),
        "4 random starts": replace(LMSettings(), random_starts=4),
        "no warm start": replace(LMSettings(), warm_start=False),
        "40 iterations": replace(LMSettings(), max_iterations=40),
        "damping 1e-1": replace(LMSettings(), initial_damping=0.1),
    }
    for name, settings in grid.items():
        rng = np.random.default_rng(7)
        errs, t_total, n_total = [], 0.0, 0
        for _ in range(4):
            scene = random_scene(rng)
            _, q = gesture_sequence(rng, spec, 90)
            elbow, wrist = scene.points_in_camera(spec, q)
            e_px = add_noise(rng, scene.camera.project(elbow), 2.0)
            w_px = add_noise(rng, scene.camera.project(wrist), 2.0)
            base = IterativeBaseline.from_scene(spec, scene, settings, seed=1)
            t0 = time.perf_counter()
            fit = base.fit_sequence(e_px, w_px)
            t_total += time.perf_counter() - t0
            n_total += len(q)
            errs.append(np.linalg.norm(fit.wrist_in_camera_m - wrist, axis=1) * 1e3)
        e = np.concatenate(errs)
        print(f"{name:>16}: wrist mean {e.mean():7.1f} mm  p95 {np.percentile(e, 95):7.1f} mm  "
              f"{n_total / t_total:7.0f} frames/s")


if __name__ == "__main__":
    _tuning_sweep()
