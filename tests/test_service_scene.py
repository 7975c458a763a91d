"""armpose.v1.ArmPoseScene over a real server (127.0.0.1, port 0): whole-body keypoints in,
the scene and both arms out, the same as armpose.track.run_track in process."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close
from test_service_support import client, server_port  # noqa: F401 - fixtures

from armpose.scene import SceneHints
from armpose.scene.synthetic import synthetic_body_track
from armpose.track import TrackOptions, run_track


@pytest.fixture(scope="module")
def body(spec):
    return synthetic_body_track(np.random.default_rng(11), spec, n_frames=60, sigma_px=2.0, swap_rate=0.03)


def _camera(cam):
    from armpose_client import Camera

    return Camera(fx_px=cam.fx_px, fy_px=cam.fy_px, cx_px=cam.cx_px, cy_px=cam.cy_px)


@pytest.mark.parametrize("ranking", ["", "comfort", "prior"])   # "": the server's default, adapted
def test_track_body_equals_run_track(client, body, ranking):  # noqa: F811
    track, truth = body
    remote = client.track_body(_camera(truth.camera), track.joints, track.points_px, track.confidence,
                               track.timestamps_s, shoulder_width_m=0.36, ranking=ranking)
    local = run_track(track, truth.camera, TrackOptions(hints=SceneHints(shoulder_width_m=0.36),
                                                        ranking=ranking or "adapted"))
    assert_close(remote.R_camera_body, local.scene.R_camera_body, 1e-9, "R_camera_body")
    assert (remote.swapped > 0).sum() == local.scene.swapped.any(axis=1).sum() > 0
    assert remote.used["depth"] == local.scene.used["depth"]
    for side, arm in local.arms.items():
        elbow, wrist, q = arm.chosen_points()
        got = remote.arms[side]
        assert_close(got.elbow_in_camera_m, elbow, 1e-9, f"{side} elbow")
        assert_close(got.joint_angles_rad, q, 1e-9, f"{side} angles")
        assert_close(got.shoulder_in_camera_m, local.scene.shoulder_in_camera_m[side], 1e-9, f"{side} shoulder")
        assert (got.chosen_slot == arm.chosen).all() and got.reason == arm.reasons
        assert got.upper_arm_m == local.scene.lengths[side].upper_arm_m


def test_track_body_with_extrinsics_and_measured_lengths(client, body):  # noqa: F811
    track, truth = body
    remote = client.track_body(_camera(truth.camera), track.joints, track.points_px, track.confidence,
                               height_m=1.78, R_camera_world=np.eye(3), t_camera_world_m=np.zeros(3),
                               up_in_world=[0.0, -1.0, 0.0], lengths_m={"right": (0.30, 0.26)}, sides=("right",))
    assert list(remote.arms) == ["right"] and remote.arms["right"].upper_arm_m == 0.30
    assert remote.used["up"] == "extrinsics (up_in_world)"


@pytest.mark.parametrize("change, field", [
    (lambda kw: kw.update(points_px=kw["points_px"][:, :, :1]), "body.points_px"),
    (lambda kw: kw.update(confidence=kw["confidence"] * 2), "body.confidence"),
    (lambda kw: kw.update(timestamps_s=kw["timestamps_s"][::-1]), "body.timestamps_s"),
    (lambda kw: kw.update(height_m=-1.0), "hints.height_m"),
    (lambda kw: kw.update(height_m=1.7, shoulder_width_m=0.4), "hints.shoulder_width_m"),
    (lambda kw: kw.update(joints=["left_shoulder"] + list(kw["joints"][1:])), "body.joints"),
    (lambda kw: kw.update(method="best"), "method"),
    (lambda kw: kw.update(ranking="likely"), "ranking"),
    (lambda kw: kw.update(R_camera_world=np.eye(3)[:2], t_camera_world_m=np.zeros(3)), "camera_pose.r_camera_world"),
])
def test_track_body_bad_input_names_the_field(client, body, change, field):  # noqa: F811
    from armpose_client import ArmPoseRpcError

    track, truth = body
    kw = dict(joints=list(track.joints), points_px=track.points_px, confidence=track.confidence,
              timestamps_s=track.timestamps_s)
    change(kw)
    with pytest.raises(ArmPoseRpcError) as info:
        client.track_body(_camera(truth.camera), kw.pop("joints"), kw.pop("points_px"), kw.pop("confidence"),
                          kw.pop("timestamps_s"), **kw)
    assert info.value.code.name == "INVALID_ARGUMENT" and info.value.field_violations[0][0] == field, info.value
