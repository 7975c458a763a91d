from armpose_proto.v1 import types_pb2 as _types_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Segment(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    SEGMENT_UNSPECIFIED: _ClassVar[Segment]
    SEGMENT_UPPER_ARM: _ClassVar[Segment]
    SEGMENT_FOREARM: _ClassVar[Segment]
SEGMENT_UNSPECIFIED: Segment
SEGMENT_UPPER_ARM: Segment
SEGMENT_FOREARM: Segment

class DhRow(_message.Message):
    __slots__ = ("name", "alpha_rad", "a_m", "r_segment", "r_m", "revolute", "theta_offset_rad", "lower_rad", "upper_rad", "velocity_limit_rad_s", "acceleration_limit_rad_s2")
    NAME_FIELD_NUMBER: _ClassVar[int]
    ALPHA_RAD_FIELD_NUMBER: _ClassVar[int]
    A_M_FIELD_NUMBER: _ClassVar[int]
    R_SEGMENT_FIELD_NUMBER: _ClassVar[int]
    R_M_FIELD_NUMBER: _ClassVar[int]
    REVOLUTE_FIELD_NUMBER: _ClassVar[int]
    THETA_OFFSET_RAD_FIELD_NUMBER: _ClassVar[int]
    LOWER_RAD_FIELD_NUMBER: _ClassVar[int]
    UPPER_RAD_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_LIMIT_RAD_S_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_LIMIT_RAD_S2_FIELD_NUMBER: _ClassVar[int]
    name: str
    alpha_rad: float
    a_m: float
    r_segment: Segment
    r_m: float
    revolute: bool
    theta_offset_rad: float
    lower_rad: float
    upper_rad: float
    velocity_limit_rad_s: float
    acceleration_limit_rad_s2: float
    def __init__(self, name: _Optional[str] = ..., alpha_rad: _Optional[float] = ..., a_m: _Optional[float] = ..., r_segment: _Optional[_Union[Segment, str]] = ..., r_m: _Optional[float] = ..., revolute: _Optional[bool] = ..., theta_offset_rad: _Optional[float] = ..., lower_rad: _Optional[float] = ..., upper_rad: _Optional[float] = ..., velocity_limit_rad_s: _Optional[float] = ..., acceleration_limit_rad_s2: _Optional[float] = ...) -> None: ...

class ArmModel(_message.Message):
    __slots__ = ("name", "upper_arm_m", "forearm_m", "rows", "comfort_q_rad", "rotation_torso_base", "urdf", "modeled_side", "source")
    NAME_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COMFORT_Q_RAD_FIELD_NUMBER: _ClassVar[int]
    ROTATION_TORSO_BASE_FIELD_NUMBER: _ClassVar[int]
    URDF_FIELD_NUMBER: _ClassVar[int]
    MODELED_SIDE_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    name: str
    upper_arm_m: float
    forearm_m: float
    rows: _containers.RepeatedCompositeFieldContainer[DhRow]
    comfort_q_rad: _containers.RepeatedScalarFieldContainer[float]
    rotation_torso_base: _types_pb2.Rotation3
    urdf: str
    modeled_side: _types_pb2.ArmSide
    source: str
    def __init__(self, name: _Optional[str] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., rows: _Optional[_Iterable[_Union[DhRow, _Mapping]]] = ..., comfort_q_rad: _Optional[_Iterable[float]] = ..., rotation_torso_base: _Optional[_Union[_types_pb2.Rotation3, _Mapping]] = ..., urdf: _Optional[str] = ..., modeled_side: _Optional[_Union[_types_pb2.ArmSide, str]] = ..., source: _Optional[str] = ...) -> None: ...
