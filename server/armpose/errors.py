"""Typed domain errors of the ArmPose core.

Every error that a caller can cause carries the offending field (a dotted path such as
``frames[3].elbow_px`` or ``camera.fx_px``) so that the CLI prints it on one line and the
gRPC layer maps it to INVALID_ARGUMENT with a BadRequest field violation. The mapping
to gRPC status codes lives in one place: ``armpose.service.status``.
"""

from __future__ import annotations


class ArmPoseError(Exception):
    """Base class of every error raised on purpose by ArmPose."""


class InvalidInputError(ArmPoseError, ValueError):
    """A request field is missing, malformed or physically impossible.

    Attributes:
        field: dotted path of the offending field, e.g. ``"frames[2].shoulder.depth_m"``.
        reason: human-readable explanation (one line).
        frame: index of the frame in a batch or sequence, or ``None``.
    """

    def __init__(self, field: str, reason: str, frame: int | None = None) -> None:
        self.field = field
        self.reason = reason
        self.frame = frame
        where = f"{field}" if frame is None or field.startswith("frames[") else f"frames[{frame}].{field}"
        super().__init__(f"{where}: {reason}")

    @property
    def path(self) -> str:
        """Field path including the frame index when there is one."""
        if self.frame is None or self.field.startswith("frames["):
            return self.field
        return f"frames[{self.frame}].{self.field}"


class ModelFileError(ArmPoseError):
    """The arm-model file (TOML) cannot be read or is inconsistent."""

    def __init__(self, path: str, field: str, reason: str) -> None:
        self.path = path
        self.field = field
        self.reason = reason
        super().__init__(f"{path}: {field}: {reason}")


class CalibrationFileError(ArmPoseError):
    """A camera calibration file cannot be read or lacks a field."""

    def __init__(self, path: str, field: str, reason: str) -> None:
        self.path = path
        self.field = field
        self.reason = reason
        super().__init__(f"{path}: {field}: {reason}")


class DependencyMissingError(ArmPoseError):
    """An optional component (e.g. the MediaPipe detector) is not installed or not usable."""

    def __init__(self, component: str, reason: str) -> None:
        self.component = component
        self.reason = reason
        super().__init__(f"{component}: {reason}")
