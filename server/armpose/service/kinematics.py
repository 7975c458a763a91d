"""GetModel, ForwardKinematics, Jacobian and CheckMotion: request -> core -> answer."""

from __future__ import annotations

import numpy as np

from armpose.api import ArmPose
from armpose.errors import InvalidInputError
from armpose.service import arrays as ar
from armpose.service import limits as lm
from armpose.service import messages as mg
from armpose.service.status import Unavailable
from armpose.service.work import Stop
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import model_pb2
from armpose_proto.v1 import types_pb2 as pb

DEFAULT_SINGULAR_THRESHOLD = 1e-3
# CheckMotion fields by the core's names.
MOTION_FIELDS = {"q": "joint_angles_rad"}
MOTION_ARRAYS = ("velocity_rad_s", "acceleration_rad_s2", "velocity_violation", "acceleration_violation",
                 "singular", "min_singular_value")


def model_response(arm: ArmPose) -> api_pb.GetModelResponse:
    """The GetModel answer (built once). ``source`` is the model file's name, never its
    path (the answer must not reveal the server's file system)."""
    spec = arm.spec
    segments = {"none": model_pb2.SEGMENT_UNSPECIFIED, "upper_arm": model_pb2.SEGMENT_UPPER_ARM,
                "forearm": model_pb2.SEGMENT_FOREARM}
    source = str(spec.source or "")
    model = model_pb2.ArmModel(
        name=spec.name, upper_arm_m=spec.upper_arm_m, forearm_m=spec.forearm_m,
        comfort_q_rad=np.asarray(spec.comfort_q_rad, float).tolist(), urdf=arm.kinematics.urdf,
        modeled_side=pb.ARM_SIDE_RIGHT, source=source.replace("\\", "/").rsplit("/", 1)[-1])
    model.rotation_torso_base.row_major[:] = np.asarray(spec.R_torso_base, float).ravel().tolist()
    for i, row in enumerate(spec.rows):
        revolute = i < 4
        msg = model.rows.add(name=row.name, alpha_rad=row.alpha_rad, a_m=row.a_m, r_segment=segments[row.r_segment],
                             r_m=spec.length_of(row), revolute=revolute)
        if revolute:
            msg.theta_offset_rad, msg.lower_rad, msg.upper_rad = row.theta_offset_rad, row.lower_rad, row.upper_rad
            msg.velocity_limit_rad_s = row.velocity_limit_rad_s
            msg.acceleration_limit_rad_s2 = row.acceleration_limit_rad_s2
    return api_pb.GetModelResponse(model=model)


def _q_and_arm(arm: ArmPose, request):
    q = np.array(request.joint_angles_rad, dtype=float)
    if q.shape != (4,):
        raise InvalidInputError("joint_angles_rad", f"must hold 4 values (q1..q4), got {q.size}")
    if not np.isfinite(q).all():
        raise InvalidInputError("joint_angles_rad", "must be finite")
    if np.abs(q).max() > MAX_ANGLE_RAD:
        raise InvalidInputError("joint_angles_rad", f"must be within ±{MAX_ANGLE_RAD:g} rad")
    l1 = mg.optional_length(request, "upper_arm_m")
    l2 = mg.optional_length(request, "forearm_m")
    return q, arm.kinematics.arm(l1, l2)


# Joint angles beyond this are not angles any more (cos/sin lose every digit near 1e16).
MAX_ANGLE_RAD = 1e6


def forward_kinematics(arm: ArmPose, request) -> api_pb.ForwardKinematicsResponse:
    q, pin_arm = _q_and_arm(arm, request)
    elbow, wrist = pin_arm.elbow_wrist_in_torso(q)
    resp = api_pb.ForwardKinematicsResponse()
    mg._vec3(resp.elbow_in_torso_m, elbow)
    mg._vec3(resp.wrist_in_torso_m, wrist)
    return resp


def jacobian(arm: ArmPose, request) -> api_pb.JacobianResponse:
    q, pin_arm = _q_and_arm(arm, request)
    jac = pin_arm.point_jacobian(q)
    elbow, wrist = pin_arm.elbow_wrist_in_torso(q)
    resp = api_pb.JacobianResponse(jacobian=jac.ravel().tolist(), rows=6, cols=4)
    mg._vec3(resp.elbow_in_torso_m, elbow)
    mg._vec3(resp.wrist_in_torso_m, wrist)
    return resp


def motion_frames(request, limits: lm.ServiceLimits) -> tuple[np.ndarray, int]:
    """The timestamps (T,) of a CheckMotion request, T checked against the limits (frames
    and answer bytes) before any work."""
    if not ar.is_given(request.timestamps_s):
        raise InvalidInputError("timestamps_s", "required")
    t = ar.read_array(request.timestamps_s, "timestamps_s")
    n = int(t.shape[0]) if t.ndim else 1
    lm.check_count("max_motion_frames", n, limits.max_motion_frames, "split the trajectory")
    lm.check_answer(lm.motion_answer_bytes(n), limits, "split the trajectory")
    return t, n


def check_motion(arm: ArmPose, request, t: np.ndarray, stop: Stop) -> api_pb.CheckMotionResponse:
    """The CheckMotion answer; ``stop`` is checked between chunks of frames."""
    try:
        from armpose.motion import check_motion as core_check_motion
    except ImportError as exc:
        raise Unavailable("CheckMotion is not available on this server (armpose.motion is not installed)") from exc

    def get(name: str) -> np.ndarray | None:
        msg = getattr(request, name)
        return ar.read_array(msg, name) if ar.is_given(msg) else None

    spec = arm.spec
    l1, l2 = mg.optional_length(request, "upper_arm_m"), mg.optional_length(request, "forearm_m")
    if l1 is not None or l2 is not None:
        spec = spec.with_lengths(l1 or spec.upper_arm_m, l2 or spec.forearm_m)
    threshold = request.singular_threshold if request.HasField("singular_threshold") else DEFAULT_SINGULAR_THRESHOLD
    try:
        report = core_check_motion(spec, t, q=get("joint_angles_rad"), elbow_in_torso_m=get("elbow_in_torso_m"),
                                   wrist_in_torso_m=get("wrist_in_torso_m"),
                                   smoothing_window=int(request.smoothing_window), singular_threshold=threshold,
                                   progress=stop.check)
    except InvalidInputError as exc:
        # The request has no frames[i]: name the array and say which frame in the reason.
        field = MOTION_FIELDS.get(exc.field, exc.field)
        reason = exc.reason if exc.frame is None else f"frame {exc.frame}: {exc.reason}"
        raise InvalidInputError(field, reason) from exc
    packed = request.response_encoding == pb.ARRAY_ENCODING_PACKED
    values = {name: np.asarray(getattr(report, name)) for name in MOTION_ARRAYS}
    for name in ("velocity_rad_s", "acceleration_rad_s2", "min_singular_value"):
        if not np.isfinite(values[name]).all():  # the adapter's guarantee: no NaN/inf answered
            raise InvalidInputError("timestamps_s", "the motion derivatives are not finite for these "
                                    "timestamps (frames too close or too far apart)")
    resp = api_pb.CheckMotionResponse()
    for name, value in values.items():
        ar.write_array(getattr(resp, name), value, packed)
    kinds = {"velocity": api_pb.VIOLATION_KIND_VELOCITY, "acceleration": api_pb.VIOLATION_KIND_ACCELERATION}
    for v in report.violations:
        resp.violations.add(frame_index=int(v.frame), joint_index=int(v.joint), kind=kinds[v.kind],
                            value=float(v.value), limit=float(v.limit))
    return resp
