"""A segment's length as the upper envelope of noisy per-frame lower bounds.

Each frame bounds a segment's length ``L`` from below (:mod:`armpose.scene.lengths`):
``b = L cos φ + ε``, φ the segment's angle out of the plane parallel to the image, ε the
noise (the keypoints' σ, their offsets from the joint centres, the shoulder's depth
error). A high quantile of the bounds is ``L`` plus about two noise σ, and the noise of
real keypoints is 4–8 % of ``L`` (docs/TRACK.md, "Lengths"). :func:`fit_envelope` fits
instead the bounds' distribution above their :data:`TOP_QUANTILE`:

- the segment swings through the image-parallel direction at an even angular rate (φ
  uniform), so ``m = L cos φ`` has the density ``∝ 1/√(L² − m²)``, peaked at ``L``;
- convolved with Gaussian noise of σ (fitted: the sharpness of the distribution's upper
  edge);
- plus a fraction η of outliers (a keypoint jump, a wrong depth) spread evenly over a
  broad background above the threshold (:data:`OUTLIER_SPAN`);

by maximum likelihood over (L, σ, η), each frame weighted by its confidence, the
likelihood conditioned on the bound being above the threshold (what lies below is left
to any distribution of φ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The fit uses the bounds above this weighted quantile (chosen among 0.5–0.8 on the
#: synthetic scenes, seeds 100–111, and on the real-motion benchmark's seed 1000).
TOP_QUANTILE = 0.6
#: Largest outlier fraction (of the bounds above the threshold) the fit may take.
MAX_OUTLIERS = 0.4
#: Outliers are spread over at least this many times the threshold above it (a broad
#: background: a few bounds just above the others are the envelope, not outliers).
OUTLIER_SPAN = 1.0
#: Largest noise σ, relative to the bounds' threshold.
MAX_NOISE = 0.3
#: Angles φ of the quadrature over [0, π/2] (midpoints).
_COS = np.cos((np.arange(48) + 0.5) / 48 * (np.pi / 2))


@dataclass
class Envelope:
    """The fit of :func:`fit_envelope`: length [m], noise σ [m], outlier fraction, and
    the start it came from (for warm starts)."""

    length_m: float
    noise_m: float
    outliers: float
    theta: np.ndarray


def _erfc(x: np.ndarray) -> np.ndarray:
    """erfc (Numerical Recipes' Chebyshev fit, relative error < 1.2e-7)."""
    z = np.abs(x)
    t = 1.0 / (1.0 + 0.5 * z)
    poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (
        -0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))))
    r = t * np.exp(poly)
    return np.where(x >= 0, r, 2.0 - r)


def _params(theta: np.ndarray, lo: float, hi: float, sigma_max: float) -> tuple[np.ndarray, ...]:
    """(L, σ, η) from the unconstrained (G, 3) ``theta``: L in [lo, hi], σ in
    (0, sigma_max], η in [0, MAX_OUTLIERS]."""
    sig = 1.0 / (1.0 + np.exp(-theta))
    return lo + (hi - lo) * sig[:, 0], sigma_max * sig[:, 1], MAX_OUTLIERS * sig[:, 2]


def _neg_loglik(length: np.ndarray, sigma: np.ndarray, eta: np.ndarray, b: np.ndarray, w: np.ndarray, t: float,
                span: float) -> np.ndarray:
    """(G,) minus the weighted log-likelihood of the bounds ``b`` (M,) (all > ``t``) at G
    parameter triples (L, σ, η)."""
    m = length[:, None] * _COS[None, :]                                     # (G, K)
    z = (b[None, :, None] - m[:, None, :]) / sigma[:, None, None]             # (G, M, K)
    density = np.exp(-0.5 * z * z).mean(-1) / (np.sqrt(2 * np.pi) * sigma[:, None])
    above = 0.5 * _erfc((t - m) / (np.sqrt(2.0) * sigma[:, None])).mean(-1)  # P(b > t)
    mix = (1 - eta[:, None]) * density / np.maximum(above[:, None], 1e-12) + eta[:, None] / span
    return -(w[None, :] * np.log(np.maximum(mix, 1e-300))).sum(1)


def _nelder_mead(f, x0: np.ndarray, step: np.ndarray, iterations: int) -> np.ndarray:
    """Minimise ``f`` ((G, d) -> (G,)) from ``x0`` (d,) by Nelder–Mead (standard
    coefficients; each step evaluates its candidates together)."""
    d = x0.size
    simplex = np.vstack([x0, x0 + np.diag(step)])
    values = f(simplex)
    for _ in range(iterations):
        order = np.argsort(values)
        simplex, values = simplex[order], values[order]
        centre = simplex[:-1].mean(0)
        worst = simplex[-1]
        trial = np.array([centre + (centre - worst), centre + 2 * (centre - worst),
                          centre + 0.5 * (centre - worst), centre - 0.5 * (centre - worst)])
        fr, fe, fo, fi = f(trial)
        if fr < values[0]:
            simplex[-1], values[-1] = (trial[1], fe) if fe < fr else (trial[0], fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = trial[0], fr
        elif min(fo, fi) < values[-1]:
            simplex[-1], values[-1] = (trial[2], fo) if fo < fi else (trial[3], fi)
        else:  # shrink towards the best
            simplex[1:] = simplex[0] + 0.5 * (simplex[1:] - simplex[0])
            values[1:] = f(simplex[1:])
        if np.ptp(values) < 1e-7 * (1 + abs(values[0])) and np.ptp(simplex[:, 0]) < 1e-6:
            break
    return simplex[int(np.argmin(values))]


def fit_envelope(bounds: np.ndarray, weights: np.ndarray, start: np.ndarray | None = None,
                 iterations: int = 120, noise_max_m: float = np.inf) -> Envelope:
    """The length [m] whose bounds' distribution (module docstring) fits ``bounds``.

    ``L`` is kept at or above the bounds' weighted median (with symmetric noise at most
    half the bounds exceed ``L``), σ at or below :data:`MAX_NOISE` of it.

    Args:
        bounds: (N,) per-frame lower bounds [m] (NaN: none).
        weights: (N,) confidences (0: the frame is ignored).
        start: ``Envelope.theta`` of an earlier fit to start from (a bootstrap replica).
        iterations: Nelder–Mead steps at most.

    Returns:
        :class:`Envelope`; NaN length when fewer than 3 frames carry weight.
    """
    ok = np.isfinite(bounds) & (weights > 0)
    b, w = bounds[ok], weights[ok]
    if b.size < 3:
        return Envelope(np.nan, np.nan, np.nan, np.full(3, np.nan))
    order = np.argsort(b)
    b, w = b[order], w[order]
    cdf = np.cumsum(w) / w.sum()
    median, t = (float(b[min(np.searchsorted(cdf, q), b.size - 1)]) for q in (0.5, TOP_QUANTILE))
    top = b > t
    if top.sum() < 3 or b[-1] <= median:  # (nearly) one value: that value
        return Envelope(float(b[-1]), 0.0, 0.0, np.full(3, np.nan))
    b, w = _binned(b[top], w[top], t)
    span = max(float(b.max()) - t, OUTLIER_SPAN * t)
    sigma_max = min(MAX_NOISE * max(t, 1e-9), noise_max_m)
    lo, hi = median, float(b.max())

    def f(theta: np.ndarray) -> np.ndarray:
        return _neg_loglik(*_params(theta, lo, hi, sigma_max), b, w, t, span)

    if start is None or not np.isfinite(start).all():  # the best of a coarse grid
        grid = np.stack(np.meshgrid(np.linspace(-3, 3, 9), np.linspace(-4, 2, 7), (-3.0, 0.0), indexing="ij"),
                        -1).reshape(-1, 3)
        start = grid[int(np.argmin(f(grid)))]
    theta = _nelder_mead(f, np.asarray(start, float), np.array([0.5, 0.5, 1.0]), iterations)
    length, sigma, eta = (float(v[0]) for v in _params(theta[None], lo, hi, sigma_max))
    return Envelope(length, sigma, eta, theta)


def _binned(b: np.ndarray, w: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds merged into bins of 1/64 of their interquartile range above ``t`` (far
    finer than their noise): the weighted bin means and the bins' weights."""
    width = max(float(np.percentile(b, 75) - t), 1e-9) / 64
    key = np.floor((b - t) / width).astype(np.int64)
    _, inverse = np.unique(key, return_inverse=True)
    total = np.bincount(inverse, weights=w)
    return np.bincount(inverse, weights=w * b) / total, total


def jitter_m(bounds: np.ndarray, weights: np.ndarray) -> float:
    """The frame-to-frame noise of a bound series [m]: the robust spread of its second
    differences over runs of weighted frames, / √6 (smooth motion contributes little)."""
    ok = np.isfinite(bounds) & (weights > 0)
    run = ok[2:] & ok[1:-1] & ok[:-2]
    d2 = (bounds[2:] - 2 * bounds[1:-1] + bounds[:-2])[run]
    if d2.size < 3:
        return np.inf
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))
