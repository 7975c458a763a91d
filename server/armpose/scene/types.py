"""What the scene estimation takes besides the keypoints (:class:`SceneHints`), what it
returns (:class:`SceneEstimate`), and the camera it accepts.

Convention:
    Camera frame is OpenCV's (x right, y down, z forward). ``R_camera_body`` holds the
    body axes (x = the person's right, y = up, z = backwards) as columns in camera axes,
    as :class:`armpose.solver.inputs.BatchInput` ``R_camera_body`` does. Extrinsics are
    OpenCV's: ``x_camera = R_camera_world · x_world + t_camera_world_m``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armpose.body2d import BodyTrack
from armpose.camera import Camera
from armpose.errors import InvalidInputError

SIDES = ("right", "left")


@dataclass
class CameraGeometry:
    """Intrinsics and, when known, extrinsics of the camera that saw the track.

    Attributes:
        camera: intrinsics.
        R_camera_world: (3, 3) or None.
        t_camera_world_m: (3,) [m] or None.
    """

    camera: Camera
    R_camera_world: np.ndarray | None = None
    t_camera_world_m: np.ndarray | None = None

    @property
    def has_extrinsics(self) -> bool:
        """Whether the world frame (and so gravity and the floor) is known."""
        return self.R_camera_world is not None


def camera_geometry(calibrated: Any) -> CameraGeometry:
    """Accept an :class:`armpose.camera.Camera` or any object with ``.camera`` and optional
    ``.R_camera_world`` / ``.t_camera_world_m`` (``armpose.calibration.CalibratedCamera``).

    Raises:
        InvalidInputError: field ``calibrated_camera`` when it is neither, or when the
            extrinsics are not a rotation and a 3-vector.
    """
    if isinstance(calibrated, CameraGeometry):
        return calibrated
    if isinstance(calibrated, Camera):
        return CameraGeometry(calibrated)
    camera = getattr(calibrated, "camera", None)
    if not isinstance(camera, Camera):
        raise InvalidInputError("calibrated_camera", f"needs a Camera or an object with .camera, got {type(calibrated).__name__}")
    rot, t = getattr(calibrated, "R_camera_world", None), getattr(calibrated, "t_camera_world_m", None)
    if rot is None:
        return CameraGeometry(camera)
    rot = np.asarray(rot, dtype=float)
    if rot.shape != (3, 3) or not np.all(np.isfinite(rot)) or np.abs(rot.T @ rot - np.eye(3)).max() > 1e-6 \
            or np.linalg.det(rot) <= 0:
        raise InvalidInputError("calibrated_camera.R_camera_world", "must be a finite proper 3x3 rotation")
    t = np.zeros(3) if t is None else np.asarray(t, dtype=float)
    if t.shape != (3,) or not np.all(np.isfinite(t)):
        raise InvalidInputError("calibrated_camera.t_camera_world_m", f"must be 3 finite numbers, got shape {t.shape}")
    return CameraGeometry(camera, rot, t)


@dataclass
class SceneHints:
    """What the caller knows about the person and the scene (all optional).

    Attributes:
        height_m: body height [m] (the torso height is :data:`TORSO_PER_HEIGHT` of it).
        shoulder_width_m: distance between the shoulder joint centres [m].
        depth_m: paper §4.1: the shoulder midpoint's depth [m] at ``reference_frame``
            (1.0 with lengths in the same unit = the scale-free mode).
        reference_frame: index into the track for ``depth_m`` (default: the frame of
            median apparent torso size).
        metric_points_m: joint name -> (N, 3) metric 3D points in any frame (e.g.
            MediaPipe world landmarks); only distances are used.
        shoulder_in_camera_m: side -> (N, 3) shoulder centres given outright [m].
        upper_arm_m, forearm_m: side -> length [m], given outright.
        profile: a saved :class:`armpose.scene.profile.SubjectProfile` to reuse.
        up_in_camera: (3,) gravity "up" in the camera frame (e.g. from an IMU).
        up_in_world: (3,) "up" in the world frame of the extrinsics (default +z).
        on_floor: the person stands on the world's floor plane (``up_in_world · x = 0``):
            with the extrinsics and ``height_m``, the shoulders' height above it fixes the
            depth.
        pixel_sigma_px: keypoint noise [px] (default: estimated from the track's jitter).
        arm_sign_evidence: let the arms' plausibility vote on which shoulder is nearer
            (:mod:`armpose.scene.arm_evidence`; two extra solves per arm).
        smoothing_s: temporal smoothing of the torso and depth (Gaussian σ) [s].
        fps: frame rate when the track has no timestamps [1/s].
    """

    height_m: float | None = None
    shoulder_width_m: float | None = None
    depth_m: float | None = None
    reference_frame: int | None = None
    metric_points_m: dict[str, np.ndarray] | None = None
    shoulder_in_camera_m: dict[str, np.ndarray] | None = None
    upper_arm_m: dict[str, float] | None = None
    forearm_m: dict[str, float] | None = None
    profile: Any = None
    up_in_camera: np.ndarray | None = None
    up_in_world: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    on_floor: bool = False
    pixel_sigma_px: float | None = None
    arm_sign_evidence: bool = True
    smoothing_s: float = 0.1
    fps: float = 30.0

    def validate(self) -> None:
        """Raise :class:`InvalidInputError` naming the bad hint."""
        for name in ("height_m", "shoulder_width_m", "depth_m", "pixel_sigma_px"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"hints.{name}", f"must be finite and > 0, got {value!r}")
        if self.height_m is not None and not 0.5 <= self.height_m <= 2.6:
            raise InvalidInputError("hints.height_m", f"must be a human height in [0.5, 2.6] m, got {self.height_m!r}")
        if self.shoulder_width_m is not None and not 0.1 <= self.shoulder_width_m <= 0.8:
            raise InvalidInputError("hints.shoulder_width_m", f"must be in [0.1, 0.8] m, got {self.shoulder_width_m!r}")
        if not (np.isfinite(self.smoothing_s) and self.smoothing_s >= 0):
            raise InvalidInputError("hints.smoothing_s", f"must be finite and >= 0, got {self.smoothing_s!r}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise InvalidInputError("hints.fps", f"must be > 0, got {self.fps!r}")
        for name in ("up_in_camera", "up_in_world"):
            value = getattr(self, name)
            if value is not None:
                v = np.asarray(value, dtype=float)
                if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-9:
                    raise InvalidInputError(f"hints.{name}", "must be a finite non-zero 3-vector")
        for name in ("upper_arm_m", "forearm_m"):
            for side, value in (getattr(self, name) or {}).items():
                if side not in SIDES:
                    raise InvalidInputError(f"hints.{name}", f"sides are 'right' and 'left', got {side!r}")
                if not (np.isfinite(value) and 0 < value < 1.0):
                    raise InvalidInputError(f"hints.{name}.{side}", f"must be in (0, 1) m, got {value!r}")


@dataclass
class ArmLengths:
    """Segment lengths of one arm with their uncertainty [m] and where they came from."""

    upper_arm_m: float
    forearm_m: float
    upper_arm_std_m: float
    forearm_std_m: float
    method: str


@dataclass
class SceneEstimate:
    """The scene of an N-frame track, estimated from its 2D keypoints.

    Attributes:
        shoulder_in_camera_m: side -> (N, 3) shoulder centre [m].
        shoulder_depth_std_m: side -> (N,) standard deviation of its depth [m].
        lengths: side -> :class:`ArmLengths`.
        R_camera_body: (N, 3, 3) body axes in the camera.
        R_std_deg: (N,) rotation uncertainty: RMS angle to the truth expected [deg].
        yaw_deg: (N,) turn from facing the camera about the body's up axis [deg]
            (positive: the person's right shoulder nearer the camera).
        swapped: (N, 4) bool, the left/right labels exchanged by the detector and
            corrected, per pair ("shoulder", "elbow", "wrist", "hip").
        track: the input track with the swaps corrected.
        used: what each part came from, in words (for reports and the JSON output).
        pixel_sigma_px: the keypoint noise used [px].
        profile: the subject's dimensions (``SubjectProfile``), to save and reuse.
    """

    shoulder_in_camera_m: dict[str, np.ndarray]
    shoulder_depth_std_m: dict[str, np.ndarray]
    lengths: dict[str, ArmLengths]
    R_camera_body: np.ndarray
    R_std_deg: np.ndarray
    yaw_deg: np.ndarray
    swapped: np.ndarray
    track: BodyTrack
    used: dict[str, str]
    pixel_sigma_px: float
    profile: Any = None

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.R_camera_body.shape[0])
