"""Intrinsic calibration from images of a planar board (OpenCV): a chessboard or a ChArUco
board, with a reprojection error per image and the refusal of bad views.

A view is refused when the board is not found (or, for ChArUco, fewer than 6 corners are),
or when its RMS reprojection error exceeds ``max_error_px`` after a first calibration; the
camera is then calibrated again from the views kept. At least 3 views must remain.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armpose.calibration.types import make_camera
from armpose.camera import Camera
from armpose.errors import CalibrationFileError, InvalidInputError

MIN_VIEWS = 3
MIN_CHARUCO_CORNERS = 6


@dataclass
class BoardSpec:
    """The board.

    Attributes:
        kind: ``chessboard`` or ``charuco``.
        cols, rows: chessboard: inner corners per row and per column (OpenCV's pattern
            size, e.g. 9 x 6); ChArUco: squares per row and per column.
        square_m: side of one square [m].
        marker_m: ChArUco marker side [m].
        dictionary: ChArUco ArUco dictionary name, e.g. ``DICT_4X4_50``.
    """

    kind: str
    cols: int
    rows: int
    square_m: float
    marker_m: float | None = None
    dictionary: str = "DICT_4X4_50"

    def __post_init__(self) -> None:
        if self.kind not in ("chessboard", "charuco"):
            raise InvalidInputError("board", f"must be chessboard or charuco, got {self.kind!r}")
        for key in ("cols", "rows"):
            if not isinstance(getattr(self, key), int) or getattr(self, key) < 2:
                raise InvalidInputError(key, f"must be an integer >= 2, got {getattr(self, key)!r}")
        if not (isinstance(self.square_m, (int, float)) and 0 < self.square_m < 10):
            raise InvalidInputError("square_m", f"must be in (0, 10) m, got {self.square_m!r}")
        if self.kind == "charuco":
            if self.marker_m is None or not 0 < self.marker_m < self.square_m:
                raise InvalidInputError("marker_m", f"ChArUco needs 0 < marker_m < square_m, got {self.marker_m!r}")
            import cv2

            if not hasattr(cv2.aruco, self.dictionary):
                raise InvalidInputError("dictionary", f"unknown ArUco dictionary {self.dictionary!r} (e.g. DICT_4X4_50)")


@dataclass
class View:
    """One image: its detected board points, its error, and why it was refused (or "")."""

    path: str
    error_px: float | None = None
    reason: str = ""
    object_points: np.ndarray | None = field(default=None, repr=False)
    image_points: np.ndarray | None = field(default=None, repr=False)

    @property
    def used(self) -> bool:
        return not self.reason


@dataclass
class CalibrationResult:
    """Camera, RMS reprojection error over the views kept [px], and every view's report."""

    camera: Camera
    rms_px: float
    views: list[View]


def calibrate_from_images(image_paths: list[str | Path], board: BoardSpec,
                          max_error_px: float = 1.0) -> CalibrationResult:
    """Calibrate the camera that took ``image_paths`` (``cv2.calibrateCamera``).

    Raises:
        CalibrationFileError: naming an unreadable image or, when fewer than 3 views remain,
            the first image with every view's reason.
        InvalidInputError: on a bad board or threshold.
    """
    import cv2

    if not max_error_px > 0:
        raise InvalidInputError("max_error_px", f"must be > 0, got {max_error_px!r}")
    if not image_paths:
        raise InvalidInputError("images", "no image given")
    detect = _chessboard_detector(board) if board.kind == "chessboard" else _charuco_detector(board)
    views, size = [], None
    for path in image_paths:
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if gray is None:
            raise CalibrationFileError(str(path), "<image>", "cannot read image")
        if size is not None and gray.shape[::-1] != size:
            views.append(View(str(path), reason=f"size {gray.shape[1]}x{gray.shape[0]} differs from the first image's "
                                                f"{size[0]}x{size[1]}"))
            continue
        size = gray.shape[::-1]
        obj, img, reason = detect(gray)
        views.append(View(str(path), reason=reason, object_points=obj, image_points=img))
    camera, rms = _calibrate(views, size, image_paths)
    refused_any = False
    for v in views:
        if v.used and v.error_px > max_error_px:
            v.reason = f"reprojection error {v.error_px:.2f} px > {max_error_px:g} px"
            refused_any = True
    if refused_any:
        camera, rms = _calibrate(views, size, image_paths)
    return CalibrationResult(camera, rms, views)


def _calibrate(views: list[View], size, image_paths) -> tuple[Camera, float]:
    """Calibrate from the views in use and set each one's RMS error [px]."""
    import cv2

    used = [v for v in views if v.used]
    if len(used) < MIN_VIEWS:
        reasons = "; ".join(f"{Path(v.path).name}: {v.reason}" for v in views if v.reason)
        raise CalibrationFileError(str(image_paths[0]), "<images>",
                                   f"{len(used)} usable view(s), need at least {MIN_VIEWS} ({reasons})")
    obj = [v.object_points.astype(np.float32) for v in used]
    img = [v.image_points.astype(np.float32) for v in used]
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj, img, size, None, None)
    for v, o, i, r, t in zip(used, obj, img, rvecs, tvecs):
        proj, _ = cv2.projectPoints(o, r, t, K, dist)
        v.error_px = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - i.reshape(-1, 2)) ** 2, axis=1))))
    return make_camera("<calibration>", "camera_matrix", K, dist.ravel(), size), float(rms)


def _chessboard_detector(board: BoardSpec):
    import cv2

    pattern = (board.cols, board.rows)
    grid = np.zeros((board.rows * board.cols, 3), np.float32)
    grid[:, :2] = np.mgrid[0:board.cols, 0:board.rows].T.reshape(-1, 2) * board.square_m
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)

    def detect(gray):
        found, corners = cv2.findChessboardCorners(gray, pattern, cv2.CALIB_CB_ADAPTIVE_THRESH
                                                   + cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not found:
            return None, None, f"chessboard of {board.cols}x{board.rows} inner corners not found"
        corners = cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), criteria)
        return grid, corners.reshape(-1, 2), ""

    return detect


def _charuco_detector(board: BoardSpec):
    import cv2

    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board.dictionary))
    charuco = cv2.aruco.CharucoBoard((board.cols, board.rows), board.square_m, board.marker_m, dictionary)
    detector = cv2.aruco.CharucoDetector(charuco)

    def detect(gray):
        corners, ids, _, _ = detector.detectBoard(gray)
        n = 0 if ids is None else len(ids)
        if n < MIN_CHARUCO_CORNERS:
            return None, None, f"{n} ChArUco corner(s) found, need {MIN_CHARUCO_CORNERS}"
        obj, img = charuco.matchImagePoints(corners, ids)
        return obj.reshape(-1, 3), img.reshape(-1, 2), ""

    return detect
