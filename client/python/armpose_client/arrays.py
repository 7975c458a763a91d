"""numpy <-> ``Float64Array`` / ``Int32Array`` (little-endian bytes or packed values)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def to_proto(msg, value, packed: bool = False) -> None:
    """Fill an array message from anything ``numpy.asarray`` takes (None: leave empty)."""
    if value is None:
        return
    is_float = msg.DESCRIPTOR.name == "Float64Array"
    arr = np.ascontiguousarray(value, dtype="<f8" if is_float else "<i4")
    msg.shape[:] = arr.shape
    if packed:
        msg.values[:] = arr.ravel().tolist()
    else:
        msg.data = arr.tobytes()


def from_proto(msg) -> NDArray:
    """The array held by a message (float64 or int32), shaped; empty (0,) when absent."""
    is_float = msg.DESCRIPTOR.name == "Float64Array"
    dtype = "<f8" if is_float else "<i4"
    shape = tuple(msg.shape)
    if msg.data:
        arr = np.frombuffer(msg.data, dtype=dtype)
    elif len(msg.values) or shape:
        arr = np.asarray(msg.values, dtype=dtype)
    else:
        return np.zeros(0, dtype=dtype)
    if arr.size != (math.prod(shape) if shape else 1):
        raise ValueError(f"array message: shape {list(shape)} does not match {arr.size} values")
    return arr.reshape(shape)


# --- zero-copy reading of raw wire bytes -----------------------------------------------

def _varint(buf, pos: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if b < 0x80:
            return result, pos
        shift += 7


def fields(buf, start: int = 0, end: int | None = None):
    """Yield ``(field number, wire type, value)`` of a protobuf message in ``buf[start:end]``:
    an int for varints, a ``(start, end)`` span for length-delimited fields. Raises
    ValueError on a wire type it does not expect in the armpose.v1 answers."""
    pos, end = start, len(buf) if end is None else end
    while pos < end:
        key, pos = _varint(buf, pos)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, pos = _varint(buf, pos)
            yield number, wire, value
        elif wire == 2:
            size, pos = _varint(buf, pos)
            yield number, wire, (pos, pos + size)
            pos += size
        elif wire == 1:
            yield number, wire, (pos, pos + 8)
            pos += 8
        elif wire == 5:
            yield number, wire, (pos, pos + 4)
            pos += 4
        else:
            raise ValueError(f"unexpected wire type {wire}")
    if pos != end:
        raise ValueError("truncated message")


def from_wire(buf, span: tuple[int, int], message_type) -> NDArray:
    """The array of the Float64Array / Int32Array encoded at ``buf[span]``: a zero-copy
    ``numpy.frombuffer`` view when it holds raw ``data`` bytes, else parsed by protobuf."""
    shape: list[int] = []
    data = None
    for number, wire, value in fields(buf, *span):
        if number == 1 and wire == 2:      # packed shape
            a, b = value
            pos = a
            while pos < b:
                d, pos = _varint(buf, pos)
                shape.append(d)
        elif number == 1 and wire == 0:    # unpacked shape
            shape.append(value)
        elif number == 2 and wire == 2:
            data = value
        else:                               # packed values or anything else: let protobuf read it
            return from_proto(message_type.FromString(bytes(buf[span[0]:span[1]])))
    dtype = "<f8" if message_type.DESCRIPTOR.name == "Float64Array" else "<i4"
    if data is None:
        if not shape:
            return np.zeros(0, dtype=dtype)
        arr = np.zeros(0, dtype=dtype)
    else:
        arr = np.frombuffer(buf, dtype=dtype, count=(data[1] - data[0]) // np.dtype(dtype).itemsize, offset=data[0])
    if arr.size != (math.prod(shape) if shape else 1):
        raise ValueError(f"array message: shape {shape} does not match {arr.size} values")
    return arr.reshape(shape)
