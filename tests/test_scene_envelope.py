"""The segment length as the upper envelope of noisy lower bounds (armpose.scene.envelope)."""

from __future__ import annotations

import numpy as np

from armpose.scene.envelope import fit_envelope
from armpose.scene.lengths import estimate_arm_lengths
from armpose.scene.synthetic import synthetic_body_track

L = 0.30


def _bounds(rng: np.random.Generator, n: int, sigma: float) -> np.ndarray:
    """Bounds of a segment swinging through the image-parallel direction: L cos φ + noise."""
    phi = rng.uniform(-np.pi / 2, np.pi / 2, n)
    return L * np.cos(phi) + sigma * rng.standard_normal(n)


def test_noise_free_bounds_parallel_once_give_the_length():
    phi = np.linspace(-1.2, 1.2, 301)            # φ = 0 in the middle frame only
    fit = fit_envelope(L * np.cos(phi), np.ones(phi.size))
    assert abs(fit.length_m - L) < 5e-4, fit


def test_noisy_bounds_give_the_length_and_the_noise():
    errors, noises = [], []
    for seed in range(8):
        fit = fit_envelope(_bounds(np.random.default_rng(seed), 800, 0.05 * L), np.ones(800))
        errors.append(fit.length_m - L)
        noises.append(fit.noise_m)
    # A 0.98 quantile of these bounds is ~2 σ = 3 cm too long; the fit is within a few mm.
    assert np.mean(np.abs(errors)) < 0.004, errors
    assert abs(np.median(noises) / (0.05 * L) - 1) < 0.3, noises


def test_outlier_frames_move_the_length_little():
    rng = np.random.default_rng(4)
    b = _bounds(rng, 800, 0.03 * L)
    clean = fit_envelope(b, np.ones(b.size))
    dirty = b.copy()
    hit = rng.choice(b.size, 16, replace=False)       # 2 % confident frames 30–150 % too long
    dirty[hit] = L * rng.uniform(1.3, 2.5, hit.size)
    fit = fit_envelope(dirty, np.ones(b.size))
    assert abs(fit.length_m - clean.length_m) < 0.003, (clean, fit)
    assert fit.outliers > 0.01


def test_zero_confidence_frames_are_ignored_exactly():
    rng = np.random.default_rng(2)
    b = _bounds(rng, 400, 0.02 * L)
    w = rng.uniform(0.3, 1.0, b.size)
    fit = fit_envelope(b, w)
    b2, w2 = np.append(b, [5.0, np.nan, 0.0]), np.append(w, [0.0, 1.0, 0.0])
    again = fit_envelope(b2, w2)
    assert again.length_m == fit.length_m and again.noise_m == fit.noise_m


def test_too_few_frames_give_nan():
    assert np.isnan(fit_envelope(np.array([0.3, 0.2]), np.ones(2)).length_m)


def test_arm_lengths_uncertainty_is_of_the_size_of_the_error(spec):
    z = []
    for seed in range(4):
        track, truth = synthetic_body_track(np.random.default_rng(seed), spec, n_frames=300, sigma_px=5.0)
        for k, side in enumerate(("right", "left")):
            est = estimate_arm_lengths(truth.camera, truth.shoulder_in_camera_m[side], track.point(f"{side}_elbow"),
                                       track.point(f"{side}_wrist"), np.ones((300, 3)), 30.0, 5.0)
            assert abs(est.upper_arm_m - truth.template.upper_arm_m[k]) < 0.012, (seed, side, est)
            z.append((est.upper_arm_m - truth.template.upper_arm_m[k]) / est.upper_arm_std_m)
            assert 5e-4 < est.upper_arm_std_m < 0.02 and 5e-4 < est.forearm_std_m < 0.04, est
    assert np.sqrt(np.mean(np.square(z))) < 3.0, z
