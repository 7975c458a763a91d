"""Virtual calibrated cameras around a trial's subject (the observation model's scenes).

Convention:
    ``x_camera = R_camera_world · x_world + t_camera_world_m`` (OpenCV's rvec/tvec, as
    ``armpose.calibration``). Camera axes are OpenCV's (x right, y down, z forward).
    A setup's ``yaw_deg`` is the camera's azimuth around the subject measured from the
    subject's mean facing direction (0 = in front, +90 = on the subject's right side).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.frames import unit
from armpose.realmotion.trial import MotionTrial

#: Viewpoint classes: ranges of |yaw| [deg] (the side is drawn at random).
VIEWPOINTS: dict[str, tuple[float, float]] = {"front": (0.0, 20.0), "oblique": (30.0, 60.0), "side": (75.0, 105.0)}
DISTANCE_M = (2.0, 5.0)
HEIGHT_M = (-0.6, 0.6)      # camera height relative to the subject's mean shoulder height
FOCAL_PX = (1000.0, 1800.0)
IMAGE_PX = (1920, 1080)
FIT_MARGIN = 0.9            # the subject's joints must stay within 90 % of the image half-size


@dataclass(frozen=True)
class CameraSetup:
    """Where a virtual camera stands relative to the subject.

    Attributes:
        viewpoint: class name (:data:`VIEWPOINTS`).
        yaw_deg: azimuth around the subject from its facing direction [deg].
        distance_m: horizontal distance from the subject's mean shoulder midpoint [m].
        height_m: camera height above that point [m].
        focal_px: focal length (fx = fy) [px], reduced by :func:`place_camera` (not below
            1000 px) or the distance increased (not beyond 5 m) if the subject would
            leave the image.
        image_px: (width, height) [px].
    """

    viewpoint: str
    yaw_deg: float
    distance_m: float
    height_m: float
    focal_px: float
    image_px: tuple[int, int] = IMAGE_PX


def camera_setups(viewpoint: str, count: int, seed: int) -> list[CameraSetup]:
    """``count`` seeded setups of one viewpoint class."""
    if viewpoint not in VIEWPOINTS:
        raise InvalidInputError("viewpoint", f"must be one of {list(VIEWPOINTS)}, got {viewpoint!r}")
    rng = np.random.default_rng([seed, list(VIEWPOINTS).index(viewpoint)])
    lo, hi = VIEWPOINTS[viewpoint]
    out = []
    for _ in range(count):
        yaw = rng.uniform(lo, hi) * rng.choice([-1.0, 1.0])
        out.append(CameraSetup(viewpoint, float(yaw), float(rng.uniform(*DISTANCE_M)), float(rng.uniform(*HEIGHT_M)),
                               float(rng.uniform(*FOCAL_PX))))
    return out


def subject_axes(trial: MotionTrial) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean shoulder midpoint, horizontal forward, horizontal right and world up (3,)."""
    up = np.asarray(trial.meta.get("world_up", [0.0, 0.0, 1.0]), dtype=float)
    shoulders = [trial.point(s, "shoulder") for s in trial.arms]
    centre = np.nanmean(np.concatenate(shoulders), axis=0)
    if len(trial.arms) == 1:  # one arm: the midpoint is half a shoulder width medially
        sign = 1.0 if trial.arms[0] == "right" else -1.0
        centre = centre - sign * 0.19 * np.nanmean(trial.R_world_body[:, :, 0], axis=0)
    forward = -np.nanmean(trial.R_world_body[:, :, 2], axis=0)
    forward = unit(forward - forward @ up * up)
    right = np.cross(forward, up)
    return centre, forward, right, up


def place_camera(trial: MotionTrial, setup: CameraSetup) -> tuple[Camera, np.ndarray, np.ndarray]:
    """The camera of ``setup`` aimed at the subject: intrinsics, R_camera_world (3, 3),
    t_camera_world_m (3,)."""
    centre, forward, right, up = subject_axes(trial)
    yaw = np.radians(setup.yaw_deg)
    points = np.concatenate([trial.point(s, j) for s in trial.arms for j in ("shoulder", "elbow", "wrist")])
    points = points[np.isfinite(points).all(axis=1)]
    width, height = setup.image_px
    focal, distance = setup.focal_px, setup.distance_m
    for _ in range(20):  # shrink the focal length, then step back, until the subject fits
        position = centre + distance * (np.cos(yaw) * forward + np.sin(yaw) * right) + setup.height_m * up
        z = unit(centre - position)
        y = unit(-up - (-up @ z) * z)
        R = np.stack([np.cross(y, z), y, z])
        t = -R @ position
        cam = (points @ R.T + t)
        half = np.max(np.abs(cam[:, :2] / cam[:, 2:3]), axis=0)   # normalised image half-extent
        scale = min(FIT_MARGIN * width / 2 / half[0], FIT_MARGIN * height / 2 / half[1])
        if focal <= scale:
            break
        if scale >= FOCAL_PX[0]:
            focal = scale
            break
        if distance >= DISTANCE_M[1]:  # as far as allowed: what still leaves the image is a dropout
            focal = FOCAL_PX[0]
            break
        focal, distance = FOCAL_PX[0], min(distance + 0.25, DISTANCE_M[1])
    camera = Camera(focal, focal, width / 2.0, height / 2.0, width_px=width, height_px=height)
    return camera, R, t
