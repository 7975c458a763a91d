"""Segment lengths from images (SPEC §5, paper §4.1).

- :func:`from_parallel_frame`: the paper's initialisation. In a reference frame where the
  arm is parallel to the image plane, all three joints are at the shoulder's depth Z0,
  so each joint is its ray scaled to depth Z0 and the lengths follow (up to the scale
  of Z0 when it is a guess: the scale-free mode).
- :func:`lower_bounds`: beyond the paper. Every frame bounds the lengths from below: the
  elbow ray must meet the sphere (P1, l1), so ``l1 ≥ distance(P1, elbow ray)``; likewise
  ``l2 ≥ distance(E, wrist ray)`` for the nearest possible elbow E (a looser bound that
  uses the elbow's closest point when l1 is at its own bound). Over many frames the
  maximum of these bounds approaches the true length from below.
"""

from __future__ import annotations

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError


def _point_ray_distance(points: np.ndarray, rays: np.ndarray) -> np.ndarray:
    lam = np.einsum("ij,ij->i", rays, points) / np.einsum("ij,ij->i", rays, rays)
    return np.linalg.norm(points - lam[:, None] * rays, axis=1)


def from_parallel_frame(camera: Camera, shoulder_px, elbow_px, wrist_px, depth_m: float = 1.0
                        ) -> tuple[float, float]:
    """(l1, l2) [m, or the unit of ``depth_m``] from one frame with the arm parallel to the
    image plane at depth ``depth_m`` (paper §4.1; the paper searches the depth by
    dichotomy, here it is the closed form ``P = Z0 · d / d_z``)."""
    if not np.isfinite(depth_m) or depth_m <= 0:
        raise InvalidInputError("depth_m", f"must be > 0, got {depth_m!r}")
    px = np.array([shoulder_px, elbow_px, wrist_px], dtype=float)
    if px.shape != (3, 2) or not np.all(np.isfinite(px)):
        raise InvalidInputError("keypoints", "need finite shoulder, elbow and wrist pixels (u, v)")
    p = camera.pixels_to_rays(px) * depth_m
    return float(np.linalg.norm(p[1] - p[0])), float(np.linalg.norm(p[2] - p[1]))


def lower_bounds(camera: Camera, shoulder_in_camera_m: np.ndarray, elbow_px: np.ndarray) -> np.ndarray:
    """(N,) per-frame lower bounds of the upper-arm length [m]: the distance from the
    shoulder to the elbow's ray. ``max()`` over frames is the tightest bound."""
    shoulder = np.atleast_2d(np.asarray(shoulder_in_camera_m, dtype=float))
    rays = camera.pixels_to_rays(np.atleast_2d(np.asarray(elbow_px, dtype=float)))
    return _point_ray_distance(np.broadcast_to(shoulder, rays.shape), rays)
