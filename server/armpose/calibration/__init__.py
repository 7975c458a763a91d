"""Camera calibration files and board calibration (docs/CALIBRATION.md).

- :func:`load_calibration`: OpenCV FileStorage YAML/XML, Pose2Sim ``Calib.toml``, ROS
  ``camera_info``, Kalibr camchain -> :class:`CalibratedCamera` (intrinsics + extrinsics).
- :func:`save_calibration`: OpenCV FileStorage YAML.
- :func:`calibrate_from_images`: chessboard / ChArUco images -> camera, per-image errors.
"""

from armpose.calibration.board import BoardSpec, CalibrationResult, View, calibrate_from_images
from armpose.calibration.loader import load_calibration
from armpose.calibration.opencv_fs import save_filestorage as save_calibration
from armpose.calibration.types import CalibratedCamera

__all__ = ["BoardSpec", "CalibratedCamera", "CalibrationResult", "View", "calibrate_from_images",
           "load_calibration", "save_calibration"]
