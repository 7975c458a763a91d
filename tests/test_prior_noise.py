"""The re-ranking's noise model: the elbow–wrist covariance against Monte Carlo, the
coverage of its ellipsoids on a seeded synthetic case, the joint-angle margins near the
straight-elbow singularity, and the benchmark's split of "closest implausible"."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.camera import Camera
from armpose.model.spec import load_model
from armpose.prior.angle_noise import angle_sigmas
from armpose.prior.rerank import PriorRankingOptions, _branches, plausibility
from armpose.prior.scene_noise import SceneUncertainty
from armpose.realmotion.evaluate import CHI2_3_95, Scored, summary
from armpose.solver import SolveOptions, solve_batch
from armpose.solver.inputs import BatchInput

CAM = Camera(1400.0, 1400.0, 960.0, 540.0)
SHOULDER = np.array([0.15, -0.1, 3.0])
L1, L2 = 0.30, 0.26
U = SceneUncertainty()


@pytest.fixture(scope="module")
def spec():
    return load_model()


def _noisy(rng, n: int, elbow: np.ndarray, wrist: np.ndarray, sigma_px: float) -> BatchInput:
    """``n`` observations of one posture with every input error the model knows, drawn
    with its standard deviations: keypoint offsets (3D), pixel noise, lengths, shoulder."""
    e_px = CAM.project(elbow + U.elbow_offset_m * rng.standard_normal((n, 3))) + sigma_px * rng.standard_normal((n, 2))
    w_px = CAM.project(wrist + U.wrist_offset_m * rng.standard_normal((n, 3))) + sigma_px * rng.standard_normal((n, 2))
    shoulder = SHOULDER + U.shoulder_m * rng.standard_normal((n, 3))
    return BatchInput.build(CAM, e_px, w_px, shoulder, L1 + U.upper_arm_m * rng.standard_normal(n),
                            L2 + U.forearm_m * rng.standard_normal(n), np.eye(3), side="right")


def _closest(sol, elbow, wrist):
    err = (np.linalg.norm(sol.elbow_in_camera_m - elbow, axis=-1) + np.linalg.norm(sol.wrist_in_camera_m - wrist, axis=-1))
    err = np.where(sol.valid, err, np.inf)
    rows = np.flatnonzero(np.isfinite(err).any(axis=1))
    return rows, np.argmin(err[rows], axis=1)


# A posture seen obliquely (both rays well inside their spheres: incidence 0.65, 0.78).
ELBOW = SHOULDER + L1 * np.array([0.3, -0.6, -0.75]) / np.linalg.norm([0.3, -0.6, -0.75])
WRIST = ELBOW + L2 * np.array([0.5, 0.2, -0.85]) / np.linalg.norm([0.5, 0.2, -0.85])


def test_joint_covariance_matches_monte_carlo(spec):
    """The first-order (6, 6) covariance of (elbow, wrist) at the true inputs against the
    sample covariance of the candidate closest to the truth over 4000 noisy solves."""
    sigma = 5.0
    options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
    exact = BatchInput.build(CAM, CAM.project(ELBOW)[None], CAM.project(WRIST)[None], SHOULDER, L1, L2, np.eye(3))
    sol0 = solve_batch(spec, exact, options)
    row, slot = _closest(sol0, ELBOW, WRIST)
    assert row.size == 1 and sol0.elbow_incidence[0, slot[0]] > 0.3 and sol0.wrist_incidence[0, slot[0]] > 0.3
    model = plausibility(spec, sol0, exact, options)
    cov_model = np.zeros((6, 6))
    cov_model[:3, :3], cov_model[3:, 3:] = model["elbow_cov_m2"][0, slot[0]], model["wrist_cov_m2"][0, slot[0]]
    inp = _noisy(np.random.default_rng(3), 4000, ELBOW, WRIST, sigma)
    sol = solve_batch(spec, inp, SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True))
    rows, slots = _closest(sol, ELBOW, WRIST)
    err = np.concatenate([sol.elbow_in_camera_m[rows, slots] - ELBOW, sol.wrist_in_camera_m[rows, slots] - WRIST], axis=1)
    cov_mc = np.cov(err.T)
    for block in (slice(0, 3), slice(3, 6)):  # the marginals the ellipsoids use
        a, b = cov_model[block, block], cov_mc[block, block]
        assert np.linalg.norm(a - b) / np.linalg.norm(b) < 0.15, (a, b)


def test_ellipsoids_cover_the_truth_at_their_nominal_rate(spec):
    """Seeded synthetic frames with known input errors (the model's own): the 95 %
    ellipsoids of the candidate closest to the truth hold it in 92-98 % of frames, and
    the candidate is judged implausible in under 1 % of them."""
    rng = np.random.default_rng(11)
    sigma = 5.0
    options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
    inp = _noisy(rng, 3000, ELBOW, WRIST, sigma)
    sol = solve_batch(spec, inp, options)
    p = plausibility(spec, sol, inp, options)
    rows, slots = _closest(sol, ELBOW, WRIST)
    for name, truth in (("elbow", ELBOW), ("wrist", WRIST)):
        err = getattr(sol, f"{name}_in_camera_m")[rows, slots] - truth
        cov = p[f"{name}_cov_m2"][rows, slots]
        d2 = np.einsum("mi,mij,mj->m", err, np.linalg.inv(cov), err)
        assert 0.92 <= np.mean(d2 <= CHI2_3_95) <= 0.98, (name, np.mean(d2 <= CHI2_3_95))
    tol = PriorRankingOptions().miss_tolerance_sigmas
    plausible = p["within"] & (p["elbow_miss_sigmas"] <= tol) & (p["wrist_miss_sigmas"] <= tol)
    assert np.mean(~plausible[rows, slots]) < 0.01


def test_near_straight_elbow_within_noise_stays_plausible(spec):
    """An elbow 5° past straight (flexion wrapped to ~355°, no branch within the limits)
    is beyond them with exact points, within its margins with 15 mm of point noise (not with 0.2 mm): θ3's
    standard deviation grows without bound as the elbow straightens (the singularity)."""
    elbow = np.array([0.0, -0.3, 0.0])
    found = 0
    for azimuth in np.radians(np.arange(0.0, 360.0, 15.0)):
        side = np.array([np.cos(azimuth), 0.0, np.sin(azimuth)])
        wrist = elbow + 0.25 * (np.cos(np.radians(5.0)) * np.array([0.0, -1.0, 0.0]) + np.sin(np.radians(5.0)) * side)
        exact = _branches(spec, elbow, wrist, np.zeros(4))
        if exact["excess_rad"] <= np.radians(1.0):
            continue  # some branch is inside the limits already
        found += 1
        sig = angle_sigmas(spec, elbow, wrist, 0.015**2 * np.eye(6))
        straighter = angle_sigmas(spec, elbow, elbow + 0.25 * np.array([0.0, -1.0, 0.01]), 0.015**2 * np.eye(6))
        assert straighter[2] > sig[2] > sig[0]
        noisy = _branches(spec, elbow, wrist, 3.0 * sig)
        assert noisy["within"] and not exact["within"]
        tight = _branches(spec, elbow, wrist, 3.0 * angle_sigmas(spec, elbow, wrist, 0.0002**2 * np.eye(6)))
        assert not tight["within"]
    assert found >= 3, found


def test_summary_splits_closest_implausible_by_frame_class():
    """Frames where the observation itself is wrong (outliers, swaps) and frames whose
    truth is outside the limits are reported apart from the clean ones."""
    n = 10
    f = np.zeros(n, bool)
    implausible = f.copy()
    implausible[[0, 5, 6]] = True
    event = f.copy()
    event[[5, 6, 7]] = True
    out = f.copy()
    out[[8]] = True
    z = np.zeros(n)
    s = summary([Scored(z, z, f, implausible, z, z, z, z, event, out)])
    assert s["closest_implausible"] == pytest.approx(0.3)
    assert s["closest_implausible_clean"] == pytest.approx(1 / 6)
    assert s["closest_implausible_event"] == pytest.approx(2 / 3)
    assert s["closest_implausible_truth_out"] == pytest.approx(0.0)
    assert s["clean_share"] + s["event_share"] + s["truth_out_share"] == pytest.approx(1.0)
