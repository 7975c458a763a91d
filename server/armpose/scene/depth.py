"""Shoulder depth: where along their rays the two shoulders are (SPEC §5, paper §4.1).

Each estimator turns one piece of knowledge into a metric scale, then places both
shoulders with the torso axes of :mod:`armpose.scene.torso` (docs/TRACK.md, "Depth"):

- :func:`from_shoulder_width`: the shoulder line is ``W · x``: ``Z_R d_R − Z_L d_L = W x``
  solved in least squares for the two depths (exact when x is).
- :func:`from_torso_height`: the torso line is ``H · y``: ``Z_s d_s − Z_h d_h = H y`` for
  the midpoints; a known body height gives ``H =`` :data:`TORSO_PER_HEIGHT` · height.
- reference frame (paper §4.1): the shoulder midpoint is at depth ``Z0`` in one frame,
  which fixes ``H = Z0 · (apparent torso angle there)``, then :func:`from_torso_height`
  follows the person's distance in every other frame (``Z0 = 1``: the scale-free mode).
- :func:`from_floor`: with the extrinsics, a standing person's shoulders are
  :data:`SHOULDER_HEIGHT_PER_HEIGHT` · height above the floor: the midpoint ray meets that
  horizontal plane (refused when the ray grazes it).
- a metric 3D hint (e.g. MediaPipe world landmarks): its median shoulder width feeds
  :func:`from_shoulder_width`.

Anthropometric ratios from Winter, *Biomechanics and Motor Control of Human Movement*
(4th ed., 2009, fig. 4.1: shoulder 0.818 H, greater trochanter 0.530 H), lowered to
joint centres (shoulder joint centre ≈ 4 cm below the acromion): approximations of
±5 % for an adult, documented as such in the estimate's ``used``.
"""

from __future__ import annotations

import numpy as np

from armpose.errors import InvalidInputError

#: Shoulder-midpoint to hip-midpoint distance per body height (joint centres).
TORSO_PER_HEIGHT = 0.28
#: Height of the shoulder joint centres above the floor per body height.
SHOULDER_HEIGHT_PER_HEIGHT = 0.80
#: A floor ray must meet the shoulder plane at more than this angle [deg].
MIN_FLOOR_ANGLE_DEG = 10.0


def _solve_two_depths(d_a: np.ndarray, d_b: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (Z_a, Z_b) of ``Z_a d_a − Z_b d_b = target``, all (..., 3)."""
    aa, bb, ab = (np.einsum("...i,...i->...", u, v) for u, v in ((d_a, d_a), (d_b, d_b), (d_a, d_b)))
    at, bt = np.einsum("...i,...i->...", d_a, target), np.einsum("...i,...i->...", d_b, target)
    det = aa * bb - ab * ab
    with np.errstate(invalid="ignore", divide="ignore"):
        return (bb * at - ab * bt) / det, (ab * at - aa * bt) / det


def from_shoulder_width(shoulder_rays: np.ndarray, x_axis: np.ndarray, width_m: float) -> np.ndarray:
    """(..., N, 2, 3) right and left shoulder centres [m] from their rays (..., N, 2, 3),
    the body's lateral axis (..., N, 3) and the shoulder width [m]."""
    d_r, d_l = shoulder_rays[..., 0, :], shoulder_rays[..., 1, :]
    z_r, z_l = _solve_two_depths(d_r, d_l, width_m * x_axis)
    return np.stack([z_r[..., None] * d_r, z_l[..., None] * d_l], axis=-2)


def from_torso_height(mid_rays: np.ndarray, y_axis: np.ndarray, torso_m: float | np.ndarray) -> np.ndarray:
    """(..., N) depth of the shoulder midpoint [m] from the midpoint rays (..., N, 2, 3)
    (shoulders, hips), the body's up axis (..., N, 3) and the torso height [m] (a scalar
    or an array broadcastable to (..., N))."""
    z_s, _ = _solve_two_depths(mid_rays[..., 0, :], mid_rays[..., 1, :], np.asarray(torso_m)[..., None] * y_axis)
    return z_s


def from_floor(mid_rays: np.ndarray, R_camera_world: np.ndarray, t_camera_world_m: np.ndarray,
               up_in_world: np.ndarray, shoulder_height_m: float) -> np.ndarray:
    """(..., N) depth of the shoulder midpoint [m]: its ray meets the plane
    ``up · x_world = shoulder_height_m``.

    Raises:
        InvalidInputError: field ``hints.on_floor`` when the rays run within
            :data:`MIN_FLOOR_ANGLE_DEG` of that plane (a camera at shoulder height).
    """
    up_w = np.asarray(up_in_world, dtype=float) / np.linalg.norm(up_in_world)
    up_c = R_camera_world @ up_w                    # the same direction in camera axes
    d = mid_rays[..., 0, :]
    along = np.einsum("...i,i->...", d, up_c)
    sine = np.abs(along) / np.linalg.norm(d, axis=-1)
    if np.nanmedian(sine) < np.sin(np.radians(MIN_FLOOR_ANGLE_DEG)):
        raise InvalidInputError("hints.on_floor", f"the shoulder rays meet the floor-parallel plane at "
                                f"{np.degrees(np.arcsin(np.nanmedian(sine))):.1f}° (< {MIN_FLOOR_ANGLE_DEG}°): "
                                "the floor cannot fix the depth; give height_m without on_floor")
    # x_world = Rᵀ (x_camera − t):  up_w · Rᵀ (Z d − t) = h.
    return (shoulder_height_m + up_c @ t_camera_world_m) / along


def shoulders_from_midpoint(shoulder_rays: np.ndarray, mid_rays: np.ndarray, depth_mid_m: np.ndarray,
                            x_axis: np.ndarray, width_m: np.ndarray | float) -> np.ndarray:
    """(..., N, 2, 3) shoulder centres: midpoint ``Z_s · d_s`` ± half the width along x,
    each moved along its own ray to that depth (so it reprojects onto its keypoint)."""
    mid = depth_mid_m[..., None] * mid_rays[..., 0, :]
    half = 0.5 * np.asarray(width_m)[..., None] * x_axis
    z_r, z_l = (mid + half)[..., 2], (mid - half)[..., 2]
    return np.stack([z_r[..., None] * shoulder_rays[..., 0, :], z_l[..., None] * shoulder_rays[..., 1, :]], axis=-2)
