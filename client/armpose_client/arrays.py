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
