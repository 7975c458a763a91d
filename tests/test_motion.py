"""Motion plausibility (SPEC §9): joint velocities/accelerations from q or 3D points."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armpose.cli import main
from armpose.errors import InvalidInputError
from armpose.model.kinematics import ArmModel
from armpose.motion import check_motion, first_derivative, second_derivative

FREQ_HZ = np.array([0.4, 0.5, 0.3, 0.6])
AMP_RAD = np.array([0.3, 0.25, 0.4, 0.5])
PHASE = np.array([0.0, 1.0, 2.0, 3.0])


def sine_motion(spec, t, speed=1.0):
    """q(t) around the comfort posture, its analytic q̇ and q̈ [rad, rad/s, rad/s²]."""
    w = 2 * np.pi * FREQ_HZ * speed
    arg = w * t[:, None] + PHASE
    q = spec.comfort_q_rad + AMP_RAD * np.sin(arg)
    return q, AMP_RAD * w * np.cos(arg), -AMP_RAD * w**2 * np.sin(arg)


def points_of(spec, q):
    arm = ArmModel(spec).arm()
    pts = [arm.elbow_wrist_in_torso(x) for x in q]
    return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])


def jittered_times(n=90, fps=30.0, seed=0):
    return np.arange(n) / fps + np.random.default_rng(seed).uniform(-0.1, 0.1, n) / fps


def test_finite_differences_exact_on_quadratics():
    t = jittered_times(20)
    f = 3 * t**2 - t + 2
    np.testing.assert_allclose(first_derivative(f, t), 6 * t - 1, atol=1e-9)
    np.testing.assert_allclose(second_derivative(f, t), np.full_like(t, 6.0), atol=1e-6)


def test_points_recover_analytic_joint_velocity(spec):
    t = jittered_times()
    q, qd, qdd = sine_motion(spec, t)
    elbow, wrist = points_of(spec, q)
    r = check_motion(spec, t, elbow_in_torso_m=elbow, wrist_in_torso_m=wrist)
    assert not r.singular.any(), f"min singular value {r.min_singular_value.min():.3g}"
    rel = np.linalg.norm(r.velocity_rad_s - qd, axis=1) / np.linalg.norm(qd, axis=1)
    assert rel.max() < 0.01, f"worst relative q̇ error {rel.max():.4f} at frame {rel.argmax()}"
    np.testing.assert_allclose(r.q_rad, q, atol=1e-9, err_msg="inverse model recovers q")
    acc_err = np.abs(r.acceleration_rad_s2 - qdd)[1:-1].max() / np.abs(qdd).max()
    assert acc_err < 0.05, f"relative q̈ error {acc_err:.3f}"
    assert r.violations == []


def test_joint_input_recovers_velocity_and_flags_too_fast(spec):
    t = jittered_times()
    q, qd, _ = sine_motion(spec, t)
    slow = check_motion(spec, t, q=q)
    rel = np.linalg.norm(slow.velocity_rad_s - qd, axis=1) / np.linalg.norm(qd, axis=1)
    assert rel.max() < 0.01 and not slow.violations
    fast_t = t / 8.0  # the same path 8× faster: peak q̇ ≈ 8 · 2π · 0.6 · 0.5 ≈ 15 rad/s
    fast = check_motion(spec, fast_t, q=q)
    kinds = {v.kind for v in fast.violations}
    assert {"velocity", "acceleration"} <= kinds, kinds
    v = next(v for v in fast.violations if v.kind == "velocity")
    assert abs(v.value) > v.limit == spec.velocity_limit_rad_s[v.joint]
    assert fast.velocity_violation[v.frame, v.joint]


def test_points_flag_too_fast_and_smoothing(spec):
    t = jittered_times()
    q, _, _ = sine_motion(spec, t)
    elbow, wrist = points_of(spec, q)
    fast = check_motion(spec, t / 8.0, elbow_in_torso_m=elbow, wrist_in_torso_m=wrist, smoothing_window=3)
    assert fast.velocity_violation.any()


def test_straight_arm_is_singular(spec):
    t = np.arange(30) / 30.0
    q = np.tile(spec.comfort_q_rad, (30, 1))
    q[:, 3] = np.linspace(0.6, -0.6, 30) ** 2  # passes through a straight arm at frame ≈ 15
    elbow, wrist = points_of(spec, q)
    r = check_motion(spec, t, elbow_in_torso_m=elbow, wrist_in_torso_m=wrist, singular_threshold=1e-2)
    assert r.singular[14:16].all() and not r.singular[:5].any() and not r.singular[-5:].any()
    assert r.min_singular_value[15] < 1e-2


@pytest.mark.parametrize("kwargs, field", [
    (dict(timestamps_s=[0, 1]), "timestamps_s"),
    (dict(timestamps_s=[0, 1, 1, 2]), "timestamps_s"),
    (dict(timestamps_s=[0, 1, np.nan]), "timestamps_s"),
    (dict(q=np.zeros((3, 3))), "q"),
    (dict(q=[[0, 0, 0, 0], [0, np.nan, 0, 0], [0, 0, 0, 0]]), "q"),
    (dict(q=None), "q"),
    (dict(q=None, elbow_in_torso_m=np.zeros((3, 3))), "q"),
    (dict(q=None, elbow_in_torso_m=np.ones((3, 3)), wrist_in_torso_m=np.ones((2, 3))), "wrist_in_torso_m"),
    (dict(smoothing_window=-1), "smoothing_window"),
    (dict(upper_arm_m=0.0), "upper_arm_m"),
])
def test_bad_input_names_the_field(spec, kwargs, field):
    args = dict(timestamps_s=[0.0, 0.1, 0.2], q=np.zeros((3, 4)))
    args.update(kwargs)
    with pytest.raises(InvalidInputError) as err:
        check_motion(spec, **args)
    assert err.value.field == field, str(err.value)


def test_bad_input_names_the_frame(spec):
    with pytest.raises(InvalidInputError) as err:
        check_motion(spec, [0.0, 0.1, 0.1, 0.3], q=np.zeros((4, 4)))
    assert err.value.frame == 2


def test_cli_check_motion(spec, tmp_path, capsys):
    t = jittered_times(30)
    q, _, _ = sine_motion(spec, t)
    good = tmp_path / "motion.json"
    good.write_text(json.dumps({"timestamps_s": (t / 8).tolist(), "q_rad": q.tolist()}))
    assert main(["check-motion", str(good), "--indent", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["frames"]) == 30 and out["violations"]
    assert set(out["frames"][0]) >= {"velocity_rad_s", "acceleration_rad_s2", "velocity_violation", "singular"}
    assert main(["check-motion", str(good), "--fail-on-violation"]) == 1
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"timestamps_s": [0, 1, 2], "q_rad": [[0, 0, 0]] * 3}))
    assert main(["check-motion", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "q_rad" in err[0], err


def test_cli_plot_writes_a_png(tmp_path):
    import json
    import subprocess
    import sys

    from armpose.model.spec import load_model

    spec = load_model()
    t = np.arange(60) / 30
    q = spec.comfort_q_rad + np.outer(np.sin(2 * np.pi * t), [0.2, 0.2, 0.3, 0.3])
    src = tmp_path / "motion.json"
    src.write_text(json.dumps({"timestamps_s": t.tolist(), "q_rad": q.tolist()}))
    png = tmp_path / "motion.png"
    out = subprocess.run([sys.executable, "-m", "armpose.cli", "check-motion", str(src), "--plot", str(png),
                          "--indent", "0"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(out.stdout)["violations"] == []
