"""Uncertainty of a candidate beyond the pixel noise: keypoint-to-joint offsets, segment
lengths and the shoulder position (issue 11, items 3 and 5).

The solver's covariance (:mod:`armpose.solver.uncertainty`) propagates isotropic pixel
noise σ with the shoulder and lengths held fixed, so the elbow's has rank 2 (it lives on
the sphere). Three more inputs are uncertain, each an option with a documented default
(:class:`SceneUncertainty`; the defaults are the observation model's errors,
armpose.realmotion.observation). :func:`joint_covariance` gives the (6, 6) covariance of
the candidate's elbow and wrist together (camera frame), from the solver's pixel
Jacobians:

- a keypoint is not the joint centre: an offset of sd ``elbow_offset_m`` (``wrist_offset_m``)
  per axis, seen as extra pixel noise ``offset · f / Z`` at that keypoint's depth Z: each
  keypoint's two pixel columns of the Jacobian get their own ``σ² + (offset f / Z)²``;
- the lengths and the shoulder: the elbow stays on its ray, ``E = λ d`` (d unit), and
  ``|λ d − P1| = l1`` gives ``δλ = (l1 δl1 + (E − P1)·δP1) / (d·(E − P1))``, so
  ``var λ = l1² (σ_l1² + σ_P²) / (d·(E − P1))²``. The wrist, ``W = μ d_w``, ``|W − E| = l2``:
  ``δμ = (l2 δl2 + (W − E)·d δλ) / (d_w·(W − E))``; it shares δλ with the elbow, so the
  scene adds ``var λ · v vᵀ + σ_l2² · w wᵀ`` with ``v = (d, k d_w)``, ``k = (W − E)·d /
  (d_w·(W − E))``, ``w = (0, l2 / (d_w·(W − E)) d_w)``: the radial term the elbow lacked,
  and the elbow–wrist correlation that the forearm's direction depends on.

Near tangency (d·(E − P1) → 0) the first order blows up while the true error stays bounded
by the sphere's chord: an error σ_r of the radius moves a tangent root by about
√(2 l σ_r), which the first order gives at incidence ``c = √(σ_r / (2 l))``; that is the
incidence floor used (the sign of the denominator is kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SceneUncertainty:
    """Input uncertainties besides pixel noise (standard deviations).

    Attributes:
        elbow_offset_m, wrist_offset_m: keypoint − joint centre, per axis [m] (defaults
            12 and 9 mm, the observation model's: issue 11 measured a median 19 mm (elbow)
            and 15 mm (wrist) between a real keypoint's ray and the joint).
        upper_arm_m, forearm_m: error of the given segment lengths [m] (default 7 mm).
        shoulder_m: error of the given shoulder centre, per axis [m] (default 11 mm).
    """

    elbow_offset_m: float = 0.012
    wrist_offset_m: float = 0.009
    upper_arm_m: float = 0.007
    forearm_m: float = 0.007
    shoulder_m: float = 0.011


def _incidence_floor(sigma_r: np.ndarray, length: np.ndarray) -> np.ndarray:
    return np.sqrt(sigma_r / (2.0 * np.maximum(length, 1e-6)))


def _floored(denominator: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """``denominator`` with |·| at least ``floor``, its sign kept (+ at 0)."""
    return np.where(denominator < 0, -1.0, 1.0) * np.maximum(np.abs(denominator), floor)


def effective_pixel_sigma(pixel_sigma_px: float, focal_px: float, depth_m: np.ndarray,
                          offset_m: float) -> np.ndarray:
    """Pixel noise plus a keypoint offset of sd ``offset_m`` seen at ``depth_m`` [px] (broadcasts)."""
    return np.sqrt(pixel_sigma_px**2 + (offset_m * focal_px / np.maximum(depth_m, 1e-3)) ** 2)


def joint_covariance(jac_e: np.ndarray, jac_w: np.ndarray, elbow_m: np.ndarray, wrist_m: np.ndarray,
                     shoulder_m: np.ndarray, upper_arm_m: np.ndarray, forearm_m: np.ndarray,
                     pixel_sigma_px: float, focal_px: float, u: SceneUncertainty) -> np.ndarray:
    """Covariance (..., 6, 6) [m²] of (elbow, wrist) in the camera frame, every input's noise.

    Args:
        jac_e, jac_w: (..., 3, 4) the solver's Jacobians of the elbow and wrist w.r.t.
            (elbow u, v, wrist u, v) [m/px] (armpose.solver.uncertainty.point_jacobians).
        elbow_m, wrist_m: the candidate's points (..., 3), shoulder_m the given shoulder
            (..., 3), camera frame [m].
        upper_arm_m, forearm_m: (...) the given lengths [m] (broadcast).
        pixel_sigma_px: the keypoints' pixel noise [px]; focal_px: mean focal length [px].
    """
    s_e = effective_pixel_sigma(pixel_sigma_px, focal_px, elbow_m[..., 2], u.elbow_offset_m)
    s_w = effective_pixel_sigma(pixel_sigma_px, focal_px, wrist_m[..., 2], u.wrist_offset_m)
    scale = np.stack([s_e, s_e, s_w, s_w], axis=-1)[..., None, :]               # (..., 1, 4)
    jac = np.concatenate([jac_e, jac_w], axis=-2)                               # (..., 6, 4)
    cov = np.einsum("...ik,...jk->...ij", jac * scale, jac * scale)
    l1 = np.broadcast_to(np.asarray(upper_arm_m, float), s_e.shape)
    l2 = np.broadcast_to(np.asarray(forearm_m, float), s_e.shape)
    ray_e = elbow_m / np.maximum(np.linalg.norm(elbow_m, axis=-1, keepdims=True), 1e-9)  # invalid slots: 0
    ray_w = wrist_m / np.maximum(np.linalg.norm(wrist_m, axis=-1, keepdims=True), 1e-9)
    sr_e = np.hypot(u.upper_arm_m, u.shoulder_m)
    a_e = _floored(np.sum(ray_e * (elbow_m - shoulder_m), axis=-1), l1 * _incidence_floor(sr_e, l1))
    var_lam = (l1 * sr_e / a_e) ** 2
    forearm = wrist_m - elbow_m
    along = np.sum(forearm * ray_e, axis=-1)                                    # (W − E)·d
    sr_w = np.sqrt(u.forearm_m**2 + (along / np.maximum(l2, 1e-9)) ** 2 * var_lam)
    b_w = _floored(np.sum(ray_w * forearm, axis=-1), l2 * _incidence_floor(sr_w, l2))
    v = np.concatenate([ray_e, (along / b_w)[..., None] * ray_w], axis=-1)      # δ(E, W) per δλ
    w = np.concatenate([np.zeros_like(ray_e), (l2 / b_w)[..., None] * ray_w], axis=-1)  # per δl2
    outer = lambda a: a[..., :, None] * a[..., None, :]  # noqa: E731
    return cov + var_lam[..., None, None] * outer(v) + (u.forearm_m**2) * outer(w)
