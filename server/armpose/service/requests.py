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
# Per message type: its enum fields (name, declared values, repeated) and the message
# fields that hold enums somewhere below (name, repeated, presence); built once.
_PLANS: dict[str, tuple[list, list]] = {}


def _plan(descriptor) -> tuple[list, list]:
    name = descriptor.full_name
    if name not in _PLANS:
        _PLANS[name] = ([], [])  # (recursion guard)
        enums = [(f.name, frozenset(f.enum_type.values_by_number), f.is_repeated)
                 for f in descriptor.fields if f.type == _ENUM]
        subs = [(f.name, f.is_repeated, f.has_presence) for f in descriptor.fields
                if f.type == _MESSAGE and any(_plan(f.message_type))]
        _PLANS[name] = (enums, subs)
    return _PLANS[name]


def check_enums(msg, prefix: str = "") -> None:
    """Raise naming the first enum field (path from the request) with an undeclared value."""
    enums, subs = _plan(msg.DESCRIPTOR)
    for name, declared, repeated in enums:
        value = getattr(msg, name)
        for v in (value if repeated else (value,)):
            if v not in declared:
                kind = msg.DESCRIPTOR.fields_by_name[name].enum_type.name
                raise InvalidInputError(f"{prefix}{name}", f"unknown {kind} value {v}")
    for name, repeated, presence in subs:
        if repeated:
            for i, item in enumerate(getattr(msg, name)):
                check_enums(item, f"{prefix}{name}[{i}].")
        elif not presence or msg.HasField(name):
            check_enums(getattr(msg, name), f"{prefix}{name}.")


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
