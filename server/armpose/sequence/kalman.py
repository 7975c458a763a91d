"""Per-survivor joint-space Kalman filters for the Viterbi decoder.

Each Viterbi state keeps, along its best (survivor) path, a constant-velocity Kalman
filter per joint (state ``(q_j, q̇_j)``, white-noise acceleration). A candidate's motion
cost is the negative log-likelihood of its joint vector under the survivor's
prediction expressed as the likelihood of the *pixels* (the candidate is a function of
them, so the change of variables removes the measurement part of the determinant):
``Σ_j ν_j² / S_j + log(S_j / R_j)`` with ``S = P_pred + R``. Unlike a three-frame acceleration, the
filtered velocity carries information across the noisy frames around a crossing (a
double root, where depth is poorly determined), so the branch that bounces back is
told from the one that goes through.

Convention:
    Survivor means are continuous (unwrapped) joint vectors [rad] in the survivor's
    own IK-branch representation; a candidate is compared through its representation
    nearest the prediction (:func:`armpose.sequence.joint_space.aligned_difference`).
    Measurement noise per joint is ``(σ_q / max(ω_j, 0.05))² + σ_floor²`` with ω the
    observability weights, so unobservable angles (θ3 of a straight arm, θ1 of an upper
    arm along base z) barely constrain the track.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.sequence.joint_space import aligned_difference, observability

OBS_FLOOR = 0.05


@dataclass
class Tracks:
    """S survivors' filters: means (S, 4, 2) = (q, q̇) and covariances (S, 4, 2, 2)."""

    mean: np.ndarray
    cov: np.ndarray


def measurement_variance(q: np.ndarray, sigma_q: np.ndarray, offset: np.ndarray, floor_rad: float,
                         obs: np.ndarray | None = None) -> np.ndarray:
    """(..., 4) joint measurement variances [rad²] of candidates q (..., 4), σ_q (...,).

    ``obs``: ``observability(q, offset)`` if already computed (the same values).
    """
    w = np.maximum(observability(q, offset) if obs is None else obs, OBS_FLOOR)
    return (np.asarray(sigma_q)[..., None] / w) ** 2 + floor_rad**2


def start(q: np.ndarray, r: np.ndarray, speed_sigma: np.ndarray) -> Tracks:
    """Filters started at joint vectors q (S, 4) with variances r (S, 4), speed std (4,)."""
    s = q.shape[0]
    mean = np.stack([q, np.zeros_like(q)], axis=-1)
    cov = np.zeros((s, 4, 2, 2))
    cov[..., 0, 0] = r
    cov[..., 1, 1] = np.broadcast_to(speed_sigma**2, (s, 4))
    return Tracks(mean, cov)


def predict(tracks: Tracks, dt: float, accel_psd: np.ndarray) -> Tracks:
    """Constant-velocity prediction over dt [s]; ``accel_psd`` (4,) [rad²/s³]."""
    m, p = tracks.mean, tracks.cov
    mean = np.stack([m[..., 0] + dt * m[..., 1], m[..., 1]], axis=-1)
    p00 = p[..., 0, 0] + 2 * dt * p[..., 0, 1] + dt * dt * p[..., 1, 1] + accel_psd * dt**3 / 3
    p01 = p[..., 0, 1] + dt * p[..., 1, 1] + accel_psd * dt**2 / 2
    p11 = p[..., 1, 1] + accel_psd * dt
    cov = np.stack([np.stack([p00, p01], -1), np.stack([p01, p11], -1)], -2)
    return Tracks(mean, cov)


def update(pred: Tracks, q: np.ndarray, r: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, Tracks]:
    """Score and update every survivor (S) with every candidate (C).

    Args:
        pred: predicted filters of S survivors.
        q: (C, 4) candidate joint vectors [rad]; r: (C, 4) their variances [rad²].

    Returns:
        cost (S, C) negative log-likelihood (up to a constant), and the (S, C) updated
        filters flattened as Tracks with leading shape (S, C).
    """
    q_pred = pred.mean[:, None, :, 0]                                  # (S, 1, 4)
    nu, _ = aligned_difference(q[None, :, :], q_pred, offset)          # (S, C, 4)
    p = pred.cov[:, None]                                              # (S, 1, 4, 2, 2)
    s = p[..., 0, 0] + r[None]                                         # (S, C, 4)
    cost = (nu**2 / s + np.log(s / r[None])).sum(-1)
    k0, k1 = p[..., 0, 0] / s, p[..., 1, 0] / s
    mean = pred.mean[:, None] + np.stack([k0 * nu, k1 * nu], axis=-1)
    p00 = p[..., 0, 0] - k0 * p[..., 0, 0]
    p01 = p[..., 0, 1] - k0 * p[..., 0, 1]
    p11 = p[..., 1, 1] - k1 * p[..., 0, 1]
    cov = np.stack([np.stack([p00, p01], -1), np.stack([p01, p11], -1)], -2)
    return cost, Tracks(mean, cov)

