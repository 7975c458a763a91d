"""Real-motion trials: loaders, marker rules, the observation model, the scoring."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.errors import InvalidInputError
from armpose.model.kinematics import PinocchioArm
from armpose.model.spec import load_model
from armpose.realmotion import list_trials, load_trial
from armpose.realmotion.cameras import DISTANCE_M, FOCAL_PX, VIEWPOINTS, camera_setups, subject_axes
from armpose.realmotion.markers import elbow_centre_from_lateral, rigid_segments
from armpose.realmotion.observation import TRACK_JOINTS, ObservationModel, observe
from armpose.realmotion.readers import read_trc

COMMITTED = ("kst_tennis_serve", "kst_wheelchair_racing", "pyomeca_box_lift")
QUIET = ObservationModel(pixel_sigma_px=0.0, offset_sd_m={k: 0.0 for k in ("shoulder", "elbow", "wrist", "hip")},
                         outlier_rate=0.0, dropout_rate=0.0, swap_rate=0.0, length_error_sd_m=0.0,
                         shoulder_bias_sd_m=0.0, shoulder_drift_sd_m=0.0)


@pytest.fixture(scope="module")
def spec():
    return load_model()


def test_committed_trials_are_listed():
    assert set(COMMITTED) <= set(list_trials())


@pytest.mark.parametrize("name", COMMITTED)
def test_trial_lengths_constant_and_markers_sane(name):
    trial = load_trial(name)
    assert trial.n > 300 and np.all(np.diff(trial.time_s) > 0)
    for side in trial.arms:
        ok = trial.available(side)
        assert ok.mean() > 0.8, f"{name} {side}: only {ok.mean():.0%} of frames complete"
        l1, l2 = trial.lengths_m(side)
        assert np.ptp(l1[ok]) < 2e-3 and np.ptp(l2[ok]) < 2e-3, f"{name} {side}: lengths vary"
        assert 0.2 < np.median(l1[ok]) < 0.36 and 0.22 < np.median(l2[ok]) < 0.3
        raw = trial.meta["lengths"][side]  # what the rigid projection removed: skin motion, a few mm to 2 cm
        assert raw["upper_arm_raw_sd_m"] < 0.02 and raw["forearm_raw_sd_m"] < 0.02, raw
    R = trial.R_world_body[np.isfinite(trial.R_world_body).all(axis=(1, 2))]
    np.testing.assert_allclose(np.einsum("nji,njk->nik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-5)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-5)


# Truth within the model's limits per committed trial and arm (issue 11: "the model's zeros
# are right"); racing's misses are near-straight elbows (flexion < 15°, θ3 unobservable) and
# the scapula-cluster torso frame.
WITHIN_FLOOR = {"kst_tennis_serve": 0.98, "kst_wheelchair_racing": 0.85, "pyomeca_box_lift": 0.99}


@pytest.mark.parametrize("name", COMMITTED)
def test_true_postures_are_anatomical(spec, name):
    """Every arm's torso frame is its own (y up: the elbow below the shoulder on median;
    z = x × y: the hand in front, posterior z for the right arm, anterior for the left's
    turned frame), and the true postures lie inside the model's joint limits."""
    trial = load_trial(name)
    for side in trial.arms:
        ok = trial.available(side)
        elbow, wrist = trial.arm_in_torso_m(side)
        assert np.median(elbow[ok, 1]) < 0, f"{name} {side}: the elbow is above the shoulder"
        z_sign = 1.0 if side == "right" else -1.0  # z = x × y: posterior for the right arm, anterior for the left
        assert np.median(z_sign * wrist[ok, 2]) < 0, f"{name} {side}: the hand is behind the body"
        within = trial.joint_angles(spec, side).within_limits[ok].mean()
        assert within >= WITHIN_FLOOR[name], f"{name} {side}: truth within limits {within:.1%}"


def test_elbow_centre_from_lateral_marker_recovers_the_centre():
    """A marker offset along the flexion axis (lateral) is moved back to the joint centre."""
    rng = np.random.default_rng(5)
    n = 400
    for side, sign in (("right", 1.0), ("left", -1.0)):
        up_arm = rng.normal(size=(n, 3))
        up_arm /= np.linalg.norm(up_arm, axis=1, keepdims=True)
        perp = np.cross(up_arm, rng.normal(size=(n, 3)))
        perp /= np.linalg.norm(perp, axis=1, keepdims=True)
        flex = rng.uniform(np.radians(20), np.radians(150), n)
        shoulder = rng.normal(size=(n, 3))
        centre = shoulder + 0.28 * up_arm
        wrist = centre + 0.26 * (np.cos(flex)[:, None] * up_arm + np.sin(flex)[:, None] * perp)
        axis = sign * np.cross(wrist - centre, shoulder - centre)
        marker = centre + 0.04 * axis / np.linalg.norm(axis, axis=1, keepdims=True)
        got = elbow_centre_from_lateral(shoulder, marker, wrist, side, offset_m=0.04)
        np.testing.assert_allclose(got, centre, atol=1e-5, err_msg=side)
        assert np.linalg.norm(marker - centre, axis=1).min() > 0.039  # the uncorrected marker was 4 cm off


def test_unknown_trial_names_the_field(tmp_path):
    with pytest.raises(InvalidInputError) as exc:
        load_trial("no_such_trial", data_dir=tmp_path)
    assert exc.value.field == "trial" and "no_such_trial" in str(exc.value)


def test_true_angles_reproduce_the_torso_points(spec):
    """The product's posture IK (trial.joint_angles) and its forward kinematics agree."""
    trial = load_trial("pyomeca_box_lift")
    ok = np.flatnonzero(trial.available("right"))[::25]
    elbow, wrist = trial.arm_in_torso_m("right")
    angles = trial.joint_angles(spec, "right")
    l1, l2 = (float(np.nanmedian(v)) for v in trial.lengths_m("right"))
    model = PinocchioArm(spec, upper_arm_m=l1, forearm_m=l2)
    for i in ok:
        e, w = model.elbow_wrist_in_torso(angles.q[i])
        np.testing.assert_allclose(e, elbow[i], atol=1e-5, err_msg=f"frame {i}")
        np.testing.assert_allclose(w, wrist[i], atol=1e-5, err_msg=f"frame {i}")
    assert angles.within_limits[trial.available("right")].mean() > 0.99


def test_rigid_segments_keeps_elbow_and_directions():
    rng = np.random.default_rng(3)
    sh, el, wr = (rng.normal(size=(50, 3)) for _ in range(3))
    s2, w2, stats = rigid_segments(sh, el, wr)
    np.testing.assert_allclose(np.linalg.norm(el - s2, axis=1), stats["upper_arm_m"])
    np.testing.assert_allclose(np.linalg.norm(w2 - el, axis=1), stats["forearm_m"])
    np.testing.assert_allclose(np.cross(el - s2, el - sh), 0, atol=1e-12)
    np.testing.assert_allclose(np.cross(w2 - el, wr - el), 0, atol=1e-12)


def test_read_trc(tmp_path):
    text = ("PathFileType\t4\t(X/Y/Z)\tx.trc\n"
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t2\t2\tmm\n"
            "Frame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
            "1\t0.00\t1\t2\t3\t4\t5\t6\n2\t0.01\t7\t8\t9\t\t\t\n")
    (tmp_path / "x.trc").write_text(text)
    m = read_trc(tmp_path / "x.trc")
    assert m.labels == ["A", "B"] and m.rate_hz == 100
    np.testing.assert_allclose(m.marker("A"), [[1e-3, 2e-3, 3e-3], [7e-3, 8e-3, 9e-3]])
    assert np.isnan(m.marker("B")[1]).all()
    with pytest.raises(InvalidInputError, match="no marker 'C'"):
        m.marker("C")
    (tmp_path / "bad.trc").write_text(text.replace("\t8\t", "\tx\t"))
    with pytest.raises(InvalidInputError, match="line 8"):
        read_trc(tmp_path / "bad.trc")


@pytest.mark.parametrize("viewpoint", list(VIEWPOINTS))
def test_camera_setups_follow_their_class(viewpoint):
    trial = load_trial("kst_tennis_serve")
    centre, forward, right, up = subject_axes(trial)
    for k, setup in enumerate(camera_setups(viewpoint, 4, seed=7)):
        obs = observe(trial, setup, k, QUIET)
        position = -obs.R_camera_world.T @ obs.t_camera_world_m
        horizontal = position - centre - (position - centre) @ up * up
        yaw = np.degrees(np.arctan2(horizontal @ right, horizontal @ forward))
        lo, hi = VIEWPOINTS[viewpoint]
        assert lo - 1e-6 <= abs(yaw) <= hi + 1e-6
        assert DISTANCE_M[0] - 1e-9 <= np.linalg.norm(horizontal) <= DISTANCE_M[1] + 1e-9
        assert FOCAL_PX[0] - 1e-9 <= obs.camera.fx_px <= FOCAL_PX[1] + 1e-9


def test_quiet_observation_is_exact(spec):
    """Without noise, offsets or scene errors the ORACLE candidate is the truth."""
    from armpose.solver import solve_batch
    from armpose.solver import SolveOptions
    from armpose.realmotion.evaluate import ArmTruth, choose, score

    trial = load_trial("kst_tennis_serve")
    obs = observe(trial, camera_setups("oblique", 1, seed=1)[0], 0, QUIET)
    for side, arm in obs.arms.items():
        sol = solve_batch(spec, obs.batch_input(side), SolveOptions(pixel_sigma_px=0.5))
        s = score(sol, ArmTruth(arm.available, arm.elbow_in_camera_m, arm.wrist_in_camera_m),
                  choose(spec, sol, obs.timestamps_s, "single"))
        assert s.top1.size > 0.9 * arm.available.sum()
        # exact up to the float32 storage of the trial (amplified near ray tangency)
        for err in (s.oracle_elbow_m, s.oracle_wrist_m):
            assert np.percentile(err, 95) < 1e-5 and err.max() < 1e-3, side


def test_observation_is_seeded_and_has_the_documented_statistics():
    trial = load_trial("kst_tennis_serve")
    setup = camera_setups("front", 1, seed=0)[0]
    model = ObservationModel(pixel_sigma_px=5.0, swap_rate=0.0)
    a, b, c = observe(trial, setup, 11, model), observe(trial, setup, 11, model), observe(trial, setup, 12, model)
    np.testing.assert_array_equal(a.track.points_px, b.track.points_px)
    assert not np.allclose(np.nan_to_num(a.track.points_px), np.nan_to_num(c.track.points_px))
    # residual = keypoint − projection of (joint centre + its offset): the pixel noise σ
    world = np.stack([trial.point(*j.split("_", 1)) for j in TRACK_JOINTS], axis=1) + a.keypoint_offset_m
    ideal = a.camera.project(world @ a.R_camera_world.T + a.t_camera_world_m)
    clean = ~a.outlier & ~a.dropout & (a.track.confidence > 0)
    res = (a.track.points_px - ideal)[clean]
    assert abs(res.std() - 5.0) < 0.25 and abs(res.mean()) < 0.3
    assert abs(a.outlier.mean() - model.outlier_rate) < 0.004
    for joint in ("elbow", "wrist"):
        cols = [TRACK_JOINTS.index(f"{s}_{joint}") for s in ("left", "right")]
        sd = a.keypoint_offset_m[:, cols].std()
        assert 0.5 * model.offset_sd_m[joint] < sd < 1.5 * model.offset_sd_m[joint]
    dropped = a.dropout & np.isfinite(a.track.points_px).all(-1)
    assert (a.track.confidence[dropped] < model.min_confidence).all()
    for side, arm in a.arms.items():
        assert abs(arm.given_upper_arm_m - arm.upper_arm_m) < 5 * model.length_error_sd_m
        err = np.linalg.norm(arm.given_shoulder_in_camera_m - arm.shoulder_in_camera_m, axis=1)
        assert np.nanmedian(err) < 0.05


def test_swaps_exchange_the_arm_labels():
    trial = load_trial("kst_tennis_serve")
    setup = camera_setups("front", 1, seed=0)[0]
    plain = observe(trial, setup, 5, ObservationModel(swap_rate=0.0))
    swapped = observe(trial, setup, 5, ObservationModel(swap_rate=0.05))
    assert 0.02 < swapped.swapped.mean() < 0.3
    i = np.flatnonzero(swapped.swapped)[0]
    left, right = TRACK_JOINTS.index("left_elbow"), TRACK_JOINTS.index("right_elbow")
    np.testing.assert_array_equal(swapped.track.points_px[i, left], plain.track.points_px[i, right])
