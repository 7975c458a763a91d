"""Pose2Sim ``Calib.toml``: one table per camera,

.. code-block:: toml

    [cam01]
    name = "cam01"
    size = [1088.0, 1920.0]            # [width, height] px
    matrix = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
    distortions = [k1, k2, p1, p2]
    rotation = [rx, ry, rz]            # Rodrigues, world -> camera
    translation = [tx, ty, tz]         # m, world -> camera
    fisheye = false

and a ``[metadata]`` table, skipped. ``fisheye = true`` is refused: armpose's Camera has
OpenCV's pinhole distortion model only.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from armpose.calibration.types import CalibratedCamera, make_camera, number_list, pick, rotation
from armpose.errors import CalibrationFileError


def camera_names(path: str, doc: dict) -> list[str]:
    """The camera tables of a decoded Calib.toml, in file order."""
    names = [k for k, v in doc.items() if isinstance(v, dict) and k != "metadata"]
    if not names:
        raise CalibrationFileError(path, "<tables>", "no camera table (e.g. [cam01] with matrix, distortions, size)")
    return names


def load_pose2sim(path: str | Path, camera: str | int | None = None) -> CalibratedCamera:
    """One camera of a Pose2Sim calibration (by table name, ``name`` value or index).

    Raises:
        CalibrationFileError: naming the file and ``table.key``.
    """
    p = str(path)
    try:
        doc = tomllib.loads(Path(p).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise CalibrationFileError(p, "<file>", f"cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationFileError(p, "<file>", f"not TOML: {exc}") from None
    tables = camera_names(p, doc)
    names = [str(doc[t].get("name", t)) for t in tables]
    if isinstance(camera, str) and camera in tables and camera not in names:
        camera = tables.index(camera)
    table = tables[pick(p, names, camera)]
    cam = doc[table]
    if cam.get("fisheye", False):
        raise CalibrationFileError(p, f"{table}.fisheye", "fisheye cameras are not supported (armpose.Camera has "
                                                         "OpenCV's pinhole distortion model only)")
    K = number_list(p, f"{table}.matrix", cam.get("matrix"), (9,))
    dist = number_list(p, f"{table}.distortions", cam.get("distortions", []), (0, 4, 5, 8, 12, 14))
    size = number_list(p, f"{table}.size", cam.get("size"), (2,))
    intrinsics = make_camera(p, f"{table}.matrix", K, dist, size)
    if "rotation" not in cam and "translation" not in cam:
        return CalibratedCamera(intrinsics, name=names[tables.index(table)], source=p)
    R = rotation(p, f"{table}.rotation", cam.get("rotation"))
    t = number_list(p, f"{table}.translation", cam.get("translation"), (3,))
    return CalibratedCamera(intrinsics, R, t, names[tables.index(table)], p)
