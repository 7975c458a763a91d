"""The trunk as an obstacle, the prior adapted to a sequence, the shipped prior and the
named rankings (armpose.prior.collision, adapt, density.default_prior, rankings)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armpose.errors import InvalidInputError
from armpose.model.spec import load_model
from armpose.prior import BodyObstacles, PosturePrior, adapt_prior, default_prior, directions, rerank
from armpose.prior.adapt import AdaptOptions, confident_choices
from armpose.prior.collision import collision_cost, penetration_m
from armpose.prior.rankings import RANKINGS, apply_ranking, check_ranking
from armpose.realmotion import load_trial
from armpose.realmotion.cameras import camera_setups
from armpose.realmotion.evaluate import ArmTruth, oracle
from armpose.realmotion.observation import ObservationModel, observe
from armpose.realmotion.priors import fit_prior, posture_samples
from armpose.solver import SolveOptions, solve_batch

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def spec():
    return load_model()


def test_penetration_inside_outside_and_nan():
    body = BodyObstacles()
    mid_chest = [-body.midline_m, -0.3, body.depth_offset_m]   # on the trunk's axis
    beside = [0.05, -0.3, 0.0]                                  # an arm hanging at the side
    in_front = [-body.midline_m, -0.3, -0.3]                    # a hand 30 cm in front of the chest
    head = [-body.midline_m, body.head_height_m, 0.0]
    above_trunk = [-body.midline_m, 0.05, 0.0]                  # at the neck, below the head ball
    d = penetration_m(np.array([mid_chest, beside, in_front, head, above_trunk]), body)
    np.testing.assert_allclose(d[0], min(body.half_width_m, body.half_depth_m))
    assert d[1] < 0 and d[2] < 0 and d[4] < 0
    np.testing.assert_allclose(d[3], body.head_radius_m)
    assert np.isnan(penetration_m(np.array([np.nan, 0, 0]), body))
    # the cost: a fixed amount beyond the margin, none within it or outside, none for NaN
    surface = [-body.midline_m + body.half_width_m - 0.5 * body.margin_m, -0.3, body.depth_offset_m]
    cost = collision_cost(np.array([beside, beside, beside, [np.nan] * 3]),
                          np.array([mid_chest, surface, in_front, mid_chest]), body)
    np.testing.assert_array_equal(cost, [body.cost_nats, 0.0, 0.0, 0.0])


def _sphere(rng, n):
    x = rng.normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def test_with_postures_stays_normalised_and_favours_the_new_postures():
    samples = posture_samples([load_trial("pyomeca_box_lift")])
    prior = PosturePrior.fit(samples, max_points=150)
    u_new, f_new = samples["pyomeca"][0][:40] * [1, 1, -1], samples["pyomeca"][1][:40] * [1, 1, -1]  # unseen: mirrored
    mixed = prior.with_postures(u_new, f_new, 0.5)
    rng = np.random.default_rng(3)
    u, f = _sphere(rng, 200_000), _sphere(rng, 200_000)
    integral = np.mean(np.exp(mixed.log_density(u, f))) * (4 * np.pi) ** 2
    assert abs(integral - 1) < 0.04, integral
    assert np.all(mixed.log_density(u_new, f_new) > prior.log_density(u_new, f_new))
    assert mixed.sources[-1] == "sequence" and len(mixed.upper) == len(prior.upper) + 40
    assert prior.with_postures(u_new[:0], f_new[:0], 0.5) is prior
    with pytest.raises(InvalidInputError, match="weight"):
        prior.with_postures(u_new, f_new, 1.0)


def _real_case(spec, viewpoint="side", n=400, sigma=5.0, seed=0):
    trial = load_trial("pyomeca_box_lift")
    obs = observe(trial, camera_setups(viewpoint, 1, seed=seed)[0], seed, ObservationModel(pixel_sigma_px=sigma))
    options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
    inp = obs.batch_input("right").slice(0, n)
    arm = obs.arms["right"]
    truth = ArmTruth(arm.available[:n], arm.elbow_in_camera_m[:n], arm.wrist_in_camera_m[:n])
    return inp, options, solve_batch(spec, inp, options), truth


def test_confident_frames_are_mostly_right_and_adaptation_needs_enough_of_them(spec):
    """On a real clip the frames whose elbow branch is clear by 2 nats choose the ORACLE's
    elbow branch far more often than the rest; with fewer than min_frames, no adaptation."""
    prior = fit_prior(exclude_source="pyomeca")
    inp, options, base, truth = _real_case(spec)
    ranked = rerank(spec, base, inp, options, prior)
    best, _, _ = oracle(ranked, truth)
    frames, slots = confident_choices(ranked, 2.0)
    assert frames.size > 50
    rest = np.setdiff1d(np.flatnonzero(best >= 0), frames)
    conf_ok = np.mean(slots[best[frames] >= 0] // 2 == best[frames][best[frames] >= 0] // 2)
    rest_ok = np.mean(ranked.order[rest, 0] // 2 == best[rest] // 2)
    assert conf_ok > 0.9 and conf_ok > rest_ok, (conf_ok, rest_ok)
    assert adapt_prior(prior, ranked, "right", AdaptOptions(min_frames=10**6)) is prior
    adapted = adapt_prior(prior, ranked, "right")
    u, f = directions(ranked.elbow_in_torso_m[frames, slots], ranked.wrist_in_torso_m[frames, slots], "right")
    gain = adapted.log_density(u, f) - prior.log_density(u, f)   # the clip's own postures become typical
    assert np.mean(gain) > 0.5 and np.mean(gain > 0) > 0.8, (np.mean(gain), np.mean(gain > 0))


@pytest.mark.parametrize("viewpoint", ["front", "side"])
def test_real_motion_rankings_beat_the_comfort_posture(spec, viewpoint):
    """400 frames of the box lift at σ 5 with a prior that never saw it: the chosen
    candidate's mean error (elbow and wrist) is lower with the prior, and with the prior
    adapted to the clip, than with the comfort posture. (Adapted beats the prior alone
    pooled over the benchmark, not on every clip: on this front view 67 vs 59 mm.)"""
    inp, options, base, truth = _real_case(spec, viewpoint)
    errors = {}
    for name in RANKINGS:
        sol, _ = apply_ranking(spec, base, inp, options, name, fit_prior(exclude_source="pyomeca"))
        best, e, w = oracle(sol, truth)
        rows = np.flatnonzero(best >= 0)
        pick = sol.order[rows, 0]
        errors[name] = float(np.mean(e[rows, pick] + w[rows, pick]) / 2)
    assert max(errors["adapted"], errors["prior"]) < 0.9 * errors["comfort"], errors


def test_comfort_ranking_is_the_solver_answer_and_bad_names_are_refused(spec):
    inp, options, base, _ = _real_case(spec, n=30)
    same, weights = apply_ranking(spec, base, inp, options, "comfort")
    assert same is base and weights is None
    with pytest.raises(InvalidInputError, match="options.ranking.*comfort"):
        check_ranking("likely", "options.ranking")


def test_the_shipped_prior_is_what_the_tool_fits_from_the_committed_trials(tmp_path):
    out = tmp_path / "p.npz"
    subprocess.run([sys.executable, str(ROOT / "tools" / "fit_prior.py"), "--out", str(out)], check=True,
                   capture_output=True)
    shipped, refit = default_prior(), PosturePrior.load(out)
    assert shipped.sources == refit.sources == ("kst", "kst_racing", "pyomeca")
    rng = np.random.default_rng(4)
    u, f = _sphere(rng, 100), _sphere(rng, 100)
    np.testing.assert_allclose(shipped.log_density(u, f), refit.log_density(u, f), atol=1e-5)


def test_track_command_refuses_an_unknown_ranking(capsys):
    from armpose.cli import main

    example = ROOT / "examples" / "track"
    with pytest.raises(SystemExit) as exc:
        main(["track", str(example / "keypoints"), "--camera-file", str(example / "camera.yaml"), "--ranking", "x"])
    assert exc.value.code == 2
    assert "--ranking" in capsys.readouterr().err
