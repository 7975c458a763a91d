"""The iterative LM baseline (armpose.evaluation.iterative): convergence and Jacobians."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from armpose.solver.batch import solve_batch
from armpose.evaluation import iterative as baseline
from armpose.evaluation.metrics import nearest_slot, take_slot
from armpose.model.spec import load_model
from armpose.synthetic import random_postures, random_scene



@pytest.fixture(scope="module")
def spec():
    return load_model()


def _observed(scene, spec, q):
    elbow, wrist = scene.points_in_camera(spec, q)
    return np.stack([scene.camera.project(elbow), scene.camera.project(wrist)])


def test_points_match_the_synthetic_scene(spec):
    rng = np.random.default_rng(3)
    for side in ("right", "left"):
        scene = random_scene(rng, side=side)
        fit = baseline.IterativeBaseline.from_scene(spec, scene)
        for q in random_postures(rng, spec, 5):
            want_e, want_w = scene.points_in_camera(spec, q)
            got_e, got_w = fit.points_in_camera(q)
            assert np.allclose(got_e, want_e, atol=1e-12), (got_e, want_e)
            assert np.allclose(got_w, want_w, atol=1e-12), (got_w, want_w)


def test_residual_jacobian_matches_finite_differences(spec):
    rng = np.random.default_rng(4)
    scene = random_scene(rng)
    fit = baseline.IterativeBaseline.from_scene(spec, scene)
    q = random_postures(rng, spec, 1, margin_rad=0.2)[0]
    obs = _observed(scene, spec, q) + 3.0
    _, jac = fit.residuals(q, obs, q_prev=q + 0.1)
    eps = 1e-6
    numeric = np.stack([(fit.residuals(q + eps * e, obs, q + 0.1)[0] - fit.residuals(q - eps * e, obs, q + 0.1)[0])
                        / (2 * eps) for e in np.eye(4)], axis=1)
    assert np.allclose(jac, numeric, rtol=1e-5, atol=1e-4), np.abs(jac - numeric).max()


def _well_conditioned(spec, scene, q, min_incidence=0.3):
    """Postures whose elbow and wrist rays meet their spheres well away from tangency, so
    the other root (an exact second solution) is not next to the true one."""
    elbow, wrist = scene.points_in_camera(spec, q)
    sol = solve_batch(spec, scene.batch_input(scene.camera.project(elbow), scene.camera.project(wrist)))
    slot = nearest_slot(sol, elbow, wrist)
    inc = np.minimum(take_slot(sol.elbow_incidence, slot), take_slot(sol.wrist_incidence, slot))
    return q[inc > min_incidence]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_converges_to_the_true_posture_from_a_nearby_start(spec, seed):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    settings = replace(baseline.LMSettings(), prior_weight=0.0, random_starts=0, max_iterations=50)
    fit = baseline.IterativeBaseline.from_scene(spec, scene, settings)
    postures = _well_conditioned(spec, scene, random_postures(rng, spec, 12, margin_rad=0.3))[:4]
    assert len(postures) >= 2
    for q_true in postures:
        start = q_true + rng.uniform(-0.1, 0.1, 4)
        q, cost, _ = fit.levenberg_marquardt(start, _observed(scene, spec, q_true))
        assert cost < 1e-10, cost
        assert np.abs(q - q_true).max() < 1e-5, (q, q_true)


def test_fit_frame_respects_joint_limits_and_fits_the_pixels(spec):
    rng = np.random.default_rng(5)
    scene = random_scene(rng)
    fit = baseline.IterativeBaseline.from_scene(spec, scene, seed=1)
    q_true = random_postures(rng, spec, 1, margin_rad=0.2)[0]
    obs = _observed(scene, spec, q_true)
    result = fit.fit_frame(obs[0], obs[1])
    assert np.all(result.q_rad >= fit.lower) and np.all(result.q_rad <= fit.upper)
    assert result.reprojection_rms_px < 0.05, result.reprojection_rms_px


def test_fit_sequence_shapes(spec):
    rng = np.random.default_rng(6)
    scene = random_scene(rng)
    q = random_postures(rng, spec, 3, margin_rad=0.2)
    elbow, wrist = scene.points_in_camera(spec, q)
    fit = baseline.IterativeBaseline.from_scene(spec, scene, replace(baseline.LMSettings(), random_starts=1))
    out = fit.fit_sequence(scene.camera.project(elbow), scene.camera.project(wrist))
    assert out.q_rad.shape == (3, 4) and out.elbow_in_camera_m.shape == (3, 3)
    assert out.reprojection_rms_px.shape == (3,)
