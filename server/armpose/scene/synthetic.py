"""Whole-body synthetic scenes with known truth: the test bed of the scene estimation.

A person (torso template + two arms driven by gesture-like joint trajectories from
:mod:`armpose.synthetic`) stands 2–3 m in front of a virtual camera, turns slowly about
the vertical (a yaw sinusoid), leans a little, and is projected into a
:class:`armpose.body2d.BodyTrack` with optional Gaussian pixel noise, outliers and
left/right label swaps. The truth (shoulder centres, body rotation, lengths) comes back
beside the track.

Convention:
    Body frame: origin at the shoulder midpoint, x = the person's right, y = up,
    z = backwards (SPEC §2); ``R_camera_body`` holds the body axes as columns in camera
    axes (OpenCV camera: x right, y down, z forward).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.body2d import BodyTrack
from armpose.camera import Camera
from armpose.model.spec import ArmModelSpec
from armpose.synthetic import Scene, gesture_sequence, yaw_rotation

#: Joints the synthetic person has, in BodyTrack order.
BODY_JOINTS = ("nose", "neck", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
               "left_wrist", "right_wrist", "left_hip", "right_hip", "mid_hip")
#: Swappable left/right pairs (the order of :attr:`BodyTruth.swapped` columns).
PAIRS = ("shoulder", "elbow", "wrist", "hip")


@dataclass
class BodyTemplate:
    """Torso dimensions [m] of the synthetic person (joint centres, not skin).

    Attributes:
        shoulder_width_m: distance between the shoulder joint centres.
        hip_width_m: distance between the hip keypoints.
        torso_height_m: shoulder midpoint to hip midpoint.
        nose_up_m, nose_forward_m: the nose relative to the shoulder midpoint.
        upper_arm_m, forearm_m: (right, left) segment lengths.
    """

    shoulder_width_m: float = 0.36
    hip_width_m: float = 0.26
    torso_height_m: float = 0.50
    nose_up_m: float = 0.24
    nose_forward_m: float = 0.10
    upper_arm_m: tuple[float, float] = (0.30, 0.295)
    forearm_m: tuple[float, float] = (0.26, 0.265)

    def torso_points_in_body(self) -> dict[str, np.ndarray]:
        """(3,) torso keypoints in the body frame [m]."""
        w, wh, h = self.shoulder_width_m / 2, self.hip_width_m / 2, self.torso_height_m
        return {"right_shoulder": np.array([w, 0.0, 0.0]), "left_shoulder": np.array([-w, 0.0, 0.0]),
                "right_hip": np.array([wh, -h, 0.0]), "left_hip": np.array([-wh, -h, 0.0]),
                "mid_hip": np.array([0.0, -h, 0.0]), "neck": np.array([0.0, 0.02, 0.0]),
                "nose": np.array([0.0, self.nose_up_m, -self.nose_forward_m])}


@dataclass
class BodyTruth:
    """The truth behind a synthetic :class:`BodyTrack` (N frames).

    Attributes:
        camera: the virtual camera.
        R_camera_body: (N, 3, 3) body axes in the camera.
        shoulder_in_camera_m: {"right", "left"}: (N, 3) shoulder centres [m].
        points_in_camera_m: joint name -> (N, 3) [m], every joint of the track.
        q_rad: {"right", "left"}: (N, 4) joint angles [rad].
        template: the body dimensions.
        swapped: (N, 4) bool, the left/right labels exchanged in the track, per
            :data:`PAIRS`.
        timestamps_s: (N,) [s].
    """

    camera: Camera
    R_camera_body: np.ndarray
    shoulder_in_camera_m: dict[str, np.ndarray]
    points_in_camera_m: dict[str, np.ndarray]
    q_rad: dict[str, np.ndarray]
    template: BodyTemplate
    swapped: np.ndarray
    timestamps_s: np.ndarray


def default_camera() -> Camera:
    """1920×1080, f = 1400 px, principal point at the centre."""
    return Camera(fx_px=1400.0, fy_px=1400.0, cx_px=960.0, cy_px=540.0, width_px=1920, height_px=1080)


def body_rotations(n: int, fps: float, yaw_amplitude_deg: float, lean_deg: float,
                   yaw_offset_deg: float = 0.0) -> np.ndarray:
    """(N, 3, 3) body frames: a slow yaw sinusoid (period 6 s) about the body's up axis,
    after a constant forward lean of ``lean_deg`` about the body's x axis."""
    t = np.arange(n) / fps
    yaw = np.radians(yaw_offset_deg + yaw_amplitude_deg * np.sin(2 * np.pi * t / 6.0))
    c, s = np.cos(np.radians(lean_deg)), np.sin(np.radians(lean_deg))
    lean = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # y towards -z: forward
    return np.stack([yaw_rotation(a) @ lean for a in yaw])


def synthetic_body_track(rng: np.random.Generator, spec: ArmModelSpec, n_frames: int = 150, fps: float = 30.0,
                         template: BodyTemplate | None = None, camera: Camera | None = None,
                         depth_m: float = 2.5, yaw_amplitude_deg: float = 30.0, yaw_offset_deg: float = 0.0,
                         lean_deg: float = 0.0, sigma_px: float = 0.0, swap_rate: float = 0.0,
                         outlier_rate: float = 0.0, centre_offset_m: tuple[float, float] = (0.0, -0.25)
                         ) -> tuple[BodyTrack, BodyTruth]:
    """A seeded whole-body track and its truth.

    Args:
        rng: the generator (a seed reproduces everything).
        spec: the arm model (limits, DH chain).
        n_frames, fps: length and rate [1/s].
        template: body dimensions (default :class:`BodyTemplate`).
        camera: default :func:`default_camera`.
        depth_m: the shoulder midpoint's distance along the optical axis [m].
        yaw_amplitude_deg, yaw_offset_deg: the slow turn about the vertical [deg].
        lean_deg: forward lean [deg].
        sigma_px: Gaussian pixel noise [px].
        swap_rate: fraction of frames whose left/right labels of one random pair (or of
            every pair, one time in three) are exchanged.
        outlier_rate: fraction of keypoints moved by 40–120 px (confidence kept).
        centre_offset_m: (x, y) of the shoulder midpoint in the camera [m].
    """
    tpl = template or BodyTemplate()
    cam = camera or default_camera()
    rot = body_rotations(n_frames, fps, yaw_amplitude_deg, lean_deg, yaw_offset_deg)
    centre = np.array([centre_offset_m[0], centre_offset_m[1], depth_m])
    points = {name: centre + rot @ p for name, p in tpl.torso_points_in_body().items()}
    times, q = None, {}
    for k, side in enumerate(("right", "left")):
        times, q[side] = gesture_sequence(rng, spec, n_frames, fps)
        upper, fore = tpl.upper_arm_m[k], tpl.forearm_m[k]
        elbows, wrists = np.empty((n_frames, 3)), np.empty((n_frames, 3))
        for i in range(n_frames):  # one rotation per frame: Scene holds one
            scene = Scene(cam, points[f"{side}_shoulder"][i], rot[i], upper, fore, side)
            elbows[i], wrists[i] = scene.points_in_camera(spec, q[side][i])
        points[f"{side}_elbow"], points[f"{side}_wrist"] = elbows, wrists
    px = np.stack([cam.project(points[name]) for name in BODY_JOINTS], axis=1)
    if sigma_px > 0:
        px = px + rng.normal(scale=sigma_px, size=px.shape)
    if outlier_rate > 0:
        hit = rng.uniform(size=px.shape[:2]) < outlier_rate
        angle, amp = rng.uniform(0, 2 * np.pi, hit.sum()), rng.uniform(40, 120, hit.sum())
        px[hit] += np.stack([amp * np.cos(angle), amp * np.sin(angle)], axis=-1)
    swapped = np.zeros((n_frames, len(PAIRS)), bool)
    if swap_rate > 0:
        frames = np.flatnonzero(rng.uniform(size=n_frames) < swap_rate)
        for i in frames:
            cols = range(len(PAIRS)) if rng.uniform() < 1 / 3 else [int(rng.integers(len(PAIRS)))]
            for c in cols:
                swapped[i, c] = True
                a, b = BODY_JOINTS.index(f"left_{PAIRS[c]}"), BODY_JOINTS.index(f"right_{PAIRS[c]}")
                px[i, [a, b]] = px[i, [b, a]]
    track = BodyTrack(joints=BODY_JOINTS, points_px=px, confidence=np.ones(px.shape[:2]),
                      frame_index=np.arange(n_frames), timestamps_s=np.arange(n_frames) / fps,
                      image_size_px=(cam.width_px, cam.height_px), skeleton="synthetic", source="synthetic")
    truth = BodyTruth(camera=cam, R_camera_body=rot,
                      shoulder_in_camera_m={s: points[f"{s}_shoulder"] for s in ("right", "left")},
                      points_in_camera_m=points, q_rad=q, template=tpl, swapped=swapped,
                      timestamps_s=np.arange(n_frames) / fps)
    return track, truth
