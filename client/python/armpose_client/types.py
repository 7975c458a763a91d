"""Plain-Python inputs and results of the client (dataclasses of floats and numpy arrays).

Shapes: N frames, K candidates per frame (1 with ``best_only``, else 4), T trajectory
samples. Units are in the names: ``_px`` pixels, ``_m`` metres, ``_rad`` radians.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from armpose_client import arrays
from armpose_proto.v1 import types_pb2 as pb


class FrameStatus(enum.IntEnum):
    """Outcome of a frame (the wire values of armpose.v1.FrameStatus)."""

    UNSPECIFIED = 0
    OK = 1
    INVALID_INPUT = 2
    LOW_CONFIDENCE = 3
    NO_CANDIDATE = 4


class CandidateFlag(enum.IntFlag):
    """Bits of a candidate's ``flags`` (armpose.v1.CandidateFlag; tests/test_client_enums.py
    checks every member against the proto descriptor)."""

    NONE = 0
    ELBOW_DOUBLE_ROOT = 1 << 0
    WRIST_DOUBLE_ROOT = 1 << 1
    ELBOW_RAY_MISSED = 1 << 2
    WRIST_RAY_MISSED = 1 << 3
    STRAIGHT_ARM = 1 << 4
    SHOULDER_SINGULAR = 1 << 5
    OUTSIDE_LIMITS = 1 << 6
    GROSS_MISS = 1 << 7
    LOW_INCIDENCE = 1 << 8
    WRIST_MISS_KEPT = 1 << 9


@dataclass(frozen=True)
class Camera:
    """Camera intrinsics [px] and OpenCV distortion coefficients."""

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    skew_px: float = 0.0
    distortion: tuple[float, ...] = ()
    width_px: int = 0
    height_px: int = 0

    def to_proto(self) -> pb.Camera:
        """The armpose.v1.Camera message."""
        return pb.Camera(fx_px=self.fx_px, fy_px=self.fy_px, cx_px=self.cx_px, cy_px=self.cy_px,
                         skew_px=self.skew_px, distortion=list(self.distortion),
                         width_px=int(self.width_px), height_px=int(self.height_px))


@dataclass(frozen=True)
class SolveOptions:
    """Solver options; None = the server's default (see armpose.v1.SolveOptions)."""

    pixel_sigma_px: float | None = None
    limit_margin_sigmas: float | None = None
    miss_tolerance_sigmas: float | None = None
    double_root_tol_m: float | None = None
    straight_arm_tol_rad: float | None = None
    min_confidence: float | None = None
    weight_limit: float | None = None
    weight_comfort: float | None = None
    weight_geometry: float | None = None
    covariance: bool = False
    keep_wrist_misses: bool = False

    def to_proto(self) -> pb.SolveOptions:
        """The armpose.v1.SolveOptions message (only the fields that are set)."""
        return pb.SolveOptions(**{k: v for k, v in self.__dict__.items() if v is not None and v is not False})


@dataclass
class Candidate:
    """One posture of a frame (armpose.v1.Candidate): 3D points [m], angles [rad], costs."""

    slot: int
    elbow_root: str
    wrist_root: str
    elbow_in_camera_m: NDArray[np.float64]
    wrist_in_camera_m: NDArray[np.float64]
    elbow_in_torso_m: NDArray[np.float64]
    wrist_in_torso_m: NDArray[np.float64]
    joint_angles_rad: NDArray[np.float64]
    ik_branch: int
    limit_distance_rad: NDArray[np.float64]
    flags: int
    elbow_miss_m: float
    wrist_miss_m: float
    elbow_incidence: float
    wrist_incidence: float
    cost: dict[str, float]
    plausible: bool
    elbow_covariance_m2: NDArray[np.float64] | None = None
    wrist_covariance_m2: NDArray[np.float64] | None = None

    @property
    def flag_names(self) -> list[str]:
        """Names of the flags that are set."""
        return [f.name for f in CandidateFlag if f.value and self.flags & f.value and f.name]

    @classmethod
    def from_proto(cls, m: pb.Candidate) -> "Candidate":
        # One numpy call for the four points (rows are views) and slices of the repeated
        # fields (``[:]`` is a list, which numpy reads far faster than the container).
        e, w, et, wt = m.elbow_in_camera_m, m.wrist_in_camera_m, m.elbow_in_torso_m, m.wrist_in_torso_m
        points = np.array([[e.x, e.y, e.z], [w.x, w.y, w.z], [et.x, et.y, et.z], [wt.x, wt.y, wt.z]])
        c = m.cost
        return cls(
            slot=m.slot, elbow_root=_ROOTS.get(m.elbow_root, ""), wrist_root=_ROOTS.get(m.wrist_root, ""),
            elbow_in_camera_m=points[0], wrist_in_camera_m=points[1],
            elbow_in_torso_m=points[2], wrist_in_torso_m=points[3],
            joint_angles_rad=np.array(m.joint_angles_rad[:], dtype=float), ik_branch=m.ik_branch,
            limit_distance_rad=np.array(m.limit_distance_rad[:], dtype=float), flags=m.flags,
            elbow_miss_m=m.elbow_miss_m, wrist_miss_m=m.wrist_miss_m,
            elbow_incidence=m.elbow_incidence, wrist_incidence=m.wrist_incidence,
            cost={"limit": c.limit, "comfort": c.comfort, "geometry": c.geometry, "motion": c.motion,
                  "total": c.total},
            plausible=m.plausible, elbow_covariance_m2=_matrix3(m.elbow_covariance_m2),
            wrist_covariance_m2=_matrix3(m.wrist_covariance_m2))


_ROOTS = {pb.ROOT_NEAR: "near", pb.ROOT_FAR: "far"}


def _matrix3(values) -> NDArray[np.float64] | None:
    """(3, 3) from 9 row-major values, None when empty."""
    return np.array(values[:], dtype=float).reshape(3, 3) if len(values) else None


@dataclass
class FrameResult:
    """SolveFrame answer: status and candidates, best first."""

    status: FrameStatus
    candidates: list[Candidate]

    @property
    def best(self) -> Candidate | None:
        """The best-ranked candidate or None."""
        return self.candidates[0] if self.candidates else None


@dataclass
class FrameError:
    """Why frame ``frame_index`` was not solved."""

    frame_index: int
    field: str
    reason: str


@dataclass
class CandidateArrays:
    """Candidates of N frames, (N, K, ...) ranked best first; padding has slot -1."""

    count: NDArray[np.int32]               # (N,)
    slot: NDArray[np.int32]                # (N, K)
    elbow_in_camera_m: NDArray[np.float64]  # (N, K, 3)
    wrist_in_camera_m: NDArray[np.float64]  # (N, K, 3)
    elbow_in_torso_m: NDArray[np.float64]   # (N, K, 3)
    wrist_in_torso_m: NDArray[np.float64]   # (N, K, 3)
    joint_angles_rad: NDArray[np.float64]   # (N, K, 4)
    ik_branch: NDArray[np.int32]            # (N, K)
    limit_distance_rad: NDArray[np.float64]  # (N, K, 4)
    flags: NDArray[np.int32]                # (N, K)
    elbow_miss_m: NDArray[np.float64]       # (N, K)
    wrist_miss_m: NDArray[np.float64]       # (N, K)
    elbow_incidence: NDArray[np.float64]    # (N, K)
    wrist_incidence: NDArray[np.float64]    # (N, K)
    cost: NDArray[np.float64]               # (N, K, 5) limit, comfort, geometry, motion, total
    plausible: NDArray[np.bool_]            # (N, K)
    elbow_covariance_m2: NDArray[np.float64] | None = None  # (N, K, 3, 3)
    wrist_covariance_m2: NDArray[np.float64] | None = None  # (N, K, 3, 3)

    @classmethod
    def from_proto(cls, m: pb.CandidateArrays) -> "CandidateArrays":
        values = {name: arrays.from_proto(getattr(m, name)) for name in cls.__dataclass_fields__}
        return cls._finish(values)

    @classmethod
    def from_wire(cls, buf, span: tuple[int, int] | None) -> "CandidateArrays":
        """Read a ``CandidateArrays`` straight from wire bytes ``buf[span]`` (raw-bytes
        arrays become zero-copy views of ``buf``); same result as :meth:`from_proto`."""
        by_number = {f.number: f for f in pb.CandidateArrays.DESCRIPTOR.fields}
        values: dict = {}
        if span is not None:
            for number, wire, value in arrays.fields(buf, *span):
                f = by_number.get(number)
                if f is not None and f.message_type is not None and wire == 2 and f.name in cls.__dataclass_fields__:
                    values[f.name] = arrays.from_wire(buf, value, getattr(pb, f.message_type.name))
        empty = {"Float64Array": np.zeros(0, "<f8"), "Int32Array": np.zeros(0, "<i4")}
        for name in cls.__dataclass_fields__:
            if name not in values:
                values[name] = empty[pb.CandidateArrays.DESCRIPTOR.fields_by_name[name].message_type.name]
        return cls._finish(values)

    @classmethod
    def _finish(cls, values: dict) -> "CandidateArrays":
        values["plausible"] = values["plausible"].astype(bool)
        for name in ("elbow_covariance_m2", "wrist_covariance_m2"):
            if values[name].size == 0:
                values[name] = None
        return cls(**values)


@dataclass
class BatchResult:
    """SolveBatch answer: per-frame status (N,), candidates, per-frame errors."""

    status: NDArray[np.int32]
    candidates: CandidateArrays
    errors: list[FrameError] = field(default_factory=list)

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.status.shape[0])


@dataclass
class TrackResult:
    """One TrackSequence answer: M rows (a frame's provisional or final decision)."""

    frame_index: NDArray[np.int32]     # (M,)
    timestamps_s: NDArray[np.float64]  # (M,)
    is_final: NDArray[np.bool_]        # (M,)
    status: NDArray[np.int32]          # (M,) FrameStatus
    chosen_slot: NDArray[np.int32]     # (M,) -1 = none
    candidates: CandidateArrays
    errors: list[FrameError]
    decoder: str = ""                  # set in the first answer only
    lag_frames: int = 0


@dataclass
class Violation:
    """A joint above its velocity or acceleration limit in one frame."""

    frame_index: int
    joint_index: int
    kind: str      # "velocity" or "acceleration"
    value: float   # |q̇| [rad/s] or |q̈| [rad/s²]
    limit: float


@dataclass
class MotionResult:
    """CheckMotion answer, arrays over T frames."""

    velocity_rad_s: NDArray[np.float64]        # (T, 4)
    acceleration_rad_s2: NDArray[np.float64]   # (T, 4)
    velocity_violation: NDArray[np.bool_]      # (T, 4)
    acceleration_violation: NDArray[np.bool_]  # (T, 4)
    singular: NDArray[np.bool_]                # (T,)
    min_singular_value: NDArray[np.float64]    # (T,)
    violations: list[Violation]


@dataclass
class JointInfo:
    """One DH row of the model (armpose.v1.DhRow)."""

    name: str
    alpha_rad: float
    a_m: float
    r_m: float
    revolute: bool
    theta_offset_rad: float
    lower_rad: float
    upper_rad: float
    velocity_limit_rad_s: float
    acceleration_limit_rad_s2: float


@dataclass
class ModelInfo:
    """GetModel answer."""

    name: str
    upper_arm_m: float
    forearm_m: float
    rows: list[JointInfo]
    comfort_q_rad: NDArray[np.float64]
    rotation_torso_base: NDArray[np.float64]  # (3, 3)
    urdf: str
    modeled_side: str
    source: str

    @property
    def lower_rad(self) -> NDArray[np.float64]:
        """(4,) lower joint limits [rad]."""
        return np.array([r.lower_rad for r in self.rows if r.revolute])

    @property
    def upper_rad(self) -> NDArray[np.float64]:
        """(4,) upper joint limits [rad]."""
        return np.array([r.upper_rad for r in self.rows if r.revolute])
