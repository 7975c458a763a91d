"""Confidence-weighted, outlier-robust temporal smoothing and the keypoint jitter.

Frames are taken as equally spaced (frame order, not timestamps): detectors run on video
frames, and a Gaussian of σ frames is what a smoothing time means there.
"""

from __future__ import annotations

import numpy as np


def weighted_smooth(values: np.ndarray, weights: np.ndarray, sigma_frames: float, robust: bool = True) -> np.ndarray:
    """Gaussian-weighted average over time of ``values`` (..., N, D) with per-frame
    ``weights`` (..., N) ≥ 0 (NaN values count as weight 0).

    With ``robust``, a second pass down-weights frames whose residual from the first
    exceeds 3 robust standard deviations (Cauchy weights), so that an outlier keypoint
    does not drag its neighbours. Frames that no weight reaches (a long gap) take the
    nearest smoothed value; all-NaN input stays NaN.
    """
    v = np.asarray(values, dtype=float)
    w = np.where(np.isfinite(v).all(axis=-1), np.asarray(weights, dtype=float), 0.0)
    out = _gauss(v, w, sigma_frames)
    if robust and v.shape[-2] > 2:
        resid = np.linalg.norm(np.where(np.isfinite(v), v, 0.0) - np.nan_to_num(out), axis=-1)
        live = w > 0
        scale = np.array([robust_sd(r[m]) for r, m in zip(resid.reshape(-1, resid.shape[-1]),
                                                        live.reshape(-1, live.shape[-1]))]).reshape(resid.shape[:-1])
        scale = np.maximum(scale, 1e-12)[..., None]
        out = _gauss(v, w / (1.0 + (resid / (3.0 * scale)) ** 2), sigma_frames)
    return _fill_nearest(out)


def _gauss(v: np.ndarray, w: np.ndarray, sigma: float) -> np.ndarray:
    """Local-linear Gaussian smoothing (a weighted line fit around each frame), so that a
    trend is not biased at the ends of the sequence or across a gap."""
    n = v.shape[-2]
    vz = np.where(np.isfinite(v), v, 0.0) * w[..., None]
    if sigma <= 0:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(w[..., None] > 0, vz / w[..., None], np.nan)
    radius = min(int(np.ceil(3 * sigma)), n - 1)
    s0, s1, s2 = np.zeros_like(w), np.zeros_like(w), np.zeros_like(w)
    t0, t1 = np.zeros_like(vz), np.zeros_like(vz)
    for k in range(-radius, radius + 1):  # banded: 2r+1 shifted adds, vectorised over frames
        g = np.exp(-0.5 * (k / sigma) ** 2)
        dst = slice(max(0, -k), n - max(0, k))
        src = slice(max(0, k), n - max(0, -k))
        gw = g * w[..., src]
        s0[..., dst] += gw
        s1[..., dst] += gw * k
        s2[..., dst] += gw * k * k
        t0[..., dst, :] += g * vz[..., src, :]
        t1[..., dst, :] += (g * k) * vz[..., src, :]
    det = s0 * s2 - s1 * s1
    with np.errstate(invalid="ignore", divide="ignore"):
        linear = (s2[..., None] * t0 - s1[..., None] * t1) / det[..., None]
        mean = t0 / s0[..., None]
    # A line needs weight on both sides; else (one-frame islands) the plain mean.
    ok_line = det > 1e-6 * np.maximum(s0, 1e-12) ** 2 * sigma**2
    out = np.where(ok_line[..., None], linear, mean)
    return np.where(s0[..., None] > 1e-9, out, np.nan)


def _fill_nearest(x: np.ndarray) -> np.ndarray:
    """NaN rows (frames) take the nearest finite row along axis -2."""
    flat = x.reshape(-1, x.shape[-2], x.shape[-1])
    for series in flat:
        ok = np.isfinite(series).all(axis=-1)
        if ok.all() or not ok.any():
            continue
        idx = np.flatnonzero(ok)
        pos = np.clip(np.searchsorted(idx, np.arange(len(series))), 1, len(idx) - 1) if len(idx) > 1 else None
        if pos is None:
            series[:] = series[idx[0]]
            continue
        left, right = idx[pos - 1], idx[pos]
        nearest = np.where(np.abs(np.arange(len(series)) - left) <= np.abs(right - np.arange(len(series))), left, right)
        series[~ok] = series[nearest[~ok]]
    return flat.reshape(x.shape)


def robust_sd(x: np.ndarray) -> float:
    """Robust standard deviation (1.4826 · median absolute deviation), 0 for < 2 values."""
    if x.size < 2:
        return 0.0
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def jitter_sigma_px(points_px: np.ndarray, confidence: np.ndarray) -> float:
    """Per-coordinate keypoint noise [px] from second differences over time.

    For white noise of σ, ``x[t+1] − 2 x[t] + x[t−1]`` has standard deviation ``√6 σ``;
    slow body motion adds little at video rates, and the robust scale ignores the
    fast frames. ``points_px`` (N, J, 2); joints below confidence 0.05 are left out.
    """
    p = np.where((confidence > 0.05)[..., None], points_px, np.nan)
    d2 = p[2:] - 2 * p[1:-1] + p[:-2]
    d2 = d2[np.isfinite(d2)]
    return robust_sd(d2) / np.sqrt(6.0) if d2.size >= 8 else 0.0
