"""Segment lengths over a sequence, with their uncertainty (SPEC §5, beyond paper §4.1).

Estimators per arm, then their combination (docs/TRACK.md, "Lengths"):

- **Envelope of the lower bounds** (the logic of :mod:`armpose.lengths`, generalised):
  every frame bounds the upper arm from below by the distance from the shoulder to the
  elbow's ray, and the forearm by the distance from the nearer of the two possible
  elbows to the wrist's ray. The bounds reach the length where the segment is parallel
  to the image plane; the noise (keypoint σ, the keypoints' offsets from the joint
  centres, the shoulder's depth error) spreads them on both sides, by 4–8 % of the
  length on real keypoints, so a high quantile of them is about two noise σ too long.
  :func:`armpose.scene.envelope.fit_envelope` fits their distribution instead
  (``L cos φ`` + Gaussian noise + outliers, by maximum likelihood, frames weighted by
  confidence: a zero-confidence keypoint bounds nothing), its noise capped at
  :data:`JITTER_CAP` times the bounds' frame-to-frame jitter.
- **The high quantile** of the forearm's bounds (:data:`BOUND_QUANTILE`, minus the
  pixel noise's share): the forearm's bounds are loose (the nearer elbow root), their
  top sparse when the clip rarely shows the forearm parallel, where the envelope's
  model fits worst.
- **Reference frames** (paper §4.1): in the frames where the whole arm looks longest,
  the arm is nearly parallel to the image plane, so the elbow and wrist are at the
  shoulder's depth: the lengths are those of the rays scaled to that depth. The median
  over the top :data:`REFERENCE_FRACTION` of frames.

They are combined by inverse variance; each variance is a block bootstrap over the
frames (blocks of one second, frames being correlated). Lengths given by a hint or a
profile are used as they are.

A short clip may never show a segment parallel to the image: its bounds then stay far
below the length. When the estimate is below an anthropometric prior (from the torso
height: :data:`PRIOR_PER_TORSO`, ±:data:`PRIOR_SD`) by more than :data:`PRIOR_Z` prior
standard deviations, it is kept as a lower bound, and the estimate becomes the prior's
mean given it (a normal truncated at the bound), with the prior's spread.
"""

from __future__ import annotations

import numpy as np

from armpose.camera import Camera
from armpose.lengths import lower_bounds
from armpose.scene.envelope import fit_envelope, jitter_m
from armpose.scene.rays import intersect_rays
from armpose.scene.types import ArmLengths

#: Quantiles of the upper-arm and forearm bounds (the forearm's bound is looser: it takes
#: the nearer elbow root, so its top is reached in fewer frames).
BOUND_QUANTILE = (0.98, 0.99)
#: Standard deviations of the bounds' noise removed from those quantiles (tuned on the
#: synthetic body scenes at σ 0–5 px: upper-arm RMS error ≤ 3.5 mm with the true shoulders).
BOUND_Z = 1.0
REFERENCE_FRACTION = 0.05
#: Nelder–Mead steps of a bootstrap replica's envelope fit (started at the full fit).
REFIT_STEPS = 40
#: The envelope's noise σ is at most this many times the bounds' frame-to-frame jitter
#: (the slow noise of keypoint offsets and depth is not in the jitter; without a cap a
#: noise-free clip whose segment is rarely parallel is fitted with a made-up noise).
JITTER_CAP = 4.0
#: The forearm also takes its bounds' high quantile (module docstring).
FOREARM_QUANTILE = True
MIN_CONFIDENCE = 0.3
BOOTSTRAP = 64
#: Upper arm and forearm per torso height (shoulder to hip midpoints): Winter (2009)
#: fig. 4.1, 0.186 H and 0.146 H over a torso of 0.28 H (armpose.scene.depth).
PRIOR_PER_TORSO = (0.66, 0.52)
#: Relative spread of that prior among adults.
PRIOR_SD = 0.10
#: An estimate this many prior standard deviations below the prior is taken for a bound.
PRIOR_Z = 3.0


def _weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    ok = np.isfinite(values) & (weights > 0)
    v, w = values[ok], weights[ok]
    if v.size == 0:
        return np.nan
    order = np.argsort(v)
    cdf = np.cumsum(w[order]) / w.sum()
    return float(v[order][min(np.searchsorted(cdf, q), v.size - 1)])


def forearm_bounds(camera: Camera, shoulder_in_camera_m: np.ndarray, elbow_px: np.ndarray, wrist_px: np.ndarray,
                   upper_arm_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(N,) lower bounds of the forearm [m]: the distance from the wrist's ray to the
    nearer of the elbow's two roots on the sphere (shoulder, ``upper_arm_m``) (the ray's
    closest point when it misses); and (N,) the half-chord between the two roots [m]
    (0: the upper arm parallel to the image plane, where the bound is tight)."""
    d_e, d_w = camera.pixels_to_rays(elbow_px), camera.pixels_to_rays(wrist_px)
    hits = intersect_rays(d_e, shoulder_in_camera_m, upper_arm_m)
    best = np.full(len(d_e), np.inf)
    for lam in (hits.near, hits.far):
        elbow = lam[:, None] * d_e
        t = np.einsum("ij,ij->i", elbow, d_w) / np.einsum("ij,ij->i", d_w, d_w)
        best = np.minimum(best, np.linalg.norm(elbow - t[:, None] * d_w, axis=1))
    return best, (hits.far - hits.near) * np.linalg.norm(d_e, axis=1) / 2


def reference_lengths(camera: Camera, shoulder_in_camera_m: np.ndarray, elbow_px: np.ndarray, wrist_px: np.ndarray,
                      weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) upper-arm and forearm lengths [m] if each frame were a reference frame:
    elbow and wrist on their rays at the shoulder's depth (paper §4.1, closed form)."""
    z = shoulder_in_camera_m[:, 2:3]
    elbow, wrist = camera.pixels_to_rays(elbow_px) * z, camera.pixels_to_rays(wrist_px) * z
    l1 = np.linalg.norm(elbow - shoulder_in_camera_m, axis=1)
    l2 = np.linalg.norm(wrist - elbow, axis=1)
    bad = ~(weight > 0)
    return np.where(bad, np.nan, l1), np.where(bad, np.nan, l2)


def _top_median(score: np.ndarray, values: np.ndarray, fraction: float) -> float:
    ok = np.flatnonzero(np.isfinite(score) & np.isfinite(values))
    if ok.size == 0:
        return np.nan
    k = max(1, int(round(fraction * ok.size)))
    top = ok[np.argsort(score[ok])[-k:]]
    return float(np.median(values[top]))


def estimate_arm_lengths(camera: Camera, shoulder_in_camera_m: np.ndarray, elbow_px: np.ndarray,
                         wrist_px: np.ndarray, confidence: np.ndarray, fps: float, pixel_sigma_px: float = 0.0,
                         rng: np.random.Generator | None = None, torso_m: float | None = None) -> ArmLengths:
    """Lengths of one arm from N frames.

    Args:
        camera: intrinsics.
        shoulder_in_camera_m: (N, 3) the shoulder centre [m] (from the scene's depth).
        elbow_px, wrist_px: (N, 2) [px], NaN where absent.
        confidence: (N, 3) shoulder, elbow, wrist confidences.
        fps: frame rate [1/s] (sets the bootstrap blocks).
        pixel_sigma_px: keypoint noise [px]: the forearm quantile's spread (√2 σ · depth
            / f) that it removes (the envelope fits its own noise).
        rng: for the bootstrap (default seeded 0: the same track gives the same answer).
        torso_m: the torso height [m] for the anthropometric floor (module docstring);
            None: no floor.
    """
    rng = rng or np.random.default_rng(0)
    n = len(elbow_px)
    w1 = np.where(np.isfinite(elbow_px).all(1) & np.isfinite(shoulder_in_camera_m).all(1),
                  np.minimum(confidence[:, 0], confidence[:, 1]), 0.0)
    w1 = np.where(w1 >= MIN_CONFIDENCE, w1, 0.0)
    w2 = np.where(np.isfinite(wrist_px).all(1), np.minimum(w1, confidence[:, 2]), 0.0)
    w2 = np.where(w2 >= MIN_CONFIDENCE, w2, 0.0)
    if not (w1 > 0).any() or not (w2 > 0).any():
        return ArmLengths(np.nan, np.nan, np.nan, np.nan, "none: no confident frame")
    safe = lambda a: np.where(np.isfinite(a), a, 0.0)  # noqa: E731  (zero-weight frames)
    shoulder, elbow, wrist = safe(shoulder_in_camera_m), safe(elbow_px), safe(wrist_px)
    shoulder = np.where((shoulder[:, 2] > 0)[:, None], shoulder, np.array([0.0, 0.0, 1.0]))
    b1 = lower_bounds(camera, shoulder, elbow)
    r1, r2 = reference_lengths(camera, shoulder, elbow, wrist, w2)
    score = np.where(w2 > 0, (r1 + r2) / shoulder[:, 2], np.nan)

    sigma_b = pixel_sigma_px * float(np.median(shoulder[w1 > 0, 2])) / (0.5 * (camera.fx_px + camera.fy_px))
    cap1 = JITTER_CAP * jitter_m(b1, w1)
    first = fit_envelope(b1, w1, noise_max_m=cap1)
    b2 = forearm_bounds(camera, shoulder, elbow, wrist, first.length_m)[0]
    cap2 = JITTER_CAP * jitter_m(b2, w2)
    second = fit_envelope(b2, w2, noise_max_m=cap2)

    def estimate(idx: np.ndarray, replica: bool) -> tuple[float, float, float, float]:
        l1, l2 = first.length_m, second.length_m
        if replica:  # a bootstrap replica: both fits again, from the full fits
            l1 = fit_envelope(b1[idx], w1[idx], first.theta, REFIT_STEPS, cap1).length_m
            l2 = fit_envelope(forearm_bounds(camera, shoulder[idx], elbow[idx], wrist[idx], l1)[0], w2[idx], second.theta, REFIT_STEPS, cap2).length_m
        b2i, _ = forearm_bounds(camera, shoulder[idx], elbow[idx], wrist[idx], l1)
        q2 = _weighted_quantile(b2i, w2[idx], BOUND_QUANTILE[1]) - BOUND_Z * np.sqrt(2) * sigma_b
        return (l1, l2, _top_median(score[idx], r1[idx], REFERENCE_FRACTION),
                _top_median(score[idx], r2[idx], REFERENCE_FRACTION), q2)

    point = np.array(estimate(np.arange(n), False))
    block = max(1, int(round(fps)))
    starts = np.arange(0, n, block)
    reps = []
    for _ in range(BOOTSTRAP):
        chosen = rng.choice(starts, size=len(starts))
        idx = np.concatenate([np.arange(s, min(s + block, n)) for s in chosen])
        reps.append(estimate(idx, True))
    std = np.maximum(np.nanstd(np.array(reps), axis=0), 1e-4)
    out, notes = [], []
    for k, parts in enumerate(((0, 2), (1, 3, 4) if FOREARM_QUANTILE else (1, 3))):
        value, sd = _inverse_variance(point[list(parts)], std[list(parts)])
        if torso_m is not None and np.isfinite(torso_m):
            mu = PRIOR_PER_TORSO[k] * torso_m
            sp = PRIOR_SD * mu
            if value < mu - PRIOR_Z * sp:  # never tight in this clip: the prior given the bound
                notes.append(f"{('upper arm', 'forearm')[k]} bound {value:.3f} m < prior {mu:.3f} ± {sp:.3f} m: "
                             "prior truncated at the bound")
                value, sd = _truncated_normal(mu, sp, value)
        out.append((value, sd))
    method = ("sequence: lower-bound envelope (+ forearm quantile) + reference frames (paper §4.1), "
              "inverse-variance")
    return ArmLengths(float(out[0][0]), float(out[1][0]), float(out[0][1]), float(out[1][1]),
                      method + ("; " + "; ".join(notes) if notes else ""))


def _truncated_normal(mu: float, sd: float, lower: float) -> tuple[float, float]:
    """Mean and standard deviation of N(mu, sd²) given ``x ≥ lower``."""
    from math import erf, exp, pi, sqrt

    a = (lower - mu) / sd
    phi, tail = exp(-0.5 * a * a) / sqrt(2 * pi), 0.5 * (1 - erf(a / sqrt(2)))
    lam = phi / max(tail, 1e-300)
    return mu + sd * lam, sd * sqrt(max(1 + a * lam - lam * lam, 0.0))


def _inverse_variance(values: np.ndarray, sds: np.ndarray) -> tuple[float, float]:
    """Inverse-variance mean of the finite estimates and its standard deviation, widened
    by their weighted spread (estimates that disagree say so)."""
    ok = np.isfinite(values) & np.isfinite(sds)
    v, w = values[ok], 1.0 / sds[ok] ** 2
    mean = float(np.sum(w * v) / np.sum(w))
    return mean, float(np.sqrt(1.0 / np.sum(w) + np.sum(w * (v - mean) ** 2) / np.sum(w)))
