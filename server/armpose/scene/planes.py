"""Torso axes that respect the image: the two planes through the optical centre.

The 3D shoulder line (left → right shoulder, along the body's lateral axis ``x``) lies in
the plane through the optical centre and both shoulder keypoints; the 3D torso line
(hip midpoint → shoulder midpoint, along the up axis ``y``) lies in the plane through
the centre and its image. In each plane one angle is left:

- ``x = cos α u1 + sin α u2``: ``u2`` the shoulder midpoint's unit ray, ``u1`` the unit
  direction in the plane perpendicular to it, from the left to the right shoulder as the
  image shows them. ``α > 0``: the right shoulder is farther from the camera than the left.
- ``y = cos β p + sin β v``: ``v`` the torso midpoint's unit ray, ``p`` perpendicular to
  it in the plane, from the hips towards the shoulders. ``β > 0``: the top leans away.

``x ⊥ y`` ties the two: ``cos β (x·p) + sin β (x·v) = 0``, a curve in (α, β) with two
branches (the two signs of α: which shoulder is nearer, the ambiguity one view leaves).
Along the curve the foreshortening fixes the point: the apparent shoulder width over the
apparent torso height is ``ρ cos α / cos β`` (``ρ`` the facing-camera ratio), and gravity,
when known, is a soft prior on ``y`` (a trunk bends sideways and backwards; without
gravity the prior is on ``β``: no lean towards or away from the camera). Each branch's
minimum is found on samples of the curve (parametrised by α and by β, so that neither
the facing, upright case nor the edge-on case is degenerate), refined twice.

Arrays have any leading dimensions (..., N, ·) (Monte-Carlo replicas in one call).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.solver.frames import unit

#: Spread of log(apparent width / height) about the rigid model's: a trunk bends and the
#: shoulder-joint width changes with the scapulae (0.25–0.38 m in a tennis serve).
RATIO_LOG_SD = 0.12
#: The hips' own spread (the pelvis turns against the thorax).
HIP_RATIO_LOG_SD = 0.25
#: Prior spread of the trunk's tilt from gravity [rad] (the serve leans 15° median, 50° p90).
GRAVITY_SD_RAD = np.radians(30.0)
#: Samples of the curve per parametrisation, and the refinement rounds.
SAMPLES = 48
REFINE = (12, 12)
_LIMIT = np.radians(89.5)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


@dataclass
class PlaneBasis:
    """Per-frame bases of the two planes (shapes (..., N, 3)), see the module docstring."""

    u1: np.ndarray
    u2: np.ndarray
    p: np.ndarray
    v: np.ndarray
    hip_view: np.ndarray   # unit ray of the hip midpoint (hip foreshortening), NaN without hips


def bases(shoulder_r: np.ndarray, shoulder_l: np.ndarray, shoulder_mid: np.ndarray, hip_mid: np.ndarray) -> PlaneBasis:
    """The planes' bases from the rays (z = 1, camera frame) of the right and left
    shoulders and of the shoulder and hip midpoints, all (..., N, 3)."""
    u2 = unit(shoulder_mid)
    line = unit(shoulder_r) - unit(shoulder_l)
    u1 = unit(line - _dot(line, u2)[..., None] * u2)
    s_hat, h_hat = unit(shoulder_mid), unit(hip_mid)
    v = unit(s_hat + h_hat)
    up = s_hat - h_hat
    p = unit(up - _dot(up, v)[..., None] * v)
    return PlaneBasis(u1, u2, p, v, h_hat)


def _x(b: PlaneBasis, alpha: np.ndarray) -> np.ndarray:
    return np.cos(alpha)[..., None] * b.u1[..., None, :] + np.sin(alpha)[..., None] * b.u2[..., None, :]


def _y(b: PlaneBasis, beta: np.ndarray) -> np.ndarray:
    return np.cos(beta)[..., None] * b.p[..., None, :] + np.sin(beta)[..., None] * b.v[..., None, :]


def beta_of_alpha(b: PlaneBasis, alpha: np.ndarray) -> np.ndarray:
    """(..., N, S) β on the curve for α (..., N, S): ``tan β = −(x·p) / (x·v)``."""
    x = _x(b, alpha)
    a, c = _dot(x, b.p[..., None, :]), _dot(x, b.v[..., None, :])
    return np.clip(np.arctan2(-a * np.sign(c + 1e-300), np.abs(c)), -_LIMIT, _LIMIT)


def alpha_of_beta(b: PlaneBasis, beta: np.ndarray) -> np.ndarray:
    """(..., N, S) α on the curve for β: ``tan α = −(u1·y) / (u2·y)``."""
    y = _y(b, beta)
    a, c = _dot(y, b.u1[..., None, :]), _dot(y, b.u2[..., None, :])
    return np.clip(np.arctan2(-a * np.sign(c + 1e-300), np.abs(c)), -_LIMIT, _LIMIT)


@dataclass
class Costs:
    """What scores a point of the curve: observed log ratios (..., N) (NaN: absent), the
    facing ratios, gravity up in the camera (3,) or None."""

    log_ratio_s: np.ndarray
    log_ratio_h: np.ndarray
    log_ref_s: float
    log_ref_h: float
    up: np.ndarray | None


def cost(b: PlaneBasis, k: Costs, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """(..., N, S) negative log-likelihood [nats] of the curve points (α, β)."""
    cb = np.maximum(np.cos(beta), 1e-3)
    r = k.log_ratio_s[..., None] - (k.log_ref_s + np.log(np.maximum(np.cos(alpha), 1e-3) / cb))
    out = 0.5 * np.nan_to_num(r / RATIO_LOG_SD) ** 2
    if np.isfinite(k.log_ref_h):
        x = _x(b, alpha)
        across = np.linalg.norm(x - _dot(x, b.hip_view[..., None, :])[..., None] * b.hip_view[..., None, :], axis=-1)
        rh = k.log_ratio_h[..., None] - (k.log_ref_h + np.log(np.maximum(across, 1e-3) / cb))
        out = out + 0.5 * np.nan_to_num(rh / HIP_RATIO_LOG_SD) ** 2
    if k.up is not None:
        y = _y(b, beta)
        out = out + (1.0 - _dot(y, unit(np.asarray(k.up, float)))) / GRAVITY_SD_RAD**2
    else:
        out = out + 0.5 * (beta / GRAVITY_SD_RAD) ** 2
    return out


def _best(b: PlaneBasis, k: Costs, alpha: np.ndarray, beta: np.ndarray, sign: float):
    """Per frame, the lowest-cost sample whose α has ``sign`` (or is 0)."""
    c = cost(b, k, alpha, beta)
    c = np.where(sign * alpha >= 0, c, np.inf)
    i = np.argmin(c, axis=-1)[..., None]
    take = lambda a: np.take_along_axis(a, i, axis=-1)[..., 0]  # noqa: E731
    return take(alpha), take(beta), take(c)


def solve_branch(b: PlaneBasis, k: Costs, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(α, β, cost) (..., N) of the best point on the branch ``sign · α ≥ 0``."""
    shape = b.u1.shape[:-1]
    grid_a = sign * np.linspace(0.0, _LIMIT, SAMPLES)
    grid_b = np.linspace(-_LIMIT, _LIMIT, SAMPLES)
    a = np.concatenate([np.broadcast_to(grid_a, shape + (SAMPLES,)), alpha_of_beta(b, np.broadcast_to(grid_b, shape + (SAMPLES,)))], -1)
    bb = np.concatenate([beta_of_alpha(b, a[..., :SAMPLES]), np.broadcast_to(grid_b, shape + (SAMPLES,))], -1)
    alpha, beta, c = _best(b, k, a, bb, sign)
    step = _LIMIT / SAMPLES * 2
    for n in REFINE:
        off = np.linspace(-step, step, n)
        fa = np.clip(alpha[..., None] + off, -_LIMIT, _LIMIT)
        fb = np.clip(beta[..., None] + off, -_LIMIT, _LIMIT)
        a = np.concatenate([fa, alpha_of_beta(b, fb), alpha[..., None]], -1)
        bb = np.concatenate([beta_of_alpha(b, fa), fb, beta[..., None]], -1)
        alpha, beta, c = _best(b, k, a, bb, sign)
        step = 2 * step / (n - 1)
    return alpha, beta, c


def axes(b: PlaneBasis, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """(..., N, 3, 3) R_camera_body (columns x, y, z = x × y) at the curve point (α, β);
    y is made exactly perpendicular to x (it is on the curve up to the refinement)."""
    x = _x(b, alpha[..., None])[..., 0, :]
    y = _y(b, beta[..., None])[..., 0, :]
    y = unit(y - _dot(y, x)[..., None] * x)
    return np.stack([x, y, np.cross(x, y)], axis=-1)
