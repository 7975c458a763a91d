"""A solve request as users write it (JSON, proto) and its conversion to solver arrays.

One frame or many share the camera, the arm side, the options and, unless given per
frame, the segment lengths and torso rotation. The shoulder is given per frame in one
of three modes (SPEC §5): its 3D position, its pixel and depth, or its pixel alone
(scale-free: depth 1, lengths in the same unit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.frames import FACING_CAMERA
from armpose.solver.inputs import (MAX_DISTANCE_M, MAX_PIXEL_PX, BatchInput, SolveOptions, check_rotation,
                                   shoulder_from_depth)
from armpose.model.spec import ArmModelSpec

SHOULDER_MODES = ("position", "depth", "scale_free")


@dataclass
class Shoulder:
    """Where the shoulder is, in one of three modes.

    Attributes:
        mode: ``"position"`` (``position_in_camera_m`` given), ``"depth"`` (``pixel_px``
            and ``depth_m``) or ``"scale_free"`` (``pixel_px``; depth 1).
        position_in_camera_m: (3,) [m], camera frame.
        pixel_px: (2,) [px].
        depth_m: Z0 [m] (camera-frame z of the shoulder).
    """

    mode: str
    position_in_camera_m: np.ndarray | None = None
    pixel_px: np.ndarray | None = None
    depth_m: float | None = None

    def resolve(self, camera: Camera, field_path: str = "shoulder") -> np.ndarray:
        """(3,) shoulder centre in the camera frame [m]; raises naming the bad field."""
        if self.mode == "position":
            if self.position_in_camera_m is None:
                raise InvalidInputError(f"{field_path}.position_in_camera_m", "required in mode 'position'")
            return _vector(self.position_in_camera_m, 3, f"{field_path}.position_in_camera_m")
        if self.mode not in SHOULDER_MODES:
            raise InvalidInputError(f"{field_path}.mode", f"must be one of {SHOULDER_MODES}, got {self.mode!r}")
        if self.pixel_px is None:
            raise InvalidInputError(f"{field_path}.pixel_px", f"required in mode {self.mode!r}")
        pixel = _vector(self.pixel_px, 2, f"{field_path}.pixel_px")
        depth = 1.0 if self.mode == "scale_free" else self.depth_m
        if depth is None or not np.isfinite(depth) or depth <= 0:
            raise InvalidInputError(f"{field_path}.depth_m", f"must be a finite depth > 0 m, got {depth!r}")
        if depth > MAX_DISTANCE_M:
            raise InvalidInputError(f"{field_path}.depth_m", f"must be at most {MAX_DISTANCE_M:g} m, got {depth!r}")
        if np.abs(pixel).max() > MAX_PIXEL_PX:
            raise InvalidInputError(f"{field_path}.pixel_px", f"must be within ±{MAX_PIXEL_PX:g} px")
        return shoulder_from_depth(camera, pixel[None], depth)[0]


@dataclass
class Frame:
    """One image's keypoints.

    Attributes:
        elbow_px, wrist_px: (2,) keypoints [px].
        shoulder: the shoulder for this frame.
        elbow_confidence, wrist_confidence: detector confidences in [0, 1] (default 1).
        upper_arm_m, forearm_m: per-frame lengths [m] (default: the request's).
        R_camera_body: (3, 3) per-frame body axes in camera axes (default: the request's).
        timestamp_s: time of the frame [s] (sequences only).
    """

    elbow_px: np.ndarray
    wrist_px: np.ndarray
    shoulder: Shoulder
    elbow_confidence: float = 1.0
    wrist_confidence: float = 1.0
    upper_arm_m: float | None = None
    forearm_m: float | None = None
    R_camera_body: np.ndarray | None = None
    timestamp_s: float | None = None


@dataclass
class SolveRequest:
    """Frames of one arm seen by one camera, with what they share.

    Attributes:
        camera: intrinsics.
        frames: the frames.
        side: ``"right"`` or ``"left"``.
        upper_arm_m, forearm_m: lengths [m] (default: the model's).
        R_camera_body: (3, 3) body axes in camera axes, x_camera = R · x_body (default:
            facing the camera, see docs/ARCHITECTURE.md).
        options: solver options (noise σ etc.).
    """

    camera: Camera
    frames: list[Frame]
    side: str = "right"
    upper_arm_m: float | None = None
    forearm_m: float | None = None
    R_camera_body: np.ndarray | None = None
    options: SolveOptions = field(default_factory=SolveOptions)

    def to_batch(self, spec: ArmModelSpec) -> tuple[BatchInput, list[InvalidInputError]]:
        """Solver arrays for every frame, and the errors of frames that cannot even be
        converted (their arrays are filled with placeholders that the solver marks bad)."""
        n = len(self.frames)
        shoulder = np.zeros((n, 3))
        elbow, wrist = np.zeros((n, 2)), np.zeros((n, 2))
        l1 = np.full(n, self.upper_arm_m if self.upper_arm_m is not None else spec.upper_arm_m, float)
        l2 = np.full(n, self.forearm_m if self.forearm_m is not None else spec.forearm_m, float)
        base_rot = FACING_CAMERA if self.R_camera_body is None else check_rotation(self.R_camera_body,
                                                                                    "R_camera_body")
        rot = np.repeat(base_rot[None], n, axis=0)
        conf = np.ones((n, 2))
        errors: list[InvalidInputError] = []
        for i, frame in enumerate(self.frames):
            try:
                elbow[i] = _vector(frame.elbow_px, 2, "elbow_px")
                wrist[i] = _vector(frame.wrist_px, 2, "wrist_px")
                shoulder[i] = frame.shoulder.resolve(self.camera)
                conf[i] = (float(frame.elbow_confidence), float(frame.wrist_confidence))
                if frame.upper_arm_m is not None:
                    l1[i] = float(frame.upper_arm_m)
                if frame.forearm_m is not None:
                    l2[i] = float(frame.forearm_m)
                if frame.R_camera_body is not None:
                    rot[i] = check_rotation(frame.R_camera_body, "R_camera_body")
            except InvalidInputError as exc:
                errors.append(InvalidInputError(exc.field, exc.reason, frame=i))
                shoulder[i] = np.nan  # makes the solver's own validation reject the frame
            except (TypeError, ValueError) as exc:
                errors.append(InvalidInputError("frame", f"cannot be read: {exc}", frame=i))
                shoulder[i] = np.nan
        inp = BatchInput.build(self.camera, elbow, wrist, shoulder, l1, l2, rot, conf[:, 0], conf[:, 1], self.side)
        return inp, errors


def _vector(value, size: int, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"must be {size} numbers: {exc}") from exc
    if arr.shape != (size,):
        raise InvalidInputError(name, f"must be {size} numbers, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(name, "must be finite (got NaN or inf)")
    return arr
