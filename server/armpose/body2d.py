"""Whole-body 2D keypoints of one person over a sequence: the exchange type between the
keypoint readers (``armpose.keypoints``), the observation model of the real-motion
benchmark (``armpose.realmotion``) and the scene estimation (``armpose.scene``).

Convention:
    Pixels, origin at the top-left pixel corner (OpenCV). "left"/"right" are the
    person's own sides, as pose estimators label them. A joint that a frame does not
    have is NaN in ``points_px`` with confidence 0: readers never invent (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armpose.errors import InvalidInputError

#: Canonical joint names, in this order wherever a layout has them.
JOINTS: tuple[str, ...] = (
    "nose", "neck",
    "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow",
    "left_wrist", "right_wrist",
    "left_hip", "right_hip", "mid_hip",
)


@dataclass
class BodyTrack:
    """One person's keypoints over N frames.

    Attributes:
        joints: names of the J joints held (a subset of :data:`JOINTS`, any order).
        points_px: (N, J, 2) pixel coordinates, NaN where absent.
        confidence: (N, J) detector scores in [0, 1]; 0 where absent.
        frame_index: (N,) source frame numbers, increasing (numeric file order).
        timestamps_s: (N,) times [s], or None when only the frame order is known.
        image_size_px: (width, height) [px] when the source says, else None.
        skeleton: name of the layout it was read from (e.g. ``"body25b"``).
        source: file or description, for messages.
        person_id: the source's person id, or the tracker's, or None.
    """

    joints: tuple[str, ...]
    points_px: np.ndarray
    confidence: np.ndarray
    frame_index: np.ndarray
    timestamps_s: np.ndarray | None = None
    image_size_px: tuple[int, int] | None = None
    skeleton: str = ""
    source: str = "<input>"
    person_id: int | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.points_px = np.asarray(self.points_px, dtype=np.float64)
        self.confidence = np.asarray(self.confidence, dtype=np.float64)
        self.frame_index = np.asarray(self.frame_index, dtype=np.int64)
        n, j = len(self.frame_index), len(self.joints)
        unknown = [name for name in self.joints if name not in JOINTS]
        if unknown:
            raise InvalidInputError("joints", f"unknown joint names {unknown}; known: {list(JOINTS)}")
        if self.points_px.shape != (n, j, 2):
            raise InvalidInputError("points_px", f"expected shape ({n}, {j}, 2), got {self.points_px.shape}")
        if self.confidence.shape != (n, j):
            raise InvalidInputError("confidence", f"expected shape ({n}, {j}), got {self.confidence.shape}")
        if self.timestamps_s is not None:
            self.timestamps_s = np.asarray(self.timestamps_s, dtype=np.float64)
            if self.timestamps_s.shape != (n,):
                raise InvalidInputError("timestamps_s", f"expected shape ({n},), got {self.timestamps_s.shape}")

    @property
    def n(self) -> int:
        """Number of frames."""
        return len(self.frame_index)

    def has(self, joint: str) -> bool:
        """Whether the layout holds ``joint`` at all."""
        return joint in self.joints

    def point(self, joint: str) -> np.ndarray:
        """(N, 2) pixels of ``joint`` (NaN where absent)."""
        return self.points_px[:, self._column(joint)]

    def score(self, joint: str) -> np.ndarray:
        """(N,) confidence of ``joint`` (0 where absent)."""
        return self.confidence[:, self._column(joint)]

    def _column(self, joint: str) -> int:
        try:
            return self.joints.index(joint)
        except ValueError:
            raise InvalidInputError("joints", f"{self.source}: layout {self.skeleton or '?'} has no {joint}") from None
