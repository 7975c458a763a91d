"""Randomized requests for every armpose.v1.ArmPose rpc and the checks on their answers,
shared by tests/test_service_fuzz.py (hypothesis, bounded) and benchmarks/fuzz.py (long
runs, a seeded ``random.Random``).

A case is a valid base request with 1-3 of its fields (any depth, arrays included)
overwritten by extreme or malformed values, or raw random / bit-flipped bytes. The
checks (:func:`check`): never INTERNAL or UNKNOWN; no NaN or inf anywhere in an
answer; every INVALID_ARGUMENT names, in a BadRequest, a field path that exists in the
request's message type ("" only for a message that does not parse).
"""

from __future__ import annotations

import math
import random
import re
import struct

import grpc
import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.rpc import error_details_pb2
from grpc_status import rpc_status

from armpose_proto.v1 import armpose_service_pb2 as api

ARRAYS = ("armpose.v1.Float64Array", "armpose.v1.Int32Array")
FLOATS = (0.0, -0.0, 1.0, -1.0, 0.5, 2.5, 1e-300, -1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308,
          -1.7976931348623157e308, math.nan, math.inf, -math.inf, 1e7, 1e6 + 1, 999.9, 1e3 + 1e-9, 0.01, 5.0,
          3.14159, 1400.0, 960.0, -0.1, 2.5, 1e10, 1e-6)
INTS = (0, 1, 2, 3, 4, 5, 7, 100, 127, 128, 255, 256, 1000, 65535, 2 ** 31 - 1, 2 ** 31, 2 ** 32 - 1)
STREAM = "TrackSequence"
METHODS = ("GetModel", "SolveFrame", "SolveBatch", "TrackSequence", "CheckMotion", "ForwardKinematics", "Jacobian")
REQUESTS = {m.name: getattr(api, m.input_type.name) for m in api.DESCRIPTOR.services_by_name["ArmPose"].methods}
RESPONSES = {m.name: getattr(api, m.output_type.name) for m in api.DESCRIPTOR.services_by_name["ArmPose"].methods}


class RandomDraw:
    """The draws a case needs, from ``random.Random`` (benchmarks/fuzz.py)."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def integer(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)

    def choice(self, seq):
        return seq[self.rng.randrange(len(seq))]

    def binary(self, max_len: int) -> bytes:
        return self.rng.randbytes(self.rng.randint(0, max_len))


# --- base requests -------------------------------------------------------------------

def _camera(msg) -> None:
    msg.fx_px = msg.fy_px = 1400.0
    msg.cx_px, msg.cy_px = 960.0, 540.0


def _array(msg, values, packed: bool = False) -> None:
    a = np.asarray(values, dtype="<f8" if msg.DESCRIPTOR.full_name == ARRAYS[0] else "<i4")
    msg.shape[:] = a.shape
    if packed:
        msg.values[:] = a.ravel().tolist()
    else:
        msg.data = a.tobytes()


def _frames(msg, n: int, t0: float = 0.0) -> None:
    rng = np.random.default_rng(n)
    _array(msg.elbow_px, rng.normal([900, 700], 20, (n, 2)))
    _array(msg.wrist_px, rng.normal([880, 860], 40, (n, 2)))
    _array(msg.shoulder_in_camera_m, [-0.1, 0.05, 2.5])
    _array(msg.timestamps_s, t0 + np.arange(n) / 30)


def base(method: str):
    """A valid request of ``method`` (a list of messages for the stream)."""
    if method == "GetModel":
        return api.GetModelRequest()
    if method in ("ForwardKinematics", "Jacobian"):
        return REQUESTS[method](joint_angles_rad=[3.6, 1.3, 1.57, 1.2], upper_arm_m=0.3)
    if method == "SolveFrame":
        req = api.SolveFrameRequest(upper_arm_m=0.3, forearm_m=0.27)
        _camera(req.camera)
        req.elbow.u_px, req.elbow.v_px, req.wrist.u_px, req.wrist.v_px = 900.0, 700.0, 880.0, 860.0
        p = req.shoulder.position_in_camera_m
        p.x, p.y, p.z = -0.1, 0.05, 2.5
        return req
    if method == "SolveBatch":
        req = api.SolveBatchRequest()
        _camera(req.camera)
        _frames(req.frames, 8)
        req.frames.ClearField("timestamps_s")
        return req
    if method == "CheckMotion":
        req = api.CheckMotionRequest()
        t = np.arange(40) / 30
        _array(req.timestamps_s, t)
        _array(req.joint_angles_rad, np.tile([3.6, 1.3, 1.57, 1.2], (40, 1)) + 0.1 * np.sin(t)[:, None])
        return req
    config = api.TrackSequenceRequest(config=api.TrackConfig(lag_frames=2))
    _camera(config.config.camera)
    chunks = []
    for i in range(2):
        msg = api.TrackSequenceRequest()
        _frames(msg.frames, 4, t0=i)
        chunks.append(msg)
    return [config, *chunks]


# --- mutations ---------------------------------------------------------------------

def leaf_paths(descriptor, prefix: str = "", depth: int = 0) -> list[tuple[str, FieldDescriptor]]:
    """Every mutable leaf of a message type: scalars, repeated scalars, array messages."""
    out = []
    for fd in descriptor.fields:
        path = prefix + fd.name
        if fd.type == FieldDescriptor.TYPE_MESSAGE and not fd.is_repeated and \
                fd.message_type.full_name not in ARRAYS and depth < 4:
            out.extend(leaf_paths(fd.message_type, path + ".", depth + 1))
        elif fd.type != FieldDescriptor.TYPE_MESSAGE or fd.message_type.full_name in ARRAYS:
            out.append((path, fd))
    return out


def _float(draw) -> float:
    if draw.integer(0, 3) == 0:
        return draw.integer(-10 ** 6, 10 ** 6) / draw.choice((1, 7, 1000, 10 ** 6))
    return draw.choice(FLOATS)


def _scalar(draw, fd: FieldDescriptor):
    t = fd.type
    if t in (FieldDescriptor.TYPE_DOUBLE, FieldDescriptor.TYPE_FLOAT):
        return _float(draw)
    if t == FieldDescriptor.TYPE_BOOL:
        return bool(draw.integer(0, 1))
    if t == FieldDescriptor.TYPE_STRING:
        return draw.choice(("", "viterbi", "single", "greedy", "x" * 300, "\u00e9\u0000", "VITERBI"))
    if t == FieldDescriptor.TYPE_ENUM:
        return draw.integer(-3, 12)
    if t in (FieldDescriptor.TYPE_INT32, FieldDescriptor.TYPE_SINT32):
        return draw.choice((0, 1, -1, 5, 2 ** 31 - 1, -(2 ** 31)))
    return draw.choice(INTS)


def _array_value(draw, msg) -> None:
    """Overwrite an array message: a random shape (matching the frames or not), data
    bytes of any length or packed values, extreme contents."""
    msg.Clear()
    ndim = draw.integer(0, 4)
    shape = [draw.choice((0, 1, 2, 3, 4, 8, 9, 40)) for _ in range(ndim)]
    msg.shape[:] = shape
    count = math.prod(shape) if shape else 1
    if draw.integer(0, 5) == 0:
        count = draw.integer(0, 50)
    is_float = msg.DESCRIPTOR.full_name == ARRAYS[0]
    values = [(_float(draw) if is_float else draw.choice(INTS) % 2 ** 31) for _ in range(min(count, 400))]
    if draw.integer(0, 1):
        if is_float:
            msg.values[:] = values
        else:
            msg.values[:] = [int(v) for v in values]
    else:
        data = struct.pack(f"<{len(values)}{'d' if is_float else 'i'}", *values)
        if draw.integer(0, 6) == 0:
            data = data[:draw.integer(0, len(data))]
        msg.data = data


def _set(msg, path: str, fd: FieldDescriptor, draw) -> None:
    parts = path.split(".")
    for name in parts[:-1]:
        msg = getattr(msg, name)
    name = parts[-1]
    if fd.type == FieldDescriptor.TYPE_MESSAGE:
        _array_value(draw, getattr(msg, name))
    elif fd.is_repeated:
        getattr(msg, name)[:] = [_scalar(draw, fd) for _ in range(draw.choice((0, 1, 3, 4, 5, 9, 14)))]
    elif draw.integer(0, 6) == 0 and fd.has_presence:
        msg.ClearField(name)
    else:
        value = _scalar(draw, fd)
        try:
            setattr(msg, name, value)
        except (ValueError, TypeError):  # an enum or int out of its wire range: set a legal one
            setattr(msg, name, 0)


def mutated(method: str, draw):
    """A base request of ``method`` with 1-3 fields overwritten (stream: of one message)."""
    request = base(method)
    messages = request if isinstance(request, list) else [request]
    i = draw.integer(0, len(messages) - 1)
    target = messages[i]
    paths = leaf_paths(target.DESCRIPTOR)
    for _ in range(draw.integer(1, 3) if paths else 0):  # (GetModelRequest has no field)
        path, fd = draw.choice(paths)
        _set(target, path, fd, draw)
    return request


def raw_bytes(method: str, draw) -> list[bytes] | bytes:
    """Random bytes, or a valid request with flipped bits / cut short (stream: the config
    and one bad message)."""
    request = base(method)
    valid = (request[1] if isinstance(request, list) else request).SerializeToString()
    kind = draw.integer(0, 2)
    if kind == 0:
        data = draw.binary(64)
    elif kind == 1 and valid:
        buf = bytearray(valid)
        for _ in range(draw.integer(1, 4)):
            buf[draw.integer(0, len(buf) - 1)] ^= 1 << draw.integer(0, 7)
        data = bytes(buf)
    else:
        data = valid[:draw.integer(0, max(0, len(valid) - 1))] + draw.binary(4)
    if method == STREAM:
        return [request[0].SerializeToString(), data]
    return data


# --- calls and checks ----------------------------------------------------------------

def call(channel: grpc.Channel, method: str, data, timeout_s: float = 20.0):
    """(status code, answers bytes list, error) of one call with raw request bytes."""
    path = f"/armpose.v1.ArmPose/{method}"
    try:
        if method == STREAM:
            answers = list(channel.stream_stream(path)(iter(data), timeout=timeout_s))
        else:
            answers = [channel.unary_unary(path)(data, timeout=timeout_s)]
        return grpc.StatusCode.OK, answers, None
    except grpc.RpcError as err:
        return err.code(), [], err


def path_exists(descriptor, path: str) -> bool:
    """True when ``path`` (``a.b[3].c``, ``frames.elbow_px.shape``) names a field of the
    message type ``descriptor`` (an index is allowed after a repeated field or an array)."""
    d = descriptor
    for part in path.split("."):
        m = re.fullmatch(r"([a-z_0-9]+)(\[\d+\])?", part)
        if d is None or not m or m.group(1) not in d.fields_by_name:
            return False
        fd = d.fields_by_name[m.group(1)]
        is_array = fd.type == FieldDescriptor.TYPE_MESSAGE and fd.message_type.full_name in ARRAYS
        if m.group(2) and not (fd.is_repeated or is_array):
            return False
        d = fd.message_type if fd.type == FieldDescriptor.TYPE_MESSAGE else None
    return True


def _non_finite(msg, prefix: str = "") -> list[str]:
    """Paths of the NaN / inf values anywhere in ``msg`` (arrays decoded)."""
    bad = []
    for fd, value in msg.ListFields():
        path = prefix + fd.name
        if fd.type == FieldDescriptor.TYPE_DOUBLE:
            values = value if fd.is_repeated else [value]
            if not all(map(math.isfinite, values)):
                bad.append(path)
        elif fd.type == FieldDescriptor.TYPE_MESSAGE:
            items = value if fd.is_repeated else [value]
            for j, item in enumerate(items):
                if item.DESCRIPTOR.full_name == ARRAYS[0]:
                    a = np.frombuffer(item.data, "<f8") if item.data else np.asarray(item.values, float)
                    if not np.isfinite(a).all():
                        bad.append(path)
                else:
                    bad.extend(_non_finite(item, f"{path}[{j}]." if fd.is_repeated else f"{path}."))
    return bad


def _parses(method: str, data) -> bool:
    try:
        for d in (data if isinstance(data, list) else [data]):
            REQUESTS[method].FromString(d)
        return True
    except Exception:  # noqa: BLE001 - any parse failure
        return False


def check(method: str, data, code: grpc.StatusCode, answers: list[bytes], err) -> str | None:
    """None when the outcome is acceptable, else what is wrong (one line)."""
    if code in (grpc.StatusCode.INTERNAL, grpc.StatusCode.UNKNOWN, grpc.StatusCode.UNIMPLEMENTED):
        return f"{code.name}: {err.details() if err else ''}"
    if code == grpc.StatusCode.OK:
        for raw in answers:
            bad = _non_finite(RESPONSES[method].FromString(raw))
            if bad:
                return f"non-finite values in the answer at {bad[:3]}"
        return None
    if code == grpc.StatusCode.INVALID_ARGUMENT:
        status = rpc_status.from_call(err)
        if status is None or not status.details:
            return "INVALID_ARGUMENT without a BadRequest"
        detail = error_details_pb2.BadRequest()
        if not status.details[0].Unpack(detail) or len(detail.field_violations) != 1:
            return "INVALID_ARGUMENT without one field violation"
        field = detail.field_violations[0].field
        if field == "":
            return None if not _parses(method, data) else f"no field named for a decodable request: {err.details()}"
        if not path_exists(REQUESTS[method].DESCRIPTOR, field):
            return f"INVALID_ARGUMENT names {field!r}, not a field of {REQUESTS[method].DESCRIPTOR.name}"
        return None
    if code in (grpc.StatusCode.RESOURCE_EXHAUSTED, grpc.StatusCode.DEADLINE_EXCEEDED):
        return None
    return f"unexpected status {code.name}: {err.details() if err else ''}"


def serialized(request) -> list[bytes] | bytes:
    if isinstance(request, list):
        return [m.SerializeToString() for m in request]
    return request.SerializeToString()

