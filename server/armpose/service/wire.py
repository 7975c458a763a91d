"""Hand-written protobuf wire bytes for the large and the frequent answers.

Why this module exists: the answers of SolveFrame (one call per frame, latency-bound)
and of SolveBatch / TrackSequence with raw-bytes arrays (tens of MB, bandwidth-bound)
are written here as proto3 wire bytes instead of through protobuf messages. For a batch
the arrays go in as numpy buffers and are joined once when sent (protobuf would copy
each array by ``tobytes``, again into its arena and again in ``SerializeToString``);
for SolveFrame one ``struct`` call per candidate part replaces ~40 field assignments
(``benchmarks/service.py`` and docs/SERVICE.md give the figures). Everything else is
built through protobuf.

The encoding is plain proto3 (defaults omitted except where noted, packed ``shape``),
field numbers come from the message descriptors, and ``tests/test_service_wire.py``
holds every answer written here byte-for-byte equal to the protobuf-serialized message
with the same content, so any protobuf parser reads it as that message.
"""

from __future__ import annotations

import itertools
import math
import operator
import struct

import numpy as np

from armpose.service.arrays import error_to_proto
from armpose.solver.solution import BatchSolution
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import types_pb2 as pb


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


def array_wire(arr, dtype: str) -> Wire:
    """A Float64Array (``<f8``) / Int32Array (``<i4``) with ``data`` bytes, as :class:`Wire`:
    one header (shape, data key and length) and the array's own buffer. ``arr`` may be a
    list of arrays (chunks of one array along axis 0): their buffers follow each other
    under one header (no concatenation)."""
    if isinstance(arr, list):
        if len(arr) == 1:
            arr = arr[0]
        else:
            chunks = [np.ascontiguousarray(a, dtype=dtype) for a in arr]
            return _array_parts(chunks, (sum(a.shape[0] for a in chunks), *chunks[0].shape[1:]))
    a = np.ascontiguousarray(arr, dtype=dtype)
    return _array_parts([a] if a.nbytes else [], a.shape)


def _array_parts(chunks: list[np.ndarray], shape: tuple[int, ...]) -> Wire:
    head = b""
    if shape:
        dims = b"".join([_varint(int(d)) for d in shape])
        head = _SHAPE_KEY + _varint(len(dims)) + dims
    w = Wire()
    nbytes = sum(a.nbytes for a in chunks)
    if nbytes:
        w.parts = [head + _DATA_KEY + _varint(nbytes), *(a for a in chunks if a.nbytes)]
        w.size = len(w.parts[0]) + nbytes
    elif head:
        w.parts, w.size = [head], len(head)
    return w


_CANDIDATE_FIELDS = {f.name: (f.number, "<f8" if f.message_type.name == "Float64Array" else "<i4")
                     for f in pb.CandidateArrays.DESCRIPTOR.fields if f.message_type is not None}
_K_FIELD = pb.CandidateArrays.DESCRIPTOR.fields_by_name["candidates_per_frame"].number


def candidate_arrays_wire(arrays: dict[str, np.ndarray] | list[dict[str, np.ndarray]], k: int) -> Wire:
    """A ``CandidateArrays`` (raw-bytes arrays) as :class:`Wire`, same bytes as protobuf
    with :func:`armpose.service.arrays.fill_candidate_arrays` (``packed=False``).
    ``arrays``: gathered arrays, or a list of them (chunks of consecutive rows)."""
    parts = arrays if isinstance(arrays, list) else [arrays]
    w = Wire()
    w.varint(_K_FIELD, k)
    for name in parts[0]:
        number, dtype = _CANDIDATE_FIELDS[name]
        w.message(number, array_wire([p[name] for p in parts], dtype))
    return w


def errors_wire(answer: Wire, number: int, errors, names: dict[str, str], offset: int = 0) -> None:
    """Append repeated ``FrameError`` field ``number`` (via protobuf: errors are few)."""
    for err in errors:
        msg = pb.FrameError()
        error_to_proto(err, msg, names, offset)
        answer.serialized(number, msg)


_ZERO = 0.0


def _getter(indices: list[int]):
    """``operator.itemgetter`` that always returns a tuple (also for 0 or 1 index)."""
    if len(indices) > 1:
        return operator.itemgetter(*indices)
    return lambda seq: tuple(seq[i] for i in indices)


class _Layout:
    """Part of a message written by one ``struct`` call (armpose.v1.Candidate parts).

    ``fields`` lists ``(name, kind)`` of ``message`` in field-number order. Kinds:
    ``"u"`` a varint below 128 (slot, enum, branch, bool), ``"d"`` a double, ``"vec3"`` a
    ``Vec3``, ``"cost"`` a ``CostParts``, ``"d4"``/``"d9"`` packed repeated doubles of that
    length. :meth:`pack` takes the values alone, in order: 1 per ``u``/``d``, 3 per
    ``vec3``, 5 per ``cost``, N per ``dN``.

    As protobuf does, a scalar equal to its default (0, or +0.0 bit for bit: -0.0 is
    written) is omitted, also inside ``vec3``/``cost``, whose length then shrinks; the
    sub-messages themselves are always written (the reference sets them), and so are
    the packed arrays (never empty). One ``struct.Struct`` per pattern of omitted
    values is built on first use and cached (a handful of patterns occur: slot 0,
    branch 0, zero motion cost, implausible).
    """

    _SUB = {"vec3": pb.Vec3, "cost": pb.CostParts}

    def __init__(self, message, fields: tuple[tuple[str, str], ...]) -> None:
        numbers = {f.name: f.number for f in message.DESCRIPTOR.fields}
        # items: (tag bytes, kind, sub-message keys or count), one per field
        self._items = []
        self._omittable: list[int] = []  # value positions of scalars (omitted when default)
        n = 0
        for name, kind in fields:
            number = numbers[name]
            if kind in ("u", "d"):
                self._items.append((_varint(number << 3 | (0 if kind == "u" else 1)), kind, n))
                self._omittable.append(n)
                n += 1
            elif kind in self._SUB:
                keys = tuple(_varint(f.number << 3 | 1) for f in self._SUB[kind].DESCRIPTOR.fields)
                self._items.append((_varint(number << 3 | 2), kind, (n, keys)))
                self._omittable.extend(range(n, n + len(keys)))
                n += len(keys)
            else:
                count = int(kind[1:])
                self._items.append((_varint(number << 3 | 2) + _varint(8 * count), kind, (n, count)))
                n += count
        self.n_values = n
        self._default = _getter(self._omittable)
        self._cache: dict[tuple[bool, ...], tuple[struct.Struct, operator.itemgetter, tuple]] = {}

    def _build(self, omit: tuple[bool, ...]):
        skipped = {pos for pos, o in zip(self._omittable, omit) if o}
        fmt, consts, order = ["<"], [], []   # order: where each struct argument comes from

        def const(data: bytes) -> None:
            fmt.append(f"{len(data)}s")
            order.append(("c", len(consts)))
            consts.append(data)

        for tag, kind, where in self._items:
            if kind in ("u", "d"):
                if where not in skipped:
                    const(tag)
                    fmt.append("B" if kind == "u" else "d")
                    order.append(("v", where))
            elif kind in self._SUB:
                start, keys = where
                kept = [(j, key) for j, key in enumerate(keys) if start + j not in skipped]
                const(tag + _varint(sum(len(key) + 8 for _, key in kept)))
                for j, key in kept:
                    const(key)
                    fmt.append("d")
                    order.append(("v", start + j))
            else:
                start, count = where
                const(tag)
                for j in range(count):
                    fmt.append("d")
                    order.append(("v", start + j))
        n_consts = len(consts)
        getter = _getter([i if src == "c" else n_consts + i for src, i in order])
        entry = (struct.Struct("".join(fmt)), getter, tuple(consts))
        self._cache[omit] = entry
        return entry

    def pack(self, values: list) -> bytes:
        """The fields' wire bytes (no tag/length of the message itself)."""
        scalars = self._default(values)
        omit = tuple(map(_ZERO.__eq__, scalars))
        # -0.0 == 0.0, but protobuf writes it (its sign bit is set): rare, checked on the zeros only
        if True in omit and any(math.copysign(1.0, z) < 0 for z in itertools.compress(scalars, omit)):
            omit = tuple(o and math.copysign(1.0, v) > 0 for o, v in zip(omit, scalars))
        entry = self._cache.get(omit) or self._build(omit)
        return entry[0].pack(*entry[1](entry[2] + tuple(values)))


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
_ROOTS = {"near": pb.ROOT_NEAR, "far": pb.ROOT_FAR}
_ROOT_PAIRS = [(_ROOTS[n], _ROOTS[m]) for n, m in (("near", "near"), ("near", "far"), ("far", "near"), ("far", "far"))]


class NotFinite(ValueError):
    """An answer would hold NaN or inf (the caller refuses the frame)."""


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
        head = [s, *_ROOT_PAIRS[s], *e_cam[s], *w_cam[s], *e_torso[s], *w_torso[s], *q[s], branch[s], *limit[s]]
        tail = [e_miss[s], w_miss[s], e_inc[s], w_inc[s], *cost[s], total[s], int(plausible[s])]
        cov = [*solution.elbow_covariance_m2[i, s].ravel().tolist(),
               *solution.wrist_covariance_m2[i, s].ravel().tolist()] if covariances else []
        if not math.isfinite(sum(head) + sum(tail) + sum(cov)):  # NaN and inf propagate
            raise NotFinite(f"frame {i} slot {s}")
        body = (_HEAD.pack(head) + (_FLAGS_KEY + _varint(flags[s]) if flags[s] else b"") + _TAIL.pack(tail))
        if covariances:
            body += _COVARIANCES.pack(cov)
        wire.raw(_CANDIDATE_KEY + _varint(len(body)) + body)
    return wire
