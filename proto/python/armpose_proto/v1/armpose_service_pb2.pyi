from armpose_proto.v1 import model_pb2 as _model_pb2
from armpose_proto.v1 import types_pb2 as _types_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ViolationKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    VIOLATION_KIND_UNSPECIFIED: _ClassVar[ViolationKind]
    VIOLATION_KIND_VELOCITY: _ClassVar[ViolationKind]
    VIOLATION_KIND_ACCELERATION: _ClassVar[ViolationKind]
VIOLATION_KIND_UNSPECIFIED: ViolationKind
VIOLATION_KIND_VELOCITY: ViolationKind
VIOLATION_KIND_ACCELERATION: ViolationKind

class GetModelRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class GetModelResponse(_message.Message):
    __slots__ = ("model",)
    MODEL_FIELD_NUMBER: _ClassVar[int]
    model: _model_pb2.ArmModel
    def __init__(self, model: _Optional[_Union[_model_pb2.ArmModel, _Mapping]] = ...) -> None: ...

class SolveFrameRequest(_message.Message):
    __slots__ = ("camera", "side", "shoulder", "elbow", "wrist", "upper_arm_m", "forearm_m", "rotation_camera_body", "options", "selection")
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    SIDE_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_FIELD_NUMBER: _ClassVar[int]
    ELBOW_FIELD_NUMBER: _ClassVar[int]
    WRIST_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    ROTATION_CAMERA_BODY_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    SELECTION_FIELD_NUMBER: _ClassVar[int]
    camera: _types_pb2.Camera
    side: _types_pb2.ArmSide
    shoulder: _types_pb2.Shoulder
    elbow: _types_pb2.Keypoint
    wrist: _types_pb2.Keypoint
    upper_arm_m: float
    forearm_m: float
    rotation_camera_body: _types_pb2.Rotation3
    options: _types_pb2.SolveOptions
    selection: _types_pb2.CandidateSelection
    def __init__(self, camera: _Optional[_Union[_types_pb2.Camera, _Mapping]] = ..., side: _Optional[_Union[_types_pb2.ArmSide, str]] = ..., shoulder: _Optional[_Union[_types_pb2.Shoulder, _Mapping]] = ..., elbow: _Optional[_Union[_types_pb2.Keypoint, _Mapping]] = ..., wrist: _Optional[_Union[_types_pb2.Keypoint, _Mapping]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., rotation_camera_body: _Optional[_Union[_types_pb2.Rotation3, _Mapping]] = ..., options: _Optional[_Union[_types_pb2.SolveOptions, _Mapping]] = ..., selection: _Optional[_Union[_types_pb2.CandidateSelection, str]] = ...) -> None: ...

class SolveFrameResponse(_message.Message):
    __slots__ = ("status", "candidates")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    CANDIDATES_FIELD_NUMBER: _ClassVar[int]
    status: _types_pb2.FrameStatus
    candidates: _containers.RepeatedCompositeFieldContainer[_types_pb2.Candidate]
    def __init__(self, status: _Optional[_Union[_types_pb2.FrameStatus, str]] = ..., candidates: _Optional[_Iterable[_Union[_types_pb2.Candidate, _Mapping]]] = ...) -> None: ...

class SolveBatchRequest(_message.Message):
    __slots__ = ("camera", "side", "frames", "upper_arm_m", "forearm_m", "rotation_camera_body", "options", "selection", "response_encoding")
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    SIDE_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    ROTATION_CAMERA_BODY_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    SELECTION_FIELD_NUMBER: _ClassVar[int]
    RESPONSE_ENCODING_FIELD_NUMBER: _ClassVar[int]
    camera: _types_pb2.Camera
    side: _types_pb2.ArmSide
    frames: _types_pb2.FrameArrays
    upper_arm_m: float
    forearm_m: float
    rotation_camera_body: _types_pb2.Rotation3
    options: _types_pb2.SolveOptions
    selection: _types_pb2.CandidateSelection
    response_encoding: _types_pb2.ArrayEncoding
    def __init__(self, camera: _Optional[_Union[_types_pb2.Camera, _Mapping]] = ..., side: _Optional[_Union[_types_pb2.ArmSide, str]] = ..., frames: _Optional[_Union[_types_pb2.FrameArrays, _Mapping]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., rotation_camera_body: _Optional[_Union[_types_pb2.Rotation3, _Mapping]] = ..., options: _Optional[_Union[_types_pb2.SolveOptions, _Mapping]] = ..., selection: _Optional[_Union[_types_pb2.CandidateSelection, str]] = ..., response_encoding: _Optional[_Union[_types_pb2.ArrayEncoding, str]] = ...) -> None: ...

class SolveBatchResponse(_message.Message):
    __slots__ = ("frame_count", "status", "candidates", "errors")
    FRAME_COUNT_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    CANDIDATES_FIELD_NUMBER: _ClassVar[int]
    ERRORS_FIELD_NUMBER: _ClassVar[int]
    frame_count: int
    status: _types_pb2.Int32Array
    candidates: _types_pb2.CandidateArrays
    errors: _containers.RepeatedCompositeFieldContainer[_types_pb2.FrameError]
    def __init__(self, frame_count: _Optional[int] = ..., status: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., candidates: _Optional[_Union[_types_pb2.CandidateArrays, _Mapping]] = ..., errors: _Optional[_Iterable[_Union[_types_pb2.FrameError, _Mapping]]] = ...) -> None: ...

class TrackConfig(_message.Message):
    __slots__ = ("camera", "side", "upper_arm_m", "forearm_m", "rotation_camera_body", "options", "decoder", "lag_frames", "selection", "response_encoding")
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    SIDE_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    ROTATION_CAMERA_BODY_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    DECODER_FIELD_NUMBER: _ClassVar[int]
    LAG_FRAMES_FIELD_NUMBER: _ClassVar[int]
    SELECTION_FIELD_NUMBER: _ClassVar[int]
    RESPONSE_ENCODING_FIELD_NUMBER: _ClassVar[int]
    camera: _types_pb2.Camera
    side: _types_pb2.ArmSide
    upper_arm_m: float
    forearm_m: float
    rotation_camera_body: _types_pb2.Rotation3
    options: _types_pb2.SolveOptions
    decoder: str
    lag_frames: int
    selection: _types_pb2.CandidateSelection
    response_encoding: _types_pb2.ArrayEncoding
    def __init__(self, camera: _Optional[_Union[_types_pb2.Camera, _Mapping]] = ..., side: _Optional[_Union[_types_pb2.ArmSide, str]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., rotation_camera_body: _Optional[_Union[_types_pb2.Rotation3, _Mapping]] = ..., options: _Optional[_Union[_types_pb2.SolveOptions, _Mapping]] = ..., decoder: _Optional[str] = ..., lag_frames: _Optional[int] = ..., selection: _Optional[_Union[_types_pb2.CandidateSelection, str]] = ..., response_encoding: _Optional[_Union[_types_pb2.ArrayEncoding, str]] = ...) -> None: ...

class TrackSequenceRequest(_message.Message):
    __slots__ = ("config", "frames")
    CONFIG_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    config: TrackConfig
    frames: _types_pb2.FrameArrays
    def __init__(self, config: _Optional[_Union[TrackConfig, _Mapping]] = ..., frames: _Optional[_Union[_types_pb2.FrameArrays, _Mapping]] = ...) -> None: ...

class TrackSessionInfo(_message.Message):
    __slots__ = ("decoder", "lag_frames")
    DECODER_FIELD_NUMBER: _ClassVar[int]
    LAG_FRAMES_FIELD_NUMBER: _ClassVar[int]
    decoder: str
    lag_frames: int
    def __init__(self, decoder: _Optional[str] = ..., lag_frames: _Optional[int] = ...) -> None: ...

class TrackSequenceResponse(_message.Message):
    __slots__ = ("session", "frame_index", "timestamps_s", "is_final", "status", "chosen_slot", "candidates", "errors")
    SESSION_FIELD_NUMBER: _ClassVar[int]
    FRAME_INDEX_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMPS_S_FIELD_NUMBER: _ClassVar[int]
    IS_FINAL_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    CHOSEN_SLOT_FIELD_NUMBER: _ClassVar[int]
    CANDIDATES_FIELD_NUMBER: _ClassVar[int]
    ERRORS_FIELD_NUMBER: _ClassVar[int]
    session: TrackSessionInfo
    frame_index: _types_pb2.Int32Array
    timestamps_s: _types_pb2.Float64Array
    is_final: _types_pb2.Int32Array
    status: _types_pb2.Int32Array
    chosen_slot: _types_pb2.Int32Array
    candidates: _types_pb2.CandidateArrays
    errors: _containers.RepeatedCompositeFieldContainer[_types_pb2.FrameError]
    def __init__(self, session: _Optional[_Union[TrackSessionInfo, _Mapping]] = ..., frame_index: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., timestamps_s: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., is_final: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., status: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., chosen_slot: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., candidates: _Optional[_Union[_types_pb2.CandidateArrays, _Mapping]] = ..., errors: _Optional[_Iterable[_Union[_types_pb2.FrameError, _Mapping]]] = ...) -> None: ...

class CheckMotionRequest(_message.Message):
    __slots__ = ("timestamps_s", "joint_angles_rad", "elbow_in_torso_m", "wrist_in_torso_m", "upper_arm_m", "forearm_m", "smoothing_window", "singular_threshold", "response_encoding")
    TIMESTAMPS_S_FIELD_NUMBER: _ClassVar[int]
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    SMOOTHING_WINDOW_FIELD_NUMBER: _ClassVar[int]
    SINGULAR_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    RESPONSE_ENCODING_FIELD_NUMBER: _ClassVar[int]
    timestamps_s: _types_pb2.Float64Array
    joint_angles_rad: _types_pb2.Float64Array
    elbow_in_torso_m: _types_pb2.Float64Array
    wrist_in_torso_m: _types_pb2.Float64Array
    upper_arm_m: float
    forearm_m: float
    smoothing_window: int
    singular_threshold: float
    response_encoding: _types_pb2.ArrayEncoding
    def __init__(self, timestamps_s: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., joint_angles_rad: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., elbow_in_torso_m: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., wrist_in_torso_m: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., smoothing_window: _Optional[int] = ..., singular_threshold: _Optional[float] = ..., response_encoding: _Optional[_Union[_types_pb2.ArrayEncoding, str]] = ...) -> None: ...

class MotionViolation(_message.Message):
    __slots__ = ("frame_index", "joint_index", "kind", "value", "limit")
    FRAME_INDEX_FIELD_NUMBER: _ClassVar[int]
    JOINT_INDEX_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    frame_index: int
    joint_index: int
    kind: ViolationKind
    value: float
    limit: float
    def __init__(self, frame_index: _Optional[int] = ..., joint_index: _Optional[int] = ..., kind: _Optional[_Union[ViolationKind, str]] = ..., value: _Optional[float] = ..., limit: _Optional[float] = ...) -> None: ...

class CheckMotionResponse(_message.Message):
    __slots__ = ("velocity_rad_s", "acceleration_rad_s2", "velocity_violation", "acceleration_violation", "singular", "min_singular_value", "violations")
    VELOCITY_RAD_S_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_RAD_S2_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_VIOLATION_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_VIOLATION_FIELD_NUMBER: _ClassVar[int]
    SINGULAR_FIELD_NUMBER: _ClassVar[int]
    MIN_SINGULAR_VALUE_FIELD_NUMBER: _ClassVar[int]
    VIOLATIONS_FIELD_NUMBER: _ClassVar[int]
    velocity_rad_s: _types_pb2.Float64Array
    acceleration_rad_s2: _types_pb2.Float64Array
    velocity_violation: _types_pb2.Int32Array
    acceleration_violation: _types_pb2.Int32Array
    singular: _types_pb2.Int32Array
    min_singular_value: _types_pb2.Float64Array
    violations: _containers.RepeatedCompositeFieldContainer[MotionViolation]
    def __init__(self, velocity_rad_s: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., acceleration_rad_s2: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., velocity_violation: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., acceleration_violation: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., singular: _Optional[_Union[_types_pb2.Int32Array, _Mapping]] = ..., min_singular_value: _Optional[_Union[_types_pb2.Float64Array, _Mapping]] = ..., violations: _Optional[_Iterable[_Union[MotionViolation, _Mapping]]] = ...) -> None: ...

class ForwardKinematicsRequest(_message.Message):
    __slots__ = ("joint_angles_rad", "upper_arm_m", "forearm_m")
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    joint_angles_rad: _containers.RepeatedScalarFieldContainer[float]
    upper_arm_m: float
    forearm_m: float
    def __init__(self, joint_angles_rad: _Optional[_Iterable[float]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ...) -> None: ...

class ForwardKinematicsResponse(_message.Message):
    __slots__ = ("elbow_in_torso_m", "wrist_in_torso_m")
    ELBOW_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    elbow_in_torso_m: _types_pb2.Vec3
    wrist_in_torso_m: _types_pb2.Vec3
    def __init__(self, elbow_in_torso_m: _Optional[_Union[_types_pb2.Vec3, _Mapping]] = ..., wrist_in_torso_m: _Optional[_Union[_types_pb2.Vec3, _Mapping]] = ...) -> None: ...

class JacobianRequest(_message.Message):
    __slots__ = ("joint_angles_rad", "upper_arm_m", "forearm_m")
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    joint_angles_rad: _containers.RepeatedScalarFieldContainer[float]
    upper_arm_m: float
    forearm_m: float
    def __init__(self, joint_angles_rad: _Optional[_Iterable[float]] = ..., upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ...) -> None: ...

class JacobianResponse(_message.Message):
    __slots__ = ("jacobian", "rows", "cols", "elbow_in_torso_m", "wrist_in_torso_m")
    JACOBIAN_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COLS_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    jacobian: _containers.RepeatedScalarFieldContainer[float]
    rows: int
    cols: int
    elbow_in_torso_m: _types_pb2.Vec3
    wrist_in_torso_m: _types_pb2.Vec3
    def __init__(self, jacobian: _Optional[_Iterable[float]] = ..., rows: _Optional[int] = ..., cols: _Optional[int] = ..., elbow_in_torso_m: _Optional[_Union[_types_pb2.Vec3, _Mapping]] = ..., wrist_in_torso_m: _Optional[_Union[_types_pb2.Vec3, _Mapping]] = ...) -> None: ...
