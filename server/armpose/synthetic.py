"""Seeded synthetic scenes with known ground truth (SPEC §11).

A virtual calibrated camera (1920×1080, f ≈ 1400 px), a person 2–3 m away facing it
(± a torso yaw), arm lengths around 0.30 / 0.27 m, and motions generated in joint space
within the limits: minimum-jerk reaches between random targets, biased towards the
gesture space in front of the chest and face. Everything takes a ``numpy`` Generator,
so a seed reproduces a scene exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.camera import Camera
from armpose.solver import frames
from armpose.solver.inputs import BatchInput
from armpose.model.dh import elbow_wrist_in_base
from armpose.model.spec import ArmModelSpec


@dataclass
class Scene:
    """Camera, person placement and arm size of one synthetic recording.

    Attributes:
        camera: the virtual camera.
        shoulder_in_camera_m: (3,) shoulder centre [m].
        R_camera_body: (3, 3) body frame (right, up, backwards) in the camera.
        upper_arm_m, forearm_m: true segment lengths [m].
        side: ``"right"`` or ``"left"``.
    """

    camera: Camera
    shoulder_in_camera_m: np.ndarray
    R_camera_body: np.ndarray
    upper_arm_m: float
    forearm_m: float
    side: str = "right"

    def points_in_camera(self, spec: ArmModelSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True elbow and wrist (..., 3) in the camera frame for joint vectors q (..., 4) [m]."""
        elbow_base, wrist_base = elbow_wrist_in_base(spec, q, self.upper_arm_m, self.forearm_m)
        R_camera_base = frames.R_camera_base(self.R_camera_body, self.side, spec.R_torso_base)
        return (elbow_base @ R_camera_base.T + self.shoulder_in_camera_m,
                wrist_base @ R_camera_base.T + self.shoulder_in_camera_m)

    def R_torso_camera(self) -> np.ndarray:
        """(3, 3) camera axes in the arm's torso axes."""
        return frames.R_torso_camera(self.R_camera_body, self.side)

    def batch_input(self, elbow_px: np.ndarray, wrist_px: np.ndarray, upper_arm_m: float | None = None,
                    forearm_m: float | None = None) -> BatchInput:
        """A solver input for these keypoints, with the scene's shoulder, torso and lengths."""
        return BatchInput.build(
            self.camera, elbow_px, wrist_px, self.shoulder_in_camera_m,
            self.upper_arm_m if upper_arm_m is None else upper_arm_m,
            self.forearm_m if forearm_m is None else forearm_m,
            R_camera_body=self.R_camera_body, side=self.side)


def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """Body frame facing the camera, turned by ``yaw_rad`` about the body's up axis."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.diag([-1.0, -1.0, 1.0]) @ turn


def random_scene(rng: np.random.Generator, side: str = "right", yaw_deg: float = 25.0,
                 distortion: bool = False) -> Scene:
    """A camera and a person 2–3 m away, turned by up to ± ``yaw_deg``."""
    f = rng.uniform(1200.0, 1600.0)
    dist = tuple(rng.uniform(-0.05, 0.05, 5) * np.array([1, 0.2, 0.02, 0.02, 0.05])) if distortion else ()
    camera = Camera(fx_px=f, fy_px=f * rng.uniform(0.98, 1.02), cx_px=960.0 + rng.uniform(-20, 20),
                    cy_px=540.0 + rng.uniform(-20, 20), skew_px=0.0, distortion=dist, width_px=1920, height_px=1080)
    depth = rng.uniform(2.0, 3.0)
    lateral = -0.18 if side == "right" else 0.18  # the person's right is the camera's left
    shoulder = np.array([lateral + rng.uniform(-0.3, 0.3), rng.uniform(-0.45, -0.2), depth])
    return Scene(camera=camera, shoulder_in_camera_m=shoulder,
                 R_camera_body=yaw_rotation(np.radians(rng.uniform(-yaw_deg, yaw_deg))),
                 upper_arm_m=rng.uniform(0.27, 0.33), forearm_m=rng.uniform(0.24, 0.30), side=side)


def random_postures(rng: np.random.Generator, spec: ArmModelSpec, n: int, margin_rad: float = 0.0) -> np.ndarray:
    """(n, 4) joint vectors uniform within the limits shrunk by ``margin_rad`` [rad]."""
    lo, hi = spec.lower_rad + margin_rad, spec.upper_rad - margin_rad
    return lo + rng.uniform(size=(n, 4)) * (hi - lo)


def gesture_targets(rng: np.random.Generator, spec: ArmModelSpec, n: int, spread: float = 0.35) -> np.ndarray:
    """(n, 4) targets around the comfort posture (the gesture space), clipped to the limits."""
    span = spec.upper_rad - spec.lower_rad
    q = spec.comfort_q_rad + rng.normal(scale=spread, size=(n, 4)) * span * np.array([0.5, 0.5, 0.5, 0.6])
    return np.clip(q, spec.lower_rad + 0.02, spec.upper_rad - 0.02)


def minimum_jerk(q_start: np.ndarray, q_end: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Minimum-jerk interpolation at normalised times s ∈ [0, 1] (Flash & Hogan), (len(s), 4)."""
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    return q_start + shape[:, None] * (q_end - q_start)


def gesture_sequence(rng: np.random.Generator, spec: ArmModelSpec, n_frames: int, fps: float = 30.0,
                     reach_s: tuple[float, float] = (0.4, 1.2), jitter_timestamps: bool = False
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Timestamps (T,) [s] and joint trajectory (T, 4) [rad] of gesture-like reaches."""
    q, times, t0 = [], [], 0.0
    current = gesture_targets(rng, spec, 1)[0]
    while len(q) < n_frames:
        target = gesture_targets(rng, spec, 1)[0]
        duration = rng.uniform(*reach_s)
        steps = max(2, int(round(duration * fps)))
        s = np.arange(steps) / steps
        q.extend(minimum_jerk(current, target, s))
        times.extend(t0 + s * duration)
        t0 += duration
        current = target
    times_arr = np.array(times[:n_frames])
    if jitter_timestamps:
        times_arr = times_arr + rng.uniform(-0.3, 0.3, n_frames) / fps
        times_arr.sort()
    return times_arr, np.array(q[:n_frames])


def add_noise(rng: np.random.Generator, pixels: np.ndarray, sigma_px: float, kind: str = "gaussian") -> np.ndarray:
    """Pixels plus noise: Gaussian of std ``sigma_px`` or uniform in a disc of radius ``sigma_px``."""
    if sigma_px == 0:
        return pixels.copy()
    if kind == "gaussian":
        return pixels + rng.normal(scale=sigma_px, size=pixels.shape)
    if kind == "uniform":
        # Uniform in direction, amplitude uniform in [0, sigma_px] (the paper's "uniform in every direction").
        angle = rng.uniform(0, 2 * np.pi, pixels.shape[:-1])
        amp = rng.uniform(0, sigma_px, pixels.shape[:-1])
        return pixels + np.stack([amp * np.cos(angle), amp * np.sin(angle)], axis=-1)
    raise ValueError(f"noise kind must be 'gaussian' or 'uniform', got {kind!r}")
