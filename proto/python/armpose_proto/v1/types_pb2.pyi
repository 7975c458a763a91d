from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ArmSide(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ARM_SIDE_UNSPECIFIED: _ClassVar[ArmSide]
    ARM_SIDE_RIGHT: _ClassVar[ArmSide]
    ARM_SIDE_LEFT: _ClassVar[ArmSide]

class CandidateSelection(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CANDIDATE_SELECTION_UNSPECIFIED: _ClassVar[CandidateSelection]
    CANDIDATE_SELECTION_BEST_ONLY: _ClassVar[CandidateSelection]
    CANDIDATE_SELECTION_ALL: _ClassVar[CandidateSelection]

class Root(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ROOT_UNSPECIFIED: _ClassVar[Root]
    ROOT_NEAR: _ClassVar[Root]
    ROOT_FAR: _ClassVar[Root]

class CandidateFlag(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CANDIDATE_FLAG_UNSPECIFIED: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_ELBOW_DOUBLE_ROOT: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_WRIST_DOUBLE_ROOT: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_ELBOW_RAY_MISSED: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_WRIST_RAY_MISSED: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_STRAIGHT_ARM: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_SHOULDER_SINGULAR: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_OUTSIDE_LIMITS: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_GROSS_MISS: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_LOW_INCIDENCE: _ClassVar[CandidateFlag]
    CANDIDATE_FLAG_WRIST_MISS_KEPT: _ClassVar[CandidateFlag]

class FrameStatus(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    FRAME_STATUS_UNSPECIFIED: _ClassVar[FrameStatus]
    FRAME_STATUS_OK: _ClassVar[FrameStatus]
    FRAME_STATUS_INVALID_INPUT: _ClassVar[FrameStatus]
    FRAME_STATUS_LOW_CONFIDENCE: _ClassVar[FrameStatus]
    FRAME_STATUS_NO_CANDIDATE: _ClassVar[FrameStatus]

class ArrayEncoding(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ARRAY_ENCODING_UNSPECIFIED: _ClassVar[ArrayEncoding]
    ARRAY_ENCODING_BYTES: _ClassVar[ArrayEncoding]
    ARRAY_ENCODING_PACKED: _ClassVar[ArrayEncoding]
ARM_SIDE_UNSPECIFIED: ArmSide
ARM_SIDE_RIGHT: ArmSide
ARM_SIDE_LEFT: ArmSide
CANDIDATE_SELECTION_UNSPECIFIED: CandidateSelection
CANDIDATE_SELECTION_BEST_ONLY: CandidateSelection
CANDIDATE_SELECTION_ALL: CandidateSelection
ROOT_UNSPECIFIED: Root
ROOT_NEAR: Root
ROOT_FAR: Root
CANDIDATE_FLAG_UNSPECIFIED: CandidateFlag
CANDIDATE_FLAG_ELBOW_DOUBLE_ROOT: CandidateFlag
CANDIDATE_FLAG_WRIST_DOUBLE_ROOT: CandidateFlag
CANDIDATE_FLAG_ELBOW_RAY_MISSED: CandidateFlag
CANDIDATE_FLAG_WRIST_RAY_MISSED: CandidateFlag
CANDIDATE_FLAG_STRAIGHT_ARM: CandidateFlag
CANDIDATE_FLAG_SHOULDER_SINGULAR: CandidateFlag
CANDIDATE_FLAG_OUTSIDE_LIMITS: CandidateFlag
CANDIDATE_FLAG_GROSS_MISS: CandidateFlag
CANDIDATE_FLAG_LOW_INCIDENCE: CandidateFlag
CANDIDATE_FLAG_WRIST_MISS_KEPT: CandidateFlag
FRAME_STATUS_UNSPECIFIED: FrameStatus
FRAME_STATUS_OK: FrameStatus
FRAME_STATUS_INVALID_INPUT: FrameStatus
FRAME_STATUS_LOW_CONFIDENCE: FrameStatus
FRAME_STATUS_NO_CANDIDATE: FrameStatus
ARRAY_ENCODING_UNSPECIFIED: ArrayEncoding
ARRAY_ENCODING_BYTES: ArrayEncoding
ARRAY_ENCODING_PACKED: ArrayEncoding

class Vec3(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Camera(_message.Message):
    __slots__ = ("fx_px", "fy_px", "cx_px", "cy_px", "skew_px", "distortion", "width_px", "height_px")
    FX_PX_FIELD_NUMBER: _ClassVar[int]
    FY_PX_FIELD_NUMBER: _ClassVar[int]
    CX_PX_FIELD_NUMBER: _ClassVar[int]
    CY_PX_FIELD_NUMBER: _ClassVar[int]
    SKEW_PX_FIELD_NUMBER: _ClassVar[int]
    DISTORTION_FIELD_NUMBER: _ClassVar[int]
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    skew_px: float
    distortion: _containers.RepeatedScalarFieldContainer[float]
    width_px: int
    height_px: int
    def __init__(self, fx_px: _Optional[float] = ..., fy_px: _Optional[float] = ..., cx_px: _Optional[float] = ..., cy_px: _Optional[float] = ..., skew_px: _Optional[float] = ..., distortion: _Optional[_Iterable[float]] = ..., width_px: _Optional[int] = ..., height_px: _Optional[int] = ...) -> None: ...

class Keypoint(_message.Message):
    __slots__ = ("u_px", "v_px", "confidence")
    U_PX_FIELD_NUMBER: _ClassVar[int]
    V_PX_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    u_px: float
    v_px: float
    confidence: float
    def __init__(self, u_px: _Optional[float] = ..., v_px: _Optional[float] = ..., confidence: _Optional[float] = ...) -> None: ...

class ShoulderDepth(_message.Message):
    __slots__ = ("u_px", "v_px", "depth_m")
    U_PX_FIELD_NUMBER: _ClassVar[int]
    V_PX_FIELD_NUMBER: _ClassVar[int]
    DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    u_px: float
    v_px: float
    depth_m: float
    def __init__(self, u_px: _Optional[float] = ..., v_px: _Optional[float] = ..., depth_m: _Optional[float] = ...) -> None: ...

class ShoulderScaleFree(_message.Message):
    __slots__ = ("u_px", "v_px")
    U_PX_FIELD_NUMBER: _ClassVar[int]
    V_PX_FIELD_NUMBER: _ClassVar[int]
    u_px: float
    v_px: float
    def __init__(self, u_px: _Optional[float] = ..., v_px: _Optional[float] = ...) -> None: ...

class Shoulder(_message.Message):
    __slots__ = ("position_in_camera_m", "depth", "scale_free")
    POSITION_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    DEPTH_FIELD_NUMBER: _ClassVar[int]
    SCALE_FREE_FIELD_NUMBER: _ClassVar[int]
    position_in_camera_m: Vec3
    depth: ShoulderDepth
    scale_free: ShoulderScaleFree
    def __init__(self, position_in_camera_m: _Optional[_Union[Vec3, _Mapping]] = ..., depth: _Optional[_Union[ShoulderDepth, _Mapping]] = ..., scale_free: _Optional[_Union[ShoulderScaleFree, _Mapping]] = ...) -> None: ...

class Rotation3(_message.Message):
    __slots__ = ("row_major",)
    ROW_MAJOR_FIELD_NUMBER: _ClassVar[int]
    row_major: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, row_major: _Optional[_Iterable[float]] = ...) -> None: ...

class SolveOptions(_message.Message):
    __slots__ = ("pixel_sigma_px", "limit_margin_sigmas", "miss_tolerance_sigmas", "double_root_tol_m", "straight_arm_tol_rad", "min_confidence", "weight_limit", "weight_comfort", "weight_geometry", "covariance", "keep_wrist_misses")
    PIXEL_SIGMA_PX_FIELD_NUMBER: _ClassVar[int]
    LIMIT_MARGIN_SIGMAS_FIELD_NUMBER: _ClassVar[int]
    MISS_TOLERANCE_SIGMAS_FIELD_NUMBER: _ClassVar[int]
    DOUBLE_ROOT_TOL_M_FIELD_NUMBER: _ClassVar[int]
    STRAIGHT_ARM_TOL_RAD_FIELD_NUMBER: _ClassVar[int]
    MIN_CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_LIMIT_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_COMFORT_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    COVARIANCE_FIELD_NUMBER: _ClassVar[int]
    KEEP_WRIST_MISSES_FIELD_NUMBER: _ClassVar[int]
    pixel_sigma_px: float
    limit_margin_sigmas: float
    miss_tolerance_sigmas: float
    double_root_tol_m: float
    straight_arm_tol_rad: float
    min_confidence: float
    weight_limit: float
    weight_comfort: float
    weight_geometry: float
    covariance: bool
    keep_wrist_misses: bool
    def __init__(self, pixel_sigma_px: _Optional[float] = ..., limit_margin_sigmas: _Optional[float] = ..., miss_tolerance_sigmas: _Optional[float] = ..., double_root_tol_m: _Optional[float] = ..., straight_arm_tol_rad: _Optional[float] = ..., min_confidence: _Optional[float] = ..., weight_limit: _Optional[float] = ..., weight_comfort: _Optional[float] = ..., weight_geometry: _Optional[float] = ..., covariance: _Optional[bool] = ..., keep_wrist_misses: _Optional[bool] = ...) -> None: ...

class CostParts(_message.Message):
    __slots__ = ("limit", "comfort", "geometry", "motion", "total")
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    COMFORT_FIELD_NUMBER: _ClassVar[int]
    GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    MOTION_FIELD_NUMBER: _ClassVar[int]
    TOTAL_FIELD_NUMBER: _ClassVar[int]
    limit: float
    comfort: float
    geometry: float
    motion: float
    total: float
    def __init__(self, limit: _Optional[float] = ..., comfort: _Optional[float] = ..., geometry: _Optional[float] = ..., motion: _Optional[float] = ..., total: _Optional[float] = ...) -> None: ...

class Candidate(_message.Message):
    __slots__ = ("slot", "elbow_root", "wrist_root", "elbow_in_camera_m", "wrist_in_camera_m", "elbow_in_torso_m", "wrist_in_torso_m", "joint_angles_rad", "ik_branch", "limit_distance_rad", "flags", "elbow_miss_m", "wrist_miss_m", "elbow_incidence", "wrist_incidence", "cost", "plausible", "elbow_covariance_m2", "wrist_covariance_m2")
    SLOT_FIELD_NUMBER: _ClassVar[int]
    ELBOW_ROOT_FIELD_NUMBER: _ClassVar[int]
    WRIST_ROOT_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    IK_BRANCH_FIELD_NUMBER: _ClassVar[int]
    LIMIT_DISTANCE_RAD_FIELD_NUMBER: _ClassVar[int]
    FLAGS_FIELD_NUMBER: _ClassVar[int]
    ELBOW_MISS_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_MISS_M_FIELD_NUMBER: _ClassVar[int]
    ELBOW_INCIDENCE_FIELD_NUMBER: _ClassVar[int]
    WRIST_INCIDENCE_FIELD_NUMBER: _ClassVar[int]
    COST_FIELD_NUMBER: _ClassVar[int]
    PLAUSIBLE_FIELD_NUMBER: _ClassVar[int]
    ELBOW_COVARIANCE_M2_FIELD_NUMBER: _ClassVar[int]
    WRIST_COVARIANCE_M2_FIELD_NUMBER: _ClassVar[int]
    slot: int
    elbow_root: Root
    wrist_root: Root
    elbow_in_camera_m: Vec3
    wrist_in_camera_m: Vec3
    elbow_in_torso_m: Vec3
    wrist_in_torso_m: Vec3
    joint_angles_rad: _containers.RepeatedScalarFieldContainer[float]
    ik_branch: int
    limit_distance_rad: _containers.RepeatedScalarFieldContainer[float]
    flags: int
    elbow_miss_m: float
    wrist_miss_m: float
    elbow_incidence: float
    wrist_incidence: float
    cost: CostParts
    plausible: bool
    elbow_covariance_m2: _containers.RepeatedScalarFieldContainer[float]
    wrist_covariance_m2: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, slot: _Optional[int] = ..., elbow_root: _Optional[_Union[Root, str]] = ..., wrist_root: _Optional[_Union[Root, str]] = ..., elbow_in_camera_m: _Optional[_Union[Vec3, _Mapping]] = ..., wrist_in_camera_m: _Optional[_Union[Vec3, _Mapping]] = ..., elbow_in_torso_m: _Optional[_Union[Vec3, _Mapping]] = ..., wrist_in_torso_m: _Optional[_Union[Vec3, _Mapping]] = ..., joint_angles_rad: _Optional[_Iterable[float]] = ..., ik_branch: _Optional[int] = ..., limit_distance_rad: _Optional[_Iterable[float]] = ..., flags: _Optional[int] = ..., elbow_miss_m: _Optional[float] = ..., wrist_miss_m: _Optional[float] = ..., elbow_incidence: _Optional[float] = ..., wrist_incidence: _Optional[float] = ..., cost: _Optional[_Union[CostParts, _Mapping]] = ..., plausible: _Optional[bool] = ..., elbow_covariance_m2: _Optional[_Iterable[float]] = ..., wrist_covariance_m2: _Optional[_Iterable[float]] = ...) -> None: ...

class FrameError(_message.Message):
    __slots__ = ("frame_index", "field", "reason")
    FRAME_INDEX_FIELD_NUMBER: _ClassVar[int]
    FIELD_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    frame_index: int
    field: str
    reason: str
    def __init__(self, frame_index: _Optional[int] = ..., field: _Optional[str] = ..., reason: _Optional[str] = ...) -> None: ...

class Float64Array(_message.Message):
    __slots__ = ("shape", "data", "values")
    SHAPE_FIELD_NUMBER: _ClassVar[int]
    DATA_FIELD_NUMBER: _ClassVar[int]
    VALUES_FIELD_NUMBER: _ClassVar[int]
    shape: _containers.RepeatedScalarFieldContainer[int]
    data: bytes
    values: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, shape: _Optional[_Iterable[int]] = ..., data: _Optional[bytes] = ..., values: _Optional[_Iterable[float]] = ...) -> None: ...

class Int32Array(_message.Message):
    __slots__ = ("shape", "data", "values")
    SHAPE_FIELD_NUMBER: _ClassVar[int]
    DATA_FIELD_NUMBER: _ClassVar[int]
    VALUES_FIELD_NUMBER: _ClassVar[int]
    shape: _containers.RepeatedScalarFieldContainer[int]
    data: bytes
    values: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, shape: _Optional[_Iterable[int]] = ..., data: _Optional[bytes] = ..., values: _Optional[_Iterable[int]] = ...) -> None: ...

class FrameArrays(_message.Message):
    __slots__ = ("elbow_px", "wrist_px", "shoulder_in_camera_m", "shoulder_px", "shoulder_depth_m", "upper_arm_m", "forearm_m", "rotation_camera_body", "elbow_confidence", "wrist_confidence", "timestamps_s")
    ELBOW_PX_FIELD_NUMBER: _ClassVar[int]
    WRIST_PX_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_PX_FIELD_NUMBER: _ClassVar[int]
    SHOULDER_DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    UPPER_ARM_M_FIELD_NUMBER: _ClassVar[int]
    FOREARM_M_FIELD_NUMBER: _ClassVar[int]
    ROTATION_CAMERA_BODY_FIELD_NUMBER: _ClassVar[int]
    ELBOW_CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    WRIST_CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMPS_S_FIELD_NUMBER: _ClassVar[int]
    elbow_px: Float64Array
    wrist_px: Float64Array
    shoulder_in_camera_m: Float64Array
    shoulder_px: Float64Array
    shoulder_depth_m: Float64Array
    upper_arm_m: Float64Array
    forearm_m: Float64Array
    rotation_camera_body: Float64Array
    elbow_confidence: Float64Array
    wrist_confidence: Float64Array
    timestamps_s: Float64Array
    def __init__(self, elbow_px: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_px: _Optional[_Union[Float64Array, _Mapping]] = ..., shoulder_in_camera_m: _Optional[_Union[Float64Array, _Mapping]] = ..., shoulder_px: _Optional[_Union[Float64Array, _Mapping]] = ..., shoulder_depth_m: _Optional[_Union[Float64Array, _Mapping]] = ..., upper_arm_m: _Optional[_Union[Float64Array, _Mapping]] = ..., forearm_m: _Optional[_Union[Float64Array, _Mapping]] = ..., rotation_camera_body: _Optional[_Union[Float64Array, _Mapping]] = ..., elbow_confidence: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_confidence: _Optional[_Union[Float64Array, _Mapping]] = ..., timestamps_s: _Optional[_Union[Float64Array, _Mapping]] = ...) -> None: ...

class CandidateArrays(_message.Message):
    __slots__ = ("candidates_per_frame", "count", "slot", "elbow_in_camera_m", "wrist_in_camera_m", "elbow_in_torso_m", "wrist_in_torso_m", "joint_angles_rad", "ik_branch", "limit_distance_rad", "flags", "elbow_miss_m", "wrist_miss_m", "elbow_incidence", "wrist_incidence", "cost", "plausible", "elbow_covariance_m2", "wrist_covariance_m2")
    CANDIDATES_PER_FRAME_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    SLOT_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_CAMERA_M_FIELD_NUMBER: _ClassVar[int]
    ELBOW_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_IN_TORSO_M_FIELD_NUMBER: _ClassVar[int]
    JOINT_ANGLES_RAD_FIELD_NUMBER: _ClassVar[int]
    IK_BRANCH_FIELD_NUMBER: _ClassVar[int]
    LIMIT_DISTANCE_RAD_FIELD_NUMBER: _ClassVar[int]
    FLAGS_FIELD_NUMBER: _ClassVar[int]
    ELBOW_MISS_M_FIELD_NUMBER: _ClassVar[int]
    WRIST_MISS_M_FIELD_NUMBER: _ClassVar[int]
    ELBOW_INCIDENCE_FIELD_NUMBER: _ClassVar[int]
    WRIST_INCIDENCE_FIELD_NUMBER: _ClassVar[int]
    COST_FIELD_NUMBER: _ClassVar[int]
    PLAUSIBLE_FIELD_NUMBER: _ClassVar[int]
    ELBOW_COVARIANCE_M2_FIELD_NUMBER: _ClassVar[int]
    WRIST_COVARIANCE_M2_FIELD_NUMBER: _ClassVar[int]
    candidates_per_frame: int
    count: Int32Array
    slot: Int32Array
    elbow_in_camera_m: Float64Array
    wrist_in_camera_m: Float64Array
    elbow_in_torso_m: Float64Array
    wrist_in_torso_m: Float64Array
    joint_angles_rad: Float64Array
    ik_branch: Int32Array
    limit_distance_rad: Float64Array
    flags: Int32Array
    elbow_miss_m: Float64Array
    wrist_miss_m: Float64Array
    elbow_incidence: Float64Array
    wrist_incidence: Float64Array
    cost: Float64Array
    plausible: Int32Array
    elbow_covariance_m2: Float64Array
    wrist_covariance_m2: Float64Array
    def __init__(self, candidates_per_frame: _Optional[int] = ..., count: _Optional[_Union[Int32Array, _Mapping]] = ..., slot: _Optional[_Union[Int32Array, _Mapping]] = ..., elbow_in_camera_m: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_in_camera_m: _Optional[_Union[Float64Array, _Mapping]] = ..., elbow_in_torso_m: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_in_torso_m: _Optional[_Union[Float64Array, _Mapping]] = ..., joint_angles_rad: _Optional[_Union[Float64Array, _Mapping]] = ..., ik_branch: _Optional[_Union[Int32Array, _Mapping]] = ..., limit_distance_rad: _Optional[_Union[Float64Array, _Mapping]] = ..., flags: _Optional[_Union[Int32Array, _Mapping]] = ..., elbow_miss_m: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_miss_m: _Optional[_Union[Float64Array, _Mapping]] = ..., elbow_incidence: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_incidence: _Optional[_Union[Float64Array, _Mapping]] = ..., cost: _Optional[_Union[Float64Array, _Mapping]] = ..., plausible: _Optional[_Union[Int32Array, _Mapping]] = ..., elbow_covariance_m2: _Optional[_Union[Float64Array, _Mapping]] = ..., wrist_covariance_m2: _Optional[_Union[Float64Array, _Mapping]] = ...) -> None: ...
