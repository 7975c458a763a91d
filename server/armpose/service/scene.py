"""``armpose.v1.ArmPoseScene``: whole-body 2D keypoints in, the estimated scene and both
arms' postures out (proto/armpose/v1/scene_service.proto, docs/TRACK.md).

The handler converts the request into an :class:`armpose.body2d.BodyTrack`, a camera
(with its pose) and :class:`armpose.track.TrackOptions`, calls
:func:`armpose.track.run_track` and lays the result out as flat arrays. Every bad field is
INVALID_ARGUMENT naming it (``body.points_px``, ``hints.height_m``, …).
"""

from __future__ import annotations

from types import SimpleNamespace

import grpc
import numpy as np

from armpose.api import ArmPose
from armpose.body2d import BodyTrack
from armpose.errors import InvalidInputError
from armpose.prior.rankings import check_ranking
from armpose.scene import SceneHints
from armpose.scene.swaps import PAIRS
from armpose.sequence import METHODS
from armpose.service.messages import camera_from_proto
from armpose.service.requests import parse
from armpose.service.status import ResourceLimitError
from armpose.service.work import Worker
from armpose.track import TrackOptions, TrackResult, run_track
from armpose_proto.v1 import scene_service_pb2 as pb
from armpose_proto.v1 import types_pb2

SERVICE_NAME = pb.DESCRIPTOR.services_by_name["ArmPoseScene"].full_name  # "armpose.v1.ArmPoseScene"
SIDE_NAMES = {types_pb2.ARM_SIDE_RIGHT: "right", types_pb2.ARM_SIDE_LEFT: "left"}
SIDE_VALUES = {name: value for value, name in SIDE_NAMES.items()}
DEFAULT_MAX_FRAMES = 20_000


def _array(values, size: int, field: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size != size:
        raise InvalidInputError(field, f"must hold {size} values, got {arr.size}")
    return arr


def track_from_proto(msg, max_frames: int) -> BodyTrack:
    """The :class:`BodyTrack` of a ``BodyKeypoints`` message (fields named on error)."""
    n, joints = int(msg.frame_count), tuple(msg.joints)
    if n > max_frames:
        raise ResourceLimitError("max_frames", n, max_frames, "split the track")
    if not joints:
        raise InvalidInputError("body.joints", "is empty")
    repeated = sorted({j for j in joints if joints.count(j) > 1})
    if repeated:
        raise InvalidInputError("body.joints", f"names repeated: {repeated}")
    points = _array(msg.points_px, n * len(joints) * 2, "body.points_px").reshape(n, len(joints), 2)
    conf = _array(msg.confidence, n * len(joints), "body.confidence").reshape(n, len(joints))
    if not np.all((conf >= 0) & (conf <= 1)):
        raise InvalidInputError("body.confidence", "must be in [0, 1]")
    if np.isinf(points).any():
        raise InvalidInputError("body.points_px", "must be finite or NaN (absent)")
    times = _array(msg.timestamps_s, n, "body.timestamps_s") if len(msg.timestamps_s) else None
    if times is not None and not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0)):
        raise InvalidInputError("body.timestamps_s", "must be finite and strictly increasing")
    try:
        return BodyTrack(joints=joints, points_px=points, confidence=np.where(np.isfinite(points).all(-1), conf, 0.0),
                         frame_index=np.arange(n), timestamps_s=times, source="request")
    except InvalidInputError as exc:
        raise InvalidInputError(f"body.{exc.field}", exc.reason) from exc


def camera_pose_from_proto(request):
    """The camera, with its pose when ``camera_pose`` is set (armpose.scene.camera_geometry
    reads ``.camera``, ``.R_camera_world``, ``.t_camera_world_m``)."""
    camera = camera_from_proto(request.camera)
    if not request.HasField("camera_pose"):
        return SimpleNamespace(camera=camera, R_camera_world=None, t_camera_world_m=None), None
    pose = request.camera_pose
    rot = _array(pose.r_camera_world, 9, "camera_pose.r_camera_world").reshape(3, 3)
    t = _array(pose.t_camera_world_m, 3, "camera_pose.t_camera_world_m")
    up = _array(pose.up_in_world, 3, "camera_pose.up_in_world") if len(pose.up_in_world) else None
    return SimpleNamespace(camera=camera, R_camera_world=rot, t_camera_world_m=t), up


def hints_from_proto(msg, up_in_world) -> SceneHints:
    """:class:`SceneHints` of a ``SceneHints`` message (validated by the scene)."""
    opt = lambda name: getattr(msg, name) if msg.HasField(name) else None  # noqa: E731
    given = [name for name in ("height_m", "shoulder_width_m", "depth_m") if msg.HasField(name)]
    if len(given) > 1:
        raise InvalidInputError(f"hints.{given[1]}", f"give one scale hint, got {given}")
    lengths = {side: getattr(msg, side) for side in ("right", "left") if msg.HasField(side)}
    hints = SceneHints(height_m=opt("height_m"), shoulder_width_m=opt("shoulder_width_m"), depth_m=opt("depth_m"),
                       reference_frame=opt("reference_frame"), pixel_sigma_px=opt("pixel_sigma_px"),
                       on_floor=bool(msg.on_floor),
                       up_in_camera=_array(msg.up_in_camera, 3, "hints.up_in_camera") if len(msg.up_in_camera) else None,
                       upper_arm_m={s: v.upper_arm_m for s, v in lengths.items()} or None,
                       forearm_m={s: v.forearm_m for s, v in lengths.items()} or None)
    if msg.HasField("fps"):
        hints.fps = msg.fps
    if up_in_world is not None:
        hints.up_in_world = up_in_world
    return hints


def options_from_request(request) -> TrackOptions:
    sides = []
    for k, value in enumerate(request.sides):
        if value not in SIDE_NAMES:
            raise InvalidInputError(f"sides[{k}]", f"must be ARM_SIDE_RIGHT or ARM_SIDE_LEFT, got {value}")
        sides.append(SIDE_NAMES[value])
    method = request.method or "viterbi"
    if method not in METHODS:  # the request's own field name, not TrackOptions'
        raise InvalidInputError("method", f"must be one of {METHODS} (or empty), got {method!r}")
    ranking = check_ranking(request.ranking or "adapted", "ranking")
    _, up_in_world = camera_pose_from_proto(request)
    return TrackOptions(hints=hints_from_proto(request.hints, up_in_world), sides=tuple(sides) or ("right", "left"),
                        method=method, ranking=ranking)


def result_to_proto(result: TrackResult) -> pb.TrackBodyResponse:
    """The response's flat arrays (layouts in the .proto)."""
    scene = result.scene
    bits = (scene.swapped * (1 << np.arange(len(PAIRS)))).sum(axis=1)
    out = pb.TrackBodyResponse(frame_count=scene.n, timestamps_s=result.timestamps_s.tolist(),
                               r_camera_body=scene.R_camera_body.ravel().tolist(), r_std_deg=scene.R_std_deg.tolist(),
                               yaw_deg=scene.yaw_deg.tolist(), swapped=bits.astype(int).tolist(),
                               pixel_sigma_px=scene.pixel_sigma_px, used=scene.used)
    for side, arm in result.arms.items():
        elbow, wrist, q = arm.chosen_points()
        rows, slot = np.arange(arm.solution.n), np.where(arm.chosen >= 0, arm.chosen, 0)
        lengths = scene.lengths[side]
        out.arms.add(side=SIDE_VALUES[side], shoulder_in_camera_m=scene.shoulder_in_camera_m[side].ravel().tolist(),
                     shoulder_depth_std_m=scene.shoulder_depth_std_m[side].tolist(),
                     elbow_in_camera_m=elbow.ravel().tolist(), wrist_in_camera_m=wrist.ravel().tolist(),
                     joint_angles_rad=q.ravel().tolist(), chosen_slot=arm.chosen.astype(int).tolist(),
                     status=arm.solution.status.astype(int).tolist(), reason=arm.reasons,
                     plausible=(arm.solution.plausible[rows, slot] & (arm.chosen >= 0)).tolist(),
                     upper_arm_m=lengths.upper_arm_m, upper_arm_std_m=lengths.upper_arm_std_m,
                     forearm_m=lengths.forearm_m, forearm_std_m=lengths.forearm_std_m, lengths_method=lengths.method)
    return out


class SceneServicer:
    """The ``ArmPoseScene`` handlers (thin: parse, run_track, lay out). On the
    ``grpc.aio`` server: the request arrives as bytes; the work runs on the solver
    threads (``worker``); errors are mapped by the service's interceptors."""

    def __init__(self, arm: ArmPose, max_frames: int = DEFAULT_MAX_FRAMES, worker: Worker | None = None):
        self.arm = arm
        self.max_frames = max_frames
        self.worker = worker or Worker()

    def track_body(self, request: pb.TrackBodyRequest) -> pb.TrackBodyResponse:
        """The answer, or raises :class:`armpose.ArmPoseError` naming the field."""
        if not request.HasField("camera"):
            raise InvalidInputError("camera", "is required")
        if not request.HasField("body"):
            raise InvalidInputError("body", "is required")
        calibrated, _ = camera_pose_from_proto(request)
        track = track_from_proto(request.body, self.max_frames)
        try:
            result = run_track(track, calibrated, options_from_request(request), solver=self.arm)
        except InvalidInputError as exc:  # the scene names the track's fields; the request calls it body
            if exc.field.split(".")[0] != "track":
                raise
            raise InvalidInputError("body" + exc.field[len("track"):], exc.reason, exc.frame) from exc
        return result_to_proto(result)

    async def TrackBody(self, data: bytes, context):  # noqa: N802 (gRPC method name)
        request = parse(pb.TrackBodyRequest, data)
        stop = self.worker.stop_for(context)
        return await self.worker.run(self.worker.inline_frames + 1, stop, self.track_body, request)


def add_scene_servicer(servicer: SceneServicer, server) -> None:
    """Register ``servicer`` as ``armpose.v1.ArmPoseScene`` (raw-bytes requests, as
    :func:`armpose.service.servicer.add_servicer`)."""
    handler = grpc.unary_unary_rpc_method_handler(servicer.TrackBody, request_deserializer=None,
                                                  response_serializer=pb.TrackBodyResponse.SerializeToString)
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler(SERVICE_NAME, {"TrackBody": handler}),))
