"""Conversion between armpose.v1 messages and the core's numpy types.

Only conversion lives here: no solving, no gRPC. Every reader raises
:class:`armpose.InvalidInputError` whose ``field`` is the proto field path.

Convention:
    Arrays travel as ``Float64Array`` / ``Int32Array`` (shape + little-endian bytes or
    packed values, C order). Wire ``FrameStatus`` = core :class:`armpose.FrameStatus` + 1.
    Candidate arrays are ranked along axis 1 (best first), padded with slot -1.
    Answers on the hot paths (SolveFrame; SolveBatch and TrackSequence with raw-bytes
    arrays) are written as wire bytes (:class:`Wire`), which any protobuf parser reads
    as the message; tests hold them equal to the protobuf-built answers.
"""

from __future__ import annotations

import math
import operator
import struct

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import FACING_CAMERA, SolveOptions
from armpose.request import Frame, Shoulder
from armpose.solver.solution import SLOTS, BatchSolution, Candidate
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import types_pb2 as pb

SIDES = {pb.ARM_SIDE_UNSPECIFIED: "right", pb.ARM_SIDE_RIGHT: "right", pb.ARM_SIDE_LEFT: "left"}
ROOTS = {"near": pb.ROOT_NEAR, "far": pb.ROOT_FAR}
COST_NAMES = ("limit", "comfort", "geometry", "motion", "total")
OPTION_NAMES = tuple(SolveOptions.__dataclass_fields__)
# Bytes of one answered candidate / frame in CandidateArrays (for the size limit).
CANDIDATE_BYTES = 8 * (3 * 4 + 4 + 4 + 4 + 5) + 4 * 4 + 64
FRAME_BYTES = 2 * 4 + 32


# --- arrays -------------------------------------------------------------------------

def is_given(msg) -> bool:
    """True when a Float64Array / Int32Array holds any value."""
    return bool(msg.data) or len(msg.values) > 0 or len(msg.shape) > 0


def read_array(msg, field: str, dtype: str = "<f8") -> np.ndarray:
    """numpy view of a Float64Array (``<f8``) or Int32Array (``<i4``), shaped."""
    shape = tuple(int(s) for s in msg.shape)
    if msg.data:
        if len(msg.values):
            raise InvalidInputError(f"{field}.values", "give data or values, not both")
        itemsize = np.dtype(dtype).itemsize
        if len(msg.data) % itemsize:
            raise InvalidInputError(f"{field}.data", f"length {len(msg.data)} is not a multiple of {itemsize} bytes")
        arr = np.frombuffer(msg.data, dtype=dtype)
    else:
        arr = np.asarray(msg.values, dtype=dtype)
    expected = math.prod(shape) if shape else 1
    if arr.size != expected:
        raise InvalidInputError(f"{field}.shape", f"shape {list(shape)} needs {expected} values, got {arr.size}")
    return arr.reshape(shape)


def write_array(msg, arr: np.ndarray, packed: bool = False) -> None:
    """Fill a Float64Array / Int32Array from ``arr`` (bytes unless ``packed``)."""
    is_float = msg.DESCRIPTOR.name == "Float64Array"
    a = np.ascontiguousarray(arr, dtype="<f8" if is_float else "<i4")
    msg.shape[:] = a.shape
    if packed:
        msg.values[:] = a.ravel().tolist()
    else:
        msg.data = a.tobytes()


def per_frame(msg, field: str, n: int, item_shape: tuple, default) -> np.ndarray:
    """An array given per frame (N, *item) or shared (*item, or a scalar/(1,) when item is
    ``()``), broadcast to (N, *item); ``default`` (or raise when None) when absent."""
    if not is_given(msg):
        if default is None:
            raise InvalidInputError(field, "required")
        return repeat(np.asarray(default, dtype=float), n)
    arr = read_array(msg, field)
    if arr.shape == (n, *item_shape):
        return arr
    if arr.shape == item_shape or (item_shape == () and arr.shape == (1,)):
        return repeat(arr.reshape(item_shape), n)
    want = f"({n}, {', '.join(map(str, item_shape))})".replace(", )", ")")
    raise InvalidInputError(f"{field}.shape", f"must be {want} or {list(item_shape)}, got {list(arr.shape)}")


def repeat(value: np.ndarray, n: int) -> np.ndarray:
    """Read-only (n, *value.shape) view that repeats ``value`` with a zero stride, as
    ``np.broadcast_to`` does but at a tenth of its cost (called per field per chunk)."""
    v = value if value.flags.c_contiguous else value.copy()  # (ascontiguousarray makes 0-d 1-d)
    out = np.ndarray((n, *v.shape), v.dtype, v, 0, (0, *v.strides))
    out.flags.writeable = False
    return out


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
    rot = np.array(msg.row_major, dtype=float).reshape(3, 3)
    if not np.isfinite(rot).all():
        raise InvalidInputError(f"{field}.row_major", "must be finite")
    if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-6 or np.linalg.det(rot) < 0:
        raise InvalidInputError(f"{field}.row_major", "must be a proper rotation matrix (RᵀR = I, det = +1)")
    return rot


def optional_length(msg, name: str, field: str | None = None) -> float | None:
    """An ``optional double`` length [m] (None when absent); must be finite and > 0."""
    if not msg.HasField(name):
        return None
    value = getattr(msg, name)
    if not math.isfinite(value) or value <= 0:
        raise InvalidInputError(field or name, f"must be a finite length > 0 m, got {value!r}")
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


def ranked_slots(solution: BatchSolution, frames: np.ndarray, k: int,
                 chosen: np.ndarray | None = None) -> np.ndarray:
    """(M, k) slots of ``frames`` best first, -1 padded. With ``chosen`` (M,) and k = 1
    the chosen slot is used instead of the best-ranked one."""
    if chosen is not None and k == 1:
        return np.asarray(chosen, dtype=np.int64).reshape(-1, 1)
    return solution.order[frames, :k].astype(np.int64)


def candidate_arrays(solution: BatchSolution, frames: np.ndarray, slots: np.ndarray) -> dict[str, np.ndarray]:
    """Gather the candidate arrays of rows ``frames`` (M,) at ``slots`` (M, K), padding zeroed.

    One ``np.take`` per field over the flat (N·4, ...) view: only the M·K answered
    candidates are touched (BEST_ONLY reads a quarter of the solution), and each result
    already has its wire dtype (``<f8`` or ``<i4``), so encoding it is a single buffer.
    Padding (slot -1) is gathered from slot 0 and then zeroed through the integer index
    of the padded rows, computed once (a boolean mask per field cost 3x more).
    """
    slots = np.asarray(slots, dtype=np.int64)
    shape = slots.shape
    pad = slots < 0
    pad_rows = np.flatnonzero(pad) if pad.any() else None  # into the flat (M·K) outputs
    flat = (np.asarray(frames, dtype=np.int64)[:, None] * SLOTS + (np.where(pad, 0, slots) if pad_rows is not None
                                                                   else slots)).ravel()

    def take(a: np.ndarray, dtype=None) -> np.ndarray:
        out = np.take(a.reshape(-1, *a.shape[2:]), flat, axis=0)
        if dtype is not None and out.dtype != dtype:
            out = out.view(dtype) if out.dtype.itemsize == np.dtype(dtype).itemsize and out.dtype.kind in "iu" \
                else out.astype(dtype)
        if pad_rows is not None:
            out[pad_rows] = 0
        return out.reshape(*shape, *a.shape[2:])

    i4 = np.dtype("<i4")
    out = {
        "count": (~pad).sum(axis=1, dtype=i4),
        "slot": slots.astype(i4),
        "elbow_in_camera_m": take(solution.elbow_in_camera_m),
        "wrist_in_camera_m": take(solution.wrist_in_camera_m),
        "elbow_in_torso_m": take(solution.elbow_in_torso_m),
        "wrist_in_torso_m": take(solution.wrist_in_torso_m),
        "joint_angles_rad": take(solution.joint_angles_rad),
        "ik_branch": take(solution.ik_branch, i4),
        "limit_distance_rad": take(solution.limit_distance_rad),
        "flags": take(solution.flags, i4),  # uint32 bits as int32 (as the wire type)
        "elbow_miss_m": take(solution.elbow_miss_m),
        "wrist_miss_m": take(solution.wrist_miss_m),
        "elbow_incidence": take(solution.elbow_incidence),
        "wrist_incidence": take(solution.wrist_incidence),
        # (M, K, 5): limit, comfort, geometry, motion, total
        "cost": np.concatenate([take(solution.cost), take(solution.total_cost)[..., None]], axis=-1),
        "plausible": take(solution.plausible, i4),
    }
    if solution.elbow_covariance_m2 is not None:
        out["elbow_covariance_m2"] = take(solution.elbow_covariance_m2)
    if solution.wrist_covariance_m2 is not None:
        out["wrist_covariance_m2"] = take(solution.wrist_covariance_m2)
    return out


def concat_candidate_arrays(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Concatenate gathered candidate arrays along the row axis."""
    if len(parts) == 1:
        return parts[0]
    keys = set.intersection(*(set(p) for p in parts))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k in keys}


def fill_candidate_arrays(msg, arrays: dict[str, np.ndarray], k: int, packed: bool) -> None:
    """Fill a ``CandidateArrays`` message."""
    msg.candidates_per_frame = k
    for name, arr in arrays.items():
        write_array(getattr(msg, name), arr, packed)


def status_to_proto(status: np.ndarray) -> np.ndarray:
    """Core FrameStatus values -> wire FrameStatus values."""
    return status.astype(np.int32) + 1


def error_to_proto(err: InvalidInputError, msg, field_names: dict[str, str] | None = None, offset: int = 0) -> None:
    """Fill a ``FrameError`` from a per-frame core error."""
    msg.frame_index = int(err.frame or 0) + offset
    msg.field = (field_names or {}).get(err.field, err.field)
    msg.reason = err.reason


# --- frame arrays (SolveBatch, TrackSequence chunks) ----------------------------------

# Core per-frame field names -> FrameArrays field names (the "shoulder" entry is set per
# request from the shoulder mode used).
ARRAY_FIELDS = {"R_camera_body": "rotation_camera_body", "shoulder": "shoulder_in_camera_m"}


def frame_count(msg, field: str = "frames") -> int:
    """N of a ``FrameArrays`` (first dimension of elbow_px), checked > 0."""
    if not is_given(msg.elbow_px):
        raise InvalidInputError(f"{field}.elbow_px", "required")
    shape = tuple(msg.elbow_px.shape)
    if len(shape) != 2 or shape[1] != 2 or shape[0] == 0:
        raise InvalidInputError(f"{field}.elbow_px.shape", f"must be [N, 2] with N >= 1, got {list(shape)}")
    return int(shape[0])


def arrays_from_proto(msg, camera: Camera, n: int, upper_arm_m: float, forearm_m: float,
                      rotation: np.ndarray | None, field: str = "frames"
                      ) -> tuple[dict[str, np.ndarray], dict[int, InvalidInputError], dict[str, str]]:
    """Per-frame solver arrays of a ``FrameArrays`` with N = ``n`` frames.

    Returns:
        The arrays for :meth:`armpose.BatchInput.build`, the errors of frames whose
        shoulder cannot be resolved (their shoulder is NaN so the solver rejects them),
        and the core-to-wire field-name map for the solver's own per-frame errors.
    """
    f = f"{field}."
    elbow = read_array(msg.elbow_px, f + "elbow_px")
    if not is_given(msg.wrist_px):
        raise InvalidInputError(f + "wrist_px", "required")
    wrist = read_array(msg.wrist_px, f + "wrist_px")
    if wrist.shape != (n, 2):
        raise InvalidInputError(f + "wrist_px.shape", f"must be [{n}, 2] like elbow_px, got {list(wrist.shape)}")
    names = dict(ARRAY_FIELDS)
    pre: dict[int, InvalidInputError] = {}
    has_pos, has_px = is_given(msg.shoulder_in_camera_m), is_given(msg.shoulder_px)
    if has_pos == has_px:
        raise InvalidInputError(f + "shoulder_in_camera_m", "give exactly one of shoulder_in_camera_m and shoulder_px")
    if has_pos:
        if is_given(msg.shoulder_depth_m):
            raise InvalidInputError(f + "shoulder_depth_m", "only with shoulder_px")
        shoulder = per_frame(msg.shoulder_in_camera_m, f + "shoulder_in_camera_m", n, (3,), None)
    else:
        px = per_frame(msg.shoulder_px, f + "shoulder_px", n, (2,), None)
        depth = per_frame(msg.shoulder_depth_m, f + "shoulder_depth_m", n, (), 1.0)
        names["shoulder"] = "shoulder_px"
        shoulder = np.array(camera.pixels_to_rays(np.where(np.isfinite(px), px, 0.0)) * depth[:, None])
        for i in np.flatnonzero(~np.isfinite(px).all(axis=1)):
            pre[int(i)] = InvalidInputError("shoulder_px", "must be finite (got NaN or inf)", frame=int(i))
        with np.errstate(invalid="ignore"):
            bad_depth = ~(np.isfinite(depth) & (depth > 0))
        for i in np.flatnonzero(bad_depth):
            pre.setdefault(int(i), InvalidInputError("shoulder_depth_m", "must be a finite depth > 0 m", frame=int(i)))
        if pre:
            shoulder[list(pre)] = np.nan
    rot = per_frame(msg.rotation_camera_body, f + "rotation_camera_body", n, (3, 3),
                    FACING_CAMERA if rotation is None else rotation)
    arrays = {
        "elbow_px": elbow, "wrist_px": wrist, "shoulder_in_camera_m": shoulder,
        "upper_arm_m": per_frame(msg.upper_arm_m, f + "upper_arm_m", n, (), upper_arm_m),
        "forearm_m": per_frame(msg.forearm_m, f + "forearm_m", n, (), forearm_m),
        "R_camera_body": rot,
        "elbow_confidence": per_frame(msg.elbow_confidence, f + "elbow_confidence", n, (), 1.0),
        "wrist_confidence": per_frame(msg.wrist_confidence, f + "wrist_confidence", n, (), 1.0),
    }
    return arrays, pre, names


def merge_errors(solution: BatchSolution, pre: dict[int, InvalidInputError]) -> list[InvalidInputError]:
    """The solver's per-frame errors with the conversion errors taking precedence."""
    if not pre:
        return solution.errors
    merged = {e.frame: e for e in solution.errors}
    merged.update(pre)
    solution.status[list(pre)] = FrameStatus.INVALID_INPUT
    return [merged[i] for i in sorted(merged)]


# --- hand-built wire bytes (answers with raw-bytes arrays) ------------------------------

_SMALL_VARINTS = tuple(bytes((i,)) for i in range(0x80))


def _varint(n: int) -> bytes:
    if 0 <= n < 0x80:  # tags, small counts and enums: most calls
        return _SMALL_VARINTS[n]
    if 0x80 <= n < 0x4000:  # lengths of small messages
        return bytes((n & 0x7F | 0x80, n >> 7))
    out = bytearray()
    while n > 0x7F:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


class Wire:
    """A protobuf message written as a list of buffers, joined once when sent.

    Large arrays go in as numpy buffers (no ``tobytes``, no copy into the protobuf
    arena, no second copy by ``SerializeToString``): the only copy is the final join.
    Has ``SerializeToString`` and ``ByteSize`` so it stands in for the message it
    encodes wherever the server serializes an answer. Field numbers come from the
    message descriptors; the encoding is plain proto3 (defaults omitted, packed
    ``shape``), so any protobuf parser reads it as the real message.
    """

    __slots__ = ("parts", "size")

    def __init__(self) -> None:
        self.parts: list = []
        self.size = 0

    def _raw(self, buf, nbytes: int) -> None:
        self.parts.append(buf)
        self.size += nbytes

    def raw(self, data: bytes) -> None:
        """Bytes that are already wire format (whole fields)."""
        self._raw(data, len(data))

    def varint(self, number: int, value: int) -> None:
        """A uint32/uint64 field (omitted when 0, as proto3 does)."""
        if value:
            b = _varint(number << 3) + _varint(int(value))
            self._raw(b, len(b))

    def bytes_(self, number: int, buf, nbytes: int) -> None:
        """A bytes field from any contiguous buffer (omitted when empty)."""
        if nbytes:
            head = _varint(number << 3 | 2) + _varint(nbytes)
            self._raw(head, len(head))
            self._raw(buf, nbytes)

    def message(self, number: int, sub: "Wire") -> None:
        """A sub-message field (always written, even when empty)."""
        head = _varint(number << 3 | 2) + _varint(sub.size)
        self._raw(head, len(head))
        self.parts.extend(sub.parts)
        self.size += sub.size

    def serialized(self, number: int, msg) -> None:
        """A sub-message field from a protobuf message."""
        b = msg.SerializeToString()
        head = _varint(number << 3 | 2) + _varint(len(b))
        self._raw(head + b, len(head) + len(b))

    def SerializeToString(self) -> bytes:  # noqa: N802 - the protobuf name
        return b"".join(self.parts)

    def ByteSize(self) -> int:  # noqa: N802
        return self.size


_ARRAY_FIELDS = {f.name: f.number for f in pb.Float64Array.DESCRIPTOR.fields}
assert _ARRAY_FIELDS == {f.name: f.number for f in pb.Int32Array.DESCRIPTOR.fields}
_SHAPE_KEY = _varint(_ARRAY_FIELDS["shape"] << 3 | 2)  # packed repeated uint32
_DATA_KEY = _varint(_ARRAY_FIELDS["data"] << 3 | 2)


def array_wire(arr: np.ndarray, dtype: str) -> Wire:
    """A Float64Array (``<f8``) / Int32Array (``<i4``) with ``data`` bytes, as :class:`Wire`:
    one header (shape, data key and length) and the array's own buffer."""
    a = np.ascontiguousarray(arr, dtype=dtype)
    head = b""
    if a.ndim:
        shape = b"".join([_varint(int(d)) for d in a.shape])
        head = _SHAPE_KEY + _varint(len(shape)) + shape
    w = Wire()
    if a.nbytes:
        w.parts = [head + _DATA_KEY + _varint(a.nbytes), a]
        w.size = len(w.parts[0]) + a.nbytes
    elif head:
        w.parts, w.size = [head], len(head)
    return w


_CANDIDATE_FIELDS = {f.name: (f.number, "<f8" if f.message_type.name == "Float64Array" else "<i4")
                     for f in pb.CandidateArrays.DESCRIPTOR.fields if f.message_type is not None}
_K_FIELD = pb.CandidateArrays.DESCRIPTOR.fields_by_name["candidates_per_frame"].number


def candidate_arrays_wire(arrays: dict[str, np.ndarray], k: int) -> Wire:
    """A ``CandidateArrays`` (raw-bytes arrays) as :class:`Wire`, same content as
    :func:`fill_candidate_arrays` with ``packed=False``."""
    w = Wire()
    w.varint(_K_FIELD, k)
    for name, arr in arrays.items():
        number, dtype = _CANDIDATE_FIELDS[name]
        w.message(number, array_wire(arr, dtype))
    return w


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
        if not (math.isfinite(depth) and depth > 0):
            return None
    elif mode == "scale_free":
        shoulder, depth = [sh.scale_free.u_px, sh.scale_free.v_px], 1.0
    else:
        raise InvalidInputError("shoulder", "required: set one of position_in_camera_m, depth, scale_free")
    keypoints = [e.u_px, e.v_px, w.u_px, w.v_px]
    if not (all(map(math.isfinite, keypoints)) and all(map(math.isfinite, shoulder))):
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


class _Layout:
    """A message of fixed size written by one ``struct`` call (armpose.v1.Candidate parts).

    ``fields`` lists ``(name, kind)`` of ``message`` in field-number order. Kinds:
    ``"u"`` a varint below 128 (slot, enum, branch, bool), ``"d"`` a double, ``"vec3"`` a
    ``Vec3``, ``"cost"`` a ``CostParts``, ``"d4"``/``"d9"`` packed repeated doubles of that
    length. Every field is written, zeros too (proto3 parsers read an explicit zero as
    the default), so tags and lengths are constants and :meth:`pack` takes the values
    alone, in order: 1 per ``u``/``d``, 3 per ``vec3``, 5 per ``cost``, N per ``dN``.
    """

    _SUB = {"vec3": pb.Vec3, "cost": pb.CostParts}

    def __init__(self, message, fields: tuple[tuple[str, str], ...]) -> None:
        fmt, consts, order = ["<"], [], []   # order: where each struct argument comes from

        def const(data: bytes) -> None:
            fmt.append(f"{len(data)}s")
            order.append(len(consts))
            consts.append(data)

        def value(code: str) -> None:
            fmt.append(code)
            order.append(~self.n_values)     # resolved below, once the constants are counted
            self.n_values += 1

        self.n_values = 0
        numbers = {f.name: f.number for f in message.DESCRIPTOR.fields}
        for name, kind in fields:
            number = numbers[name]
            if kind in ("u", "d"):
                const(_varint(number << 3 | (0 if kind == "u" else 1)))
                value("B" if kind == "u" else "d")
            elif kind in self._SUB:                # a sub-message of doubles
                keys = [_varint(f.number << 3 | 1) for f in self._SUB[kind].DESCRIPTOR.fields]
                const(_varint(number << 3 | 2) + _varint(sum(len(key) + 8 for key in keys)))
                for key in keys:
                    const(key)
                    value("d")
            else:                                 # "dN": packed repeated double
                count = int(kind[1:])
                const(_varint(number << 3 | 2) + _varint(8 * count))
                for _ in range(count):
                    value("d")
        self._struct = struct.Struct("".join(fmt))
        self._consts = tuple(consts)
        self._order = operator.itemgetter(*(len(consts) + ~i if i < 0 else i for i in order))
        self.size = self._struct.size

    def pack(self, values: list) -> bytes:
        """The fields' wire bytes (no tag/length of the message itself)."""
        return self._struct.pack(*self._order(self._consts + tuple(values)))


# Candidate = head (fields 1-10) + flags (a varint of variable length) + tail (12-17)
# [+ the two covariances, when computed].
_HEAD = _Layout(pb.Candidate, (
    ("slot", "u"), ("elbow_root", "u"), ("wrist_root", "u"), ("elbow_in_camera_m", "vec3"),
    ("wrist_in_camera_m", "vec3"), ("elbow_in_torso_m", "vec3"), ("wrist_in_torso_m", "vec3"),
    ("joint_angles_rad", "d4"), ("ik_branch", "u"), ("limit_distance_rad", "d4")))
_TAIL = _Layout(pb.Candidate, (
    ("elbow_miss_m", "d"), ("wrist_miss_m", "d"), ("elbow_incidence", "d"), ("wrist_incidence", "d"),
    ("cost", "cost"), ("plausible", "u")))
_COVARIANCES = _Layout(pb.Candidate, (("elbow_covariance_m2", "d9"), ("wrist_covariance_m2", "d9")))
_FLAGS_KEY = _varint(pb.Candidate.DESCRIPTOR.fields_by_name["flags"].number << 3)
_FRAME_FIELDS = {f.name: f.number for f in api_pb.SolveFrameResponse.DESCRIPTOR.fields}
_STATUS_KEY = _varint(_FRAME_FIELDS["status"] << 3)
_CANDIDATE_KEY = _varint(_FRAME_FIELDS["candidates"] << 3 | 2)
_ROOT_PAIRS = [(ROOTS[n], ROOTS[m]) for n, m in (("near", "near"), ("near", "far"), ("far", "near"), ("far", "far"))]


def frame_answer(solution: BatchSolution, i: int, k: int) -> Wire:
    """``SolveFrameResponse`` of frame ``i``: its wire status and its best ``k``
    candidates, the fields of :func:`candidate_to_proto` read straight from the arrays
    (one ``tolist`` per array, one ``struct`` call per part; no protobuf objects)."""
    wire = Wire()
    status = _STATUS_KEY + _varint(int(solution.status[i]) + 1)
    wire.raw(status)
    slots = solution.order[i, :min(int(solution.count[i]), k)].tolist()
    if not slots:
        return wire
    def row(a: np.ndarray) -> list:  # frame i's 4 slots as Python numbers
        return a[i].tolist()

    e_cam, w_cam, e_torso, w_torso = (row(solution.elbow_in_camera_m), row(solution.wrist_in_camera_m),
                                      row(solution.elbow_in_torso_m), row(solution.wrist_in_torso_m))
    q, limit, branch, flags = (row(solution.joint_angles_rad), row(solution.limit_distance_rad),
                               row(solution.ik_branch), row(solution.flags))
    e_miss, w_miss, e_inc, w_inc = (row(solution.elbow_miss_m), row(solution.wrist_miss_m),
                                    row(solution.elbow_incidence), row(solution.wrist_incidence))
    cost, total, plausible = row(solution.cost), row(solution.total_cost), row(solution.plausible)
    covariances = solution.elbow_covariance_m2 is not None and solution.wrist_covariance_m2 is not None
    for s in slots:
        body = (_HEAD.pack([s, *_ROOT_PAIRS[s], *e_cam[s], *w_cam[s], *e_torso[s], *w_torso[s], *q[s], branch[s],
                            *limit[s]])
                + _FLAGS_KEY + _varint(flags[s])
                + _TAIL.pack([e_miss[s], w_miss[s], e_inc[s], w_inc[s], *cost[s], total[s], int(plausible[s])]))
        if covariances:
            body += _COVARIANCES.pack([*solution.elbow_covariance_m2[i, s].ravel().tolist(),
                                       *solution.wrist_covariance_m2[i, s].ravel().tolist()])
        wire.raw(_CANDIDATE_KEY + _varint(len(body)) + body)
    return wire
