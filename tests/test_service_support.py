"""Shared fixtures of the service tests (no tests here): a real server on 127.0.0.1, port 0."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.model.spec import load_model
from armpose.synthetic import add_noise, gesture_sequence, random_scene


@pytest.fixture(scope="module")
def server_port():
    from armpose.service import create_server, stop

    server, port = create_server("127.0.0.1:0", max_workers=8, max_batch_frames=5000,
                                 max_message_bytes=4 * 1024 * 1024)
    yield port
    stop(server, 0.5)


@pytest.fixture(scope="module")
def client(server_port):
    from armpose_client import ArmPoseClient

    with ArmPoseClient(f"127.0.0.1:{server_port}", timeout_s=20.0) as c:
        yield c


@pytest.fixture(scope="module")
def scene_data():
    """A seeded synthetic recording: scene, timestamps, truth and noisy pixels."""
    rng = np.random.default_rng(3)
    spec = load_model()
    scene = random_scene(rng)
    t, q = gesture_sequence(rng, spec, 120)
    elbow, wrist = scene.points_in_camera(spec, q)
    cam = scene.camera
    return dict(scene=scene, t=t, q=q, elbow=elbow, wrist=wrist,
                elbow_px=add_noise(rng, cam.project(elbow), 1.0), wrist_px=add_noise(rng, cam.project(wrist), 1.0))


def client_camera(cam):
    from armpose_client import Camera

    return Camera(cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px, cam.skew_px, cam.distortion, cam.width_px, cam.height_px)
