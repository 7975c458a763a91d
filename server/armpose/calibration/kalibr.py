"""Kalibr camchain YAML (``camchain.yaml`` / ``camchain-imucam.yaml``)::

    cam0:
      camera_model: pinhole
      intrinsics: [fu, fv, pu, pv]
      distortion_model: radtan          # k1, k2, r1, r2 = OpenCV's k1, k2, p1, p2
      distortion_coeffs: [k1, k2, r1, r2]
      resolution: [width, height]
    cam1:
      T_cn_cnm1: 4x4                     # cam0 -> cam1
      T_cam_imu: 4x4                     # imu -> cam (imucam files)
      ...

Supported: ``pinhole`` with ``radtan`` or ``none``. Refused with the key named:
``equidistant`` (fisheye) and ``fov`` distortion, and the ``omni``, ``ds``, ``eucm``
camera models, which armpose's pinhole Camera cannot represent.

Extrinsics: with ``T_cam_imu`` the world is the IMU frame; otherwise the world is cam0's
frame and ``T_cn_cnm1`` is chained from it (cam0 gets the identity).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armpose.calibration.types import CalibratedCamera, make_camera, number_list, pick
from armpose.errors import CalibrationFileError


def is_camchain(doc: Any) -> bool:
    """Whether a decoded YAML document looks like a Kalibr camchain."""
    return isinstance(doc, dict) and isinstance(doc.get("cam0"), dict)


def load_camchain(path: str, doc: dict, camera: str | int | None = None) -> CalibratedCamera:
    """One camera (``cam0``, ``cam1``, … or an index) of a decoded camchain.

    Raises:
        CalibrationFileError: naming the file and ``camN.key``.
    """
    names = []
    while isinstance(doc.get(f"cam{len(names)}"), dict):
        names.append(f"cam{len(names)}")
    index = pick(path, names, camera)
    name = names[index]
    cam = doc[name]
    model = cam.get("camera_model", "pinhole")
    if model != "pinhole":
        raise CalibrationFileError(path, f"{name}.camera_model", f"{model!r} is not supported (pinhole only)")
    distortion_model = cam.get("distortion_model", "none")
    if distortion_model not in ("radtan", "none"):
        raise CalibrationFileError(path, f"{name}.distortion_model",
                                   f"{distortion_model!r} is not supported (radtan or none; armpose.Camera has "
                                   "OpenCV's pinhole distortion model only)")
    fu, fv, pu, pv = number_list(path, f"{name}.intrinsics", cam.get("intrinsics"), (4,))
    dist = number_list(path, f"{name}.distortion_coeffs", cam.get("distortion_coeffs", []),
                       (4,) if distortion_model == "radtan" else (0, 4))
    if distortion_model == "none":
        dist = dist[:0]
    size = number_list(path, f"{name}.resolution", cam.get("resolution"), (2,))
    K = np.array([[fu, 0.0, pu], [0.0, fv, pv], [0.0, 0.0, 1.0]])
    intrinsics = make_camera(path, f"{name}.intrinsics", K, dist, size)
    T = _pose(path, doc, names, index)
    if T is None:
        return CalibratedCamera(intrinsics, name=name, source=path)
    return CalibratedCamera(intrinsics, T[:3, :3], T[:3, 3], name, path)


def _pose(path: str, doc: dict, names: list[str], index: int) -> np.ndarray | None:
    """4x4 world -> camera ``index``, or None for a lone camera without an IMU."""
    name = names[index]
    if "T_cam_imu" in doc[name]:
        return _transform(path, f"{name}.T_cam_imu", doc[name]["T_cam_imu"])
    if len(names) == 1:
        return None
    T = np.eye(4)
    for i in range(1, index + 1):
        T = _transform(path, f"{names[i]}.T_cn_cnm1", doc[names[i]].get("T_cn_cnm1")) @ T
    return T


def _transform(path: str, key: str, value: Any) -> np.ndarray:
    T = number_list(path, key, value, (16,)).reshape(4, 4)
    R = T[:3, :3]
    if not np.allclose(T[3], [0, 0, 0, 1]) or not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or np.linalg.det(R) < 0:
        raise CalibrationFileError(path, key, "not a rigid 4x4 transform")
    return T
