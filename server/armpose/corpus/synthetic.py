"""Synthetic corpora for tests and benchmarks: seeded gesture sequences written as JSON
solve requests (the schema of ``armpose solve``), one file per sequence."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from armpose.camera import Camera
from armpose.model.spec import ArmModelSpec
from armpose.synthetic import add_noise, gesture_sequence, random_scene


def camera_json(camera: Camera) -> dict:
    """A camera in the JSON request schema (docs/JSON.md)."""
    return {"fx_px": camera.fx_px, "fy_px": camera.fy_px, "cx_px": camera.cx_px, "cy_px": camera.cy_px,
            "skew_px": camera.skew_px, "distortion": list(camera.distortion), "width_px": camera.width_px,
            "height_px": camera.height_px}


def synthetic_request(spec: ArmModelSpec, seed: int, n_frames: int, sigma_px: float = 1.0) -> dict:
    """One sequence (a random scene, a minimum-jerk gesture, Gaussian pixel noise) as a
    JSON request with ``timestamp_s`` on every frame."""
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, side="left" if seed % 2 else "right")
    times, q = gesture_sequence(rng, spec, n_frames, jitter_timestamps=True)
    elbow, wrist = scene.points_in_camera(spec, q)
    elbow_px = add_noise(rng, scene.camera.project(elbow), sigma_px)
    wrist_px = add_noise(rng, scene.camera.project(wrist), sigma_px)
    shoulder = {"position_in_camera_m": scene.shoulder_in_camera_m.tolist()}
    return {
        "camera": camera_json(scene.camera), "side": scene.side,
        "upper_arm_m": scene.upper_arm_m, "forearm_m": scene.forearm_m,
        "R_camera_body": scene.R_camera_body.tolist(),
        "frames": [{"elbow_px": e.tolist(), "wrist_px": w.tolist(), "shoulder": shoulder, "timestamp_s": float(t)}
                   for e, w, t in zip(elbow_px, wrist_px, times)],
    }


def write_synthetic_corpus(directory: str | Path, spec: ArmModelSpec, n_sequences: int,
                           frames: tuple[int, int] = (30, 90), seed: int = 0) -> list[Path]:
    """Write ``n_sequences`` files ``seq00000.json``...; lengths drawn in ``frames`` (inclusive)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    lengths = np.random.default_rng(seed).integers(frames[0], frames[1] + 1, n_sequences)
    paths = []
    for i, n in enumerate(lengths):
        path = out / f"seq{i:05d}.json"
        path.write_text(json.dumps(synthetic_request(spec, seed * 1_000_003 + i, int(n))), encoding="utf-8")
        paths.append(path)
    return paths
