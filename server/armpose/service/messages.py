"""proto messages <-> core types: camera, options, side, lengths, rotation, shoulder,
one frame (SolveFrame), candidates.

Every reader raises :class:`armpose.InvalidInputError` whose ``field`` is the path in
the request; readers of nested messages take the path prefix (``config.camera`` inside
TrackSequence). Enum values outside the proto's declared ones are refused.
"""

from __future__ import annotations

import math

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.frames import FACING_CAMERA
from armpose.solver.inputs import MAX_DISTANCE_M, MAX_PIXEL_PX, MAX_SEGMENT_M, MIN_SEGMENT_M, SolveOptions, check_rotation
from armpose.request import Frame, Shoulder
from armpose.solver.solution import Candidate
from armpose_proto.v1 import types_pb2 as pb

SIDES = {pb.ARM_SIDE_UNSPECIFIED: "right", pb.ARM_SIDE_RIGHT: "right", pb.ARM_SIDE_LEFT: "left"}
ROOTS = {"near": pb.ROOT_NEAR, "far": pb.ROOT_FAR}
COST_NAMES = ("limit", "comfort", "geometry", "motion", "total")
OPTION_NAMES = tuple(SolveOptions.__dataclass_fields__)

# --- request parts ------------------------------------------------------------------

def camera_from_proto(msg, field: str = "camera") -> Camera:
    """Core camera from a ``Camera`` message (raises naming ``camera.fx_px`` etc.)."""
    names = {"fx": "fx_px", "fy": "fy_px", "cx": "cx_px", "cy": "cy_px", "skew": "skew_px",
             "width": "width_px", "distortion": "distortion"}
    try:
        return Camera(fx_px=msg.fx_px, fy_px=msg.fy_px, cx_px=msg.cx_px, cy_px=msg.cy_px, skew_px=msg.skew_px,
                      distortion=tuple(msg.distortion), width_px=int(msg.width_px), height_px=int(msg.height_px))
    except InvalidInputError as exc:
        leaf = exc.field.rsplit(".", 1)[-1]
        raise InvalidInputError(f"{field}.{names.get(leaf, leaf)}", exc.reason) from exc


def options_from_proto(msg, field: str = "options") -> SolveOptions:
    """Core options; absent fields keep their defaults."""
    values = {}
    for fd in msg.DESCRIPTOR.fields:
        if fd.name in OPTION_NAMES and (msg.HasField(fd.name) if fd.has_presence else getattr(msg, fd.name)):
            values[fd.name] = getattr(msg, fd.name)
    options = SolveOptions(**values)
    options.validate(field)
    return options


def side_from_proto(value: int, field: str = "side") -> str:
    """``"right"`` or ``"left"``."""
    if value not in SIDES:
        raise InvalidInputError(field, f"unknown ArmSide value {value}")
    return SIDES[value]


def rotation_from_proto(msg, field: str) -> np.ndarray | None:
    """(3, 3) rotation from a ``Rotation3`` (None when empty)."""
    if not len(msg.row_major):
        return None
    if len(msg.row_major) != 9:
        raise InvalidInputError(f"{field}.row_major", f"must hold 9 values (row-major 3x3), got {len(msg.row_major)}")
    return check_rotation(np.array(msg.row_major, dtype=float), f"{field}.row_major")


def optional_length(msg, name: str, field: str | None = None) -> float | None:
    """An ``optional double`` segment length [m] (None when absent), in the core's range
    [MIN_SEGMENT_M, MAX_SEGMENT_M]."""
    if not msg.HasField(name):
        return None
    value = getattr(msg, name)
    if not (MIN_SEGMENT_M <= value <= MAX_SEGMENT_M):
        raise InvalidInputError(field or name, f"must be a segment length in [{MIN_SEGMENT_M:g}, "
                                f"{MAX_SEGMENT_M:g}] m, got {value!r}")
    return float(value)


def shoulder_from_proto(msg, field: str = "shoulder") -> Shoulder:
    """Core shoulder from the ``Shoulder`` oneof."""
    mode = msg.WhichOneof("mode")
    if mode == "position_in_camera_m":
        p = msg.position_in_camera_m
        return Shoulder("position", position_in_camera_m=np.array([p.x, p.y, p.z]))
    if mode == "depth":
        return Shoulder("depth", pixel_px=np.array([msg.depth.u_px, msg.depth.v_px]), depth_m=msg.depth.depth_m)
    if mode == "scale_free":
        return Shoulder("scale_free", pixel_px=np.array([msg.scale_free.u_px, msg.scale_free.v_px]))
    raise InvalidInputError(field, "required: set one of position_in_camera_m, depth, scale_free")


def frame_from_proto(req) -> Frame:
    """Core frame of a ``SolveFrameRequest``."""
    for name in ("elbow", "wrist"):
        if not req.HasField(name):
            raise InvalidInputError(name, "required")
    return Frame(
        elbow_px=np.array([req.elbow.u_px, req.elbow.v_px]),
        wrist_px=np.array([req.wrist.u_px, req.wrist.v_px]),
        shoulder=shoulder_from_proto(req.shoulder),
        elbow_confidence=req.elbow.confidence if req.elbow.HasField("confidence") else 1.0,
        wrist_confidence=req.wrist.confidence if req.wrist.HasField("confidence") else 1.0,
    )


# Core field names of a single frame -> SolveFrameRequest field paths.
FRAME_FIELDS = {
    "elbow_px": "elbow", "wrist_px": "wrist", "elbow_confidence": "elbow.confidence",
    "wrist_confidence": "wrist.confidence", "R_camera_body": "rotation_camera_body",
    "shoulder.pixel_px": "shoulder", "shoulder.depth_m": "shoulder.depth.depth_m",
    "shoulder.position_in_camera_m": "shoulder.position_in_camera_m",
}


def frame_field(core_field: str, shoulder_mode: str | None) -> str:
    """The SolveFrameRequest path of a core field name."""
    if core_field == "shoulder.pixel_px" and shoulder_mode:
        return f"shoulder.{shoulder_mode}"
    return FRAME_FIELDS.get(core_field, core_field)


# --- answers ------------------------------------------------------------------------

def _vec3(msg, v) -> None:
    msg.x, msg.y, msg.z = float(v[0]), float(v[1]), float(v[2])


def candidate_to_proto(c: Candidate, msg) -> None:
    """Fill a ``Candidate`` message from a core candidate."""
    msg.slot = c.slot
    msg.elbow_root = ROOTS[c.elbow_root]
    msg.wrist_root = ROOTS[c.wrist_root]
    _vec3(msg.elbow_in_camera_m, c.elbow_in_camera_m)
    _vec3(msg.wrist_in_camera_m, c.wrist_in_camera_m)
    _vec3(msg.elbow_in_torso_m, c.elbow_in_torso_m)
    _vec3(msg.wrist_in_torso_m, c.wrist_in_torso_m)
    msg.joint_angles_rad[:] = c.joint_angles_rad.tolist()
    msg.ik_branch = c.ik_branch
    msg.limit_distance_rad[:] = c.limit_distance_rad.tolist()
    msg.flags = c.flags
    msg.elbow_miss_m, msg.wrist_miss_m = c.elbow_miss_m, c.wrist_miss_m
    msg.elbow_incidence, msg.wrist_incidence = c.elbow_incidence, c.wrist_incidence
    for name in COST_NAMES:
        setattr(msg.cost, name, c.cost[name])
    msg.plausible = c.plausible
    if c.elbow_covariance_m2 is not None:
        msg.elbow_covariance_m2[:] = np.asarray(c.elbow_covariance_m2).ravel().tolist()
    if c.wrist_covariance_m2 is not None:
        msg.wrist_covariance_m2[:] = np.asarray(c.wrist_covariance_m2).ravel().tolist()


# --- SolveFrame without per-frame dataclasses ------------------------------------------

# The default torso rotation as one frame's (1, 3, 3), read-only: shared by every call.
_FACING_CAMERA_1 = FACING_CAMERA[None].copy()
_FACING_CAMERA_1.flags.writeable = False


def frame_input(req, camera: Camera, side: str, upper_arm_m: float, forearm_m: float,
                rotation: np.ndarray | None):
    """The one-frame :class:`armpose.BatchInput` of a ``SolveFrameRequest`` built directly
    from the message, or None when a value is not finite or the depth is bad (the caller
    then takes the ``SolveRequest`` path, which names the bad field exactly as before).
    Raises like :func:`frame_from_proto` for missing fields.

    ``rotation`` is (3, 3) or None; every per-frame array is a view of one small array
    (or of the read-only rotation): one allocation instead of eight.
    """
    from armpose.solver.inputs import BatchInput, shoulder_from_depth

    for name in ("elbow", "wrist"):
        if not req.HasField(name):
            raise InvalidInputError(name, "required")
    sh = req.shoulder
    mode = sh.WhichOneof("mode")
    e, w = req.elbow, req.wrist
    if mode == "position_in_camera_m":
        p = sh.position_in_camera_m
        shoulder = [p.x, p.y, p.z]
    elif mode == "depth":
        d = sh.depth
        shoulder, depth = [d.u_px, d.v_px], d.depth_m
        if not (0 < depth <= MAX_DISTANCE_M):  # (NaN too) the reference path names it
            return None
    elif mode == "scale_free":
        shoulder, depth = [sh.scale_free.u_px, sh.scale_free.v_px], 1.0
    else:
        raise InvalidInputError("shoulder", "required: set one of position_in_camera_m, depth, scale_free")
    keypoints = [e.u_px, e.v_px, w.u_px, w.v_px]
    if not (all(map(math.isfinite, keypoints)) and all(map(math.isfinite, shoulder))):
        return None
    if mode != "position_in_camera_m" and max(map(abs, shoulder)) > MAX_PIXEL_PX:
        return None
    if mode != "position_in_camera_m":
        shoulder = shoulder_from_depth(camera, np.array([shoulder]), depth)[0].tolist()
    # Columns: elbow u v, wrist u v, shoulder x y z, l1, l2, elbow and wrist confidence.
    row = np.array([keypoints + shoulder + [float(upper_arm_m), float(forearm_m),
                                             e.confidence if e.HasField("confidence") else 1.0,
                                             w.confidence if w.HasField("confidence") else 1.0]])
    return BatchInput(
        camera=camera, elbow_px=row[:, 0:2], wrist_px=row[:, 2:4], shoulder_in_camera_m=row[:, 4:7],
        upper_arm_m=row[:, 7], forearm_m=row[:, 8],
        R_camera_body=_FACING_CAMERA_1 if rotation is None else rotation[None],
        elbow_confidence=row[:, 9], wrist_confidence=row[:, 10], side=side)
