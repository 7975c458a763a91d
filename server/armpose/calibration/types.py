"""The result of reading a calibration file: intrinsics and, when the file has them,
extrinsics, plus the shared checks that turn a bad value into one error naming its key.

Convention:
    ``x_camera = R_camera_world @ x_world + t_camera_world_m`` (OpenCV's rvec/tvec,
    Pose2Sim's ``rotation``/``translation``): world points [m] into the camera frame
    (x right, y down, z forward).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armpose.camera import Camera
from armpose.errors import CalibrationFileError, InvalidInputError


@dataclass(frozen=True)
class CalibratedCamera:
    """A camera read from a file.

    Attributes:
        camera: intrinsics (pinhole, skew, OpenCV distortion).
        R_camera_world: (3, 3) rotation, world axes in the camera frame, or None.
        t_camera_world_m: (3,) the world origin in the camera frame [m], or None.
        name: the camera's name in the file ("" when the file holds one unnamed camera).
        source: the file, for messages.
    """

    camera: Camera
    R_camera_world: np.ndarray | None = None
    t_camera_world_m: np.ndarray | None = None
    name: str = ""
    source: str = ""

    @property
    def has_extrinsics(self) -> bool:
        """True when the file gave the camera's pose in a world frame."""
        return self.R_camera_world is not None

    def world_to_camera(self, points_in_world_m: np.ndarray) -> np.ndarray:
        """(..., 3) world points [m] -> camera frame [m]; needs extrinsics."""
        if self.R_camera_world is None or self.t_camera_world_m is None:
            raise InvalidInputError("extrinsics", f"{self.source or 'calibration'}: the file has no camera pose")
        return np.asarray(points_in_world_m, float) @ self.R_camera_world.T + self.t_camera_world_m


def number_list(path: str, key: str, value: Any, sizes: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a flat float array of one of ``sizes`` (any length when None), finite.

    Raises:
        CalibrationFileError: naming ``path`` and ``key``.
    """
    if value is None:
        raise CalibrationFileError(path, key, "missing")
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise CalibrationFileError(path, key, f"must be numbers, got {value!r}"[:200]) from None
    if sizes is not None and arr.size not in sizes:
        raise CalibrationFileError(path, key, f"needs {' or '.join(map(str, sizes))} numbers, got {arr.size}")
    if not np.isfinite(arr).all():
        raise CalibrationFileError(path, key, "values must be finite")
    return arr


def make_camera(path: str, key: str, K: np.ndarray, distortion=(), image_size_px=(0, 0),
                distortion_key: str = "distortion") -> Camera:
    """A :class:`Camera` from a 3x3 matrix, distortion and (width, height) [px].

    Raises:
        CalibrationFileError: naming ``key`` when the matrix is not an upper-triangular K or
            the camera is invalid (e.g. focal length <= 0).
    """
    K = np.asarray(K, dtype=float).reshape(3, 3)
    if K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
        raise CalibrationFileError(path, key, f"not an intrinsic matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]]: "
                                              f"{K.tolist()}")
    width, height = (int(round(float(v))) for v in image_size_px)
    try:
        return Camera(fx_px=float(K[0, 0]), fy_px=float(K[1, 1]), cx_px=float(K[0, 2]), cy_px=float(K[1, 2]),
                      skew_px=float(K[0, 1]), distortion=tuple(float(v) for v in np.ravel(distortion)),
                      width_px=width, height_px=height)
    except InvalidInputError as exc:
        raise CalibrationFileError(path, distortion_key if "distortion" in exc.field else key, exc.reason) from None


def rotation(path: str, key: str, value: Any) -> np.ndarray:
    """A rotation from a Rodrigues vector (3 numbers) or a 3x3 matrix, checked orthonormal.

    Raises:
        CalibrationFileError: naming ``key``.
    """
    arr = number_list(path, key, value, (3, 9))
    if arr.size == 3:
        import cv2

        return cv2.Rodrigues(arr.reshape(3, 1))[0]
    R = arr.reshape(3, 3)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise CalibrationFileError(path, key, "not a rotation matrix (R Rᵀ ≠ I or det < 0)")
    return R


def pick(path: str, names: list[str], camera: str | int | None) -> int:
    """Index of the camera asked for among ``names`` (a name, or an index from 0).

    Raises:
        CalibrationFileError: on key ``camera`` for -1, an index out of range or an unknown
            name, listing the cameras the file has.
    """
    listing = ", ".join(f"{i}: {n}" for i, n in enumerate(names))
    if camera is None:
        if len(names) > 1:
            raise CalibrationFileError(path, "camera", f"the file has {len(names)} cameras; choose one by name or "
                                                       f"index ({listing})")
        return 0
    if isinstance(camera, str) and camera.strip().lstrip("-").isdigit():
        camera = int(camera)
    if isinstance(camera, bool):
        raise CalibrationFileError(path, "camera", f"must be a name or an index, got {camera!r}")
    if isinstance(camera, int):
        if not 0 <= camera < len(names):
            raise CalibrationFileError(path, "camera", f"index {camera} out of range; cameras: {listing}")
        return camera
    if camera not in names:
        raise CalibrationFileError(path, "camera", f"no camera named {camera!r}; cameras: {listing}")
    return names.index(camera)
