"""Bit flags carried by every candidate (SPEC §4.3, §6). Never silent: each special case
of the solver sets one of these on the candidates it affects."""

from __future__ import annotations

import enum


class CandidateFlag(enum.IntFlag):
    """Per-candidate flags (``uint32`` bit field on the wire and in batch arrays)."""

    NONE = 0
    ELBOW_DOUBLE_ROOT = 1 << 0   # Δ ≈ 0 for the elbow: upper arm parallel to the image plane
    WRIST_DOUBLE_ROOT = 1 << 1   # Δ ≈ 0 for the wrist: forearm parallel to the image plane
    ELBOW_RAY_MISSED = 1 << 2    # Δ < 0 for the elbow: closest point used, see elbow_miss_m
    WRIST_RAY_MISSED = 1 << 3    # Δ < 0 for the wrist: closest point used, see wrist_miss_m
    STRAIGHT_ARM = 1 << 4        # θ4 ≈ 0: humeral rotation unobservable, chosen not measured
    SHOULDER_SINGULAR = 1 << 5   # upper arm along base z: θ1 unobservable, chosen not measured
    OUTSIDE_LIMITS = 1 << 6      # a joint is outside its limits beyond the soft margin
    GROSS_MISS = 1 << 7          # a ray misses its sphere by more than the noise tolerance
    LOW_INCIDENCE = 1 << 8       # a ray is nearly tangent to its sphere: depth poorly determined
    WRIST_MISS_KEPT = 1 << 9     # the wrist ray misses beyond the tolerance: kept, not dropped as the
                                 # paper does (SolveOptions.keep_wrist_misses)

    @classmethod
    def names(cls, value: int) -> list[str]:
        """Names of the flags set in ``value``, in bit order."""
        return [f.name for f in cls if f.value and value & f.value and f.name]


class FrameStatus(enum.IntEnum):
    """Outcome of one frame."""

    OK = 0               # at least one candidate
    INVALID_INPUT = 1    # a field of this frame is bad; see the frame's error
    LOW_CONFIDENCE = 2   # the elbow or wrist keypoint is below the confidence threshold
    NO_CANDIDATE = 3     # every branch was eliminated (roots behind the camera, gross wrist miss)
