"""Covariance propagation (SPEC §10): first-order, checked by finite-difference steps
and by empirical coverage of the 95% ellipsoid."""

from __future__ import annotations

import numpy as np
import pytest

from armpose import ArmPose
from armpose.solver.batch import solve_batch
from armpose.camera import Camera
from armpose.solver.inputs import SolveOptions
from armpose.synthetic import Scene, add_noise, yaw_rotation
from armpose.solver.uncertainty import covariance, propagate
from armpose.solver.uncertainty import point_jacobians as analytic_point_jacobians
from oracle.finite_differences import point_jacobians

CHI2_95 = {2: 5.991, 3: 7.815}


def scene():
    cam = Camera(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540, width_px=1920, height_px=1080)
    return Scene(cam, np.array([-0.18, -0.3, 2.5]), yaw_rotation(0.2), 0.30, 0.27)


def posture_pixels(spec, sc, q):
    elbow, wrist = sc.points_in_camera(spec, np.atleast_2d(q))
    return elbow, wrist, sc.camera.project(elbow), sc.camera.project(wrist)


# Upper arm forwards and out, elbow flexed: both rays well away from tangency (incidence ≈ 0.55).
Q_CLEAR = np.radians([255.0, 70.0, 90.0, 80.0])


def test_shapes_symmetry_and_rank(spec):
    sc = scene()
    _, _, epx, wpx = posture_pixels(spec, sc, Q_CLEAR)
    inp = sc.batch_input(np.repeat(epx, 3, 0), np.repeat(wpx, 3, 0))
    opts = SolveOptions(pixel_sigma_px=1.0)
    sol = solve_batch(spec, inp, opts)
    ce, cw = propagate(spec, inp, opts, sol)
    assert ce.shape == cw.shape == (3, 4, 3, 3)
    k = int(sol.order[0, 0])
    np.testing.assert_allclose(ce[0, k], ce[0, k].T, atol=1e-18)
    ev_e, ev_w = np.linalg.eigvalsh(ce[0, k]), np.linalg.eigvalsh(cw[0, k])
    assert ev_e[0] < 1e-9 * ev_e[-1], f"elbow covariance has rank 2 (stays on its sphere): {ev_e}"
    assert ev_w[0] > 1e-6 * ev_w[-1], f"wrist covariance has rank 3: {ev_w}"
    assert np.all(ce[~sol.valid] == 0)


def test_finite_difference_step_independent(spec):
    sc = scene()
    _, _, epx, wpx = posture_pixels(spec, sc, Q_CLEAR)
    inp = sc.batch_input(epx, wpx)
    a = point_jacobians(spec, inp, step_px=1e-2)
    b = point_jacobians(spec, inp, step_px=1e-4)
    for ja, jb in zip(a, b):
        np.testing.assert_allclose(ja, jb, rtol=1e-3, atol=1e-9)


def test_depth_variance_grows_towards_tangency(spec):
    sc = scene()
    opts = SolveOptions(pixel_sigma_px=1.0)
    depth_sd, incidence = [], []
    for polar_deg in (50.0, 70.0, 80.0, 85.0):
        q = np.radians([225.0, polar_deg, 90.0, 80.0])  # elbow incidence falls as polar grows
        _, _, epx, wpx = posture_pixels(spec, sc, q)
        inp = sc.batch_input(epx, wpx)
        sol = solve_batch(spec, inp, opts)
        ce, _ = propagate(spec, inp, opts, sol)
        depth_sd.append(np.sqrt(ce[0, 0, 2, 2]))
        incidence.append(sol.elbow_incidence[0, 0])
    order = np.argsort(incidence)
    assert np.all(np.diff(np.array(depth_sd)[order]) < 0), (incidence, depth_sd)


@pytest.mark.parametrize("seed", [0, 1])
def test_coverage_of_95_percent_ellipsoid(spec, seed):
    sc = scene()
    elbow, wrist, epx, wpx = posture_pixels(spec, sc, Q_CLEAR)
    sigma = 0.2
    opts = SolveOptions(pixel_sigma_px=sigma)
    sol = solve_batch(spec, sc.batch_input(epx, wpx), opts)
    err = np.linalg.norm(sol.elbow_in_camera_m[0] - elbow[0], axis=-1)
    k = int(np.argmin(np.where(sol.valid[0], err, np.inf)))
    assert min(sol.elbow_incidence[0, k], sol.wrist_incidence[0, k]) > 0.3, "posture chosen away from tangency"
    ce, cw = propagate(spec, sc.batch_input(epx, wpx), opts, sol)
    rng = np.random.default_rng(seed)
    m = 3000
    noisy = solve_batch(spec, sc.batch_input(add_noise(rng, np.repeat(epx, m, 0), sigma),
                                             add_noise(rng, np.repeat(wpx, m, 0), sigma)), opts)
    for name, pts, cov, truth, dof in (("elbow", noisy.elbow_in_camera_m, ce, elbow[0], 2),
                                       ("wrist", noisy.wrist_in_camera_m, cw, wrist[0], 3)):
        d = pts[:, k] - truth
        inv = np.linalg.pinv(cov[0, k], rcond=1e-9)
        d2 = np.einsum("ni,ij,nj->n", d, inv, d)
        inside = float(np.mean(d2 < CHI2_95[dof]))
        assert 0.93 <= inside <= 0.97, f"{name}: {inside:.3f} of noisy solutions inside the 95% ellipsoid"


def test_api_fills_covariances_on_request(spec):
    sc = scene()
    _, _, epx, wpx = posture_pixels(spec, sc, Q_CLEAR)
    arm = ArmPose(spec)
    inp = sc.batch_input(epx, wpx)
    assert arm.solve_arrays(inp, SolveOptions()).elbow_covariance_m2 is None
    sol = arm.solve_arrays(inp, SolveOptions(covariance=True, pixel_sigma_px=2.0))
    assert sol.elbow_covariance_m2.shape == (1, 4, 3, 3) and sol.wrist_covariance_m2.shape == (1, 4, 3, 3)
    cand = sol.frame(0).best
    assert cand.elbow_covariance_m2.shape == (3, 3) and np.trace(cand.wrist_covariance_m2) > 0


# --- Analytic Jacobian (the default) against the finite-difference reference ---------------

def random_frames(spec, seed, n=200, sigma=2.0):
    from armpose.synthetic import gesture_sequence, random_scene
    rng = np.random.default_rng(seed)
    sc = random_scene(rng)
    _, q = gesture_sequence(rng, spec, n, 30.0)
    elbow, wrist = sc.points_in_camera(spec, q)
    return sc, sc.batch_input(add_noise(rng, sc.camera.project(elbow), sigma),
                              add_noise(rng, sc.camera.project(wrist), sigma))


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_analytic_jacobian_matches_finite_differences(spec, seed):
    _, inp = random_frames(spec, seed)
    opts = SolveOptions(pixel_sigma_px=2.0)
    sol = solve_batch(spec, inp, opts)
    ref = point_jacobians(spec, inp, opts, sol, step_px=1e-4)   # truncation error ∝ step²
    got = analytic_point_jacobians(spec, inp, opts, sol)
    clear = sol.valid & (np.minimum(sol.elbow_incidence, sol.wrist_incidence) > 0.05)
    assert clear.sum() > 100
    for r, g in zip(ref, got):
        assert np.all(np.isfinite(g))
        rel = np.linalg.norm(g - r, axis=(-2, -1)) / np.maximum(np.linalg.norm(r, axis=(-2, -1)), 1e-300)
        assert rel[clear].max() < 1e-6, rel[clear].max()
        assert np.all(g[~sol.valid] == 0)
    # and the covariances of solve_batch(covariance=True) are the analytic ones
    full = solve_batch(spec, inp, SolveOptions(pixel_sigma_px=2.0, covariance=True))
    ce, cw = (covariance(j, opts.pixel_sigma_px) for j in ref)
    for a, b in ((full.elbow_covariance_m2, ce), (full.wrist_covariance_m2, cw)):
        rel = np.linalg.norm(a - b, axis=(-2, -1)) / np.maximum(np.linalg.norm(b, axis=(-2, -1)), 1e-300)
        assert rel[clear].max() < 2e-6


def test_analytic_jacobian_with_distortion(spec):
    """A distorted camera: the ray's derivative is numerical (cv2.undistortPoints), the rest analytic."""
    from dataclasses import replace as dc_replace

    sc, _ = random_frames(spec, 21, n=1)
    cam = Camera(fx_px=1400, fy_px=1380, cx_px=960, cy_px=540, width_px=1920, height_px=1080, skew_px=2.0,
                 distortion=(-0.2, 0.05, 0.001, -0.001, 0.0))
    sc = dc_replace(sc, camera=cam)
    rng = np.random.default_rng(3)
    from armpose.synthetic import gesture_sequence
    _, q = gesture_sequence(rng, spec, 100, 30.0)
    elbow, wrist = sc.points_in_camera(spec, q)
    inp = sc.batch_input(cam.project(elbow), cam.project(wrist))
    opts = SolveOptions(pixel_sigma_px=1.0)
    sol = solve_batch(spec, inp, opts)
    ref = point_jacobians(spec, inp, opts, sol, step_px=1e-3)
    got = analytic_point_jacobians(spec, inp, opts, sol)
    clear = sol.valid & (np.minimum(sol.elbow_incidence, sol.wrist_incidence) > 0.05)
    assert clear.sum() > 50
    for r, g in zip(ref, got):
        rel = np.linalg.norm(g - r, axis=(-2, -1)) / np.maximum(np.linalg.norm(r, axis=(-2, -1)), 1e-300)
        assert rel[clear].max() < 1e-4, rel[clear].max()


def test_double_root_gives_a_finite_flagged_covariance(spec):
    """An elbow ray exactly tangent to the upper-arm sphere: the derivative is infinite; the
    analytic method returns the reference's finite secant there (never NaN), flagged."""
    from armpose.solver.flags import CandidateFlag
    sc = scene()
    s = sc.shoulder_in_camera_m
    r = sc.upper_arm_m
    dist = np.linalg.norm(s)
    axis = s / dist
    side = np.cross(axis, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    elbow = axis * (dist**2 - r**2) / dist + side * r * np.sqrt(dist**2 - r**2) / dist   # tangent point
    wrist = elbow + sc.forearm_m * np.array([0.3, 0.9, -0.3]) / np.linalg.norm([0.3, 0.9, -0.3])
    inp = sc.batch_input(sc.camera.project(elbow[None]), sc.camera.project(wrist[None]))
    opts = SolveOptions(pixel_sigma_px=1.0)
    sol = solve_batch(spec, inp, opts)
    slots = np.flatnonzero(sol.valid[0] & (sol.flags[0] & CandidateFlag.ELBOW_DOUBLE_ROOT).astype(bool))
    assert slots.size, "the constructed elbow ray is a double root"
    j_e, j_w = analytic_point_jacobians(spec, inp, opts, sol)
    assert np.all(np.isfinite(j_e)) and np.all(np.isfinite(j_w))
    ref_e, _ = point_jacobians(spec, inp, opts, sol)
    ok = np.isfinite(ref_e[0, slots]).all(axis=(-2, -1))
    np.testing.assert_array_equal(j_e[0, slots[ok]], ref_e[0, slots[ok]])   # the secant, as documented
    ce, cw = propagate(spec, inp, opts, sol)
    assert np.all(np.isfinite(ce)) and np.all(np.isfinite(cw))
    # far larger than away from tangency (depth is undetermined there)
    _, _, epx, wpx = posture_pixels(spec, sc, Q_CLEAR)
    clear_inp = sc.batch_input(epx, wpx)
    clear_e, _ = propagate(spec, clear_inp, opts, solve_batch(spec, clear_inp, opts))
    assert np.trace(ce[0, slots[0]]) > 100 * np.trace(clear_e[0, 0])
