"""One entry point for every calibration file armpose reads (docs/CALIBRATION.md)."""

from __future__ import annotations

from pathlib import Path

from armpose.calibration.kalibr import is_camchain, load_camchain
from armpose.calibration.opencv_fs import load_filestorage
from armpose.calibration.pose2sim import load_pose2sim
from armpose.calibration.ros import is_camera_info, load_camera_info
from armpose.calibration.types import CalibratedCamera, pick
from armpose.errors import CalibrationFileError


def load_calibration(path: str | Path, camera: str | int | None = None) -> CalibratedCamera:
    """Read a camera from an OpenCV FileStorage (YAML/XML/JSON), Pose2Sim ``Calib.toml``, ROS
    ``camera_info`` YAML or Kalibr camchain YAML file, recognised by content.

    Args:
        path: the file.
        camera: name or index (from 0) of the camera in a multi-camera file (Pose2Sim,
            Kalibr); None for a file with one camera.

    Raises:
        CalibrationFileError: one line naming the file and the key that is missing or wrong.
    """
    p = str(path)
    if not Path(p).is_file():
        raise CalibrationFileError(p, "<file>", "no such file")
    try:
        head = Path(p).read_bytes()[:4096].decode("utf-8", errors="replace").lstrip()
    except OSError as exc:
        raise CalibrationFileError(p, "<file>", f"cannot read: {exc}") from None
    if p.lower().endswith(".toml") or head.startswith("["):
        return load_pose2sim(p, camera)
    if (head.startswith(("%YAML", "<?xml")) or "!!opencv-matrix" in head or '"opencv-matrix"' in head
            or p.lower().endswith((".xml", ".json"))):
        return _single(load_filestorage(p), camera)
    doc = _yaml(p)
    if is_camchain(doc):
        return load_camchain(p, doc, camera)
    if is_camera_info(doc):
        return _single(load_camera_info(p, doc), camera)
    raise CalibrationFileError(p, "<file>", "not a known calibration format (OpenCV FileStorage, Pose2Sim "
                                            "Calib.toml, ROS camera_info, Kalibr camchain)")


def _single(cal: CalibratedCamera, camera: str | int | None) -> CalibratedCamera:
    """Check a camera choice against a one-camera file."""
    if camera is not None:
        pick(cal.source, [cal.name or "0"], camera if camera != cal.name else 0)
    return cal


def _yaml(p: str):
    import yaml

    try:
        with open(p, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except (OSError, UnicodeDecodeError) as exc:
        raise CalibrationFileError(p, "<file>", f"cannot read: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise CalibrationFileError(p, "<file>", f"not YAML{where}: {getattr(exc, 'problem', exc)}") from None
