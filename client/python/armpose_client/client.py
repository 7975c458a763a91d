"""The typed client of the armpose.v1.ArmPose service.

Example:
    >>> from armpose_client import ArmPoseClient, Camera
    >>> with ArmPoseClient("127.0.0.1:50051") as client:          # doctest: +SKIP
    ...     cam = Camera(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540)
    ...     res = client.solve_frame(cam, elbow_px=[900, 700], wrist_px=[880, 860],
    ...                              shoulder_in_camera_m=[-0.1, 0.05, 2.5])
    ...     res.best.joint_angles_rad
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

import grpc
import numpy as np
from google.rpc import error_details_pb2
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_status import rpc_status

from armpose_client import arrays
from armpose_client.credentials import token_metadata
from armpose_client.types import (BatchResult, Camera, CandidateArrays, Candidate, FrameError, FrameResult,
                                  FrameStatus, JointInfo, ModelInfo, MotionResult, SolveOptions, TrackResult,
                                  Violation)
from armpose_proto.v1 import armpose_service_pb2 as api
from armpose_proto.v1 import armpose_service_pb2_grpc as api_grpc
from armpose_proto.v1 import types_pb2 as pb

SIDES = {"right": pb.ARM_SIDE_RIGHT, "left": pb.ARM_SIDE_LEFT}


class ArmPoseRpcError(Exception):
    """A failed call, with the status code and the field violations the server named.

    Attributes:
        code: the ``grpc.StatusCode``.
        message: the server's message.
        field_violations: ``(field, description)`` pairs from a google.rpc.BadRequest.
    """

    def __init__(self, code: grpc.StatusCode, message: str, field_violations: list[tuple[str, str]]):
        self.code, self.message, self.field_violations = code, message, field_violations
        super().__init__(f"{code.name}: {message}")

    @classmethod
    def from_rpc_error(cls, err: grpc.RpcError) -> "ArmPoseRpcError":
        violations: list[tuple[str, str]] = []
        status = rpc_status.from_call(err) if hasattr(err, "trailing_metadata") else None
        if status is not None:
            for detail in status.details:
                if detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
                    br = error_details_pb2.BadRequest()
                    detail.Unpack(br)
                    violations += [(v.field, v.description) for v in br.field_violations]
        return cls(err.code(), err.details() or "", violations)


@dataclass
class FrameChunk:
    """Frames of a TrackSequence chunk (arrays over n frames; see ``solve_batch``)."""

    elbow_px: np.ndarray
    wrist_px: np.ndarray
    timestamps_s: np.ndarray
    shoulder_in_camera_m: np.ndarray | None = None
    shoulder_px: np.ndarray | None = None
    shoulder_depth_m: np.ndarray | float | None = None
    upper_arm_m: np.ndarray | float | None = None
    forearm_m: np.ndarray | float | None = None
    rotation_camera_body: np.ndarray | None = None
    elbow_confidence: np.ndarray | None = None
    wrist_confidence: np.ndarray | None = None


def _frames_proto(msg, packed: bool = False, **values) -> None:
    for name, value in values.items():
        if value is not None:
            arrays.to_proto(getattr(msg, name), value, packed)


def _rotation(msg, value) -> None:
    if value is not None:
        msg.row_major[:] = np.asarray(value, dtype=float).ravel().tolist()


def _errors(msgs) -> list[FrameError]:
    return [FrameError(e.frame_index, e.field, e.reason) for e in msgs]


_BATCH = {f.name: f.number for f in api.SolveBatchResponse.DESCRIPTOR.fields}


def _batch_result(raw: bytes) -> BatchResult:
    """A SolveBatchResponse read from its wire bytes (arrays are views of ``raw``)."""
    status, span, errors = np.zeros(0, "<i4"), None, []
    for number, wire, value in arrays.fields(raw):
        if wire != 2:
            continue
        if number == _BATCH["status"]:
            status = arrays.from_wire(raw, value, pb.Int32Array)
        elif number == _BATCH["candidates"]:
            span = value
        elif number == _BATCH["errors"]:
            e = pb.FrameError.FromString(raw[value[0]:value[1]])
            errors.append(FrameError(e.frame_index, e.field, e.reason))
    return BatchResult(status=status, candidates=CandidateArrays.from_wire(raw, span), errors=errors)


class ArmPoseClient:
    """Connection to an ArmPose server.

    Args:
        target: ``host:port``.
        timeout_s: default deadline of every call [s] (None: no deadline).
        credentials: ``grpc.ChannelCredentials`` for TLS
            (:func:`armpose_client.credentials.tls_credentials`); None = plaintext.
        token: bearer token sent as ``authorization: Bearer <token>`` on every call
            (servers started with ``--token-file``); None = none.
        options: extra channel options, e.g. ``[("grpc.max_receive_message_length", n)]``.
            Default message limits: 64 MiB each way.
    """

    def __init__(self, target: str, timeout_s: float | None = 30.0,
                 credentials: grpc.ChannelCredentials | None = None,
                 options: Iterable[tuple[str, object]] | None = None, token: str | None = None) -> None:
        merged = {"grpc.max_receive_message_length": 64 * 1024 * 1024,
                  "grpc.max_send_message_length": 64 * 1024 * 1024}
        merged.update(dict(options or []))
        opts = list(merged.items())
        self.target = target
        self.timeout_s = timeout_s
        self._metadata = token_metadata(token)
        self.channel = (grpc.secure_channel(target, credentials, options=opts) if credentials is not None
                        else grpc.insecure_channel(target, options=opts))
        self.stub = api_grpc.ArmPoseStub(self.channel)
        # SolveBatch answers are read from their wire bytes (zero-copy numpy views).
        self._solve_batch_raw = self.channel.unary_unary(
            "/armpose.v1.ArmPose/SolveBatch", request_serializer=api.SolveBatchRequest.SerializeToString,
            response_deserializer=None)
        self._health = health_pb2_grpc.HealthStub(self.channel)

    def close(self) -> None:
        """Close the channel."""
        self.channel.close()

    def __enter__(self) -> "ArmPoseClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @classmethod
    def replicas(cls, replicas: str | Iterable[str], *, max_attempts: int = 4, **kwargs) -> "ArmPoseClient":
        """A client balancing over several replicas with gRPC ``round_robin``, retrying the
        idempotent unary calls on UNAVAILABLE (:mod:`armpose_client.balancing`).

        Args:
            replicas: ``["127.0.0.1:p1", "127.0.0.1:p2", ...]`` or one target such as
                ``"dns:///armpose-headless:50051"``.
            max_attempts: attempts per unary call, the first included (2..5).
            kwargs: as for the constructor (``timeout_s``, ``credentials``, ``options``...).
        """
        from armpose_client.balancing import channel_options, replicas_target

        target = replicas_target(replicas if isinstance(replicas, str) else list(replicas))
        options = channel_options(max_attempts) + list(kwargs.pop("options", None) or [])
        return cls(target, options=options, **kwargs)

    def _call(self, rpc, request, timeout_s):
        try:
            return rpc(request, timeout=self.timeout_s if timeout_s is None else timeout_s, metadata=self._metadata)
        except grpc.RpcError as err:
            raise ArmPoseRpcError.from_rpc_error(err) from None

    # --- service health and model --------------------------------------------------

    def health(self, service: str = "", timeout_s: float | None = None) -> str:
        """Health status name of ``service`` ("" = the server): "SERVING", "NOT_SERVING"..."""
        resp = self._call(self._health.Check, health_pb2.HealthCheckRequest(service=service), timeout_s)
        return health_pb2.HealthCheckResponse.ServingStatus.Name(resp.status)

    def get_model(self, timeout_s: float | None = None) -> ModelInfo:
        """The server's arm model."""
        m = self._call(self.stub.GetModel, api.GetModelRequest(), timeout_s).model
        rows = [JointInfo(r.name, r.alpha_rad, r.a_m, r.r_m, r.revolute, r.theta_offset_rad, r.lower_rad,
                          r.upper_rad, r.velocity_limit_rad_s, r.acceleration_limit_rad_s2) for r in m.rows]
        return ModelInfo(name=m.name, upper_arm_m=m.upper_arm_m, forearm_m=m.forearm_m, rows=rows,
                         comfort_q_rad=np.array(m.comfort_q_rad),
                         rotation_torso_base=np.array(m.rotation_torso_base.row_major).reshape(3, 3),
                         urdf=m.urdf, modeled_side=pb.ArmSide.Name(m.modeled_side), source=m.source)

    def forward_kinematics(self, q_rad, upper_arm_m: float | None = None, forearm_m: float | None = None,
                           timeout_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and wrist (3,) in the torso frame [m] for q (4,) [rad]."""
        req = api.ForwardKinematicsRequest(joint_angles_rad=np.asarray(q_rad, float).ravel().tolist(),
                                           upper_arm_m=upper_arm_m, forearm_m=forearm_m)
        r = self._call(self.stub.ForwardKinematics, req, timeout_s)
        vec = lambda v: np.array([v.x, v.y, v.z])  # noqa: E731
        return vec(r.elbow_in_torso_m), vec(r.wrist_in_torso_m)

    def jacobian(self, q_rad, upper_arm_m: float | None = None, forearm_m: float | None = None,
                 timeout_s: float | None = None) -> np.ndarray:
        """(6, 4) stacked linear Jacobian of elbow (rows 0-2) and wrist, torso axes [m/rad]."""
        req = api.JacobianRequest(joint_angles_rad=np.asarray(q_rad, float).ravel().tolist(),
                                  upper_arm_m=upper_arm_m, forearm_m=forearm_m)
        r = self._call(self.stub.Jacobian, req, timeout_s)
        return np.array(r.jacobian).reshape(r.rows, r.cols)

    # --- solving -------------------------------------------------------------------

    def solve_frame(self, camera: Camera, elbow_px, wrist_px, *, shoulder_in_camera_m=None, shoulder_px=None,
                    shoulder_depth_m: float | None = None, elbow_confidence: float | None = None,
                    wrist_confidence: float | None = None, side: str = "right", upper_arm_m: float | None = None,
                    forearm_m: float | None = None, rotation_camera_body=None, options: SolveOptions | None = None,
                    best_only: bool = False, timeout_s: float | None = None) -> FrameResult:
        """Solve one frame. The shoulder: ``shoulder_in_camera_m`` (3,) [m], or
        ``shoulder_px`` (2,) with ``shoulder_depth_m`` (depth mode) or without (scale-free)."""
        req = api.SolveFrameRequest(camera=camera.to_proto(), side=SIDES[side], upper_arm_m=upper_arm_m,
                                    forearm_m=forearm_m, options=(options or SolveOptions()).to_proto(),
                                    selection=pb.CANDIDATE_SELECTION_BEST_ONLY if best_only
                                    else pb.CANDIDATE_SELECTION_ALL)
        req.elbow.u_px, req.elbow.v_px = (float(v) for v in elbow_px)
        req.wrist.u_px, req.wrist.v_px = (float(v) for v in wrist_px)
        if elbow_confidence is not None:
            req.elbow.confidence = elbow_confidence
        if wrist_confidence is not None:
            req.wrist.confidence = wrist_confidence
        if shoulder_in_camera_m is not None:
            p = req.shoulder.position_in_camera_m
            p.x, p.y, p.z = (float(v) for v in shoulder_in_camera_m)
        elif shoulder_px is not None and shoulder_depth_m is not None:
            d = req.shoulder.depth
            d.u_px, d.v_px, d.depth_m = float(shoulder_px[0]), float(shoulder_px[1]), float(shoulder_depth_m)
        elif shoulder_px is not None:
            req.shoulder.scale_free.u_px, req.shoulder.scale_free.v_px = (float(v) for v in shoulder_px)
        _rotation(req.rotation_camera_body, rotation_camera_body)
        resp = self._call(self.stub.SolveFrame, req, timeout_s)
        return FrameResult(FrameStatus(resp.status), [Candidate.from_proto(c) for c in resp.candidates])

    def solve_batch(self, camera: Camera, elbow_px, wrist_px, *, shoulder_in_camera_m=None, shoulder_px=None,
                    shoulder_depth_m=None, upper_arm_m=None, forearm_m=None, rotation_camera_body=None,
                    elbow_confidence=None, wrist_confidence=None, side: str = "right",
                    options: SolveOptions | None = None, best_only: bool = False, packed: bool = False,
                    timeout_s: float | None = None) -> BatchResult:
        """Solve N frames given as arrays: elbow_px, wrist_px (N, 2) [px]; the shoulder
        (N, 3)/(3,) [m], or shoulder_px (N, 2)/(2,) with optional depths (N,)/scalar [m];
        lengths (N,)/scalar [m]; rotations (N, 3, 3)/(3, 3); confidences (N,)/scalar.
        ``packed`` sends and asks for packed repeated doubles instead of raw bytes."""
        req = api.SolveBatchRequest(camera=camera.to_proto(), side=SIDES[side],
                                    options=(options or SolveOptions()).to_proto(),
                                    selection=pb.CANDIDATE_SELECTION_BEST_ONLY if best_only
                                    else pb.CANDIDATE_SELECTION_ALL,
                                    response_encoding=pb.ARRAY_ENCODING_PACKED if packed else pb.ARRAY_ENCODING_BYTES)
        _frames_proto(req.frames, packed, elbow_px=elbow_px, wrist_px=wrist_px,
                      shoulder_in_camera_m=shoulder_in_camera_m, shoulder_px=shoulder_px,
                      shoulder_depth_m=shoulder_depth_m, upper_arm_m=upper_arm_m, forearm_m=forearm_m,
                      rotation_camera_body=rotation_camera_body, elbow_confidence=elbow_confidence,
                      wrist_confidence=wrist_confidence)
        return _batch_result(self._call(self._solve_batch_raw, req, timeout_s))

    def track(self, camera: Camera, chunks: Iterable[FrameChunk | Mapping], *, side: str = "right",
              decoder: str = "viterbi", lag_frames: int | None = None, upper_arm_m: float | None = None,
              forearm_m: float | None = None, rotation_camera_body=None, options: SolveOptions | None = None,
              best_only: bool = False, packed: bool = False, timeout_s: float | None = None
              ) -> Iterator[TrackResult]:
        """Run one TrackSequence session: send ``chunks`` (FrameChunk or dicts of the same
        fields), yield one :class:`TrackResult` per server message (one per chunk, plus a
        last one with the remaining final rows)."""
        config = api.TrackConfig(camera=camera.to_proto(), side=SIDES[side], decoder=decoder,
                                 lag_frames=lag_frames, upper_arm_m=upper_arm_m, forearm_m=forearm_m,
                                 options=(options or SolveOptions()).to_proto(),
                                 selection=pb.CANDIDATE_SELECTION_BEST_ONLY if best_only
                                 else pb.CANDIDATE_SELECTION_ALL,
                                 response_encoding=pb.ARRAY_ENCODING_PACKED if packed else pb.ARRAY_ENCODING_BYTES)
        _rotation(config.rotation_camera_body, rotation_camera_body)

        def requests():
            first = True
            for chunk in chunks:
                values = chunk.__dict__ if isinstance(chunk, FrameChunk) else dict(chunk)
                req = api.TrackSequenceRequest(config=config) if first else api.TrackSequenceRequest()
                _frames_proto(req.frames, packed, **values)
                first = False
                yield req
            if first:
                yield api.TrackSequenceRequest(config=config)

        call = self.stub.TrackSequence(requests(), timeout=self.timeout_s if timeout_s is None else timeout_s,
                                       metadata=self._metadata)
        try:
            for r in call:
                yield TrackResult(
                    frame_index=arrays.from_proto(r.frame_index), timestamps_s=arrays.from_proto(r.timestamps_s),
                    is_final=arrays.from_proto(r.is_final).astype(bool), status=arrays.from_proto(r.status),
                    chosen_slot=arrays.from_proto(r.chosen_slot),
                    candidates=CandidateArrays.from_proto(r.candidates), errors=_errors(r.errors),
                    decoder=r.session.decoder, lag_frames=r.session.lag_frames)
        except grpc.RpcError as err:
            raise ArmPoseRpcError.from_rpc_error(err) from None

    def track_body(self, camera: Camera, joints, points_px, confidence, timestamps_s=None, **hints):
        """Whole-body keypoints to the scene and both arms (``armpose.v1.ArmPoseScene``;
        arguments in :func:`armpose_client.scene.track_body`)."""
        from armpose_client.scene import track_body

        return track_body(self, camera, joints, points_px, confidence, timestamps_s, **hints)

    def check_motion(self, timestamps_s, joint_angles_rad=None, elbow_in_torso_m=None, wrist_in_torso_m=None, *,
                     upper_arm_m: float | None = None, forearm_m: float | None = None, smoothing_window: int = 0,
                     singular_threshold: float | None = None, timeout_s: float | None = None) -> MotionResult:
        """Joint velocities/accelerations and violations of a trajectory: timestamps (T,) [s]
        with q (T, 4) [rad], or elbow and wrist (T, 3) in the torso frame [m]."""
        req = api.CheckMotionRequest(upper_arm_m=upper_arm_m, forearm_m=forearm_m,
                                     smoothing_window=smoothing_window, singular_threshold=singular_threshold)
        _frames_proto(req, timestamps_s=timestamps_s, joint_angles_rad=joint_angles_rad,
                      elbow_in_torso_m=elbow_in_torso_m, wrist_in_torso_m=wrist_in_torso_m)
        r = self._call(self.stub.CheckMotion, req, timeout_s)
        kinds = {api.VIOLATION_KIND_VELOCITY: "velocity", api.VIOLATION_KIND_ACCELERATION: "acceleration"}
        return MotionResult(
            velocity_rad_s=arrays.from_proto(r.velocity_rad_s),
            acceleration_rad_s2=arrays.from_proto(r.acceleration_rad_s2),
            velocity_violation=arrays.from_proto(r.velocity_violation).astype(bool),
            acceleration_violation=arrays.from_proto(r.acceleration_violation).astype(bool),
            singular=arrays.from_proto(r.singular).astype(bool),
            min_singular_value=arrays.from_proto(r.min_singular_value),
            violations=[Violation(v.frame_index, v.joint_index, kinds.get(v.kind, ""), v.value, v.limit)
                        for v in r.violations])
