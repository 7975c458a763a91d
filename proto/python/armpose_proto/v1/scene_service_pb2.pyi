from armpose_proto.v1 import types_pb2 as _types_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class BodyKeypoints(_message.Message):
    __slots__ = ("joints", "frame_count", "points_px", "confidence", "timestamps_s")
    JOINTS_FIELD_NUMBER: _ClassVar[int]
    FRAME_COUNT_FIELD_NUMBER: _ClassVar[int]
    POINTS_PX_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMPS_S_FIELD_NUMBER: _ClassVar[int]
    joints: _containers.RepeatedScalarFieldContainer[str]
    frame_count: int
    points_px: _containers.RepeatedScalarFieldContainer[float]
    confidence: _containers.RepeatedScalarFieldContainer[float]
    timestamps_s: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, joints: _Optional[_Iterable[str]] = ..., frame_count: _Optional[int] = ..., points_px: _Optional[_Iterable[float]] = ..., confidence: _Optional[_Iterable[float]] = ..., timestamps_s: _Optional[_Iterable[float]] = ...) -> None: ...

class CameraPose(_message.Message):
    __slots__ = ("r_camera_world", "t_camera_world_m", "up_in_world")
    R_CAMERA_WORLD_FIELD_NUMBER: _ClassVar[int]
    T_CAMERA_WORLD_M_FIELD_NUMBER: _ClassVar[int]
    UP_IN_WORLD_FIELD_NUMBER: _ClassVar[int]
    r_camera_world: _containers.RepeatedScalarFieldContainer[float]
    t_camera_world_m: _containers.RepeatedScalarFieldContainer[float]
    up_in_world: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, r_camera_world: _Optional[_Iterable[float]] = ..., t_camera_world_m: _Optional[_Iterable[float]] = ..., up_in_world: _Optional[_Iterable[float]] = ...) -> None: ...

class KnownLengths(_message.Message):
    __slots__ = ("upper_arm_m", "forearm_m")
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    upper_arm_m: float
    forearm_m: float
    def __init__(self, upper_arm_m: _Optional[float] = ..., forearm_m: _Optional[float] = ...) -> None: ...

class SceneHints(_message.Message):
    __slots__ = ("height_m", "shoulder_width_m", "depth_m", "reference_frame", "up_in_camera", "pixel_sigma_px", "fps", "on_floor", "right", "left")
    HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_WIDTH_M_FIELD_NUMBER: _ClassVar[int]
    DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    UP_IN_CAMERA_FIELD_NUMBER: _ClassVar[int]
    PIXEL_SIGMA_PX_FIELD_NUMBER: _ClassVar[int]
    FPS_FIELD_NUMBER: _ClassVar[int]
    ON_FLOOR_FIELD_NUMBER: _ClassVar[int]
    RIGHT_FIELD_NUMBER: _ClassVar[int]
    LEFT_FIELD_NUMBER: _ClassVar[int]
    height_m: float
    shoulder_width_m: float
    depth_m: float
    reference_frame: int
    up_in_camera: _containers.RepeatedScalarFieldContainer[float]
    pixel_sigma_px: float
    fps: float
    on_floor: bool
    right: KnownLengths
    left: KnownLengths
    def __init__(self, height_m: _Optional[float] = ..., shoulder_width_m: _Optional[float] = ..., depth_m: _Optional[float] = ..., reference_frame: _Optional[int] = ..., up_in_camera: _Optional[_Iterable[float]] = ..., pixel_sigma_px: _Optional[float] = ..., fps: _Optional[float] = ..., on_floor: _Optional[bool] = ..., right: _Optional[_Union[KnownLengths, _Mapping]] = ..., left: _Optional[_Union[KnownLengths, _Mapping]] = ...) -> None: ...

class TrackBodyRequest(_message.Message):
    __slots__ = ("camera", "camera_pose", "body", "hints", "sides", "method", "ranking")
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    CAMERA_POSE_FIELD_NUMBER: _ClassVar[int]
    BODY_FIELD_NUMBER: _ClassVar[int]
    HINTS_FIELD_NUMBER: _ClassVar[int]
    SIDES_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    RANKING_FIELD_NUMBER: _ClassVar[int]
    camera: _types_pb2.Camera
    camera_pose: CameraPose
    body: BodyKeypoints
    hints: SceneHints
    sides: _containers.RepeatedScalarFieldContainer[_types_pb2.ArmSide]
    method: str
    ranking: str
    def __init__(self, camera: _Optional[_Union[_types_pb2.Camera, _Mapping]] = ..., camera_pose: _Optional[_Union[CameraPose, _Mapping]] = ..., body: _Optional[_Union[BodyKeypoints, _Mapping]] = ..., hints: _Optional[_Union[SceneHints, _Mapping]] = ..., sides: _Optional[_Iterable[_Union[_types_pb2.ArmSide, str]]] = ..., method: _Optional[str] = ..., ranking: _Optional[str] = ...) -> None: ...

class ArmTrack(_message.Message):
    __slots__ = ("side", "shoulder_in_camera_m", "shoulder_depth_std_m", "elbow_in_camera_m", "wrist_in_camera_m", "joint_angles_rad", "chosen_slot", "status", "reason", "plausible", "upper_arm_m", "upper_arm_std_m", "forearm_m", "forearm_std_m", "lengths_method")
    SIDE_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_DEPTH_STD_M_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    CHOSEN_SLOT_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    PLAUSIBLE_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_STD_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_STD_M_FIELD_NUMBER: _ClassVar[int]
    LENGTHS_METHOD_FIELD_NUMBER: _ClassVar[int]
    side: _types_pb2.ArmSide
    shoulder_in_camera_m: _containers.RepeatedScalarFieldContainer[float]
    shoulder_depth_std_m: _containers.RepeatedScalarFieldContainer[float]
    elbow_in_camera_m: _containers.RepeatedScalarFieldContainer[float]
    wrist_in_camera_m: _containers.RepeatedScalarFieldContainer[float]
    joint_angles_rad: _containers.RepeatedScalarFieldContainer[float]
    chosen_slot: _containers.RepeatedScalarFieldContainer[int]
    status: _containers.RepeatedScalarFieldContainer[int]
    reason: _containers.RepeatedScalarFieldContainer[str]
    plausible: _containers.RepeatedScalarFieldContainer[bool]
    upper_arm_m: float
    upper_arm_std_m: float
    forearm_m: float
    forearm_std_m: float
    lengths_method: str
    def __init__(self, side: _Optional[_Union[_types_pb2.ArmSide, str]] = ..., shoulder_in_camera_m: _Optional[_Iterable[float]] = ..., shoulder_depth_std_m: _Optional[_Iterable[float]] = ..., elbow_in_camera_m: _Optional[_Iterable[float]] = ..., wrist_in_camera_m: _Optional[_Iterable[float]] = ..., joint_angles_rad: _Optional[_Iterable[float]] = ..., chosen_slot: _Optional[_Iterable[int]] = ..., status: _Optional[_Iterable[int]] = ..., reason: _Optional[_Iterable[str]] = ..., plausible: _Optional[_Iterable[bool]] = ..., upper_arm_m: _Optional[float] = ..., upper_arm_std_m: _Optional[float] = ..., forearm_m: _Optional[float] = ..., forearm_std_m: _Optional[float] = ..., lengths_method: _Optional[str] = ...) -> None: ...

class TrackBodyResponse(_message.Message):
    __slots__ = ("frame_count", "timestamps_s", "r_camera_body", "r_std_deg", "yaw_deg", "swapped", "pixel_sigma_px", "used", "arms")
    class UsedEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    FRAME_COUNT_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMPS_S_FIELD_NUMBER: _ClassVar[int]
    R_CAMERA_BODY_FIELD_NUMBER: _ClassVar[int]
    R_STD_DEG_FIELD_NUMBER: _ClassVar[int]
    YAW_DEG_FIELD_NUMBER: _ClassVar[int]
    SWAPPED_FIELD_NUMBER: _ClassVar[int]
    PIXEL_SIGMA_PX_FIELD_NUMBER: _ClassVar[int]
    USED_FIELD_NUMBER: _ClassVar[int]
    ARMS_FIELD_NUMBER: _ClassVar[int]
    frame_count: int
    timestamps_s: _containers.RepeatedScalarFieldContainer[float]
    r_camera_body: _containers.RepeatedScalarFieldContainer[float]
    r_std_deg: _containers.RepeatedScalarFieldContainer[float]
    yaw_deg: _containers.RepeatedScalarFieldContainer[float]
    swapped: _containers.RepeatedScalarFieldContainer[int]
    pixel_sigma_px: float
    used: _containers.ScalarMap[str, str]
    arms: _containers.RepeatedCompositeFieldContainer[ArmTrack]
    def __init__(self, frame_count: _Optional[int] = ..., timestamps_s: _Optional[_Iterable[float]] = ..., r_camera_body: _Optional[_Iterable[float]] = ..., r_std_deg: _Optional[_Iterable[float]] = ..., yaw_deg: _Optional[_Iterable[float]] = ..., swapped: _Optional[_Iterable[int]] = ..., pixel_sigma_px: _Optional[float] = ..., used: _Optional[_Mapping[str, str]] = ..., arms: _Optional[_Iterable[_Union[ArmTrack, _Mapping]]] = ...) -> None: ...
