"""OpenCV ``FileStorage`` calibration files (YAML, XML or JSON), read and written.

Read: ``camera_matrix`` or ``cameraMatrix`` (3x3), ``distortion_coefficients`` or
``distCoeffs`` (0, 4, 5, 8, 12 or 14 values), the image size as ``image_width`` /
``image_height`` or ``image_size`` / ``imageSize`` / ``cameraResolution`` ``[w, h]``, and
optional extrinsics: ``rvec`` / ``rotation_vector`` (Rodrigues) or ``R`` /
``rotation_matrix`` (3x3) with ``tvec`` / ``translation_vector`` / ``T`` [m].
Written (what OpenCV's calibration sample writes, so its tools read it back):

.. code-block:: yaml

    %YAML:1.0
    ---
    image_width: 1920
    image_height: 1080
    camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [fx, s, cx, 0, fy, cy, 0, 0, 1]}
    distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5, dt: d, data: [k1, k2, p1, p2, k3]}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from armpose.calibration.types import CalibratedCamera, make_camera, number_list, rotation
from armpose.errors import CalibrationFileError

MATRIX_KEYS = ("camera_matrix", "cameraMatrix", "K")
DISTORTION_KEYS = ("distortion_coefficients", "distCoeffs", "dist_coeffs", "D")
SIZE_KEYS = ("image_size", "imageSize", "cameraResolution")
ROTATION_KEYS = ("rvec", "rotation_vector", "R", "rotation_matrix")
TRANSLATION_KEYS = ("tvec", "translation_vector", "T")


def load_filestorage(path: str | Path) -> CalibratedCamera:
    """Read one camera from a FileStorage YAML/XML file.

    Raises:
        CalibrationFileError: naming the file and the key that is missing or wrong.
    """
    import cv2

    p = str(path)
    try:
        fs = cv2.FileStorage(p, cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise CalibrationFileError(p, "<file>", f"OpenCV FileStorage cannot parse it: {_first_line(exc)}") from None
    try:
        if not fs.isOpened():
            raise CalibrationFileError(p, "<file>", "OpenCV FileStorage cannot open it")
        values = {key: _node(p, key, fs.getNode(key)) for key in
                  MATRIX_KEYS + DISTORTION_KEYS + SIZE_KEYS + ROTATION_KEYS + TRANSLATION_KEYS
                  + ("image_width", "image_height")}
    finally:
        fs.release()
    matrix_key = next((k for k in MATRIX_KEYS if values[k] is not None), None)
    if matrix_key is None:
        raise CalibrationFileError(p, "camera_matrix", f"missing (looked for {' / '.join(MATRIX_KEYS)})")
    K = number_list(p, matrix_key, values[matrix_key], (9,))
    dist_key = next((k for k in DISTORTION_KEYS if values[k] is not None), None)
    dist = number_list(p, dist_key, values[dist_key]) if dist_key else ()
    size = _size(p, values)
    camera = make_camera(p, matrix_key, K, dist, size, dist_key or "distortion_coefficients")
    rot_key = next((k for k in ROTATION_KEYS if values[k] is not None), None)
    tr_key = next((k for k in TRANSLATION_KEYS if values[k] is not None), None)
    if (rot_key is None) != (tr_key is None):
        missing = "tvec" if tr_key is None else "rvec"
        raise CalibrationFileError(p, missing, "extrinsics need both a rotation and a translation")
    if rot_key is None:
        return CalibratedCamera(camera, source=p)
    return CalibratedCamera(camera, rotation(p, rot_key, values[rot_key]),
                            number_list(p, tr_key, values[tr_key], (3,)), source=p)


def save_filestorage(path: str | Path, camera, extra: dict[str, Any] | None = None) -> None:
    """Write ``camera`` (a :class:`armpose.Camera`) in the layout of the module docstring,
    plus ``extra`` scalars (e.g. ``avg_reprojection_error``)."""
    import cv2

    width, height = camera.width_px, camera.height_px
    if not Path(path).parent.is_dir():
        raise CalibrationFileError(str(path), "<file>", "cannot write: no such folder")
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        raise CalibrationFileError(str(path), "<file>", "cannot write it")
    try:
        fs.write("image_width", int(width))
        fs.write("image_height", int(height))
        fs.write("camera_matrix", camera.matrix)
        fs.write("distortion_coefficients", np.asarray(camera.distortion, dtype=float).reshape(1, -1)
                 if camera.distortion else np.zeros((1, 5)))
        for key, value in (extra or {}).items():
            fs.write(key, value)
    finally:
        fs.release()


def _size(p: str, values: dict) -> tuple[float, float]:
    if values["image_width"] is not None or values["image_height"] is not None:
        w = number_list(p, "image_width", values["image_width"], (1,))[0]
        h = number_list(p, "image_height", values["image_height"], (1,))[0]
        return w, h
    key = next((k for k in SIZE_KEYS if values[k] is not None), None)
    if key is None:
        return 0, 0
    w, h = number_list(p, key, values[key], (2,))
    return w, h


def _node(p: str, key: str, node) -> Any:
    """A FileNode as a matrix, a list of numbers, a number, or None when absent/empty."""
    import cv2

    if node is None or node.empty() or node.isNone():
        return None
    if node.isMap():
        try:
            mat = node.mat()
        except cv2.error as exc:
            raise CalibrationFileError(p, key, f"not a readable !!opencv-matrix: {_first_line(exc)}") from None
        return None if mat is None else mat
    if node.isSeq():
        return [node.at(i).real() for i in range(node.size())]
    if node.isReal() or node.isInt():
        return node.real()
    return node.string()


def _first_line(exc: Exception) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__
