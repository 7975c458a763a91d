"""Pinhole camera with skew and OpenCV distortion; pixels to rays (SPEC §3).

Convention:
    Camera frame is OpenCV's: x right, y down, z forward. Pixel origin is the top-left
    pixel corner. ``K = [[fx_px, skew_px, cx_px], [0, fy_px, cy_px], [0, 0, 1]]`` and a ray is
    ``d = K⁻¹ (u, v, 1)ᵀ``, normalised so that ``d_z = 1``. Distortion coefficients are
    OpenCV's ``(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, τx, τy]]]])``.

Calibration files (OpenCV FileStorage, Pose2Sim, ROS, Kalibr) are read and written by
:mod:`armpose.calibration` (docs/CALIBRATION.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armpose.errors import InvalidInputError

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
