"""Importing keypoints from OpenPose, COCO-17 (MMPose/RTMPose) and MediaPipe output."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from armpose import ArmPose, InvalidInputError
from armpose.io_json import loads_request
from armpose.keypoints import ARM_INDICES, read_arm
from armpose.synthetic import Scene, random_postures, yaw_rotation
from armpose.camera import Camera

SOLVER = ArmPose()
CAM = Camera(1400, 1400, 960, 540)


def _scene_points(n=6, seed=0, side="right"):
    shoulder = np.array([-0.2 if side == "right" else 0.2, -0.3, 2.5])
    scene = Scene(CAM, shoulder, yaw_rotation(0.0), 0.30, 0.27, side=side)
    q = random_postures(np.random.default_rng(seed), SOLVER.spec, n)
    elbow, wrist = scene.points_in_camera(SOLVER.spec, q)
    return scene, CAM.project(shoulder[None])[0], CAM.project(elbow), CAM.project(wrist), elbow, wrist


def _openpose_doc(shoulder, elbow, wrist, side="right", people_before=0):
    table = np.zeros((25, 3))
    for i, p in zip(ARM_INDICES["openpose"][side], (shoulder, elbow, wrist)):
        table[i] = [p[0], p[1], 0.9]
    other = {"pose_keypoints_2d": [0.0] * 75}
    return {"version": 1.3, "people": [other] * people_before + [{"pose_keypoints_2d": table.ravel().tolist()}]}


@pytest.mark.parametrize("side", ["right", "left"])
def test_openpose_files_to_solve_recovers_the_posture(tmp_path, side):
    scene, s_px, e_px, w_px, elbow, wrist = _scene_points(side=side)
    for i in range(len(e_px)):
        (tmp_path / f"frame_{i:012d}_keypoints.json").write_text(json.dumps(_openpose_doc(s_px, e_px[i], w_px[i], side)))
    out = subprocess.run([sys.executable, "-m", "armpose.cli", "keypoints", "openpose", str(tmp_path),
                          "--skeleton", "body25", "--camera", "1400", "1400", "960", "540", "--shoulder-depth-m", "2.5", "--side", side,
                          "--fps", "25", "--sigma-px", "0"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    request = loads_request(out.stdout)
    assert [f.timestamp_s for f in request.frames] == pytest.approx([i / 25 for i in range(len(e_px))])
    frames = SOLVER.solve(request)
    for i, frame in enumerate(frames):
        err = min(np.linalg.norm(c.elbow_in_camera_m - elbow[i]) + np.linalg.norm(c.wrist_in_camera_m - wrist[i])
                  for c in frame.candidates)
        assert err < 1e-6


def test_openpose_person_selection_and_absence():
    _, s_px, e_px, w_px, _, _ = _scene_points(1)
    doc = _openpose_doc(s_px, e_px[0], w_px[0], people_before=1)
    arm = read_arm(doc, "openpose", person=1, skeleton="body25")
    assert np.allclose(arm.elbow_px, e_px[0]) and arm.elbow_confidence == pytest.approx(0.9)
    assert read_arm(doc, "openpose", person=2, skeleton="body25") is None
    assert read_arm({"people": []}, "openpose") is None
    absent = read_arm(doc, "openpose", person=0, skeleton="body25")  # all-zero person: absent, not (0, 0)
    assert np.isnan(absent.elbow_px).all() and absent.elbow_confidence == 0.0


def test_coco17_flat_and_nested_and_mmpose_predictions():
    pts = np.arange(34, dtype=float).reshape(17, 2)
    scores = np.linspace(0, 1, 17)
    nested = {"keypoints": pts.tolist(), "keypoint_scores": scores.tolist()}
    arm = read_arm(nested, "coco17", side="left")
    assert np.allclose(arm.shoulder_px, pts[5]) and np.allclose(arm.wrist_px, pts[9])
    assert arm.wrist_confidence == pytest.approx(scores[9])
    flat = {"keypoints": np.column_stack([pts, np.full(17, 2.0)]).ravel().tolist()}
    assert np.allclose(read_arm(flat, "coco17").elbow_px, pts[8])
    mmpose = {"predictions": [[nested, nested]]}
    assert np.allclose(read_arm(mmpose, "coco17", person=1).elbow_px, pts[8])


def test_mediapipe_needs_image_size_and_scales():
    marks = [{"x": i / 40, "y": i / 80, "visibility": 0.5} for i in range(33)]
    with pytest.raises(InvalidInputError, match="image"):
        read_arm(marks, "mediapipe")
    arm = read_arm({"landmarks": marks}, "mediapipe", image_size_px=(1920, 1080))
    assert np.allclose(arm.elbow_px, [14 / 40 * 1920, 14 / 80 * 1080]) and arm.elbow_confidence == 0.5


@pytest.mark.parametrize("doc, fmt, field", [
    ({"no_people": 1}, "openpose", "people"),
    ({"people": [{"pose_keypoints_2d": [1, 2]}]}, "openpose", "pose_keypoints_2d"),
    ({"people": [{"pose_keypoints_2d": [0.0] * 9}]}, "openpose", "keypoints"),
    ({"people": [{"pose_keypoints_2d": [0.0] * 75}]}, "openpose", "skeleton"),
    ([{"no_keypoints": 1}], "coco17", "keypoints"),
])
def test_bad_layouts_name_the_field(doc, fmt, field):
    with pytest.raises(InvalidInputError) as info:
        read_arm(doc, fmt, source="f.json")
    assert field in str(info.value) and "f.json" in str(info.value)


def test_cli_errors_are_one_line(tmp_path):
    (tmp_path / "a.json").write_text("{not json")
    out = subprocess.run([sys.executable, "-m", "armpose.cli", "keypoints", "openpose", str(tmp_path / "a.json"),
                          "--camera", "1400", "1400", "960", "540", "--scale-free"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "a.json" in out.stderr
