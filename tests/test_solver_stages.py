"""Each compiled stage of the solver on its own, against the independent oracle
(tests/oracle/reference.py: the paper's quadratic, Pinocchio's frames, math.fmod) and its
derivatives against central finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpose.model.kinematics import ArmModel
from armpose.solver import angles, frames, joints, kernel, ranking
from armpose.solver.arrays import slot_jacobians
from armpose.solver.flags import CandidateFlag
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.ray_sphere import intersect, root_gradients
from armpose.synthetic import yaw_rotation
from helpers import assert_close
from oracle import reference as oracle

TOL = 1e-7
finite = st.floats(-3.0, 3.0, allow_nan=False)


def random_ray_and_sphere(rng):
    """A sphere in front of the camera and a ray aimed near it (it meets it or misses)."""
    centre = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(1.5, 3.5)])
    radius = rng.uniform(0.1, 0.5)
    target = centre + rng.uniform(-1.3, 1.3, 3) * radius
    return target / target[2], centre, radius


@pytest.mark.parametrize("seed", range(4))
def test_intersect_matches_the_quadratic(seed):
    """Roots, special cases, miss distance and incidence as the paper's quadratic gives them."""
    rng = np.random.default_rng(seed)
    seen = set()
    for _ in range(500):
        d, c, r = random_ray_and_sphere(rng)
        near, far, near_ok, far_ok, double, missed, miss_m, inc = intersect(*d, *c, r, 1e-7)
        roots, inc_ref = oracle.roots(d, c, r, 1e-7)
        assert missed == roots[0][2] and double == roots[0][1]
        assert_close([near, miss_m, inc], [roots[0][0], roots[0][3], inc_ref], TOL, "near root")
        assert near_ok == (roots[0][0] > 0)
        if len(roots) == 2:
            assert far_ok == (roots[1][0] > 0)
            assert_close(far, roots[1][0], TOL, "far root")
        else:
            assert not far_ok
        seen.add("missed" if missed else "two roots")
    assert seen == {"missed", "two roots"}


def test_intersect_tangent_ray_is_one_double_root():
    c, r = np.array([0.0, 0.0, 2.0]), 0.3
    d = np.array([r / math.sqrt(4 - r * r), 0.0, 1.0])  # passes at distance r from the centre
    near, far, near_ok, far_ok, double, missed, miss_m, inc = intersect(*d, *c, r, 1e-7)
    assert double and not missed and near_ok and not far_ok and near == far and inc == 0.0 and miss_m == 0.0


def _lam(d, c, r, root):
    return intersect(*d, *c, r, 1e-7)[root]


@pytest.mark.parametrize("seed", range(3))
def test_root_gradients_match_finite_differences(seed):
    rng = np.random.default_rng(10 + seed)
    checked = 0
    for _ in range(300):
        d, c, r = random_ray_and_sphere(rng)
        out = intersect(*d, *c, r, 1e-7)
        if out[5] or out[7] < 0.05:  # misses and near-tangent rays: see the next test
            continue
        for root in (0, 1):
            grad = np.array(root_gradients(*d, *c, r, 1e-7, root))
            h = 1e-6
            fd = [(_lam(d + h * e, c, r, root) - _lam(d - h * e, c, r, root)) / (2 * h) for e in np.eye(3)]
            fd += [(_lam(d, c + h * e, r, root) - _lam(d, c - h * e, r, root)) / (2 * h) for e in np.eye(3)]
            assert_close(grad, fd, 1e-5 * max(1.0, np.abs(fd).max()), f"root {root} gradient")
        checked += 1
    assert checked > 50


def test_root_gradient_of_a_miss_is_that_of_the_closest_point():
    """A missing ray returns λ_mid = d·C / d·d: its gradient is (C − 2 λ d)/d·d and d/d·d."""
    d, c, r = np.array([0.3, 0.0, 1.0]), np.array([0.0, 0.0, 2.0]), 0.2
    assert intersect(*d, *c, r, 1e-7)[5]
    lam = d @ c / (d @ d)
    assert_close(root_gradients(*d, *c, r, 1e-7, 1), np.concatenate([(c - 2 * lam * d) / (d @ d), d / (d @ d)]),
                 1e-15, "miss gradient")


@settings(max_examples=200, deadline=None)
@given(finite, st.floats(-4.0, 4.0))
def test_angle_stages_match_the_oracle(x, lower):
    assert math.isclose(angles.wrap(x, lower), oracle.wrap(x, lower), abs_tol=1e-12)
    wrapped = oracle.wrap(x, lower)
    upper = lower + 2.0
    assert math.isclose(angles.limit_distance(wrapped, lower, upper), oracle.limit_distance(wrapped, lower, upper),
                        abs_tol=1e-12)
    assert math.isclose(angles.angle_difference(x, lower), math.remainder(x - lower, 2 * math.pi), abs_tol=1e-12) \
        or math.isclose(abs(angles.angle_difference(x, lower)), math.pi, abs_tol=1e-12)
    # the ufuncs are the same stages over arrays
    assert angles.wrap_angles(np.array([x]), lower)[0] == angles.wrap(x, lower)
    assert angles.limit_distances(np.array([wrapped]), lower, upper)[0] == angles.limit_distance(wrapped, lower, upper)


def _directions(spec, rng):
    """Unit upper-arm and forearm directions in the base frame from a random posture."""
    q = rng.uniform(spec.lower_rad, spec.upper_rad)
    arm = ArmModel(spec).arm()
    elbow, wrist = arm.elbow_wrist_in_torso(q)
    R_base_torso = spec.R_torso_base.T
    u, f = R_base_torso @ elbow, R_base_torso @ (wrist - elbow)
    return u / np.linalg.norm(u), f / np.linalg.norm(f)


def test_joint_stages_match_pinocchio(spec):
    """θ1..θ4 of both picks from the closed form equal the oracle's reading in Pinocchio's
    frame of joint 3 (every branch checked there by FK)."""
    rng = np.random.default_rng(3)
    kin = ArmModel(spec)
    arm = kin.arm()
    joint3 = arm.model.getJointId(spec.joints[2].name)
    model = kernel.model_array(spec)
    mid1 = 0.5 * (model[1, 0] + model[2, 0]) + model[0, 0]
    mid3 = 0.5 * (model[1, 2] + model[2, 2]) + model[0, 2]
    for _ in range(100):
        u, f = _directions(spec, rng)
        theta1, theta2, c1, s1, s2, singular = joints.shoulder_joints(*u, mid1)
        theta3, theta4, sin4 = joints.elbow_joints(*f, c1, s1, s2, u[2], mid3)
        pairs = joints.shoulder_pairs(theta1, theta2, model) + joints.elbow_pairs(theta3, theta4, model)
        values, straight, singular_ref, sin_polar, sin_flexion = oracle.joint_values_pinocchio(
            arm, joint3, u, f, SolveOptions())
        got = np.array([[pairs[4 * j], pairs[4 * j + 1]] for j in range(4)])
        diff = np.vectorize(angles.angle_difference)(got, values)
        assert_close(diff, np.zeros((4, 2)), 1e-9, "joint values")
        assert singular == singular_ref
        assert_close([s2, sin4], [sin_polar, sin_flexion], 1e-9, "sines")
        for j in range(4):  # limit distances of both picks
            for p in range(2):
                assert math.isclose(pairs[4 * j + 2 + p], oracle.limit_distance(got[j, p], arm.lower[j], arm.upper[j]),
                                    abs_tol=1e-12)


def test_singular_shoulder_takes_theta1_at_mid_range():
    theta1, theta2, c1, s1, s2, singular = joints.shoulder_joints(0.0, 0.0, 1.0, 0.7)
    assert singular and theta1 == 0.7 and (c1, s1) == (math.cos(0.7), math.sin(0.7)) and theta2 == 0.0


def test_branch_choice_matches_the_oracle(spec):
    """Branch index, limit, comfort and within of the branch stage equal the oracle's loop."""
    rng = np.random.default_rng(4)
    model = kernel.model_array(spec)
    arm = ArmModel(spec).arm()
    for _ in range(300):
        theta = rng.uniform(-math.pi, math.pi, 4)
        pairs = joints.shoulder_pairs(theta[0], theta[1], model) + joints.elbow_pairs(theta[2], theta[3], model)
        margins = tuple(rng.uniform(0.0, 0.2, 4))
        w_limit, w_comfort = rng.uniform(0.5, 20.0), rng.uniform(0.1, 2.0)
        best, picked, limit, comfort, within = ranking.choose_branch(pairs, margins, model, w_limit, w_comfort)
        values = np.array([[pairs[4 * j], pairs[4 * j + 1]] for j in range(4)])
        ref = None
        for b, pick in enumerate(oracle.BRANCH_PICKS):
            q = values[np.arange(4), pick]
            dist = np.array([oracle.limit_distance(q[j], arm.lower[j], arm.upper[j]) for j in range(4)])
            inside = all(dist[j] <= margins[j] for j in range(4))
            key = w_limit * dist.sum() + w_comfort * oracle.comfort(q, spec, arm.lower, arm.upper) + 1e6 * (not inside)
            if ref is None or key < ref[0] - 1e-12:
                ref = (key, b, q, dist, inside)
        assert best == ref[1]
        assert_close(picked[:4], ref[2], 1e-12, "joint values")
        assert_close([limit, comfort], [ref[3].sum(), oracle.comfort(ref[2], spec, arm.lower, arm.upper)], 1e-12, "parts")
        assert within == ref[4]


def test_posture_cost_is_zero_at_the_comfort_posture(spec):
    model = kernel.model_array(spec)
    assert ranking.posture_cost(*spec.comfort_q_rad, model) == 0.0
    far = spec.comfort_q_rad + np.pi
    assert math.isclose(ranking.posture_cost(*far, model), oracle.comfort(far, spec, spec.lower_rad, spec.upper_rad),
                        rel_tol=1e-12)


def test_geometry_cost_and_margins():
    assert ranking.geometry_cost(0.0, 0.0, 1.0, 1.0, 0.01) == 0.0
    assert math.isclose(ranking.geometry_cost(0.01, 0.02, 0.5, 0.0, 0.01), 3.0 + 0.05 * 1.5)
    assert ranking.angular_margins(0.01, 0.02, 1.0, 1.0) == (0.01, 0.01, 0.03, 0.03)
    assert ranking.angular_margins(0.01, 0.02, 0.0, 0.0) == (0.01 / 0.05, 0.01, 0.03 / 0.05, 0.03)


@pytest.mark.parametrize("bit", range(10))
def test_each_flag_sets_its_own_bit(bit):
    args = [False] * 10
    args[6] = True  # within: OUTSIDE_LIMITS is set when *not* within
    args[bit] = not args[bit]
    names = ("ELBOW_DOUBLE_ROOT", "WRIST_DOUBLE_ROOT", "ELBOW_RAY_MISSED", "WRIST_RAY_MISSED", "STRAIGHT_ARM",
             "SHOULDER_SINGULAR", "OUTSIDE_LIMITS", "GROSS_MISS", "LOW_INCIDENCE", "WRIST_MISS_KEPT")
    assert kernel.candidate_flags(*args) == int(CandidateFlag[names[bit]])


@pytest.mark.parametrize("side", ["right", "left"])
def test_frames_match_the_oracle(spec, side):
    rot = yaw_rotation(0.4)
    inp = BatchInput.build(kernel_camera(), [[900, 700]], [[880, 860]], [0.0, 0.0, 2.5], 0.3, 0.27, rot, side=side)
    R_torso_camera, R_base_camera = frames.arm_rotations(inp.R_camera_body, side, spec.R_torso_base)
    ref = oracle.arm_rotations(inp, 0, spec)
    assert_close(R_torso_camera[0], ref[0], 1e-15, "R_torso_camera")
    assert_close(R_base_camera[0], ref[1], 1e-15, "R_base_camera")
    assert_close(frames.R_camera_base(rot, side, spec.R_torso_base), ref[1].T, 1e-15, "R_camera_base")
    assert_close(frames.R_torso_camera(rot, side), ref[0], 1e-15, "R_torso_camera of one")


def kernel_camera():
    from armpose.camera import Camera

    return Camera(1400, 1400, 960, 540)


def test_slot_jacobians_match_finite_differences_of_the_roots():
    """The compiled chain rule against central differences of the intersect stage alone."""
    rng = np.random.default_rng(8)
    n = 40
    shoulder = np.column_stack([rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(2.0, 3.0, n)])
    ray_e = np.column_stack([shoulder[:, :2] / shoulder[:, 2:] + rng.normal(0, 0.05, (n, 2)), np.ones(n)])
    ray_w = np.column_stack([ray_e[:, :2] + rng.normal(0, 0.05, (n, 2)), np.ones(n)])
    dray = np.zeros((n, 3, 2))
    dray[:, 0, 0] = dray[:, 1, 1] = 1.0  # derivatives w.r.t. the ray's x, y directly
    l1, l2 = np.full(n, 0.3), np.full(n, 0.27)
    jac_e, jac_w, double = np.zeros((n, 4, 3, 4)), np.zeros((n, 4, 3, 4)), np.zeros((n, 4), bool)
    slot_jacobians(ray_e, dray, ray_w, dray, shoulder, l1, l2, 1e-7, jac_e, jac_w, double)

    def points(re, rw, i, k):
        e_root, w_root = divmod(k, 2)
        lam_e = intersect(*re, *shoulder[i], 0.3, 1e-7)[e_root]
        lam_w = intersect(*rw, *(lam_e * re), 0.27, 1e-7)[w_root]
        return np.concatenate([lam_e * re, lam_w * rw])

    checked = 0
    for i in range(n):
        e_out = intersect(*ray_e[i], *shoulder[i], 0.3, 1e-7)
        for k in range(4):
            lam_e = e_out[k // 2]
            w_out = intersect(*ray_w[i], *(lam_e * ray_e[i]), 0.27, 1e-7)
            if e_out[5] or w_out[5] or min(e_out[7], w_out[7]) < 0.05:
                continue
            h = 1e-7
            cols = []
            for p in range(4):
                step = np.zeros(3)
                step[p % 2] = h
                ep, em = (ray_e[i] + step, ray_e[i] - step) if p < 2 else (ray_e[i], ray_e[i])
                wp, wm = (ray_w[i] + step, ray_w[i] - step) if p >= 2 else (ray_w[i], ray_w[i])
                cols.append((points(ep, wp, i, k) - points(em, wm, i, k)) / (2 * h))
            fd = np.array(cols).T  # (6, 4)
            got = np.vstack([jac_e[i, k], jac_w[i, k]])
            assert_close(got, fd, 1e-5 * max(1.0, np.abs(fd).max()), f"frame {i} slot {k}")
            checked += 1
    assert checked > 20


def test_kernel_caches_depend_on_every_file_they_compile_in():
    """numba keys its cache on the defining file only; the stages live in other files, so
    every cached kernel also carries a digest of all of them (armpose.jit)."""
    from armpose import jit
    from armpose.sequence import kernels as sequence_kernels
    from armpose.solver import arrays

    names = {p.name for p in jit.KERNEL_SOURCES}
    assert {"ray_sphere.py", "joints.py", "angles.py", "ranking.py", "numeric.py", "flags.py", "kernels.py"} <= names
    for fn in (kernel.solve_frames, arrays.slot_jacobians, arrays.posture_joints, sequence_kernels.motion_costs):
        assert fn._cache._cache_file._source_stamp[1] == jit.SOURCE_DIGEST
    for ufunc in (angles.wrap_angles, angles.angle_differences, angles.limit_distances):
        assert ufunc._dispatcher.cache._cache_file._source_stamp[1] == jit.SOURCE_DIGEST
