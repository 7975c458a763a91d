"""ROS ``camera_info`` YAML, as ``camera_calibration`` writes it (ROS 1 and 2)::

    image_width: 640
    image_height: 480
    camera_name: narrow_stereo
    camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
    distortion_model: plumb_bob
    distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
    rectification_matrix: ...
    projection_matrix: ...

and the ``sensor_msgs/CameraInfo`` message as ``rostopic echo`` / ``ros2 topic echo``
prints it (``width``, ``height``, ``K`` or ``k``, ``D`` or ``d``). ``plumb_bob`` and
``rational_polynomial`` are OpenCV's model; ``equidistant`` (fisheye) is refused.
Rectification and projection matrices are ignored (the raw image's intrinsics are used).
"""

from __future__ import annotations

from typing import Any

from armpose.calibration.types import CalibratedCamera, make_camera, number_list
from armpose.errors import CalibrationFileError

SUPPORTED_MODELS = ("plumb_bob", "rational_polynomial", "none", "")


def is_camera_info(doc: Any) -> bool:
    """Whether a decoded YAML document looks like a camera_info file or message."""
    return isinstance(doc, dict) and (isinstance(doc.get("camera_matrix"), dict) or "K" in doc or "k" in doc)


def load_camera_info(path: str, doc: dict) -> CalibratedCamera:
    """The camera of a decoded camera_info document (no extrinsics: ROS keeps them in tf).

    Raises:
        CalibrationFileError: naming the file and the key.
    """
    if isinstance(doc.get("camera_matrix"), dict):
        K = number_list(path, "camera_matrix.data", doc["camera_matrix"].get("data"), (9,))
        dist_node = doc.get("distortion_coefficients") or {}
        if not isinstance(dist_node, dict):
            raise CalibrationFileError(path, "distortion_coefficients", "must be {rows, cols, data}")
        dist_key, dist = "distortion_coefficients.data", dist_node.get("data", [])
        w_key, h_key = "image_width", "image_height"
    else:
        k_key = "K" if "K" in doc else "k"
        K = number_list(path, k_key, doc[k_key], (9,))
        dist_key = "D" if "D" in doc else "d"
        dist = doc.get(dist_key, [])
        w_key, h_key = "width", "height"
    model = str(doc.get("distortion_model", "plumb_bob") or "")
    if model not in SUPPORTED_MODELS:
        raise CalibrationFileError(path, "distortion_model", f"{model!r} is not supported (armpose.Camera has "
                                                             f"OpenCV's model: {', '.join(SUPPORTED_MODELS[:2])})")
    coefficients = number_list(path, dist_key, dist if dist is not None else [], (0, 4, 5, 8, 12, 14))
    size = (number_list(path, w_key, doc.get(w_key, 0), (1,))[0], number_list(path, h_key, doc.get(h_key, 0), (1,))[0])
    return CalibratedCamera(make_camera(path, "camera_matrix" if w_key == "image_width" else "K", K, coefficients, size),
                            name=str(doc.get("camera_name", "")), source=path)
