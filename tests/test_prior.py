"""The posture prior, the re-ranking, the input uncertainties and the point-space decoder."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from armpose.model.spec import load_model
from armpose.prior import PosturePrior, SceneUncertainty, rerank
from armpose.prior.density import directions, log_vmf_norm
from armpose.prior.scene_noise import joint_covariance
from armpose.realmotion import load_trial
from armpose.realmotion.cameras import camera_setups
from armpose.realmotion.evaluate import ArmTruth, oracle
from armpose.realmotion.observation import ObservationModel, observe
from armpose.realmotion.priors import fit_motion, fit_prior, posture_samples
from armpose.sequence.points import PointDecoder, PointMotionModel, decode_points
from armpose.solver import SolveOptions, solve_batch


@pytest.fixture(scope="module")
def spec():
    return load_model()


@pytest.fixture(scope="module")
def box_lift_prior():
    """Fitted to every committed source but the box lift (leave-one-source-out)."""
    return fit_prior(exclude_source="pyomeca")


def _sphere(rng, n):
    x = rng.normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def test_vmf_normaliser_integrates_to_one():
    rng = np.random.default_rng(0)
    x = _sphere(rng, 400_000)
    for kappa in (0.5, 4.0, 16.0):
        mean = np.mean(np.exp(log_vmf_norm(kappa) + kappa * x[:, 2])) * 4 * np.pi
        assert abs(mean - 1) < 0.02, (kappa, mean)


@pytest.mark.parametrize("relative", [True, False])
def test_prior_is_normalised(relative):
    samples = posture_samples([load_trial("pyomeca_box_lift"), load_trial("kst_wheelchair_racing")])
    prior = PosturePrior.fit(samples, max_points=200, relative=relative)  # few kernels: a fast integral
    rng = np.random.default_rng(1)
    u, f = _sphere(rng, 200_000), _sphere(rng, 200_000)  # Monte Carlo over S² × S²
    integral = np.mean(np.exp(prior.log_density(u, f))) * (4 * np.pi) ** 2
    assert abs(integral - 1) < 0.04, integral


def test_prior_save_load_round_trip(tmp_path, box_lift_prior):
    box_lift_prior.save(tmp_path / "p.npz")
    back = PosturePrior.load(tmp_path / "p.npz")
    rng = np.random.default_rng(2)
    u, f = _sphere(rng, 50), _sphere(rng, 50)
    np.testing.assert_allclose(back.log_density(u, f), box_lift_prior.log_density(u, f), atol=1e-5)
    assert back.sources == box_lift_prior.sources and "pyomeca" not in back.sources


def test_prior_prefers_held_out_real_postures_to_their_mirror_candidates(spec, box_lift_prior):
    """On a source it was not fitted to, the true posture (the ORACLE candidate of a nearly
    noise-free observation) costs less than the other candidates, which explain the same
    keypoints with mirrored depths."""
    trial = load_trial("pyomeca_box_lift")
    quiet = ObservationModel(pixel_sigma_px=0.5, outlier_rate=0.0, dropout_rate=0.0, swap_rate=0.0,
                             offset_sd_m={k: 0.0 for k in ("shoulder", "elbow", "wrist", "hip")},
                             length_error_sd_m=0.0, shoulder_bias_sd_m=0.0, shoulder_drift_sd_m=0.0)
    wins, totals = 0, 0
    for k, setup in enumerate(camera_setups("oblique", 2, seed=3)):
        obs = observe(trial, setup, k, quiet)
        arm = obs.arms["right"]
        sol = solve_batch(spec, obs.batch_input("right"), SolveOptions(pixel_sigma_px=0.5))
        best, _, _ = oracle(sol, ArmTruth(arm.available, arm.elbow_in_camera_m, arm.wrist_in_camera_m))
        u, f = directions(sol.elbow_in_torso_m, sol.wrist_in_torso_m, "right")
        cost = np.where(sol.valid, box_lift_prior.cost(np.nan_to_num(u), np.nan_to_num(f)), np.nan)
        rows = np.flatnonzero(best >= 0)
        truth = cost[rows, best[rows]]
        others = np.where(np.arange(4)[None] != best[rows, None], cost[rows], np.nan)
        has = np.isfinite(others).any(axis=1)
        wins += int(np.sum(truth[has] < np.nanmin(others[has], axis=1)))
        totals += int(has.sum())
        assert np.mean(truth[has]) < np.nanmean(others[has])
    assert wins / totals > 0.6, wins / totals


def test_samples_mirror_the_left_arm():
    trial = load_trial("kst_tennis_serve")
    samples = posture_samples([trial])["kst"]
    n_right = int(trial.available("right").sum())
    u_left = samples[0][n_right:]
    # the left upper arm hangs down and to its own side: lateral x > 0 after the mirror, as the right's
    assert np.median(samples[0][:n_right, 0]) > -0.2 and np.median(u_left[:, 0]) > -0.2
    np.testing.assert_allclose(np.linalg.norm(u_left, axis=1), 1.0, atol=1e-6)


def test_joint_covariance_scene_term_matches_finite_differences():
    """The scene part of the (elbow, wrist) covariance: moving l1, l2 or the shoulder moves
    each ray's root along its ray, the wrist's also through the elbow (δλ shared), so the
    two points are correlated; finite differences of the two ray–sphere roots agree."""
    P1 = np.array([0.1, -0.2, 2.5])
    d = P1 + np.array([0.2, 0.1, 0.0])  # passes 0.22 m from the shoulder: two roots
    d /= np.linalg.norm(d)
    l1, l2 = 0.3, 0.25

    def near(ray, centre, length):
        b = ray @ centre
        return b - np.sqrt(b * b - centre @ centre + length**2)

    E0 = near(d, P1, l1) * d
    W_guess = E0 + l2 * np.array([0.0, 0.6, -0.8])
    d_w = W_guess / np.linalg.norm(W_guess)

    def points(x):  # x = (δl1, δl2, δP1 (3)) -> (E, W) (6,)
        E = near(d, P1 + x[2:], l1 + x[0]) * d
        return np.concatenate([E, near(d_w, E, l2 + x[1]) * d_w])

    h = 1e-6
    jac = np.stack([(points(h * e) - points(-h * e)) / (2 * h) for e in np.eye(5)], axis=1)  # (6, 5)
    u = SceneUncertainty(elbow_offset_m=0.0, wrist_offset_m=0.0, upper_arm_m=0.007, forearm_m=0.006, shoulder_m=0.011)
    cov_fd = jac @ np.diag([u.upper_arm_m**2, u.forearm_m**2] + [u.shoulder_m**2] * 3) @ jac.T
    E, W = points(np.zeros(5))[:3], points(np.zeros(5))[3:]
    zero = np.zeros((3, 4))
    cov = joint_covariance(zero, zero, E, W, P1, np.array(l1), np.array(l2), 1.0, 1400.0, u)
    np.testing.assert_allclose(cov, cov_fd, rtol=1e-4, atol=1e-12)
    assert abs(cov[0:3, 3:6]).max() > 1e-5  # the elbow and the wrist move together


def test_rerank_explains_its_costs(spec, box_lift_prior):
    trial = load_trial("pyomeca_box_lift")
    obs = observe(trial, camera_setups("front", 1, seed=0)[0], 0, ObservationModel(pixel_sigma_px=5.0))
    options = SolveOptions(pixel_sigma_px=5.0, keep_wrist_misses=True, covariance=True)
    inp = obs.batch_input("right")
    base = solve_batch(spec, inp, options)
    sol = rerank(spec, base, inp, options, box_lift_prior)
    v = sol.valid
    np.testing.assert_array_equal(v, base.valid)
    np.testing.assert_allclose(sol.total_cost[v], sol.cost[v][:, :3] @ np.array([10.0, 1.0, 1.0]))
    first = sol.order[:, 0]
    rows = np.flatnonzero(sol.count > 0)
    assert np.all(sol.total_cost[rows, first[rows]] <= np.where(v[rows], sol.total_cost[rows], np.inf).min(axis=1))
    assert (sol.cost[v] >= -1e-9).all()
    # covariances now have a radial part: full rank for the elbow
    ranks = np.linalg.matrix_rank(sol.elbow_covariance_m2[v][:50], tol=1e-10)
    assert (ranks == 3).all()


def test_point_decoder_on_a_short_real_clip(spec, box_lift_prior):
    """200 frames of the box lift, σ 2 px: the point-space Viterbi picks the ORACLE slot far
    above chance; with an overwhelming unary weight it is the single-frame ranking; the
    stream decides as the whole sequence (exactly with a lag as long as the clip, mostly
    with 15 frames), and every frame with candidates gets a decision."""
    trial = load_trial("pyomeca_box_lift")
    obs = observe(trial, camera_setups("oblique", 1, seed=0)[0], 4, ObservationModel(pixel_sigma_px=2.0))
    options = SolveOptions(pixel_sigma_px=2.0, keep_wrist_misses=True, covariance=True)
    inp = obs.batch_input("right").slice(0, 200)
    sol = rerank(spec, solve_batch(spec, inp, options), inp, options, box_lift_prior)
    arm = obs.arms["right"]
    truth = ArmTruth(arm.available[:200], arm.elbow_in_camera_m[:200], arm.wrist_in_camera_m[:200])
    best, _, _ = oracle(sol, truth)
    model = fit_motion(exclude_source="pyomeca")
    whole = decode_points(sol, obs.timestamps_s[:200], model)
    rows = best >= 0
    assert np.mean(whole[rows] == best[rows]) > 0.5
    heavy = decode_points(sol, obs.timestamps_s[:200], replace(model, weight_unary=1e6))
    single = np.where(sol.count > 0, sol.order[:, 0], -1)
    np.testing.assert_array_equal(heavy, single)
    long = PointDecoder(model, lag=200)
    got = long.push(sol, obs.timestamps_s[:200]) | long.finish()
    np.testing.assert_array_equal([got[i] for i in range(200)], whole)
    dec = PointDecoder(model, lag=15)
    stream = {}
    for a in range(0, 200, 10):
        stream.update(dec.push(_take(sol, a, a + 10), obs.timestamps_s[a:a + 10]))
    stream.update(dec.finish())
    assert sorted(stream) == list(range(200))
    online = np.array([stream[i] for i in range(200)])
    assert np.mean(online == whole) > 0.9
    assert np.all((online >= 0) == (sol.count > 0))


def _take(sol, a, b):
    from armpose.realmotion.evaluate import take_frames
    return take_frames(sol, a, b)


def test_point_model_fit_is_positive_and_bad_input_raises():
    assert fit_motion(exclude_source="kst").accel_psd_m2_s3 > 0
    with pytest.raises(ValueError, match="no trajectory"):
        from armpose.sequence.points import fit_accel_psd
        fit_accel_psd([np.full((5, 3), np.nan)], [np.arange(5.0)])
    with pytest.raises(ValueError, match="covariances"):
        PointDecoder(PointMotionModel()).push(replace(_empty(), elbow_covariance_m2=None), np.zeros(0))


def _empty():
    from armpose.solver.solution import BatchSolution
    return BatchSolution.allocate(0)
