"""Pinhole camera with skew and OpenCV distortion; pixels to rays (SPEC §3).

Convention:
    Camera frame is OpenCV's: x right, y down, z forward. Pixel origin is the top-left
    pixel corner. ``K = [[fx_px, skew_px, cx_px], [0, fy_px, cy_px], [0, 0, 1]]`` and a ray is
    ``d = K⁻¹ (u, v, 1)ᵀ``, normalised so that ``d_z = 1``. Distortion coefficients are
    OpenCV's ``(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, τx, τy]]]])``.

File format (read and written with ``cv2.FileStorage``, so OpenCV's own tools read it):

.. code-block:: yaml

    %YAML:1.0
    ---
    image_width: 1920
    image_height: 1080
    camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [fx, s, cx, 0, fy, cy, 0, 0, 1]}
    distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5, dt: d, data: [k1, k2, p1, p2, k3]}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armpose.errors import CalibrationFileError, InvalidInputError

_DISTORTION_SIZES = (0, 4, 5, 8, 12, 14)
# Physical ranges (docs/SERVICE.md, "Ranges"): focal lengths 1 px to 1e6 px, principal
# point, skew and image size within 1e6 px, distortion coefficients within ±1e3.
MIN_FOCAL_PX, MAX_IMAGE_PX, MAX_DISTORTION = 1.0, 1e6, 1e3


@dataclass(frozen=True)
class Camera:
    """Intrinsics of a calibrated camera.

    Attributes:
        fx_px, fy_px: focal lengths [px].
        cx_px, cy_px: principal point [px].
        skew_px: K[0, 1] [px] (0 for square pixels).
        distortion: OpenCV distortion coefficients (0, 4, 5, 8, 12 or 14 values).
        width_px, height_px: image size [px] (0 = unknown; informative only).
    """

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    skew_px: float = 0.0
    distortion: tuple[float, ...] = field(default_factory=tuple)
    width_px: int = 0
    height_px: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "distortion", tuple(float(v) for v in self.distortion))
        self.validate()

    def validate(self, prefix: str = "camera") -> None:
        """Raise :class:`InvalidInputError` naming the bad field."""
        for name in ("fx_px", "fy_px", "cx_px", "cy_px", "skew_px"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidInputError(f"{prefix}.{name}", f"must be a finite number, got {value!r}")
        for name in ("fx_px", "fy_px"):
            if getattr(self, name) <= 0:
                raise InvalidInputError(f"{prefix}.{name}", f"focal length must be > 0 px, got {getattr(self, name)!r}")
            if not MIN_FOCAL_PX <= getattr(self, name) <= MAX_IMAGE_PX:
                raise InvalidInputError(f"{prefix}.{name}", f"focal length must be in [{MIN_FOCAL_PX:g}, "
                                        f"{MAX_IMAGE_PX:g}] px, got {getattr(self, name)!r}")
        for name in ("cx_px", "cy_px", "skew_px"):
            if abs(getattr(self, name)) > MAX_IMAGE_PX:
                raise InvalidInputError(f"{prefix}.{name}", f"must be within ±{MAX_IMAGE_PX:g} px, "
                                        f"got {getattr(self, name)!r}")
        if len(self.distortion) not in _DISTORTION_SIZES:
            raise InvalidInputError(f"{prefix}.distortion",
                                    f"OpenCV takes 0, 4, 5, 8, 12 or 14 coefficients, got {len(self.distortion)}")
        if not all(math.isfinite(v) for v in self.distortion):
            raise InvalidInputError(f"{prefix}.distortion", "coefficients must be finite")
        if any(abs(v) > MAX_DISTORTION for v in self.distortion):
            raise InvalidInputError(f"{prefix}.distortion", f"coefficients must be within ±{MAX_DISTORTION:g}")
        for name in ("width_px", "height_px"):
            if not 0 <= getattr(self, name) <= MAX_IMAGE_PX:
                raise InvalidInputError(f"{prefix}.{name}", f"image size must be in [0, {MAX_IMAGE_PX:g}] px")

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) intrinsic matrix K."""
        return np.array([[self.fx_px, self.skew_px, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return any(v != 0.0 for v in self.distortion)

    def pixels_to_rays(self, pixels: np.ndarray) -> np.ndarray:
        """Rays through pixels, shape (..., 2) [px] -> (..., 3) with z = 1, camera frame.

        With distortion the normalised points are undistorted by ``cv2.undistortPoints``
        (skew is removed first, since OpenCV's model has none).
        """
        px = np.asarray(pixels, dtype=float)
        y = (px[..., 1] - self.cy_px) / self.fy_px
        x = (px[..., 0] - self.cx_px - self.skew_px * y) / self.fx_px
        if self.has_distortion:
            import cv2  # local: only distorted cameras need OpenCV

            pts = np.stack([x, y], axis=-1).reshape(-1, 1, 2)
            und = cv2.undistortPoints(pts, np.eye(3), np.asarray(self.distortion)).reshape(px.shape)
            x, y = und[..., 0], und[..., 1]
        return np.stack([x, y, np.ones_like(x)], axis=-1)

    def project(self, points_in_camera: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) of camera-frame points (..., 3) [m]; points must have z > 0."""
        p = np.asarray(points_in_camera, dtype=float)
        x, y = p[..., 0] / p[..., 2], p[..., 1] / p[..., 2]
        if self.has_distortion:
            import cv2

            pts = np.stack([x, y, np.ones_like(x)], axis=-1).reshape(-1, 1, 3)
            img, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), np.eye(3), np.asarray(self.distortion))
            img = img.reshape(p.shape[:-1] + (2,))
            x, y = img[..., 0], img[..., 1]
        return np.stack([self.fx_px * x + self.skew_px * y + self.cx_px, self.fy_px * y + self.cy_px], axis=-1)

    def save(self, path: str | Path) -> None:
        """Write the OpenCV ``FileStorage`` YAML described in the module docstring."""
        import cv2

        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        try:
            fs.write("image_width", int(self.width_px))
            fs.write("image_height", int(self.height_px))
            fs.write("camera_matrix", self.matrix)
            fs.write("distortion_coefficients", np.asarray(self.distortion, dtype=float).reshape(1, -1)
                     if self.distortion else np.zeros((1, 5)))
        finally:
            fs.release()

    @classmethod
    def load(cls, path: str | Path) -> "Camera":
        """Read a calibration written by :meth:`save` or by OpenCV's calibration sample."""
        import cv2

        p = str(path)
        if not Path(p).is_file():
            raise CalibrationFileError(p, "<file>", "no such file")
        try:  # OpenCV raises (cv2.error, or SystemError from its bindings) on an unparsable file
            fs = cv2.FileStorage(p, cv2.FILE_STORAGE_READ)
        except (cv2.error, SystemError) as exc:
            raise CalibrationFileError(p, "<file>", f"not an OpenCV FileStorage file ({_first_line(exc)})") from None
        try:
            return cls._from_storage(fs, p)
        except cv2.error as exc:  # e.g. a node that is not the expected map or matrix
            raise CalibrationFileError(p, "<file>", f"unexpected layout ({_first_line(exc)})") from None
        finally:
            fs.release()

    @classmethod
    def _from_storage(cls, fs, p: str) -> "Camera":
        """The camera of an opened ``cv2.FileStorage`` (``p``: its path, for errors)."""
        if not fs.isOpened():
            raise CalibrationFileError(p, "<file>", "OpenCV FileStorage cannot open it")
        k = fs.getNode("camera_matrix").mat()
        if k is None or k.shape != (3, 3):
            raise CalibrationFileError(p, "camera_matrix", "missing or not a 3x3 matrix")
        dist_node = fs.getNode("distortion_coefficients")
        dist = dist_node.mat() if not dist_node.empty() else None
        width = fs.getNode("image_width").real() if not fs.getNode("image_width").empty() else 0
        height = fs.getNode("image_height").real() if not fs.getNode("image_height").empty() else 0
        coefficients = tuple(np.asarray(dist, dtype=float).ravel()) if dist is not None else ()
        try:
            return cls(fx_px=float(k[0, 0]), fy_px=float(k[1, 1]), cx_px=float(k[0, 2]), cy_px=float(k[1, 2]),
                       skew_px=float(k[0, 1]), distortion=coefficients, width_px=int(width), height_px=int(height))
        except InvalidInputError as exc:
            raise CalibrationFileError(p, exc.field, exc.reason) from exc


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[-1][:200] if text else type(exc).__name__


def calibrate_from_images(image_paths: list[str | Path], pattern_size: tuple[int, int],
                          square_size_m: float) -> tuple[Camera, float]:
    """Calibrate from images of a planar chessboard (``cv2.calibrateCamera``).

    Args:
        image_paths: images of the board in varied poses.
        pattern_size: inner corners per row and column, e.g. ``(9, 6)``.
        square_size_m: side of one square [m].

    Returns:
        The camera and the RMS reprojection error [px].
    """
    import cv2

    cols, rows = pattern_size
    board = np.zeros((rows * cols, 3), np.float32)
    board[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_size_m
    object_points, image_points, size = [], [], None
    for path in image_paths:
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if gray is None:
            raise CalibrationFileError(str(path), "<image>", "cannot read image")
        found, corners = cv2.findChessboardCorners(gray, pattern_size)
        if not found:
            continue
        corners = cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1),
                                   (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3))
        object_points.append(board)
        image_points.append(corners)
        size = gray.shape[::-1]
    if len(object_points) < 3:
        raise CalibrationFileError(str(image_paths[0]) if image_paths else "<none>", "<images>",
                                   f"the chessboard was found in {len(object_points)} image(s); need at least 3")
    rms, k, dist, _, _ = cv2.calibrateCamera(object_points, image_points, size, None, None)
    camera = Camera(fx_px=k[0, 0], fy_px=k[1, 1], cx_px=k[0, 2], cy_px=k[1, 2], skew_px=k[0, 1],
                    distortion=tuple(dist.ravel()), width_px=size[0], height_px=size[1])
    return camera, float(rms)
