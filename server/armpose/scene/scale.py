"""Which depth estimator a scene uses, chosen from the hints, and the shoulders it gives.

Order of preference (the first that applies; docs/TRACK.md "Depth"):
shoulders given outright > a metric 3D hint > ``shoulder_width_m`` > the profile's
shoulder width > ``height_m`` on the floor (with extrinsics) > ``height_m`` > the profile's
torso height > ``depth_m`` at a reference frame (paper §4.1) > an assumed height of
:data:`ASSUMED_HEIGHT_M` (said so in ``used``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.errors import InvalidInputError
from armpose.scene import depth
from armpose.scene.smooth import weighted_smooth
from armpose.scene.torso import TorsoFit
from armpose.scene.types import CameraGeometry, SceneHints

ASSUMED_HEIGHT_M = 1.70
#: Relative depth error of the torso route (the torso bends: its length varies ±10 %), of the
#: width route with exact axes (keypoint offsets, the scapulae), and the yaw's error [rad]
#: that moves the width route by tan ψ · δψ (see :func:`place_shoulders`).
TORSO_DEPTH_SD = 0.08
WIDTH_DEPTH_SD = 0.03
YAW_SD_RAD = 0.1


@dataclass
class ScaleChoice:
    """The metric knowledge a scene uses.

    Attributes:
        kind: "given", "width", "torso", "floor" or "reference".
        width_m: shoulder width [m] (width mode), else None.
        torso_m: torso height [m] (torso and floor modes), else None; reference mode
            computes it from the fit.
        text: what it is, for ``SceneEstimate.used``.
    """

    kind: str
    width_m: float | None
    torso_m: float | None
    text: str


def metric_dimensions(points: dict[str, np.ndarray]) -> dict[str, float]:
    """Median distances [m] of a metric 3D hint: shoulder width, torso height, and each
    side's upper arm and forearm, where the joints are there."""
    def dist(a: str, b: str) -> float | None:
        if a in points and b in points:
            d = np.linalg.norm(np.asarray(points[a], float) - np.asarray(points[b], float), axis=-1)
            return float(np.nanmedian(d)) if np.isfinite(d).any() else None
        return None

    out = {"shoulder_width_m": dist("right_shoulder", "left_shoulder")}
    if all(k in points for k in ("right_shoulder", "left_shoulder", "right_hip", "left_hip")):
        s = (np.asarray(points["right_shoulder"]) + np.asarray(points["left_shoulder"])) / 2
        h = (np.asarray(points["right_hip"]) + np.asarray(points["left_hip"])) / 2
        out["torso_height_m"] = float(np.nanmedian(np.linalg.norm(s - h, axis=-1)))
    for side in ("right", "left"):
        out[f"{side}.upper_arm_m"] = dist(f"{side}_shoulder", f"{side}_elbow")
        out[f"{side}.forearm_m"] = dist(f"{side}_elbow", f"{side}_wrist")
    return {k: v for k, v in out.items() if v is not None}


def choose_scale(hints: SceneHints, profile, geometry: CameraGeometry) -> ScaleChoice:
    """The first applicable estimator (module docstring)."""
    if hints.shoulder_in_camera_m is not None:
        return ScaleChoice("given", None, None, "shoulders given (hints.shoulder_in_camera_m)")
    if hints.metric_points_m is not None:
        dims = metric_dimensions(hints.metric_points_m)
        if "shoulder_width_m" not in dims:
            raise InvalidInputError("hints.metric_points_m", "needs right_shoulder and left_shoulder points")
        w = dims["shoulder_width_m"]
        return ScaleChoice("width", w, None, f"shoulder width {w:.3f} m from the metric 3D hint")
    if hints.shoulder_width_m is not None:
        return ScaleChoice("width", hints.shoulder_width_m, None, f"shoulder width {hints.shoulder_width_m:.3f} m (hint)")
    if profile is not None and profile.shoulder_width_m:
        return ScaleChoice("width", profile.shoulder_width_m, None,
                           f"shoulder width {profile.shoulder_width_m:.3f} m (profile)")
    if hints.height_m is not None:
        torso = depth.TORSO_PER_HEIGHT * hints.height_m
        if hints.on_floor:
            if not geometry.has_extrinsics:
                raise InvalidInputError("hints.on_floor", "needs the camera's extrinsics (a calibration with R, t)")
            return ScaleChoice("floor", None, torso, f"height {hints.height_m:.2f} m, shoulders "
                               f"{depth.SHOULDER_HEIGHT_PER_HEIGHT:.2f}·height above the floor (extrinsics)")
        return ScaleChoice("torso", None, torso, f"height {hints.height_m:.2f} m: torso "
                           f"{depth.TORSO_PER_HEIGHT:.2f}·height = {torso:.3f} m (anthropometric, ±5 %)")
    if profile is not None and profile.torso_height_m:
        return ScaleChoice("torso", None, profile.torso_height_m, f"torso height {profile.torso_height_m:.3f} m (profile)")
    if hints.depth_m is not None:
        where = "the frame of median torso size" if hints.reference_frame is None else f"frame {hints.reference_frame}"
        return ScaleChoice("reference", None, None, f"shoulder depth {hints.depth_m:g} at {where} (paper §4.1"
                           + (", scale-free" if hints.depth_m == 1.0 else "") + ")")
    torso = depth.TORSO_PER_HEIGHT * ASSUMED_HEIGHT_M
    return ScaleChoice("torso", None, torso, f"ASSUMED height {ASSUMED_HEIGHT_M} m (no scale hint): torso {torso:.3f} m")


def place_shoulders(choice: ScaleChoice, fit: TorsoFit, hints: SceneHints, geometry: CameraGeometry,
                    depth_sigma_frames: float = 0.0) -> np.ndarray:
    """(..., N, 2, 3) right and left shoulder centres [m] for the torso fit; with
    ``depth_sigma_frames`` the midpoint's log depth is smoothed over time (Gaussian σ
    [frames]) and each shoulder moved along its ray by the same factor."""
    out = _place(choice, fit, hints, geometry)
    if depth_sigma_frames <= 0 or choice.kind == "given":
        return out
    log_z = np.log(np.abs(out[..., 2].mean(axis=-1)))[..., None]                  # (..., N, 1)
    ok = np.isfinite(log_z[..., 0]).astype(float)
    smooth = weighted_smooth(log_z, ok, depth_sigma_frames)
    return out * np.exp(smooth - log_z)[..., None]


def _place(choice: ScaleChoice, fit: TorsoFit, hints: SceneHints, geometry: CameraGeometry) -> np.ndarray:
    x, y = fit.R_camera_body[..., :, 0], fit.R_camera_body[..., :, 1]
    ratio = float(fit.ratio_ref[0])
    if choice.kind == "given":
        given = hints.shoulder_in_camera_m
        n = fit.R_camera_body.shape[-3]
        try:
            both = np.stack([np.broadcast_to(np.asarray(given[s], float), (n, 3)) for s in ("right", "left")], axis=-2)
        except (KeyError, ValueError) as exc:
            raise InvalidInputError("hints.shoulder_in_camera_m", f"needs 'right' and 'left', each (N, 3): {exc}") from exc
        return np.broadcast_to(both, fit.R_camera_body.shape[:-2] + (2, 3))
    if choice.kind == "width":
        # Two routes: the width fixes the torso height through the facing ratio and the
        # torso line (which a turn does not shorten) gives the depth, ±8 % as the trunk
        # bends; or the width equation, exact with exact axes but moving with tan ψ · δψ
        # and with the keypoints' offsets from the joint centres (1 cm on a 36 cm width is
        # 3 % of the depth). They are blended by inverse variance per frame.
        z_mid = depth.from_torso_height(fit.mid_rays, y, choice.width_m / ratio)
        by_torso = depth.shoulders_from_midpoint(fit.shoulder_rays, fit.mid_rays, z_mid, x, choice.width_m)
        by_width = depth.from_shoulder_width(fit.shoulder_rays, x, choice.width_m)
        tan2 = (1.0 - fit.cos_yaw**2) / np.maximum(fit.cos_yaw, 1e-3) ** 2
        var_w = WIDTH_DEPTH_SD**2 + tan2 * YAW_SD_RAD**2
        w = (TORSO_DEPTH_SD**2 / (TORSO_DEPTH_SD**2 + var_w))[..., None, None]
        return np.where(np.isfinite(by_width), w * by_width + (1 - w) * by_torso, by_torso)
    if choice.kind == "floor":
        up_w = np.asarray(hints.up_in_world, float)
        z_mid = depth.from_floor(fit.mid_rays, geometry.R_camera_world, geometry.t_camera_world_m, up_w,
                                 depth.SHOULDER_HEIGHT_PER_HEIGHT * hints.height_m)
        return depth.shoulders_from_midpoint(fit.shoulder_rays, fit.mid_rays, z_mid, x, ratio * choice.torso_m)
    torso = choice.torso_m
    if choice.kind == "reference":
        # The midpoint depth is linear in the torso height: Z = H · k. H is the one that
        # puts the midpoint at depth_m in the reference frame (or the median frame).
        per_metre = depth.from_torso_height(fit.mid_rays, y, 1.0)
        if hints.reference_frame is not None:
            if not 0 <= hints.reference_frame < per_metre.shape[-1]:
                raise InvalidInputError("hints.reference_frame",
                                        f"must be in [0, {per_metre.shape[-1]}), got {hints.reference_frame}")
            ref = per_metre[..., hints.reference_frame]
        else:
            ref = np.nanmedian(per_metre, axis=-1)
        torso = np.asarray(hints.depth_m / ref)[..., None]
    z_mid = depth.from_torso_height(fit.mid_rays, y, torso)
    return depth.shoulders_from_midpoint(fit.shoulder_rays, fit.mid_rays, z_mid, x, ratio * np.asarray(torso))
