"""Camera: pixels ↔ rays round trips, distortion through OpenCV, FileStorage files."""

from __future__ import annotations

import numpy as np
import pytest

from armpose import Camera
from armpose.lengths import from_parallel_frame, lower_bounds
from helpers import assert_close


def _points(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-0.6, 0.6, n), rng.uniform(1.5, 4, n)])


@pytest.mark.parametrize("camera", [
    Camera(1400, 1400, 960, 540),
    Camera(1200, 1250, 950, 530, skew_px=2.0),
    Camera(1400, 1390, 960, 540, distortion=(-0.12, 0.03, 0.001, -0.0005, 0.0)),
    Camera(1400, 1400, 960, 540, skew_px=1.0, distortion=(0.05, -0.01, 0.0, 0.0)),
])
def test_project_then_ray_round_trip(camera):
    pts = _points()
    rays = camera.pixels_to_rays(camera.project(pts))
    assert_close(rays[:, 2], np.ones(len(pts)), 0, "rays have z = 1")
    tol = 1e-12 if not camera.has_distortion else 1e-6  # cv2.undistortPoints iterates
    assert_close(rays * pts[:, 2:3], pts, tol * 4, "ray · depth = point")


def test_rays_are_k_inverse_without_distortion():
    cam = Camera(1300, 1310, 955, 545, skew_px=3.0)
    px = np.array([[100.0, 200.0], [960.0, 540.0], [1800.0, 1000.0]])
    homog = np.column_stack([px, np.ones(3)])
    assert_close(cam.pixels_to_rays(px), (np.linalg.inv(cam.matrix) @ homog.T).T, 1e-15, "K⁻¹ (u, v, 1)")


def test_batch_shapes():
    cam = Camera(1400, 1400, 960, 540)
    assert cam.pixels_to_rays(np.zeros((5, 4, 2))).shape == (5, 4, 3)
    assert cam.project(np.ones((7, 3))).shape == (7, 2)


# FileStorage files: tests/test_calibration_files.py (armpose.calibration).


def test_lengths_from_a_parallel_frame():
    """Paper §4.1: joints at one depth give the lengths, up to the depth's scale."""
    cam = Camera(1400, 1400, 960, 540)
    shoulder = np.array([-0.2, -0.3, 2.5])
    elbow = shoulder + 0.30 * np.array([0.6, 0.8, 0.0])
    wrist = elbow + 0.27 * np.array([1.0, 0.0, 0.0])
    px = cam.project(np.array([shoulder, elbow, wrist]))
    l1, l2 = from_parallel_frame(cam, *px, depth_m=2.5)
    assert (l1, l2) == pytest.approx((0.30, 0.27), rel=1e-12)
    s1, s2 = from_parallel_frame(cam, *px)  # scale-free: Z0 = 1
    assert s1 / s2 == pytest.approx(0.30 / 0.27, rel=1e-12)


def test_length_lower_bounds_hold_and_tighten():
    from armpose import ArmPose
    from armpose.synthetic import random_postures, random_scene

    spec = ArmPose().spec
    rng = np.random.default_rng(3)
    scene = random_scene(rng)
    elbow, _ = scene.points_in_camera(spec, random_postures(rng, spec, 500))
    bounds = lower_bounds(scene.camera, scene.shoulder_in_camera_m, scene.camera.project(elbow))
    assert np.all(bounds <= scene.upper_arm_m + 1e-12)
    assert bounds.max() > 0.95 * scene.upper_arm_m
