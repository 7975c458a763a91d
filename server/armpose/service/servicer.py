"""The armpose.v1.ArmPose servicer: proto in, core call, proto out.

Bad-frame policy per call:
    - SolveFrame: a bad field fails the call with INVALID_ARGUMENT (field path in a
      BadRequest detail).
    - SolveBatch, TrackSequence: a bad frame gets FRAME_STATUS_INVALID_INPUT and a
      FrameError (frame index, field, reason) in the answer; the other frames are
      answered. Request-wide problems (camera, options, shapes, config) fail the call.
    - CheckMotion, ForwardKinematics, Jacobian: INVALID_ARGUMENT.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.api import ArmPose
from armpose.errors import InvalidInputError
from armpose.solver.inputs import BatchInput
from armpose.request import SolveRequest
from armpose.service import convert as cv
from armpose.service.calls import Call, stream, unary
from armpose.service.status import ResourceLimitError, Unavailable
from armpose.service.tracking import TrackSession
from armpose.solver.solution import BatchSolution
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import armpose_service_pb2_grpc as api_grpc
from armpose_proto.v1 import model_pb2
from armpose_proto.v1 import types_pb2 as pb


_BATCH_FIELDS = {f.name: f.number for f in api_pb.SolveBatchResponse.DESCRIPTOR.fields}


@dataclass(frozen=True)
class ServiceLimits:
    """Documented size limits (docs/SERVICE.md).

    Attributes:
        max_batch_frames: frames per SolveBatch request or TrackSequence chunk.
        max_message_bytes: largest message received or sent [bytes].
    """

    max_batch_frames: int = 200_000
    max_message_bytes: int = 64 * 1024 * 1024


class ArmPoseServicer(api_grpc.ArmPoseServicer):
    """Serves one :class:`armpose.ArmPose` (thread-safe; one instance per server)."""

    def __init__(self, arm: ArmPose | None = None, limits: ServiceLimits = ServiceLimits()) -> None:
        self.arm = arm or ArmPose()
        self.limits = limits
        self._model = _model_response(self.arm)
        self._cameras: dict = {}
        self._option_cache: dict = {}
        self._rotations: dict = {}

    # --- model ---------------------------------------------------------------------

    @unary
    def GetModel(self, request, context, call: Call):
        return self._model

    @unary
    def ForwardKinematics(self, request, context, call: Call):
        q, pin_arm = self._q_and_arm(request)
        elbow, wrist = pin_arm.elbow_wrist_in_torso(q)
        resp = api_pb.ForwardKinematicsResponse()
        cv._vec3(resp.elbow_in_torso_m, elbow)
        cv._vec3(resp.wrist_in_torso_m, wrist)
        return resp

    @unary
    def Jacobian(self, request, context, call: Call):
        q, pin_arm = self._q_and_arm(request)
        jac = pin_arm.point_jacobian(q)
        elbow, wrist = pin_arm.elbow_wrist_in_torso(q)
        resp = api_pb.JacobianResponse(jacobian=jac.ravel().tolist(), rows=6, cols=4)
        cv._vec3(resp.elbow_in_torso_m, elbow)
        cv._vec3(resp.wrist_in_torso_m, wrist)
        return resp

    def _q_and_arm(self, request):
        q = np.array(request.joint_angles_rad, dtype=float)
        if q.shape != (4,):
            raise InvalidInputError("joint_angles_rad", f"must hold 4 values (q1..q4), got {q.size}")
        if not np.isfinite(q).all():
            raise InvalidInputError("joint_angles_rad", "must be finite")
        l1 = cv.optional_length(request, "upper_arm_m")
        l2 = cv.optional_length(request, "forearm_m")
        return q, self.arm.kinematics.arm(l1, l2)

    # --- solving -------------------------------------------------------------------

    @unary
    def SolveFrame(self, request, context, call: Call):
        call.frames = 1
        camera = self._camera(request)
        mode = request.shoulder.WhichOneof("mode")
        # Same checks, in the same order, as building a SolveRequest (frame, side,
        # lengths, rotation, options), but the one frame goes straight into solver arrays.
        if not (request.HasField("elbow") and request.HasField("wrist") and mode):
            cv.frame_from_proto(request)  # raises naming the missing field
        side = cv.side_from_proto(request.side)
        l1 = cv.optional_length(request, "upper_arm_m")
        l2 = cv.optional_length(request, "forearm_m")
        rot = self._rotation(request.rotation_camera_body, "rotation_camera_body")
        options = self._options(request.options, "options")
        spec = self.arm.spec
        inp = cv.frame_input(request, camera, side, spec.upper_arm_m if l1 is None else l1,
                             spec.forearm_m if l2 is None else l2, rot)
        if inp is None:  # a non-finite value or a bad depth: the reference path names it
            solution = self.arm.solve_batch(SolveRequest(
                camera=camera, frames=[cv.frame_from_proto(request)], side=side, upper_arm_m=l1, forearm_m=l2,
                R_camera_body=rot, options=options))
        else:
            solution = self.arm.solve_arrays(inp, options)
        if solution.errors:
            err = solution.errors[0]
            raise InvalidInputError(cv.frame_field(err.field, mode), err.reason)
        # Written as wire bytes (no Candidate messages, no SerializeToString).
        return cv.frame_answer(solution, 0, 1 if request.selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4)

    @unary
    def SolveBatch(self, request, context, call: Call):
        n = cv.frame_count(request.frames)
        call.frames = n
        k = self._check_size(n, request.selection)
        camera = self._camera(request)
        options = self._options(request.options, "options")
        side = cv.side_from_proto(request.side)
        l1 = cv.optional_length(request, "upper_arm_m")
        l2 = cv.optional_length(request, "forearm_m")
        rot = self._rotation(request.rotation_camera_body, "rotation_camera_body")
        call.check_deadline()
        solution, errors, names = self._solve_arrays(request.frames, camera, side, options, n, l1, l2, rot)
        call.check_deadline()
        rows = np.arange(n)
        arrays = cv.candidate_arrays(solution, rows, cv.ranked_slots(solution, rows, k))
        status = cv.status_to_proto(solution.status)
        if request.response_encoding == pb.ARRAY_ENCODING_PACKED:
            resp = api_pb.SolveBatchResponse(frame_count=n)
            cv.write_array(resp.status, status, True)
            cv.fill_candidate_arrays(resp.candidates, arrays, k, True)
            for err in errors:
                cv.error_to_proto(err, resp.errors.add(), names)
            return resp
        # Raw bytes: the answer is written as wire bytes around the gathered arrays
        # (one copy when sent instead of tobytes + protobuf arena + SerializeToString).
        wire = cv.Wire()
        wire.varint(_BATCH_FIELDS["frame_count"], n)
        wire.message(_BATCH_FIELDS["status"], cv.array_wire(status, "<i4"))
        wire.message(_BATCH_FIELDS["candidates"], cv.candidate_arrays_wire(arrays, k))
        for err in errors:
            msg = pb.FrameError()
            cv.error_to_proto(err, msg, names)
            wire.serialized(_BATCH_FIELDS["errors"], msg)
        return wire

    # Request parts that repeat from call to call (the camera, the options, the
    # rotation) are converted and validated once per distinct value: the core types
    # are immutable, and a bad value is never cached (it raises).
    _CACHE_SIZE = 256

    def _cached(self, cache: dict, key, make):
        value = cache.get(key)
        if value is None:
            value = make()
            if len(cache) >= self._CACHE_SIZE:
                cache.clear()
            cache[key] = value
        return value

    def _camera(self, request):
        if not request.HasField("camera"):
            raise InvalidInputError("camera", "required")
        msg = request.camera
        return self._cached(self._cameras, msg.SerializeToString(deterministic=True),
                            lambda: cv.camera_from_proto(msg))

    def _options(self, msg, field: str):
        return self._cached(self._option_cache, (field, msg.SerializeToString(deterministic=True)),
                            lambda: cv.options_from_proto(msg, field))

    def _rotation(self, msg, field: str):
        if not len(msg.row_major):
            return None
        def make():
            rot = cv.rotation_from_proto(msg, field)
            rot.flags.writeable = False  # shared between calls
            return rot

        return self._cached(self._rotations, (field, tuple(msg.row_major)), make)

    def _check_size(self, n: int, selection: int) -> int:
        """K for ``selection``; raise when N frames or their answer exceed the limits."""
        if n > self.limits.max_batch_frames:
            raise ResourceLimitError("max_batch_frames", n, self.limits.max_batch_frames, "split the batch")
        k = 1 if selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4
        answer = n * (cv.FRAME_BYTES + k * cv.CANDIDATE_BYTES)
        if answer > self.limits.max_message_bytes:
            raise ResourceLimitError("max_message_bytes", answer, self.limits.max_message_bytes,
                                     "the answer would be too large: ask for CANDIDATE_SELECTION_BEST_ONLY "
                                     "or split the batch")
        return k

    def _solve_arrays(self, frames, camera, side, options, n, l1, l2, rot
                      ) -> tuple[BatchSolution, list[InvalidInputError], dict[str, str]]:
        spec = self.arm.spec
        arrays, pre, names = cv.arrays_from_proto(frames, camera, n, spec.upper_arm_m if l1 is None else l1,
                                                  spec.forearm_m if l2 is None else l2, rot)
        # The arrays are (N, ...) float64 already (shapes checked by arrays_from_proto);
        # shared values stay broadcast views instead of being copied N times by build().
        inp = BatchInput(camera=camera, side=side, **arrays)
        solution = self.arm.solve_arrays(inp, options)
        return solution, cv.merge_errors(solution, pre), names

    # --- sequences -----------------------------------------------------------------

    @stream
    def TrackSequence(self, request_iterator, context, call: Call):
        session: TrackSession | None = None
        for request in request_iterator:
            call.check_deadline()
            info = session is None  # the first answer carries the session info
            if info:
                if not request.HasField("config"):
                    raise InvalidInputError("config", "required in the first message of the stream")
                session = TrackSession(self, request.config)
            elif request.HasField("config"):
                raise InvalidInputError("config", "only allowed in the first message of the stream")
            if request.HasField("frames"):
                answer, n = session.push(request.frames, info)
                call.frames += n
            else:
                answer = session.empty(info)
            yield answer
        if session is not None:
            yield session.finish()

    @unary
    def CheckMotion(self, request, context, call: Call):
        try:
            from armpose.motion import check_motion
        except ImportError as exc:
            raise Unavailable("CheckMotion is not available on this server (armpose.motion is not installed)") from exc
        if not cv.is_given(request.timestamps_s):
            raise InvalidInputError("timestamps_s", "required")
        t = cv.read_array(request.timestamps_s, "timestamps_s")
        call.frames = int(t.shape[0]) if t.ndim else 1
        if call.frames > self.limits.max_batch_frames:
            raise ResourceLimitError("max_batch_frames", call.frames, self.limits.max_batch_frames)
        def get(name: str) -> np.ndarray | None:
            msg = getattr(request, name)
            return cv.read_array(msg, name) if cv.is_given(msg) else None

        spec = self.arm.spec
        l1, l2 = cv.optional_length(request, "upper_arm_m"), cv.optional_length(request, "forearm_m")
        if l1 is not None or l2 is not None:
            spec = spec.with_lengths(l1 or spec.upper_arm_m, l2 or spec.forearm_m)
        threshold = request.singular_threshold if request.HasField("singular_threshold") else 1e-3
        try:
            report = check_motion(spec, t, q=get("joint_angles_rad"), elbow_in_torso_m=get("elbow_in_torso_m"),
                                  wrist_in_torso_m=get("wrist_in_torso_m"),
                                  smoothing_window=int(request.smoothing_window), singular_threshold=threshold)
        except InvalidInputError as exc:
            field = {"q": "joint_angles_rad"}.get(exc.field, exc.field)
            raise InvalidInputError(field, exc.reason, exc.frame) from exc
        packed = request.response_encoding == pb.ARRAY_ENCODING_PACKED
        resp = api_pb.CheckMotionResponse()
        for name in ("velocity_rad_s", "acceleration_rad_s2", "velocity_violation", "acceleration_violation",
                     "singular", "min_singular_value"):
            cv.write_array(getattr(resp, name), np.asarray(getattr(report, name)), packed)
        kinds = {"velocity": api_pb.VIOLATION_KIND_VELOCITY, "acceleration": api_pb.VIOLATION_KIND_ACCELERATION}
        for v in report.violations:
            resp.violations.add(frame_index=int(v.frame), joint_index=int(v.joint), kind=kinds[v.kind],
                                value=float(v.value), limit=float(v.limit))
        return resp


def _model_response(arm: ArmPose) -> api_pb.GetModelResponse:
    spec = arm.spec
    segments = {"none": model_pb2.SEGMENT_UNSPECIFIED, "upper_arm": model_pb2.SEGMENT_UPPER_ARM,
                "forearm": model_pb2.SEGMENT_FOREARM}
    model = model_pb2.ArmModel(
        name=spec.name, upper_arm_m=spec.upper_arm_m, forearm_m=spec.forearm_m,
        comfort_q_rad=np.asarray(spec.comfort_q_rad, float).tolist(), urdf=arm.kinematics.urdf,
        modeled_side=pb.ARM_SIDE_RIGHT, source=str(spec.source))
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
