"""The two-plane torso geometry (armpose.scene.planes): recovery of a known rotation from
noiseless projections, including a near-vertical shoulder line and the special cases.

The plane constraints are exact; the foreshortening (apparent width over height =
ρ cos α / cos β) is first order in the body's size over its distance, so a body 3 m away
is recovered to about a degree, not to rounding."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.scene import planes
from armpose.solver.frames import unit

W, H = 0.36, 0.50          # shoulder width, torso height [m]
TOL_DEG = 2.5              # the first-order foreshortening model at 3 m


def _rot(yaw_deg: float, lean_deg: float, tilt_deg: float) -> np.ndarray:
    """R_camera_body of a body turned by yaw about its up axis, leaning towards the camera
    by ``lean`` and sideways by ``tilt`` (camera: x right, y down, z forward; the body
    faces the camera at 0, its up = −y_camera)."""
    def axis(a, deg):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        i, j = [(1, 2), (0, 2), (0, 1)][a]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m
    facing = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])   # x right, y up, z towards the camera
    return axis(2, tilt_deg) @ axis(0, lean_deg) @ facing @ axis(1, yaw_deg)


def _project(R: np.ndarray, centre=np.array([0.2, -0.1, 3.0])):
    """Rays (z = 1) of the right/left shoulders and of the shoulder and hip midpoints."""
    x, y = R[:, 0], R[:, 1]
    s, h = centre + H * y / 2, centre - H * y / 2
    ray = lambda p: p / p[2]  # noqa: E731
    return ray(s + W * x / 2), ray(s - W * x / 2), ray(s), ray(h), (s, h)


def _fit(R: np.ndarray, up: np.ndarray | None):
    r, l, s, h, (s3, h3) = _project(R)
    b = planes.bases(r[None], l[None], ((r + l) / 2)[None], h[None])
    width = np.linalg.norm(unit(r) - unit(l))
    torso = np.linalg.norm(np.cross(unit(s), unit(h)))
    costs = planes.Costs(np.log([width / torso]), np.array([np.nan]), float(np.log(W / H)), np.nan, up)
    return b, costs


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))))


@pytest.mark.parametrize("yaw, lean, tilt", [
    (0.0, 0.0, 0.0),        # facing, upright: the two branches meet
    (35.0, 0.0, 0.0),       # turned
    (-50.0, 15.0, 0.0),     # turned and leaning towards the camera
    (40.0, -20.0, 25.0),    # leaning away, bent sideways
    (30.0, 10.0, 70.0),     # shoulder line nearly vertical in the image
    (-25.0, 0.0, -80.0),
    (80.0, 5.0, 10.0),      # nearly edge-on
])
def test_recovery_with_gravity_along_the_body(yaw, lean, tilt):
    # With gravity equal to the body's up (no prior conflict) the branch of the true sign
    # recovers the rotation (to the foreshortening model's first order).
    R = _rot(yaw, lean, tilt)
    b, costs = _fit(R, up=R[:, 1])
    sign = 1.0 if R[:, 0] @ unit(np.array([0.2, -0.1, 3.0])) >= 0 else -1.0
    alpha, beta, cost = planes.solve_branch(b, costs, sign)
    got = planes.axes(b, alpha, beta)[0]
    assert _angle_deg(got, R) < TOL_DEG, _angle_deg(got, R)
    assert cost[0] < 0.05


def test_the_other_branch_is_the_mirror_turn():
    # The other sign explains the same image (zero foreshortening residual) with the
    # other shoulder nearer: the ambiguity the sign chain resolves.
    R = _rot(40.0, 0.0, 0.0)
    b, costs = _fit(R, up=None)
    a_pos, _, _ = planes.solve_branch(b, costs, 1.0)
    a_neg, _, _ = planes.solve_branch(b, costs, -1.0)
    assert a_pos[0] > 0.3 and a_neg[0] < -0.3
    assert abs(abs(a_pos[0]) - abs(a_neg[0])) < 0.05


def test_without_gravity_no_lean_is_preferred():
    # Upright, turned, no gravity given: the prior (no lean towards the camera) is right.
    R = _rot(-30.0, 0.0, 20.0)
    b, costs = _fit(R, up=None)
    alpha, beta, _ = planes.solve_branch(b, costs, -1.0 if R[:, 0] @ unit(np.array([0.2, -0.1, 3.0])) < 0 else 1.0)
    assert _angle_deg(planes.axes(b, alpha, beta)[0], R) < TOL_DEG


@pytest.mark.parametrize("yaw, lean, tilt", [(20.0, 10.0, 60.0), (-70.0, -15.0, 30.0), (0.0, 25.0, 0.0)])
def test_the_axes_respect_both_image_planes(yaw, lean, tilt):
    # Whatever the costs choose, x lies in the shoulders' plane and y in the torso's.
    R = _rot(yaw, lean, tilt)
    r, l, s, h, _ = _project(R)
    b, costs = _fit(R, up=np.array([0.0, -1.0, 0.0]))
    for sign in (1.0, -1.0):
        got = planes.axes(b, *planes.solve_branch(b, costs, sign)[:2])[0]
        assert abs(got[:, 0] @ unit(np.cross(r, l))) < 1e-9
        # y ⊥ x exactly; in the torso plane up to the midpoint (the 3D shoulder midpoint
        # does not project exactly onto the image midpoint) and the refinement
        assert abs(got[:, 1] @ unit(np.cross((r + l) / 2, h))) < 1e-3
        np.testing.assert_allclose(got.T @ got, np.eye(3), atol=1e-9)
        assert np.linalg.det(got) > 0


def test_curve_parametrisations_agree():
    # β(α) and α(β) are the same curve: going one way and back returns the start.
    R = _rot(30.0, 10.0, 40.0)
    b, _ = _fit(R, up=None)
    alpha = np.radians(np.linspace(-80, 80, 17))[None]
    beta = planes.beta_of_alpha(b, alpha)
    ok = np.abs(beta) < np.radians(80)
    np.testing.assert_allclose(planes.alpha_of_beta(b, beta)[ok], alpha[ok], atol=1e-9)
