"""Covariance propagation (SPEC §10): first-order, checked by finite-difference steps
and by empirical coverage of the 95% ellipsoid."""

from __future__ import annotations

import numpy as np
import pytest

from armpose import ArmPose
from armpose.batch import solve_batch
from armpose.camera import Camera
from armpose.inputs import SolveOptions
from armpose.synthetic import Scene, add_noise, yaw_rotation
from armpose.uncertainty import point_jacobians, propagate

CHI2_95 = {2: 5.991, 3: 7.815}


def scene():
    cam = Camera(fx=1400, fy=1400, cx=960, cy=540, width=1920, height=1080)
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
    ce, cw = propagate(spec, inp, opts)
    assert ce.shape == cw.shape == (3, 4, 3, 3)
    sol = solve_batch(spec, inp, opts)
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
