"""The arm-model file (TOML) and its in-memory form.

The file holds the modified Denavit–Hartenberg table of SPEC §6, the default segment
lengths, the joint limits (degrees, as the paper gives them), the per-joint velocity
and acceleration limits, the comfort posture and the constant rotation from the torso
frame to the DH base frame 0. See ``models/human_arm.toml`` (package data
``armpose/model/data/human_arm.toml``) for the documented format.

Convention:
    ``T_i = Rx(alpha_i) · Tx(a_i) · Rz(theta_offset_i + q_i) · Tz(r_i)``.
    ``q_i`` is the joint variable that Pinocchio, the API and the wire use; the joint
    limits apply to ``q_i`` (compared modulo 2π). ``r_i`` is 0 or one of the two
    segment lengths, so one table serves every arm size.
"""

from __future__ import annotations

import importlib.resources
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from armpose.errors import ModelFileError

SEGMENTS = ("none", "upper_arm", "forearm")


@dataclass(frozen=True)
class DHRow:
    """One row of the modified DH table.

    Attributes:
        name: joint name (``shoulder_azimuth`` ...), used in the URDF and in reports.
        alpha_rad: twist about the previous x axis [rad].
        a_m: offset along the previous x axis [m].
        r_segment: which length ``r_i`` is: ``"none"`` (0), ``"upper_arm"`` or ``"forearm"``.
        theta_offset_rad: constant added to the joint variable, ``theta_i = q_i + offset`` [rad].
        lower_rad, upper_rad: joint-limit interval of ``q_i`` [rad] (modulo 2π).
        velocity_limit_rad_s: max |q̇_i| [rad/s].
        acceleration_limit_rad_s2: max |q̈_i| [rad/s²].
    """

    name: str
    alpha_rad: float
    a_m: float
    r_segment: str
    theta_offset_rad: float = 0.0
    lower_rad: float = -math.pi
    upper_rad: float = math.pi
    velocity_limit_rad_s: float = math.inf
    acceleration_limit_rad_s2: float = math.inf


@dataclass(frozen=True)
class ArmModelSpec:
    """Everything the model file says, with lengths in metres and angles in radians.

    Attributes:
        name: model name.
        upper_arm_m: default shoulder-to-elbow length l1 [m].
        forearm_m: default elbow-to-wrist length l2 [m].
        joints: the four revolute rows (θ1..θ4).
        wrist: the fixed fifth row that carries the forearm to the wrist frame.
        R_torso_base: (3, 3) rotation of DH frame 0 expressed in the torso frame
            (columns = base axes in torso coordinates), so ``p_torso = R @ p_base``.
        comfort_q_rad: (4,) comfortable posture used by the comfort cost.
        source: path of the file this came from ("" when built in code).
    """

    name: str
    upper_arm_m: float
    forearm_m: float
    joints: tuple[DHRow, DHRow, DHRow, DHRow]
    wrist: DHRow
    R_torso_base: np.ndarray
    comfort_q_rad: np.ndarray
    source: str = ""
    notes: dict[str, str] = field(default_factory=dict)

    @property
    def rows(self) -> tuple[DHRow, ...]:
        """All five DH rows, revolute first."""
        return (*self.joints, self.wrist)

    @property
    def lower_rad(self) -> np.ndarray:
        """(4,) lower joint limits [rad]."""
        return np.array([j.lower_rad for j in self.joints])

    @property
    def upper_rad(self) -> np.ndarray:
        """(4,) upper joint limits [rad]."""
        return np.array([j.upper_rad for j in self.joints])

    @property
    def theta_offset_rad(self) -> np.ndarray:
        """(4,) DH angle offsets, ``theta = q + offset`` [rad]."""
        return np.array([j.theta_offset_rad for j in self.joints])

    @property
    def velocity_limit_rad_s(self) -> np.ndarray:
        """(4,) per-joint velocity limits [rad/s]."""
        return np.array([j.velocity_limit_rad_s for j in self.joints])

    @property
    def acceleration_limit_rad_s2(self) -> np.ndarray:
        """(4,) per-joint acceleration limits [rad/s²]."""
        return np.array([j.acceleration_limit_rad_s2 for j in self.joints])

    def length_of(self, row: DHRow, upper_arm_m: float | None = None, forearm_m: float | None = None) -> float:
        """Value of ``r_i`` for ``row`` with the given (or default) segment lengths [m]."""
        if row.r_segment == "upper_arm":
            return self.upper_arm_m if upper_arm_m is None else upper_arm_m
        if row.r_segment == "forearm":
            return self.forearm_m if forearm_m is None else forearm_m
        return 0.0

    def with_lengths(self, upper_arm_m: float, forearm_m: float) -> "ArmModelSpec":
        """Copy with other default segment lengths [m]."""
        return replace(self, upper_arm_m=float(upper_arm_m), forearm_m=float(forearm_m))


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF/ROS fixed-axis roll-pitch-yaw: ``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` [rad]."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def matrix_to_rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_to_matrix` (pitch in [-π/2, π/2]) [rad]."""
    r = np.asarray(rotation, dtype=float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put everything in yaw
        return 0.0, pitch, math.atan2(-r[0, 1], r[1, 1])
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def _number(table: dict, key: str, where: str, path: str, *, positive: bool = False) -> float:
    if key not in table:
        raise ModelFileError(path, f"{where}.{key}", "missing")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ModelFileError(path, f"{where}.{key}", f"must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ModelFileError(path, f"{where}.{key}", f"must be > 0, got {value!r}")
    return float(value)


def _row(table: dict, where: str, path: str, revolute: bool) -> DHRow:
    segment = table.get("r", "none")
    if segment not in SEGMENTS:
        raise ModelFileError(path, f"{where}.r", f"must be one of {SEGMENTS}, got {segment!r}")
    name = table.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise ModelFileError(path, f"{where}.name", f"must be an identifier, got {name!r}")
    row = DHRow(
        name=name,
        alpha_rad=math.radians(_number(table, "alpha_deg", where, path)),
        a_m=_number(table, "a_m", where, path),
        r_segment=segment,
    )
    if not revolute:
        return row
    lower = _number(table, "lower_deg", where, path)
    upper = _number(table, "upper_deg", where, path)
    if not lower < upper or upper - lower > 360:
        raise ModelFileError(path, f"{where}.upper_deg", f"need lower < upper <= lower + 360, got [{lower}, {upper}]")
    return replace(
        row,
        theta_offset_rad=math.radians(_number(table, "theta_offset_deg", where, path)),
        lower_rad=math.radians(lower),
        upper_rad=math.radians(upper),
        velocity_limit_rad_s=_number(table, "velocity_limit_rad_s", where, path, positive=True),
        acceleration_limit_rad_s2=_number(table, "acceleration_limit_rad_s2", where, path, positive=True),
    )


def parse_model(text: str, path: str = "<string>") -> ArmModelSpec:
    """Parse the TOML text of a model file.

    Raises:
        ModelFileError: naming the file and the key that is missing or wrong.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(path, "<toml>", str(exc)) from exc
    segments = doc.get("segments", {})
    joints = doc.get("joints", [])
    if len(joints) != 4:
        raise ModelFileError(path, "joints", f"need exactly 4 [[joints]] rows, got {len(joints)}")
    base = doc.get("base", {})
    rpy = base.get("rotation_rpy_deg")
    if not (isinstance(rpy, list) and len(rpy) == 3 and all(isinstance(v, (int, float)) for v in rpy)):
        raise ModelFileError(path, "base.rotation_rpy_deg", f"need 3 numbers [roll, pitch, yaw], got {rpy!r}")
    comfort = doc.get("comfort", {}).get("q_deg")
    if not (isinstance(comfort, list) and len(comfort) == 4):
        raise ModelFileError(path, "comfort.q_deg", f"need 4 numbers, got {comfort!r}")
    rows = tuple(_row(j, f"joints[{i}]", path, revolute=True) for i, j in enumerate(joints))
    return ArmModelSpec(
        name=str(doc.get("name", "arm")),
        upper_arm_m=_number(segments, "upper_arm_m", "segments", path, positive=True),
        forearm_m=_number(segments, "forearm_m", "segments", path, positive=True),
        joints=rows,  # type: ignore[arg-type]
        wrist=_row(doc.get("wrist", {}), "wrist", path, revolute=False),
        R_torso_base=rpy_to_matrix(*(math.radians(v) for v in rpy)),
        comfort_q_rad=np.radians(np.array(comfort, dtype=float)),
        source=path,
    )


def default_model_path() -> Path:
    """Path of the embedded default model: package data ``armpose/model/data/human_arm.toml``
    (``models/human_arm.toml`` in the repository links to it)."""
    return Path(str(importlib.resources.files("armpose.model").joinpath("data", "human_arm.toml")))


def load_model(path: str | Path | None = None) -> ArmModelSpec:
    """Load a model file (default: the embedded human-arm model)."""
    p = Path(path) if path is not None else default_model_path()
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelFileError(str(p), "<file>", exc.strerror or str(exc)) from exc
    return parse_model(text, str(p))
