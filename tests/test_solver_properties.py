"""Property tests over random postures, shoulders and cameras (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armpose import ArmPose, Camera, SolveOptions
from armpose.solver.flags import CandidateFlag as F
from armpose.solver.inputs import BatchInput
from armpose.model.dh import elbow_wrist_in_base
from armpose.solver.posture import joint_angles
from oracle.reference import solve_frame
from armpose.synthetic import Scene, random_postures, yaw_rotation
from helpers import assert_close

SOLVER = ArmPose()
SPEC = SOLVER.spec
NOISELESS = SolveOptions(pixel_sigma_px=0.0)


@st.composite
def scenes(draw):
    f = draw(st.floats(300, 3000))
    camera = Camera(fx_px=f, fy_px=f * draw(st.floats(0.9, 1.1)), cx_px=draw(st.floats(200, 1000)),
                    cy_px=draw(st.floats(200, 800)), skew_px=draw(st.sampled_from([0.0, 0.0, 1.5])))
    shoulder = np.array([draw(st.floats(-0.8, 0.8)), draw(st.floats(-0.8, 0.8)), draw(st.floats(1.2, 6.0))])
    return Scene(camera=camera, shoulder_in_camera_m=shoulder,
                 R_camera_body=yaw_rotation(draw(st.floats(-1.0, 1.0))),
                 upper_arm_m=draw(st.floats(0.2, 0.4)), forearm_m=draw(st.floats(0.2, 0.35)),
                 side=draw(st.sampled_from(["right", "left"])))


def _recovery_errors(scene, q):
    elbow, wrist = scene.points_in_camera(SPEC, q)
    inp = scene.batch_input(scene.camera.project(elbow), scene.camera.project(wrist))
    sol = SOLVER.solve_arrays(inp, NOISELESS)
    err = np.maximum(np.linalg.norm(sol.elbow_in_camera_m - elbow[:, None], axis=-1),
                     np.linalg.norm(sol.wrist_in_camera_m - wrist[:, None], axis=-1))
    err = np.where(sol.valid, err, np.inf)
    return inp, sol, err, elbow, wrist


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(), seed=st.integers(0, 2**31 - 1))
def test_true_posture_is_among_candidates(scene, seed):
    q = random_postures(np.random.default_rng(seed), SPEC, 64)
    _, sol, err, _, _ = _recovery_errors(scene, q)
    best = err.min(axis=1)
    slot = err.argmin(axis=1)
    double = (sol.flags[np.arange(len(q)), slot] & (F.ELBOW_DOUBLE_ROOT | F.WRIST_DOUBLE_ROOT)) != 0
    # Away from tangency the recovery is exact; at a double root within double_root_tol_m.
    assert np.all(best[~double] < 1e-9), f"worst {best[~double].max():.3e} m"
    assert np.all(best[double] < 1e-6)
    # And the true posture is judged plausible (it is within the limits by construction).
    assert np.all(sol.plausible[np.arange(len(q)), slot])


@settings(max_examples=60, deadline=None)
@given(scene=scenes(), seed=st.integers(0, 2**31 - 1))
def test_fk_of_ik_is_the_point(scene, seed):
    """FK(IK(x)) = x for every candidate, whichever branch the ranking picked."""
    q = random_postures(np.random.default_rng(seed), SPEC, 32)
    inp, sol, _, _, _ = _recovery_errors(scene, q)
    valid = sol.valid
    rebuilt_e, rebuilt_w = elbow_wrist_in_base(SPEC, sol.joint_angles_rad, inp.upper_arm_m[:, None],
                                               inp.forearm_m[:, None])
    arm = scene.R_torso_camera()
    mirror = np.array([1.0, 1.0, -1.0]) if scene.side == "left" else np.ones(3)
    torso_e = rebuilt_e @ SPEC.R_torso_base.T * mirror
    torso_w = rebuilt_w @ SPEC.R_torso_base.T * mirror
    assert_close(torso_e[valid], sol.elbow_in_torso_m[valid], 1e-9, "FK(IK) elbow")
    assert_close(torso_w[valid], sol.wrist_in_torso_m[valid], 1e-9, "FK(IK) wrist")
    assert arm.shape == (3, 3)


@settings(max_examples=25, deadline=None)
@given(scene=scenes(), seed=st.integers(0, 2**31 - 1), sigma=st.sampled_from([0.0, 1.0, 4.0]))
def test_vectorised_equals_per_frame_pinocchio(scene, seed, sigma):
    rng = np.random.default_rng(seed)
    q = random_postures(rng, SPEC, 12)
    elbow, wrist = scene.points_in_camera(SPEC, q)
    pe = scene.camera.project(elbow) + rng.normal(scale=sigma, size=(12, 2))
    pw = scene.camera.project(wrist) + rng.normal(scale=sigma, size=(12, 2))
    inp = scene.batch_input(pe, pw)
    options = SolveOptions(pixel_sigma_px=sigma)
    sol = SOLVER.solve_arrays(inp, options)
    for i in range(12):
        fast, slow = sol.frame(i), solve_frame(SOLVER.kinematics, inp, i, options)
        assert fast.status == slow.status
        assert [c.slot for c in fast.candidates] == [c.slot for c in slow.candidates]
        for a, b in zip(fast.candidates, slow.candidates):
            for name in ("elbow_in_camera_m", "wrist_in_camera_m", "elbow_in_torso_m", "wrist_in_torso_m",
                         "joint_angles_rad", "limit_distance_rad"):
                assert_close(getattr(a, name), getattr(b, name), 1e-9, f"frame {i} slot {a.slot} {name}")
            # Costs are dimensionless; a miss divided by a 1e-7 m tolerance (σ = 0) amplifies
            # round-off, so they agree relatively.
            scale = max(1.0, abs(b.cost["total"]))
            assert_close([a.cost[k] for k in a.cost], [b.cost[k] for k in b.cost], 1e-9 * scale, "cost")
            assert (a.flags, a.plausible, a.ik_branch) == (b.flags, b.plausible, b.ik_branch)


def test_batch_shapes_and_order():
    scene = Scene(Camera(1400, 1400, 960, 540), np.array([-0.2, -0.3, 2.5]), yaw_rotation(0.0), 0.3, 0.27)
    q = random_postures(np.random.default_rng(5), SPEC, 100)
    _, sol, _, _, _ = _recovery_errors(scene, q)
    assert sol.elbow_in_camera_m.shape == (100, 4, 3) and sol.joint_angles_rad.shape == (100, 4, 4)
    for i in range(100):
        costs = [sol.total_cost[i, k] for k in sol.order[i, : sol.count[i]]]
        assert costs == sorted(costs)
        assert set(sol.order[i, : sol.count[i]]) == set(np.flatnonzero(sol.valid[i]))


def test_joint_angles_round_trip_in_torso_frame():
    q = random_postures(np.random.default_rng(9), SPEC, 500, margin_rad=0.01)
    elbow_b, wrist_b = elbow_wrist_in_base(SPEC, q)
    r = SPEC.R_torso_base
    result = joint_angles(SPEC, elbow_b @ r.T, wrist_b @ r.T)
    assert np.all(result.within_limits)
    e2, w2 = elbow_wrist_in_base(SPEC, result.q)
    assert_close(e2, elbow_b, 1e-12, "elbow")
    assert_close(w2, wrist_b, 1e-12, "wrist")


def test_batch_input_is_validated_per_frame():
    cam = Camera(1400, 1400, 960, 540)
    inp = BatchInput.build(cam, [[900, 700], [np.nan, 1]], [[880, 860], [1, 1]], [0, 0, 2.5], 0.3, 0.27)
    errors = inp.validate()
    assert [(e.frame, e.field) for e in errors] == [(1, "elbow_px")]


def test_chunked_threaded_batch_equals_one_chunk():
    """Batches larger than a chunk run on threads; the answer is the same, errors keep their index."""
    import armpose.solver.threads as threads_module
    from armpose.solver.batch import solve_batch
    from armpose.solver.threads import CHUNK_FRAMES

    scene = Scene(Camera(1400, 1400, 960, 540), np.array([-0.2, -0.3, 2.5]), yaw_rotation(0.2), 0.3, 0.27)
    n = 2 * CHUNK_FRAMES + 17
    q = random_postures(np.random.default_rng(11), SPEC, n)
    elbow, wrist = scene.points_in_camera(SPEC, q)
    pe = scene.camera.project(elbow)
    pe[CHUNK_FRAMES + 5] = np.nan
    inp = scene.batch_input(pe, scene.camera.project(wrist))
    options = SolveOptions(pixel_sigma_px=1.0, covariance=True)
    saved, threads_module.CHUNK_FRAMES = threads_module.CHUNK_FRAMES, n
    try:
        whole = solve_batch(SPEC, inp, options)
    finally:
        threads_module.CHUNK_FRAMES = saved
    for threads in (1, 2):
        chunked = solve_batch(SPEC, inp, options, threads=threads)
        for name in ("valid", "joint_angles_rad", "elbow_in_camera_m", "total_cost", "order", "flags", "status",
                     "elbow_covariance_m2", "wrist_covariance_m2"):
            assert np.array_equal(getattr(chunked, name), getattr(whole, name)), name
        assert [(e.frame, e.field) for e in chunked.errors] == [(CHUNK_FRAMES + 5, "elbow_px")]
