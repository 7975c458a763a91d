"""armpose.scene on synthetic whole-body scenes with known truth (issue 12 item 3)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.lengths import lower_bounds
from armpose.scene import SceneHints, SubjectProfile, estimate_scene
from armpose.scene import depth
from armpose.scene.lengths import _truncated_normal, estimate_arm_lengths
from armpose.scene.swaps import correct_swaps
from armpose.scene.synthetic import synthetic_body_track
from armpose.scene.types import ArmLengths


def rotation_error_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (np.einsum("nij,nij->n", a, b) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def scene(spec, seed=3, **kw):
    return synthetic_body_track(np.random.default_rng(seed), spec, **kw)


# ---- torso orientation ---------------------------------------------------------------

def test_facing_camera_noise_free_is_exact(spec):
    track, truth = scene(spec, n_frames=60, yaw_amplitude_deg=0.0)
    est = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36, smoothing_s=0.0))
    err = rotation_error_deg(est.R_camera_body, truth.R_camera_body)
    assert err.max() < 1e-4, err.max()


@pytest.mark.parametrize("offset_deg", [-20.0, 0.0, 25.0])
def test_turning_torso_noise_free_within_a_few_degrees(spec, offset_deg):
    track, truth = scene(spec, n_frames=200, yaw_amplitude_deg=30.0, yaw_offset_deg=offset_deg)
    est = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36, smoothing_s=0.0))
    err = rotation_error_deg(est.R_camera_body, truth.R_camera_body)
    assert err.mean() < 1.5 and np.percentile(err, 95) < 5.0, (err.mean(), np.percentile(err, 95))


def test_never_facing_the_camera_needs_the_profile_ratio(spec):
    # Turned by 10–70°: the sequence never shows the facing ratio; the profile gives it.
    track, truth = scene(spec, n_frames=200, yaw_amplitude_deg=30.0, yaw_offset_deg=-40.0)
    tpl = truth.template
    profile = SubjectProfile(shoulder_width_m=tpl.shoulder_width_m, torso_height_m=tpl.torso_height_m,
                             hip_width_m=tpl.hip_width_m)
    est = estimate_scene(track, truth.camera, SceneHints(profile=profile, smoothing_s=0.0))
    err = rotation_error_deg(est.R_camera_body, truth.R_camera_body)
    assert err.mean() < 1.5 and np.percentile(err, 95) < 5.0, (err.mean(), np.percentile(err, 95))
    assert est.used["facing_ratio"] == "profile widths / torso height"


def test_gravity_fixes_the_lean_towards_the_camera(spec):
    # A camera pitched by 20° sees an upright person "leaning": without gravity the model
    # takes the torso perpendicular to the viewing ray; with gravity it is right.
    track, truth = scene(spec, n_frames=120, yaw_amplitude_deg=0.0, lean_deg=20.0)
    up = truth.R_camera_body[0][:, 1]
    with_g = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36, up_in_camera=up, smoothing_s=0.0))
    without = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36, smoothing_s=0.0))
    assert rotation_error_deg(with_g.R_camera_body, truth.R_camera_body).max() < 1.0
    assert rotation_error_deg(without.R_camera_body, truth.R_camera_body).mean() > 15.0


def test_torso_uncertainty_is_of_the_size_of_the_error(spec):
    track, truth = scene(spec, n_frames=300, sigma_px=5.0)
    est = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36))
    err = rotation_error_deg(est.R_camera_body, truth.R_camera_body)
    rms, reported = float(np.sqrt(np.mean(err**2))), float(np.sqrt(np.mean(est.R_std_deg**2)))
    assert 0.3 < reported / rms < 3.0, (reported, rms)
    assert err.mean() < 10.0


# ---- shoulder depth -------------------------------------------------------------------

def test_depth_from_shoulder_width_is_exact_with_the_true_axes(spec):
    track, truth = scene(spec, n_frames=50, yaw_amplitude_deg=40.0)
    cam = truth.camera
    rays = np.stack([cam.pixels_to_rays(track.point("right_shoulder")), cam.pixels_to_rays(track.point("left_shoulder"))], 1)
    both = depth.from_shoulder_width(rays, truth.R_camera_body[:, :, 0], truth.template.shoulder_width_m)
    assert_close(both[:, 0], truth.shoulder_in_camera_m["right"], 1e-9, "right shoulder")
    assert_close(both[:, 1], truth.shoulder_in_camera_m["left"], 1e-9, "left shoulder")


def test_depth_from_torso_height_is_exact_facing_the_camera(spec):
    track, truth = scene(spec, n_frames=30, yaw_amplitude_deg=0.0)
    cam = truth.camera
    mid = lambda a, b: (cam.pixels_to_rays(track.point(a)) + cam.pixels_to_rays(track.point(b))) / 2  # noqa: E731
    rays = np.stack([mid("right_shoulder", "left_shoulder"), mid("right_hip", "left_hip")], 1)
    z = depth.from_torso_height(rays, truth.R_camera_body[:, :, 1], truth.template.torso_height_m)
    assert_close(z, truth.shoulder_in_camera_m["right"][:, 2], 1e-9, "midpoint depth")


def test_depth_from_the_floor_is_exact_and_refuses_a_grazing_ray():
    pitch = np.radians(25.0)  # camera 2 m up, looking down 25°; world z up
    c, s = np.cos(pitch), np.sin(pitch)
    R = np.array([[1, 0, 0], [0, -s, -c], [0, c, -s]], float)  # world (x, y fwd, z up) -> camera
    centre_w = np.array([0.0, 0.0, 2.0])
    t = -R @ centre_w
    shoulder_w = np.array([[0.2, 3.0, 1.4], [-0.1, 2.5, 1.4]])
    shoulder_c = shoulder_w @ R.T + t
    rays = np.stack([shoulder_c / shoulder_c[:, 2:], shoulder_c / shoulder_c[:, 2:]], 1)
    z = depth.from_floor(rays, R, t, np.array([0, 0, 1.0]), 1.4)
    assert_close(z, shoulder_c[:, 2], 1e-9, "depth from the floor")
    level = np.eye(3)[[0, 2, 1]] * np.array([[1], [-1], [1]])  # camera at shoulder height, level
    with pytest.raises(InvalidInputError, match="on_floor"):
        depth.from_floor(np.array([[[0, 0, 1.0], [0, 0.3, 1]]]), level, np.zeros(3), np.array([0, 0, 1.0]), 0.0)


def test_shoulder_width_hint_places_the_shoulders(spec):
    track, truth = scene(spec, n_frames=200, yaw_amplitude_deg=30.0)
    est = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36, smoothing_s=0.0))
    for side in ("right", "left"):
        err = np.linalg.norm(est.shoulder_in_camera_m[side] - truth.shoulder_in_camera_m[side], axis=1)
        assert err.max() < 0.015, (side, err.max())


def test_reference_frame_depth_and_the_scale_free_mode(spec):
    track, truth = scene(spec, n_frames=120, yaw_amplitude_deg=0.0)
    ref = 40
    z_true = truth.shoulder_in_camera_m["right"][ref, 2]
    metric = estimate_scene(track, truth.camera, SceneHints(depth_m=float(z_true), reference_frame=ref, smoothing_s=0))
    free = estimate_scene(track, truth.camera, SceneHints(depth_m=1.0, reference_frame=ref, smoothing_s=0))
    assert abs(metric.shoulder_in_camera_m["right"][ref, 2] - z_true) < 1e-6
    # The scale-free scene is the metric one divided by the depth: lengths too.
    assert_close(free.shoulder_in_camera_m["right"] * z_true, metric.shoulder_in_camera_m["right"], 1e-6, "shoulders")
    assert abs(free.lengths["right"].upper_arm_m * z_true - metric.lengths["right"].upper_arm_m) < 2e-3
    assert free.profile.scale == "relative" and metric.profile.scale == "metric"


def test_metric_3d_hint_gives_the_lengths_in_any_frame(spec):
    track, truth = scene(spec, n_frames=80)
    q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))  # any frame: only distances count
    points = {k: v @ q.T + 5.0 for k, v in truth.points_in_camera_m.items()}
    est = estimate_scene(track, truth.camera, SceneHints(metric_points_m=points))
    tpl = truth.template
    assert abs(est.lengths["right"].upper_arm_m - tpl.upper_arm_m[0]) < 1e-9
    assert abs(est.lengths["left"].forearm_m - tpl.forearm_m[1]) < 1e-9
    assert "metric 3D hint" in est.used["depth"]


# ---- lengths --------------------------------------------------------------------------

def test_lengths_recover_the_truth_from_the_true_shoulders(spec):
    for seed in range(3):
        track, truth = scene(spec, seed=seed, n_frames=300, sigma_px=2.0)
        for k, side in enumerate(("right", "left")):
            est = estimate_arm_lengths(truth.camera, truth.shoulder_in_camera_m[side], track.point(f"{side}_elbow"),
                                       track.point(f"{side}_wrist"), np.ones((300, 3)), 30.0, 2.0)
            assert abs(est.upper_arm_m - truth.template.upper_arm_m[k]) < 0.006, (seed, side, est)
            assert abs(est.forearm_m - truth.template.forearm_m[k]) < 0.02, (seed, side, est)
            assert 0 < est.upper_arm_std_m < 0.02


def test_every_noise_free_bound_is_below_the_length(spec):
    track, truth = scene(spec, n_frames=100)
    b = lower_bounds(truth.camera, truth.shoulder_in_camera_m["right"], track.point("right_elbow"))
    assert b.max() <= truth.template.upper_arm_m[0] + 1e-9


def test_a_zero_confidence_outlier_bounds_nothing(spec):
    track, truth = scene(spec, n_frames=200)
    conf = np.ones((200, 3))
    elbow = track.point("right_elbow").copy()
    args = (truth.camera, truth.shoulder_in_camera_m["right"])
    clean = estimate_arm_lengths(*args, elbow, track.point("right_wrist"), conf, 30.0)
    elbow[50] = [0.0, 0.0]   # what a reader that invents (0, 0) would give: 1.8 m bounds
    conf[50, 1] = 0.0
    dirty = estimate_arm_lengths(*args, elbow, track.point("right_wrist"), conf, 30.0)
    assert abs(clean.upper_arm_m - dirty.upper_arm_m) < 1e-3


def test_truncated_normal_matches_sampling():
    rng = np.random.default_rng(1)
    x = rng.normal(0.26, 0.026, 400_000)
    for lower in (0.2, 0.26, 0.29):
        mean, sd = _truncated_normal(0.26, 0.026, lower)
        kept = x[x >= lower]
        assert abs(mean - kept.mean()) < 3e-4 and abs(sd - kept.std()) < 3e-4, (lower, mean, kept.mean())


# ---- swaps ----------------------------------------------------------------------------

@pytest.mark.parametrize("sigma", [0.0, 4.0])
def test_swaps_are_detected_and_corrected(spec, sigma):
    track, truth = scene(spec, seed=2, n_frames=300, sigma_px=sigma, swap_rate=0.05)
    assert truth.swapped.any()
    fixed, mask = correct_swaps(track)
    assert (mask == truth.swapped).all(), np.argwhere(mask != truth.swapped)
    clean, _ = scene(spec, seed=2, n_frames=300, sigma_px=sigma, swap_rate=0.0)
    # The same noise stream? No: the swap draws come after the noise, so the pixels match.
    assert_close(fixed.points_px, clean.points_px, 1e-9, "corrected keypoints")


# ---- profile and hints ----------------------------------------------------------------

@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_profile_round_trip_and_reuse(spec, tmp_path, suffix):
    track, truth = scene(spec, n_frames=120, sigma_px=1.0)
    est = estimate_scene(track, truth.camera, SceneHints(shoulder_width_m=0.36))
    path = tmp_path / f"subject{suffix}"
    est.profile.save(path)
    back = SubjectProfile.load(path)
    assert abs(back.arms["right"].upper_arm_m - est.lengths["right"].upper_arm_m) < 1e-6
    assert abs(back.shoulder_width_m - est.profile.shoulder_width_m) < 1e-6
    again = estimate_scene(track, truth.camera, SceneHints(profile=path))
    assert again.lengths["left"].forearm_m == back.arms["left"].forearm_m
    assert "profile" in again.used["depth"]


@pytest.mark.parametrize("text, key", [
    ("scale = 'metric'\nshoulder_width_m = -1\n", "shoulder_width_m"),
    ("wingspan_m = 1.0\n", "wingspan_m"),
    ("[right]\nupper_arm_m = 0.3\n", "right.forearm_m"),
    ("[right]\nupper_arm_m = 0.3\nforearm_m = 0.2\nhand_m = 0.1\n", "right.hand_m"),
    ("scale = 'inches'\n", "scale"),
    ("[right\n", "not valid TOML"),
])
def test_bad_profile_names_the_key(tmp_path, text, key):
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=key.replace(".", r"\.")):
        SubjectProfile.load(path)


@pytest.mark.parametrize("hints, field", [
    (SceneHints(height_m=-1.0), "hints.height_m"), (SceneHints(height_m=7.0), "hints.height_m"),
    (SceneHints(shoulder_width_m=float("nan")), "hints.shoulder_width_m"), (SceneHints(depth_m=0.0), "hints.depth_m"),
    (SceneHints(up_in_camera=np.zeros(3)), "hints.up_in_camera"), (SceneHints(fps=0.0), "hints.fps"),
    (SceneHints(upper_arm_m={"middle": 0.3}), "hints.upper_arm_m"),
    (SceneHints(depth_m=2.0, reference_frame=999), "hints.reference_frame"),
    (SceneHints(height_m=1.7, on_floor=True), "hints.on_floor"),
])
def test_bad_hints_name_the_field(spec, hints, field):
    track, truth = scene(spec, n_frames=20)
    with pytest.raises(InvalidInputError) as info:
        estimate_scene(track, truth.camera, hints)
    assert info.value.field == field


def test_a_track_without_shoulders_or_hips_is_refused(spec):
    from dataclasses import replace

    track, truth = scene(spec, n_frames=10)
    keep = [j for j in track.joints if j != "left_shoulder"]
    cols = [track.joints.index(j) for j in keep]
    no_shoulder = replace(track, joints=tuple(keep), points_px=track.points_px[:, cols], confidence=track.confidence[:, cols])
    with pytest.raises(InvalidInputError, match="left_shoulder"):
        estimate_scene(no_shoulder, truth.camera)
    with pytest.raises(InvalidInputError, match="calibrated_camera"):
        estimate_scene(track, "camera.yaml")


def test_profile_lengths_are_used_as_given(spec):
    track, truth = scene(spec, n_frames=40)
    arms = {s: ArmLengths(0.31, 0.25, 0.0, 0.0, "test") for s in ("right", "left")}
    est = estimate_scene(track, Camera(1400.0, 1400.0, 960.0, 540.0), SceneHints(profile=SubjectProfile(arms=arms)))
    assert est.lengths["right"].upper_arm_m == 0.31 and "ASSUMED" in est.used["depth"]
