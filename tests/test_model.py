"""The arm model: model file, URDF, Pinocchio vs the DH product, Jacobians."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpose.errors import ModelFileError
from armpose.model.dh import dh_chain, elbow_wrist_in_base
from armpose.model.kinematics import PinocchioArm
from armpose.model.spec import load_model, matrix_to_rpy, parse_model, rpy_to_matrix
from armpose.model.urdf import generate_urdf
from helpers import assert_close

REPO = Path(__file__).resolve().parents[1]
angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
lengths = st.floats(0.05, 1.0)


def test_model_file_has_the_papers_limits_in_degrees(spec):
    assert_close(np.degrees(spec.lower_rad), [40, 40, 0, 0], 1e-12, "lower limits")
    assert_close(np.degrees(spec.upper_rad), [40 + 230, 270, 180, 160], 1e-12, "upper limits")
    assert spec.upper_arm_m == 0.30 and spec.forearm_m == 0.27
    assert np.all(spec.velocity_limit_rad_s > 0) and np.all(spec.acceleration_limit_rad_s2 > 0)


def test_committed_urdf_is_up_to_date(spec):
    committed = (REPO / "models" / "human_arm.urdf").read_text()
    assert committed == generate_urdf(spec), "run: armpose model urdf > models/human_arm.urdf"


def test_urdf_from_file_and_from_string_agree(spec):
    from_file = pin.buildModelFromUrdf(str(REPO / "models" / "human_arm.urdf"))
    from_string = pin.buildModelFromXML(generate_urdf(spec))
    assert from_file.nq == from_string.nq == 4
    q = np.array([3.0, 1.0, 1.5, 0.7])
    d1, d2 = from_file.createData(), from_string.createData()
    pin.framesForwardKinematics(from_file, d1, q)
    pin.framesForwardKinematics(from_string, d2, q)
    for name in ("elbow", "wrist"):
        assert_close(d1.oMf[from_file.getFrameId(name)].homogeneous,
                     d2.oMf[from_string.getFrameId(name)].homogeneous, 1e-15, name)
    assert_close(from_file.lowerPositionLimit, spec.lower_rad, 1e-15, "pinocchio lower limits")
    assert_close(from_file.upperPositionLimit, spec.upper_rad, 1e-15, "pinocchio upper limits")


@settings(max_examples=200, deadline=None)
@given(q=st.tuples(angles, angles, angles, angles), l1=lengths, l2=lengths)
def test_pinocchio_equals_dh_product(spec, q, l1, l2):
    arm = PinocchioArm(spec, l1, l2)
    q = np.array(q)
    chain = dh_chain(spec, q, l1, l2)
    assert_close(arm.frame_in_base(q, arm.wrist_id), chain[4], 1e-12, "wrist placement")
    assert_close(arm.frame_in_base(q, arm.elbow_id)[:3, 3], chain[2][:3, 3], 1e-12, "elbow position")
    elbow, wrist = elbow_wrist_in_base(spec, q, l1, l2)
    assert_close(elbow, chain[2][:3, 3], 1e-12, "closed-form elbow")
    assert_close(wrist, chain[4][:3, 3], 1e-12, "closed-form wrist")


def test_elbow_matches_spec_formula(spec):
    q = np.array([1.1, 0.7, 0.3, 0.9])
    th = q + spec.theta_offset_rad
    elbow = dh_chain(spec, q)[2][:3, 3]
    expected = spec.upper_arm_m * np.array([-math.cos(th[0]) * math.sin(th[1]),
                                            -math.sin(th[0]) * math.sin(th[1]), math.cos(th[1])])
    assert_close(elbow, expected, 1e-15, "SPEC §6 elbow")


def test_wrist_moves_with_elbow_flexion(spec):
    """The paper's Table 1 read literally puts the forearm on the elbow axis (SPEC §6)."""
    _, w0 = elbow_wrist_in_base(spec, np.array([3.0, 1.0, 1.0, 0.2]))
    _, w1 = elbow_wrist_in_base(spec, np.array([3.0, 1.0, 1.0, 1.2]))
    assert np.linalg.norm(w1 - w0) > 0.1


def test_jacobian_matches_finite_differences(spec):
    arm = PinocchioArm(spec)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-3, 3, 4)
        jac = arm.point_jacobian(q)
        h = 1e-6
        numeric = np.zeros((6, 4))
        for j in range(4):
            dq = np.zeros(4)
            dq[j] = h
            plus, minus = np.concatenate(arm.elbow_wrist_in_torso(q + dq)), np.concatenate(arm.elbow_wrist_in_torso(q - dq))
            numeric[:, j] = (plus - minus) / (2 * h)
        assert_close(jac, numeric, 1e-8, "point Jacobian")


def test_jacobian_dot_matches_finite_differences(spec):
    arm = PinocchioArm(spec)
    q, v = np.array([3.0, 1.2, 1.4, 0.8]), np.array([0.4, -0.3, 0.7, 0.5])
    h = 1e-6
    jdot = (arm.point_jacobian(q + h * v) - arm.point_jacobian(q - h * v)) / (2 * h)
    assert_close(arm.point_jacobian_dot_times_v(q, v), jdot @ v, 1e-7, "J̇ q̇")


def test_rpy_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(50):
        r = rpy_to_matrix(*rng.uniform(-3, 3, 3))
        assert_close(rpy_to_matrix(*matrix_to_rpy(r)), r, 1e-12, "rpy round trip")
        assert_close(r, pin.rpy.rpyToMatrix(*matrix_to_rpy(r)), 1e-12, "pinocchio rpy")


def test_limit_distance_is_modulo_two_pi(spec):
    arm = PinocchioArm(spec)
    inside = np.radians([100, 100, 90, 80])
    assert arm.within_limits(inside) and arm.within_limits(inside + 2 * math.pi)
    outside = np.radians([100, 100, 90, 170])
    assert_close(arm.limit_distance(outside), [0, 0, 0, math.radians(10)], 1e-12, "10° past the elbow limit")
    assert_close(arm.limit_distance(np.radians([100, 100, 90, -10])), [0, 0, 0, math.radians(10)], 1e-12,
                 "10° below zero is 10° from the lower limit, the short way round")


MODEL_TEXT = (REPO / "models" / "human_arm.toml").read_text()


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace("upper_arm_m = 0.30", "upper_arm_m = 0.0"), "segments.upper_arm_m"),
    (lambda t: t.replace("forearm_m = 0.27", "forearm_m = \"long\""), "segments.forearm_m"),
    (lambda t: t.replace("lower_deg = 40.0 ", "lower_deg = 300.0 ", 1), "joints[0].upper_deg"),
    (lambda t: t.replace("rotation_rpy_deg = [90.0, 30.0, -75.0]", "rotation_rpy_deg = [90.0]"), "base.rotation_rpy_deg"),
    (lambda t: t.replace('r = "upper_arm"', 'r = "thigh"'), "joints[2].r"),
    (lambda t: t + "\n[[joints]]\nname = \"extra\"\n", "joints"),
    (lambda t: t.replace("[segments]", "[segments"), "<toml>"),
])
def test_bad_model_file_names_the_key(edit, field):
    with pytest.raises(ModelFileError) as info:
        parse_model(edit(MODEL_TEXT), "edited.toml")
    assert info.value.field == field, str(info.value)


def test_missing_model_file():
    with pytest.raises(ModelFileError, match="no-such.toml"):
        load_model("/no-such.toml")
