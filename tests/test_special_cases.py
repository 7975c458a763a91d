"""Every special case of the solver (SPEC §4.3, §5, §6), each flagged, never silent."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armpose import ArmPose, Camera, SolveOptions
from armpose.solver.flags import CandidateFlag as F
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput, shoulder_from_depth
from armpose.synthetic import Scene, random_postures, yaw_rotation
from helpers import assert_close

SOLVER = ArmPose()
SPEC = SOLVER.spec
CAM = Camera(1400.0, 1400.0, 960.0, 540.0)
SHOULDER = np.array([-0.2, -0.3, 2.5])
L1, L2 = 0.30, 0.27
EXACT = SolveOptions(pixel_sigma_px=0.0)


def tangent_point(centre: np.ndarray, radius: float, w: np.ndarray) -> np.ndarray:
    """A point on the sphere whose ray from the camera is tangent to it (E ⟂ E − C)."""
    c_hat = centre / np.linalg.norm(centre)
    w = w - (w @ c_hat) * c_hat
    w /= np.linalg.norm(w)
    k = radius / np.linalg.norm(centre)
    return centre + radius * (-k * c_hat + math.sqrt(1 - k * k) * w)


def solve_points(elbow, wrist, shoulder=SHOULDER, options=EXACT, **kw):
    inp = BatchInput.build(CAM, CAM.project(np.atleast_2d(elbow)), CAM.project(np.atleast_2d(wrist)),
                           shoulder, L1, L2, **kw)
    return SOLVER.solve_arrays(inp, options)


def test_elbow_double_root_is_one_candidate_of_both_branches():
    elbow = tangent_point(SHOULDER, L1, np.array([0.0, 1.0, 0.0]))
    wrist = elbow + L2 * np.array([0.0, 0.6, -0.8])
    sol = solve_points(elbow, wrist)
    frame = sol.frame(0)
    assert all(c.elbow_root == "near" and c.flags & F.ELBOW_DOUBLE_ROOT for c in frame.candidates)
    assert not sol.valid[0, 2] and not sol.valid[0, 3], "the far elbow slots duplicate the near one"
    nearest = min(np.linalg.norm(c.elbow_in_camera_m - elbow) for c in frame.candidates)
    assert nearest < 1e-6


def test_wrist_double_root_is_flagged():
    elbow = SHOULDER + L1 * np.array([0.0, 0.8, -0.6])
    wrist = tangent_point(elbow, L2, np.array([1.0, 0.0, 0.0]))
    frame = solve_points(elbow, wrist).frame(0)
    hits = [c for c in frame.candidates if np.linalg.norm(c.wrist_in_camera_m - wrist) < 1e-6]
    assert hits and hits[0].flags & F.WRIST_DOUBLE_ROOT and hits[0].wrist_root == "near"


def test_elbow_ray_miss_uses_closest_point_and_reports_distance():
    elbow = tangent_point(SHOULDER, L1, np.array([1.0, 0.0, 0.0]))
    wrist = elbow + L2 * np.array([0.0, 1.0, 0.0])
    px = CAM.project(elbow[None])[0] + 3.0 * np.sign(CAM.project(elbow[None])[0] - CAM.project(SHOULDER[None])[0])
    inp = BatchInput.build(CAM, px[None], CAM.project(wrist[None]), SHOULDER, L1, L2)
    sol = SOLVER.solve_arrays(inp, SolveOptions(pixel_sigma_px=2.0))
    frame = sol.frame(0)
    assert frame.candidates, "a graze keeps its candidate"
    ray = CAM.pixels_to_rays(px)
    lam = ray @ SHOULDER / (ray @ ray)
    expected_miss = np.linalg.norm(SHOULDER - lam * ray) - L1
    for c in frame.candidates:
        assert c.flags & F.ELBOW_RAY_MISSED
        assert c.elbow_miss_m == pytest.approx(expected_miss, rel=1e-9) and expected_miss > 0
        assert_close(c.elbow_in_camera_m, lam * ray, 1e-12, "closest point of the ray (paper §2.5)")
        # The closest point of the ray is miss_m *outside* the sphere: the segment is longer
        # than l1 by exactly the miss distance (SPEC §4.3 says "shorter"; it is not).
        assert np.linalg.norm(c.elbow_in_camera_m - SHOULDER) == pytest.approx(L1 + expected_miss, rel=1e-12)
    # With σ = 0 the same graze is beyond the tolerance: implausible and flagged as gross.
    strict = SOLVER.solve_arrays(inp, SolveOptions(pixel_sigma_px=0.0)).frame(0)
    assert strict.candidates and all(not c.plausible and c.flags & F.GROSS_MISS for c in strict.candidates)


def test_wrist_branch_on_the_wrong_elbow_is_eliminated():
    """Noise-free, only the wrist on the wrong elbow can miss: that branch is dropped (§2.4 case 2)."""
    scene = Scene(CAM, SHOULDER, yaw_rotation(0.0), L1, L2)
    q = random_postures(np.random.default_rng(2), SPEC, 400)
    elbow, wrist = scene.points_in_camera(SPEC, q)
    sol = SOLVER.solve_arrays(scene.batch_input(CAM.project(elbow), CAM.project(wrist)), EXACT)
    eliminated = np.flatnonzero((sol.count == 2) & ~(sol.flags[:, 0] & (F.ELBOW_DOUBLE_ROOT | F.WRIST_DOUBLE_ROOT)).astype(bool))
    assert eliminated.size > 10
    for i in eliminated[:20]:
        kept_elbows = {int(k) // 2 for k in sol.order[i, :2]}
        assert len(kept_elbows) == 1
        wrong = 1 - kept_elbows.pop()
        wrong_elbow = sol.frame(i).candidates[0].elbow_in_camera_m  # placeholder for shape
        ray = CAM.pixels_to_rays(CAM.project(wrist[i][None]))[0]
        lam_e = np.sort(np.roots([ray @ ray, -2 * ray @ SHOULDER, SHOULDER @ SHOULDER - L1**2]).real)
        d_elbow = CAM.pixels_to_rays(CAM.project(elbow[i][None]))[0]
        roots = np.sort(np.roots([d_elbow @ d_elbow, -2 * d_elbow @ SHOULDER, SHOULDER @ SHOULDER - L1**2]).real)
        wrong_elbow = roots[wrong] * d_elbow
        lam = ray @ wrong_elbow / (ray @ ray)
        assert np.linalg.norm(wrong_elbow - lam * ray) > L2, "the eliminated wrist ray misses its sphere"
        assert lam_e.shape == (2,)


def test_kept_wrist_misses_are_flagged_implausible_and_ranked_last():
    """With ``keep_wrist_misses`` the slots the paper drops come back, flagged, implausible,
    after every other candidate, finite, with finite covariances; the other slots and the
    default (dropping) solve are unchanged; the Pinocchio reference agrees."""
    from oracle.reference import solve_frame

    scene = Scene(CAM, SHOULDER, yaw_rotation(0.0), L1, L2)
    q = random_postures(np.random.default_rng(2), SPEC, 400)
    elbow, wrist = scene.points_in_camera(SPEC, q)
    inp = scene.batch_input(CAM.project(elbow), CAM.project(wrist))
    dropped = SOLVER.solve_arrays(inp, EXACT)
    keep = SolveOptions(pixel_sigma_px=0.0, keep_wrist_misses=True, covariance=True)
    kept = SOLVER.solve_arrays(inp, keep)
    new = kept.valid & ~dropped.valid
    assert new.sum() > 10
    assert not (dropped.flags & F.WRIST_MISS_KEPT).any()
    np.testing.assert_array_equal(new, (kept.flags & F.WRIST_MISS_KEPT).astype(bool))
    flags = kept.flags[new]
    assert np.all(flags & F.GROSS_MISS) and np.all(flags & F.WRIST_RAY_MISSED) and not kept.plausible[new].any()
    assert np.all(kept.wrist_miss_m[new] > 0)
    for i in np.flatnonzero(new.any(axis=1)):
        n_old = int(dropped.count[i])
        np.testing.assert_array_equal(kept.order[i, :n_old], dropped.order[i, :n_old])  # the new ones rank last
        assert set(kept.order[i, n_old:kept.count[i]]) == set(np.flatnonzero(new[i]))
    for name in ("elbow_in_camera_m", "wrist_in_camera_m", "joint_angles_rad", "total_cost"):
        np.testing.assert_array_equal(getattr(kept, name)[dropped.valid], getattr(dropped, name)[dropped.valid])
        assert np.isfinite(getattr(kept, name)).all()
    assert np.isfinite(kept.elbow_covariance_m2).all() and np.isfinite(kept.wrist_covariance_m2).all()
    for i in np.flatnonzero(new.any(axis=1))[:10]:
        ref = solve_frame(SOLVER.kinematics, inp, i, keep)
        assert sorted(c.slot for c in ref.candidates) == sorted(int(k) for k in kept.order[i, :kept.count[i]])
        for c in ref.candidates:
            assert c.flags == kept.flags[i, c.slot], (i, c.slot)
            assert_close(c.wrist_in_camera_m, kept.wrist_in_camera_m[i, c.slot], 1e-9, "wrist")


def test_roots_behind_the_camera_are_rejected():
    shoulder = np.array([0.05, 0.0, 0.2])  # closer to the camera than the upper arm is long
    elbow = shoulder + L1 * np.array([0.0, 0.6, 0.8])
    wrist = elbow + L2 * np.array([0.0, 0.0, 1.0])
    sol = solve_points(elbow, wrist, shoulder=shoulder)
    assert sol.count[0] >= 1
    for c in sol.frame(0).candidates:
        assert c.elbow_in_camera_m[2] > 0 and c.wrist_in_camera_m[2] > 0 and c.elbow_root == "far"


def test_straight_arm_flags_and_chooses_humeral_rotation():
    scene = Scene(CAM, SHOULDER, yaw_rotation(0.0), L1, L2)
    q = np.array([[3.6, 1.3, 0.4, 0.0]])
    elbow, wrist = scene.points_in_camera(SPEC, q)
    inp = scene.batch_input(CAM.project(elbow), CAM.project(wrist))
    sol = SOLVER.solve_arrays(inp, EXACT)
    true = [c for c in sol.frame(0).candidates if np.linalg.norm(c.wrist_in_camera_m - wrist[0]) < 1e-9]
    assert true and true[0].flags & F.STRAIGHT_ARM
    assert np.all(np.isfinite(true[0].joint_angles_rad))
    assert true[0].joint_angles_rad[2] == pytest.approx(math.pi / 2, abs=1e-6), "middle of θ3's range"
    chosen = SOLVER.solve_arrays(inp, EXACT, default_q3=np.array([1.0])).frame(0)
    true = [c for c in chosen.candidates if np.linalg.norm(c.wrist_in_camera_m - wrist[0]) < 1e-9]
    assert true[0].joint_angles_rad[2] == pytest.approx(1.0, abs=1e-6), "previous frame's θ3"


@pytest.mark.parametrize("mode", ["depth", "scale_free"])
def test_shoulder_modes(mode):
    px = CAM.project(SHOULDER[None])
    depth = SHOULDER[2] if mode == "depth" else 1.0
    resolved = shoulder_from_depth(CAM, px, depth)[0]
    assert_close(resolved, SHOULDER / SHOULDER[2] * depth, 1e-12, "P1 = Z0 d1 / d1_z")
    scene = Scene(CAM, SHOULDER, yaw_rotation(0.0), L1, L2)
    q = random_postures(np.random.default_rng(4), SPEC, 50)
    elbow, wrist = scene.points_in_camera(SPEC, q)
    scale = depth / SHOULDER[2]
    inp = BatchInput.build(CAM, CAM.project(elbow), CAM.project(wrist), resolved, L1 * scale, L2 * scale)
    sol = SOLVER.solve_arrays(inp, EXACT)
    reference = SOLVER.solve_arrays(scene.batch_input(CAM.project(elbow), CAM.project(wrist)), EXACT)
    # Scale-free: the same angles, points scaled by Z0 / true depth.
    assert_close(sol.joint_angles_rad, reference.joint_angles_rad, 1e-9, "angles are scale-free")
    assert_close(sol.elbow_in_camera_m, reference.elbow_in_camera_m * scale, 1e-9, "scaled points")


def test_torso_rotation_changes_points_not_angles():
    q = random_postures(np.random.default_rng(6), SPEC, 30)
    answers = []
    for yaw in (0.0, 0.6, -0.4):
        scene = Scene(CAM, SHOULDER, yaw_rotation(yaw), L1, L2)
        elbow, wrist = scene.points_in_camera(SPEC, q)
        sol = SOLVER.solve_arrays(scene.batch_input(CAM.project(elbow), CAM.project(wrist)), EXACT)
        err = np.linalg.norm(sol.wrist_in_camera_m - wrist[:, None], axis=-1) + \
            np.linalg.norm(sol.elbow_in_camera_m - elbow[:, None], axis=-1)
        slot = np.where(sol.valid, err, np.inf).argmin(axis=1)
        answers.append(sol.joint_angles_rad[np.arange(30), slot])
    assert_close(answers[1], answers[0], 1e-9, "yaw 0.6")
    assert_close(answers[2], answers[0], 1e-9, "yaw -0.4")


def test_left_arm_is_the_mirror_image():
    q = random_postures(np.random.default_rng(8), SPEC, 40)
    out = {}
    for side in ("right", "left"):
        shoulder = SHOULDER * np.array([-1 if side == "left" else 1, 1, 1])
        scene = Scene(CAM, shoulder, yaw_rotation(0.0), L1, L2, side=side)
        elbow, wrist = scene.points_in_camera(SPEC, q)
        assert np.sign(elbow[:, 0] - shoulder[0]).mean() != 0
        sol = SOLVER.solve_arrays(scene.batch_input(CAM.project(elbow), CAM.project(wrist)), EXACT)
        err = np.linalg.norm(sol.elbow_in_camera_m - elbow[:, None], axis=-1)
        err += np.linalg.norm(sol.wrist_in_camera_m - wrist[:, None], axis=-1)
        slot = np.where(sol.valid, err, np.inf).argmin(axis=1)
        assert np.all(err[np.arange(40), slot] < 1e-9)
        out[side] = sol.joint_angles_rad[np.arange(40), slot]
    assert_close(out["left"], out["right"], 1e-9, "mirror arms share joint angles")


def test_low_confidence_frame_has_status_and_no_candidates():
    inp = BatchInput.build(CAM, [[900, 700]] * 2, [[880, 860]] * 2, SHOULDER, L1, L2,
                           wrist_confidence=[0.9, 0.01])
    sol = SOLVER.solve_arrays(inp)
    assert sol.status.tolist() == [FrameStatus.OK, FrameStatus.LOW_CONFIDENCE]
    assert sol.count[1] == 0


def test_double_root_is_the_papers_eq_9():
    """Paper eq. 9: at Δ = 0, λ = (x̃ X1 + ỹ Y1 + Z1) / (x̃² + ỹ² + 1)."""
    elbow = tangent_point(SHOULDER, L1, np.array([0.3, 1.0, 0.0]))
    ray = CAM.pixels_to_rays(CAM.project(elbow[None]))[0]
    lam = (ray[0] * SHOULDER[0] + ray[1] * SHOULDER[1] + SHOULDER[2]) / (ray[0] ** 2 + ray[1] ** 2 + 1)
    wrist = elbow + L2 * np.array([0.0, 0.6, -0.8])
    frame = solve_points(elbow, wrist).frame(0)
    assert_close(frame.candidates[0].elbow_in_camera_m, lam * ray, 1e-12, "eq. 9")
