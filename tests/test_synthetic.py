"""Synthetic scenes (SPEC §11): seeded, within limits, with known truth."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.synthetic import add_noise, gesture_sequence, minimum_jerk, random_scene
from helpers import assert_close


def test_same_seed_same_scene_and_motion(spec):
    a = random_scene(np.random.default_rng(7)), gesture_sequence(np.random.default_rng(8), spec, 120)
    b = random_scene(np.random.default_rng(7)), gesture_sequence(np.random.default_rng(8), spec, 120)
    assert a[0].camera == b[0].camera and np.array_equal(a[0].shoulder_in_camera_m, b[0].shoulder_in_camera_m)
    assert np.array_equal(a[1][1], b[1][1])


def test_gesture_sequence_is_smooth_within_limits_and_in_view(spec):
    rng = np.random.default_rng(1)
    times, q = gesture_sequence(rng, spec, 300, fps=30.0)
    assert q.shape == (300, 4) and np.all(np.diff(times) > 0)
    assert np.all(q >= spec.lower_rad) and np.all(q <= spec.upper_rad)
    velocity = np.diff(q, axis=0) / np.diff(times)[:, None]
    assert np.abs(velocity).max() < spec.velocity_limit_rad_s.min()
    scene = random_scene(rng)
    elbow, wrist = scene.points_in_camera(spec, q)
    px = scene.camera.project(np.concatenate([elbow, wrist]))
    assert np.all((px > 0) & (px < [1920, 1080])), "the arm stays in the image"
    assert_close(np.linalg.norm(elbow - scene.shoulder_in_camera_m, axis=1), np.full(300, scene.upper_arm_m),
                 1e-12, "upper-arm length")


def test_minimum_jerk_endpoints_and_zero_end_velocity():
    q0, q1 = np.zeros(4), np.ones(4)
    s = np.linspace(0, 1, 101)
    path = minimum_jerk(q0, q1, s)
    assert_close(path[0], q0, 0, "start")
    assert_close(path[-1], q1, 1e-15, "end")
    assert np.abs(path[1] - path[0]).max() < 1e-4 and np.abs(path[-1] - path[-2]).max() < 1e-4


@pytest.mark.parametrize("kind", ["gaussian", "uniform"])
def test_noise_amplitude(kind):
    rng = np.random.default_rng(0)
    px = np.zeros((20000, 2))
    noisy = add_noise(rng, px, 4.0, kind)
    radius = np.linalg.norm(noisy, axis=1)
    if kind == "gaussian":
        assert noisy.std(axis=0) == pytest.approx([4.0, 4.0], rel=0.03)
    else:
        assert radius.max() <= 4.0 and radius.mean() == pytest.approx(2.0, rel=0.03)
    with pytest.raises(ValueError):
        add_noise(rng, px, 1.0, "salt")
