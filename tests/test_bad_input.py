"""Bad input gets a clear error naming the field and frame; nothing returns NaN."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from armpose import ArmPose, Camera, InvalidInputError, SolveOptions
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput
from armpose.io_json import loads_request

SOLVER = ArmPose()
CAM = Camera(1400, 1400, 960, 540)
GOOD = {"elbow_px": [900, 700], "wrist_px": [880, 860], "shoulder": {"position_in_camera_m": [-0.1, 0.05, 2.5]}}


def request(**frame_changes):
    frame = {**GOOD, **frame_changes}
    return {"camera": {"fx": 1400, "fy": 1400, "cx": 960, "cy": 540}, "frames": [GOOD, frame, GOOD]}


@pytest.mark.parametrize("value, field", [
    (dict(upper_arm_m=[0.3, 0.0, 0.3]), "upper_arm_m"),
    (dict(forearm_m=[0.27, -1.0, 0.27]), "forearm_m"),
    (dict(upper_arm_m=[0.3, np.inf, 0.3]), "upper_arm_m"),
    (dict(elbow_px=[[900, 700], [np.nan, 700], [900, 700]]), "elbow_px"),
    (dict(wrist_px=[[880, 860], [np.inf, 0], [880, 860]]), "wrist_px"),
    (dict(shoulder_in_camera_m=[[-0.1, 0.05, 2.5], [0, 0, -1.0], [-0.1, 0.05, 2.5]]), "shoulder"),
    (dict(shoulder_in_camera_m=[[-0.1, 0.05, 2.5], [0, 0, 0.0], [-0.1, 0.05, 2.5]]), "shoulder"),
    (dict(R_camera_body=[np.eye(3), 2 * np.eye(3), np.eye(3)]), "R_camera_body"),
    (dict(R_camera_body=[np.eye(3), np.diag([1.0, 1.0, -1.0]), np.eye(3)]), "R_camera_body"),
    (dict(wrist_confidence=[1, 1.5, 1]), "wrist_confidence"),
])
def test_one_bad_frame_is_reported_and_the_others_answered(value, field):
    args = dict(elbow_px=[[900, 700]] * 3, wrist_px=[[880, 860]] * 3, shoulder_in_camera_m=[-0.1, 0.05, 2.5],
                upper_arm_m=0.3, forearm_m=0.27)
    args.update(value)
    inp = BatchInput.build(CAM, **args)
    sol = SOLVER.solve_arrays(inp, SolveOptions())
    assert [(e.frame, e.field) for e in sol.errors] == [(1, field)]
    assert "frames[1]." + field in str(sol.errors[0])
    assert sol.status.tolist() == [FrameStatus.OK, FrameStatus.INVALID_INPUT, FrameStatus.OK]
    assert sol.count.tolist()[0] > 0 and sol.count[1] == 0 and sol.count[2] == sol.count[0]
    for name in ("elbow_in_camera_m", "joint_angles_rad", "total_cost"):
        assert np.all(np.isfinite(getattr(sol, name))), f"{name} holds NaN"


@pytest.mark.parametrize("camera, field", [
    (dict(fx_px=0), "camera.fx_px"), (dict(fy_px=-3), "camera.fy_px"), (dict(cx_px=np.nan), "camera.cx_px"),
    (dict(distortion=(0.1, 0.2, 0.3)), "camera.distortion"),
])
def test_bad_camera(camera, field):
    with pytest.raises(InvalidInputError) as info:
        Camera(**{**dict(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540), **camera})
    assert info.value.field == field


@pytest.mark.parametrize("text, field", [
    ('{"camera": ', "<json>"),
    ("[]", "<root>"),
    ('{"frames": []}', "camera"),
    (json.dumps({**request(), "camera": {"fx": 1400, "fy": 1400, "cx": 960}}), "camera.cy_px"),
    (json.dumps(request(elbow_px=[900])), "frames[1].elbow_px"),
    (json.dumps(request(elbow_px=[900, "x"])), "frames[1].elbow_px[1]"),
    (json.dumps(request(shoulder={"pixel_px": [900, 560]})), "frames[1].shoulder.depth_m"),
    (json.dumps(request(shoulder={"pixel_px": [900, 560], "depth_m": -2})), "frames[1].shoulder.depth_m"),
    (json.dumps(request(upper_arm_m=0)), "frames[1].upper_arm_m"),
    (json.dumps({**request(), "options": {"pixel_sigma_px": -1}}), "options.pixel_sigma_px"),
    (json.dumps({**request(), "options": {"sigma": 1}}), "options.sigma"),
    (json.dumps({**request(), "side": "middle"}), "side"),
    (json.dumps({**request(), "camera": {"fx": 1400, "fx_px": 1400, "fy": 1400, "cx": 960, "cy": 540}}),
     "camera.fx_px"),
    (json.dumps({**request(), "R_camera_body": np.eye(3).tolist(), "torso_rotation": np.eye(3).tolist()}),
     "R_camera_body"),
    (json.dumps({**request(), "R_camera_body": [[1, 0, 0], [0, 1, 0], [0, 0, "x"]]}), "R_camera_body[2][2]"),
])
def test_bad_json_names_the_field(text, field):
    with pytest.raises(InvalidInputError) as info:
        loads_request(text)
    assert info.value.path == field, str(info.value)


def test_shoulder_behind_camera_in_json_is_a_frame_error():
    req = loads_request(json.dumps(request(shoulder={"position_in_camera_m": [0, 0, -2]})))
    sol = SOLVER.solve_batch(req)
    assert [(e.frame, e.field) for e in sol.errors] == [(1, "shoulder")]
    assert sol.count[0] > 0 and sol.count[2] > 0


def _cli(args, stdin=""):
    return subprocess.run([sys.executable, "-m", "armpose.cli", *args], input=stdin, capture_output=True,
                          text=True, timeout=120)


def test_cli_malformed_json_is_one_line_and_nonzero():
    out = _cli(["solve"], stdin='{"camera": ')
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "input: not valid JSON" in lines[0] and "Traceback" not in out.stderr


def test_cli_bad_value_names_the_field():
    out = _cli(["solve"], stdin=json.dumps(request(forearm_m=-1)))
    assert out.returncode == 2 and "frames[1].forearm_m" in out.stderr


def test_cli_frame_error_keeps_other_frames():
    out = _cli(["solve", "--indent", "0"], stdin=json.dumps(request(shoulder={"position_in_camera_m": [0, 0, -1]})))
    assert out.returncode == 1
    doc = json.loads(out.stdout)
    statuses = [f["status"] for f in doc["frames"]]
    assert statuses == ["OK", "INVALID_INPUT", "OK"]
    assert doc["frames"][1]["error"]["field"] == "frames[1].shoulder"
    assert doc["frames"][0]["candidates"]


def test_json_reads_the_unit_names_and_the_older_ones_alike():
    """``fx_px``... and ``R_camera_body`` are the JSON keys; ``fx``... and ``torso_rotation``
    (their names before they carried units) still read to the same request."""
    rot = [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]
    new = {"camera": {"fx_px": 1400, "fy_px": 1390, "cx_px": 960, "cy_px": 540, "skew_px": 1.5,
                      "width_px": 1920, "height_px": 1080}, "R_camera_body": rot, "frames": [GOOD]}
    old = {"camera": {"fx": 1400, "fy": 1390, "cx": 960, "cy": 540, "skew": 1.5, "width": 1920, "height": 1080},
           "torso_rotation": rot, "frames": [{**GOOD, "torso_rotation": rot}]}
    a, b = loads_request(json.dumps(new)), loads_request(json.dumps(old))
    assert a.camera == b.camera == Camera(1400, 1390, 960, 540, 1.5, (), 1920, 1080)
    assert np.array_equal(a.R_camera_body, b.R_camera_body) and np.array_equal(b.frames[0].R_camera_body, rot)
