"""The client's enums are the proto's: same names (without the enum prefix) and values, both ways.

A member missing on either side fails (e.g. a flag added to types.proto but not to
armpose_client.CandidateFlag would make ``Candidate.flag_names`` drop it silently).
"""

from __future__ import annotations

import enum

import pytest

from armpose_client import CandidateFlag, FrameStatus
from armpose_proto.v1 import types_pb2


def _proto_members(enum_name: str) -> dict[str, int]:
    """{short name: value} of an armpose.v1 enum, read from the generated descriptor."""
    descriptor = types_pb2.DESCRIPTOR.enum_types_by_name[enum_name]
    prefix = "".join("_" + c if c.isupper() and i else c for i, c in enumerate(enum_name)).upper() + "_"
    return {v.name.removeprefix(prefix): v.number for v in descriptor.values}


@pytest.mark.parametrize(("client_enum", "proto_name", "zero_name"), [
    (CandidateFlag, "CandidateFlag", "NONE"),
    (FrameStatus, "FrameStatus", "UNSPECIFIED"),
])
def test_client_enum_matches_proto(client_enum: type[enum.IntEnum], proto_name: str, zero_name: str):
    proto = _proto_members(proto_name)
    assert proto.pop("UNSPECIFIED") == 0
    client = {name: m.value for name, m in client_enum.__members__.items()}
    assert client.pop(zero_name) == 0
    assert client == proto


def test_flag_names_keeps_every_proto_flag():
    every = 0
    for value in _proto_members("CandidateFlag").values():
        every |= value
    from armpose_client.types import Candidate

    names = Candidate.flag_names.fget(type("C", (), {"flags": every})())  # type: ignore[union-attr]
    assert len(names) == len(_proto_members("CandidateFlag")) - 1
    assert "WRIST_MISS_KEPT" in names
