"""The service's limits (each one a flag of ``armpose serve``, docs/SERVICE.md) and the
answer sizes they are checked against, computed before any work is done.

Sizes are upper bounds of the serialized answer with raw-bytes arrays, which is never
smaller than the packed one for the same content (a packed double is 8 bytes too, a
packed int32 of these fields 1-5 bytes instead of 4: only the int32 fields can be
larger packed, by at most 1 byte per value for values >= 2^21, i.e. frame indices of
streams longer than two million frames: that margin is in :data:`INT_BYTES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from armpose.service.status import ResourceLimitError


@dataclass(frozen=True)
class ServiceLimits:
    """Documented limits (docs/SERVICE.md, "Limits"); defaults are the serve defaults.

    Attributes:
        max_message_bytes: largest message received or sent [bytes].
        max_batch_frames: frames per SolveBatch request or TrackSequence chunk.
        max_motion_frames: frames per CheckMotion request (its work is ~60 µs per frame).
        max_lag_frames: largest TrackSequence ``lag_frames`` (the decoder keeps this many
            frames per stream).
        max_frame_errors: FrameErrors listed in one answer (the first ones; every bad
            frame's status says INVALID_INPUT).
        max_streams: open TrackSequence streams; one more gets RESOURCE_EXHAUSTED.
        max_batch_calls: SolveBatch and CheckMotion calls running at once (each may take
            the solver threads for a while); one more gets RESOURCE_EXHAUSTED.
        max_unary_calls: other ArmPose calls running at once.
        stream_idle_timeout_s: a stream that sends nothing for this long is ended with
            DEADLINE_EXCEEDED (0: never).
        inline_frames: work on at most this many frames runs on the server's event loop;
            larger work goes to the solver threads.
        chunk_frames: SolveBatch is solved in chunks of this many frames; the deadline and
            cancellation are checked between chunks.
    """

    max_message_bytes: int = 64 * 1024 * 1024
    max_batch_frames: int = 200_000
    max_motion_frames: int = 50_000
    max_lag_frames: int = 300
    max_frame_errors: int = 1000
    max_streams: int = 4096
    max_batch_calls: int = 8
    max_unary_calls: int = 512
    stream_idle_timeout_s: float = 60.0
    inline_frames: int = 256
    chunk_frames: int = 32768

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            low = 0 if f.name == "stream_idle_timeout_s" else 1
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and low <= value < math.inf):
                raise ValueError(f"ServiceLimits.{f.name} must be a finite number >= {low}, got {value!r}")


# Upper bounds of the encoded parts [bytes]. An array field: key + length + shape
# (key, length, <= 4 dims of <= 5 bytes) + data key + length = ARRAY_HEAD at most.
ARRAY_HEAD = 2 + 5 + 2 + 5 * 4 + 1 + 5
INT_BYTES = 4 + 1
# One answered candidate in CandidateArrays: 4 Vec3 (24 B), q and limit distance (32 B
# each), 4 misses/incidences (8 B), cost (5 doubles); slot, branch, flags, plausible.
CANDIDATE_BYTES = 4 * 24 + 2 * 32 + 4 * 8 + 40 + 4 * INT_BYTES
COVARIANCE_BYTES = 2 * 72
CANDIDATE_ARRAYS = 19  # array fields of CandidateArrays (+ candidates_per_frame)
# A FrameError: frame index, field path (< 120 B), reason (< 400 B) with keys and lengths.
FRAME_ERROR_BYTES = 2 + 6 + 3 + 120 + 3 + 400
# CheckMotion: per frame velocity and acceleration (4 doubles each), violation flags
# (4 int32 each), singular (int32), min singular value (double); per violation (at most
# 8 per frame) a MotionViolation message.
MOTION_FRAME_BYTES = 2 * 32 + 2 * 4 * INT_BYTES + INT_BYTES + 8
VIOLATION_BYTES = 2 + 6 + 6 + 2 + 9 + 9


def candidate_rows_bytes(rows: int, k: int, covariance: bool) -> int:
    """Bound of a ``CandidateArrays`` of ``rows`` frames with ``k`` candidates each."""
    per_row = INT_BYTES + k * (CANDIDATE_BYTES + (COVARIANCE_BYTES if covariance else 0))
    return 8 + CANDIDATE_ARRAYS * ARRAY_HEAD + rows * per_row


def batch_answer_bytes(n: int, k: int, covariance: bool, max_errors: int) -> int:
    """Bound of a SolveBatchResponse for ``n`` frames (status, candidates, errors)."""
    return 8 + ARRAY_HEAD + n * INT_BYTES + candidate_rows_bytes(n, k, covariance) + \
        min(n, max_errors) * FRAME_ERROR_BYTES


def track_answer_bytes(rows: int, k: int, covariance: bool, max_errors: int) -> int:
    """Bound of a TrackSequenceResponse with ``rows`` rows (frame index, timestamp,
    is_final, status, chosen slot per row) and its session info."""
    return 64 + 5 * ARRAY_HEAD + rows * (4 * INT_BYTES + 8) + candidate_rows_bytes(rows, k, covariance) + \
        min(rows, max_errors) * FRAME_ERROR_BYTES


def motion_answer_bytes(n: int) -> int:
    """Bound of a CheckMotionResponse of ``n`` frames (every joint of every frame may
    violate both limits)."""
    return 6 * ARRAY_HEAD + n * (MOTION_FRAME_BYTES + 8 * VIOLATION_BYTES)


def check_answer(size: int, limits: ServiceLimits, hint: str) -> None:
    """Raise RESOURCE_EXHAUSTED when an answer bound exceeds ``max_message_bytes``."""
    if size > limits.max_message_bytes:
        raise ResourceLimitError("max_message_bytes", size, limits.max_message_bytes,
                                 f"the answer would be too large: {hint}")


def check_count(name: str, value: int, maximum: int, hint: str = "") -> None:
    """Raise RESOURCE_EXHAUSTED when ``value`` exceeds the limit ``name``."""
    if value > maximum:
        raise ResourceLimitError(name, value, maximum, hint)
