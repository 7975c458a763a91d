"""Requests from their wire bytes, and the request parts converted once per value.

The handlers receive raw bytes (no grpcio deserializer: an undecodable message made
grpcio leak memory per call and hang the shutdown, issue 13) and parse them here: an
undecodable message is INVALID_ARGUMENT naming the whole message (field path ``""``).
Enum fields holding a value the proto does not declare are refused, with their path.
"""

from __future__ import annotations

import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import DecodeError

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.inputs import SolveOptions
from armpose.service import messages as mg


def parse(message_type, data: bytes, what: str = "the request"):
    """``message_type`` parsed from ``data``, its enums checked."""
    try:
        msg = message_type.FromString(data)
    except (DecodeError, RuntimeError, ValueError) as exc:  # upb raises DecodeError; be broad
        raise InvalidInputError("", f"{what} is not a valid {message_type.DESCRIPTOR.full_name} "
                                f"({type(exc).__name__})") from None
    check_enums(msg)
    return msg


_ENUM, _MESSAGE = FieldDescriptor.TYPE_ENUM, FieldDescriptor.TYPE_MESSAGE
# Messages holding no enum anywhere (array payloads): not walked.
_NO_ENUMS: dict[str, bool] = {}


def _has_enums(descriptor) -> bool:
    name = descriptor.full_name
    if name not in _NO_ENUMS:
        _NO_ENUMS[name] = False  # (recursion guard)
        _NO_ENUMS[name] = any(f.type == _ENUM or (f.type == _MESSAGE and _has_enums(f.message_type))
                              for f in descriptor.fields)
    return _NO_ENUMS[name]


def check_enums(msg, prefix: str = "") -> None:
    """Raise naming the first enum field (path from the request) with an undeclared value."""
    for fd, value in msg.ListFields():
        path = f"{prefix}{fd.name}"
        if fd.type == _ENUM:
            values = value if fd.is_repeated else (value,)
            for v in values:
                if v not in fd.enum_type.values_by_number:
                    raise InvalidInputError(path, f"unknown {fd.enum_type.name} value {v}")
        elif fd.type == _MESSAGE and _has_enums(fd.message_type):
            items = value if fd.is_repeated else (value,)
            for i, item in enumerate(items):
                sub = f"{path}[{i}]." if fd.is_repeated else f"{path}."
                check_enums(item, sub)


class PartCache:
    """Request parts that repeat from call to call (camera, options, rotation) converted
    and validated once per distinct value: the core types are immutable, and a bad value
    is never cached (it raises). Used from the event loop only (no lock needed)."""

    SIZE = 256

    def __init__(self) -> None:
        self._cache: dict = {}

    def _get(self, key, make):
        value = self._cache.get(key)
        if value is None:
            value = make()
            if len(self._cache) >= self.SIZE:
                self._cache.clear()
            self._cache[key] = value
        return value

    def camera(self, request, field: str = "camera") -> Camera:
        """The camera of ``request`` (which has a ``camera`` field); ``field``: its path."""
        if not request.HasField("camera"):
            raise InvalidInputError(field, "required")
        msg = request.camera
        return self._get(("camera", field, msg.SerializeToString(deterministic=True)),
                         lambda: mg.camera_from_proto(msg, field))

    def options(self, msg, field: str = "options") -> SolveOptions:
        return self._get(("options", field, msg.SerializeToString(deterministic=True)),
                         lambda: mg.options_from_proto(msg, field))

    def rotation(self, msg, field: str) -> np.ndarray | None:
        if not len(msg.row_major):
            return None

        def make():
            rot = mg.rotation_from_proto(msg, field)
            rot.flags.writeable = False  # shared between calls
            return rot
        return self._get(("rotation", field, tuple(msg.row_major)), make)
