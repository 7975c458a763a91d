"""Uncertainty of a candidate beyond the pixel noise: keypoint-to-joint offsets, segment
lengths and the shoulder position (issue 11, item 5).

The solver's covariance (:mod:`armpose.uncertainty`) propagates isotropic pixel noise
σ with the shoulder and lengths held fixed, so the elbow's has rank 2 (it lives on the
sphere). Three more inputs are uncertain, each an option with a documented default
(:class:`SceneUncertainty`; the defaults are the observation model's errors,
armpose.realmotion.observation):

- a keypoint is not the joint centre: an offset of sd ``keypoint_offset_m`` per axis, seen
  as extra pixel noise ``keypoint_offset_m · f / Z`` at the joint's depth Z; the pixel
  covariance is scaled by ``(σ² + (offset f / Z)²) / σ²``;
- the lengths and the shoulder: the elbow estimate stays on its ray, ``E = λ d`` (d unit),
  and ``|λ d − P1| = l1`` gives ``δλ = (l1 δl1 + (E − P1)·δP1) / (d·(E − P1))``, i.e.
  ``var λ = (σ_l1² + σ_P²) / c_e²`` with ``c_e`` the ray's incidence (|cos| between the ray
  and the sphere normal, 1 = head-on). The wrist, ``W = μ d_w``, ``|W − E| = l2``:
  ``var μ = (σ_l2² + (ŵ·d)² var λ) / c_w²`` (ŵ the forearm's unit direction).
  They add ``var λ · d dᵀ`` and ``var μ · d_w d_wᵀ``: the radial term the elbow lacked.

Near tangency (c → 0) the first order blows up while the true error stays bounded by the
sphere's chord: an error σ_r of the radius moves a tangent root by about √(2 l σ_r), which
the first order gives at ``c = √(σ_r / (2 l))``; that is the incidence floor used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SceneUncertainty:
    """Input uncertainties besides pixel noise (standard deviations).

    Attributes:
        keypoint_offset_m: keypoint − joint centre, per axis [m] (default 12 mm: issue 11
            measured a median 15–19 mm between a real keypoint's ray and the joint).
        upper_arm_m, forearm_m: error of the given segment lengths [m] (default 7 mm).
        shoulder_m: error of the given shoulder centre, per axis [m] (default 11 mm).
    """

    keypoint_offset_m: float = 0.012
    upper_arm_m: float = 0.007
    forearm_m: float = 0.007
    shoulder_m: float = 0.011


def _incidence_floor(sigma_r: float, length: np.ndarray) -> np.ndarray:
    return np.sqrt(sigma_r / (2.0 * np.maximum(length, 1e-6)))


def effective_pixel_sigma(pixel_sigma_px: float, focal_px: float, depth_m: np.ndarray,
                          u: SceneUncertainty) -> np.ndarray:
    """Pixel noise plus the keypoint offset seen at ``depth_m`` [px] (broadcasts)."""
    return np.sqrt(pixel_sigma_px**2 + (u.keypoint_offset_m * focal_px / np.maximum(depth_m, 1e-3)) ** 2)


def total_covariances(elbow_cov_m2: np.ndarray, wrist_cov_m2: np.ndarray, elbow_m: np.ndarray, wrist_m: np.ndarray,
                      elbow_incidence: np.ndarray, wrist_incidence: np.ndarray, upper_arm_m: np.ndarray,
                      pixel_sigma_px: float, focal_px: float, u: SceneUncertainty) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist covariances (..., 3, 3) [m²] with every input uncertainty.

    Args:
        elbow_cov_m2, wrist_cov_m2: the solver's pixel-noise covariances (..., 3, 3) [m²],
            for ``pixel_sigma_px`` > 0.
        elbow_m, wrist_m: the candidate's points in the camera frame (..., 3) [m].
        elbow_incidence, wrist_incidence: (...) the solver's incidences.
        upper_arm_m: (...) the given upper-arm length [m] (broadcasts).
        focal_px: mean focal length [px].
    """
    depth = 0.5 * (elbow_m[..., 2] + wrist_m[..., 2])
    scale = effective_pixel_sigma(pixel_sigma_px, focal_px, depth, u) ** 2 / max(pixel_sigma_px, 1e-9) ** 2
    ray_e = elbow_m / np.maximum(np.linalg.norm(elbow_m, axis=-1, keepdims=True), 1e-9)  # invalid slots: 0
    ray_w = wrist_m / np.maximum(np.linalg.norm(wrist_m, axis=-1, keepdims=True), 1e-9)
    forearm = wrist_m - elbow_m
    l2 = np.linalg.norm(forearm, axis=-1)
    sr_e = np.hypot(u.upper_arm_m, u.shoulder_m)
    c_e = np.maximum(np.abs(elbow_incidence), _incidence_floor(sr_e, np.asarray(upper_arm_m, float)))
    var_lam = sr_e**2 / c_e**2
    w_hat = forearm / np.maximum(l2, 1e-9)[..., None]
    var_mu_num = u.forearm_m**2 + np.sum(w_hat * ray_e, axis=-1) ** 2 * var_lam
    c_w = np.maximum(np.abs(wrist_incidence), _incidence_floor(np.sqrt(var_mu_num), l2))
    var_mu = var_mu_num / c_w**2
    outer = lambda d: d[..., :, None] * d[..., None, :]  # noqa: E731
    elbow = elbow_cov_m2 * scale[..., None, None] + var_lam[..., None, None] * outer(ray_e)
    wrist = wrist_cov_m2 * scale[..., None, None] + var_mu[..., None, None] * outer(ray_w)
    return elbow, wrist
