"""The command line: solve JSON in, JSON out; model show/urdf/json."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from armpose import ArmPose
from armpose.io_json import loads_request
from armpose.synthetic import random_postures, random_scene

REPO = Path(__file__).resolve().parents[1]


def run(*args, stdin=""):
    return subprocess.run([sys.executable, "-m", "armpose.cli", *args], input=stdin, capture_output=True,
                          text=True, timeout=120)


def synthetic_request(n=5, seed=0):
    solver = ArmPose()
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    q = random_postures(rng, solver.spec, n)
    elbow, wrist = scene.points_in_camera(solver.spec, q)
    pe, pw = scene.camera.project(elbow), scene.camera.project(wrist)
    cam = scene.camera
    return {
        "camera": {"fx": cam.fx_px, "fy": cam.fy_px, "cx": cam.cx_px, "cy": cam.cy_px},
        "upper_arm_m": scene.upper_arm_m, "forearm_m": scene.forearm_m,
        "torso_rotation": scene.R_camera_body.tolist(),
        "options": {"pixel_sigma_px": 0.0},
        "frames": [{"elbow_px": pe[i].tolist(), "wrist_px": pw[i].tolist(),
                    "shoulder": {"position_in_camera_m": scene.shoulder_in_camera_m.tolist()}} for i in range(n)],
    }, elbow, wrist


def test_solve_prints_every_candidate_best_first_and_recovers_truth(tmp_path):
    req, elbow, wrist = synthetic_request()
    path = tmp_path / "frames.json"
    path.write_text(json.dumps(req))
    out = run("solve", str(path))
    assert out.returncode == 0, out.stderr
    frames = json.loads(out.stdout)["frames"]
    assert len(frames) == 5
    for i, frame in enumerate(frames):
        totals = [c["cost"]["total"] for c in frame["candidates"]]
        assert totals == sorted(totals)
        err = min(np.linalg.norm(np.array(c["elbow_in_camera_m"]) - elbow[i])
                  + np.linalg.norm(np.array(c["wrist_in_camera_m"]) - wrist[i]) for c in frame["candidates"])
        assert err < 1e-9
        keys = set(frame["candidates"][0])
        assert {"joint_angles_rad", "flags", "cost", "plausible", "elbow_in_torso_m"} <= keys


def test_solve_stdin_matches_library():
    req, _, _ = synthetic_request(3, seed=1)
    out = run("solve", "--best", "--indent", "0", stdin=json.dumps(req))
    assert out.returncode == 0
    frames = json.loads(out.stdout)["frames"]
    library = ArmPose().solve(loads_request(json.dumps(req)))
    for got, want in zip(frames, library):
        assert len(got["candidates"]) == 1
        assert np.allclose(got["candidates"][0]["joint_angles_rad"], want.best.joint_angles_rad, atol=1e-15)


def test_model_commands():
    assert run("model", "urdf").stdout == (REPO / "models" / "human_arm.urdf").read_text()
    desc = json.loads(run("model", "json").stdout)
    assert len(desc["dh"]) == 5 and desc["upper_arm_m"] == 0.30
    show = run("model", "show").stdout
    assert "humeral_rotation" in show and "[40, 270]" in show


def test_missing_input_file():
    out = run("solve", "/no/such/file.json")
    assert out.returncode == 2 and "input" in out.stderr
