"""The client side of ``armpose.v1.ArmPoseScene``: whole-body 2D keypoints in, the
estimated scene and both arms' postures out (docs/TRACK.md, "Over gRPC").

Example:
    >>> with ArmPoseClient("127.0.0.1:50051") as client:                 # doctest: +SKIP
    ...     res = client.track_body(cam, joints, points_px, confidence, height_m=1.75)
    ...     res.arms["right"].elbow_in_camera_m.shape                      # (N, 3)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose_proto.v1 import scene_service_pb2 as scene_pb
from armpose_proto.v1 import scene_service_pb2_grpc as scene_grpc
from armpose_proto.v1 import types_pb2 as pb

SIDE_NAMES = {pb.ARM_SIDE_RIGHT: "right", pb.ARM_SIDE_LEFT: "left"}


@dataclass
class ArmTrackResult:
    """One arm over N frames (arrays; NaN / −1 where a frame has no posture)."""

    shoulder_in_camera_m: np.ndarray   # (N, 3) [m]
    shoulder_depth_std_m: np.ndarray   # (N,) [m]
    elbow_in_camera_m: np.ndarray      # (N, 3) [m]
    wrist_in_camera_m: np.ndarray      # (N, 3) [m]
    joint_angles_rad: np.ndarray       # (N, 4) [rad]
    chosen_slot: np.ndarray            # (N,) int
    status: np.ndarray                 # (N,) FrameStatus numbers
    reason: list[str]                  # (N,) "" where a posture was chosen
    plausible: np.ndarray              # (N,) bool
    upper_arm_m: float
    upper_arm_std_m: float
    forearm_m: float
    forearm_std_m: float
    lengths_method: str


@dataclass
class BodyTrackResult:
    """The scene and the arms of a TrackBody answer."""

    timestamps_s: np.ndarray   # (N,) [s]
    R_camera_body: np.ndarray  # (N, 3, 3)
    R_std_deg: np.ndarray      # (N,) [deg]
    yaw_deg: np.ndarray        # (N,) [deg]
    swapped: np.ndarray        # (N,) bit masks: shoulders, elbows, wrists, hips
    pixel_sigma_px: float
    used: dict[str, str]
    arms: dict[str, ArmTrackResult]


def track_body(client, camera, joints, points_px, confidence, timestamps_s=None, *, timeout_s=None,
               **hints) -> BodyTrackResult:
    """Send one person's keypoints and what is known (arguments: :func:`track_body_request`);
    return the server's scene estimate and arm postures. Raises
    :class:`armpose_client.ArmPoseRpcError`."""
    request = track_body_request(camera, joints, points_px, confidence, timestamps_s, **hints)
    reply = client._call(scene_grpc.ArmPoseSceneStub(client.channel).TrackBody, request, timeout_s)
    return from_proto(reply)


def track_body_request(camera, joints, points_px, confidence, timestamps_s=None, *, height_m=None,
                       shoulder_width_m=None, depth_m=None, reference_frame=None, pixel_sigma_px=None, fps=None,
                       up_in_camera=None, R_camera_world=None, t_camera_world_m=None, up_in_world=None,
                       on_floor=False, lengths_m=None, sides=("right", "left"),
                       method="viterbi", ranking="") -> scene_pb.TrackBodyRequest:
    """The ``TrackBodyRequest`` of one person's keypoints (``points_px`` (N, J, 2) [px], NaN
    where absent; ``confidence`` (N, J); ``joints``: the J canonical names) and what is
    known (``lengths_m``: side -> (upper arm, forearm) [m] when measured; the rest as in
    ``SceneHints`` / ``CameraPose`` of scene_service.proto; ``ranking`` "" = the server's
    default, "adapted")."""
    points = np.asarray(points_px, dtype=float)
    n = points.shape[0]
    body = scene_pb.BodyKeypoints(joints=list(joints), frame_count=n, points_px=points.ravel().tolist(),
                                  confidence=np.asarray(confidence, dtype=float).ravel().tolist(),
                                  timestamps_s=[] if timestamps_s is None else list(map(float, timestamps_s)))
    hints = scene_pb.SceneHints(on_floor=on_floor,
                                up_in_camera=[] if up_in_camera is None else list(map(float, up_in_camera)))
    for name, value in (("height_m", height_m), ("shoulder_width_m", shoulder_width_m), ("depth_m", depth_m),
                        ("reference_frame", reference_frame), ("pixel_sigma_px", pixel_sigma_px), ("fps", fps)):
        if value is not None:
            setattr(hints, name, value)
    for side, (upper, fore) in (lengths_m or {}).items():
        getattr(hints, side).CopyFrom(scene_pb.KnownLengths(upper_arm_m=upper, forearm_m=fore))
    request = scene_pb.TrackBodyRequest(camera=camera.to_proto(), body=body, hints=hints, method=method,
                                        ranking=ranking,
                                        sides=[{"right": pb.ARM_SIDE_RIGHT, "left": pb.ARM_SIDE_LEFT}[s] for s in sides])
    if R_camera_world is not None:
        request.camera_pose.CopyFrom(scene_pb.CameraPose(
            r_camera_world=np.asarray(R_camera_world, float).ravel().tolist(),
            t_camera_world_m=np.asarray(t_camera_world_m, float).ravel().tolist(),
            up_in_world=[] if up_in_world is None else list(map(float, up_in_world))))
    return request


def from_proto(reply: scene_pb.TrackBodyResponse) -> BodyTrackResult:
    """Arrays of a ``TrackBodyResponse`` (layouts in scene_service.proto)."""
    n = reply.frame_count
    arr = lambda values, *shape: np.asarray(values, dtype=float).reshape(n, *shape)  # noqa: E731
    arms = {}
    for a in reply.arms:
        arms[SIDE_NAMES[a.side]] = ArmTrackResult(
            arr(a.shoulder_in_camera_m, 3), np.asarray(a.shoulder_depth_std_m), arr(a.elbow_in_camera_m, 3),
            arr(a.wrist_in_camera_m, 3), arr(a.joint_angles_rad, 4), np.asarray(a.chosen_slot, int),
            np.asarray(a.status, int), list(a.reason), np.asarray(a.plausible, bool), a.upper_arm_m,
            a.upper_arm_std_m, a.forearm_m, a.forearm_std_m, a.lengths_method)
    return BodyTrackResult(np.asarray(reply.timestamps_s), arr(reply.r_camera_body, 3, 3), np.asarray(reply.r_std_deg),
                           np.asarray(reply.yaw_deg), np.asarray(reply.swapped, int), reply.pixel_sigma_px,
                           dict(reply.used), arms)
