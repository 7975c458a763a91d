"""2D keypoints straight from a video: frames through ``cv2.VideoCapture``, one pose
landmarker per frame, tracks through the same code as the keypoint files.

The default landmarker is MediaPipe's legacy Pose solution (BlazePose 33, one person), the
only MediaPipe whose model ships inside the wheel (``mediapipe`` <= 0.10.21:
``modules/pose_landmark/pose_landmark_full.tflite``). Those wheels need protobuf < 5 while
ArmPose needs protobuf >= 7.35 (its generated gRPC code), and under protobuf 7 the
solution fails (``FieldDescriptor`` has no ``label``); later MediaPipe wheels carry no pose
model (the Tasks API downloads ``pose_landmarker.task`` at run time). So no ``[detect]``
extra is declared; see docs/KEYPOINTS.md. Any other landmarker can be passed in.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from armpose.body2d import BodyTrack
from armpose.errors import DependencyMissingError, InvalidInputError
from armpose.keypoints.formats import landmark_detections
from armpose.keypoints.reader import tracks_from_frames

#: A landmarker: an RGB frame (H, W, 3) uint8 -> per person, 33 (x, y, visibility) with
#: x, y normalised to the image width and height (MediaPipe's convention).
Landmarker = Callable[[np.ndarray], Sequence[Sequence[tuple[float, float, float]]]]


def detect_video(path: str | Path, landmarker: Landmarker | None = None, *, min_confidence: float = 0.0,
                 max_frames: int | None = None) -> list[BodyTrack]:
    """One track per person seen in the video (BlazePose 33 layout).

    Args:
        path: a video file OpenCV can read.
        landmarker: per-frame pose landmarker; None = MediaPipe's legacy Pose.
        min_confidence: a landmark whose visibility is at or below this is absent.
        max_frames: stop after this many frames (None = all).

    Returns:
        Tracks with ``frame_index`` 0, 1, …, ``timestamps_s`` from the video's frame rate
        (None when the container does not say), and the image size.

    Raises:
        InvalidInputError: on ``video`` when the file cannot be opened or has no frame.
        DependencyMissingError: when no landmarker is given and MediaPipe is unusable.
    """
    import cv2

    if landmarker is None:
        landmarker = mediapipe_landmarker()
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InvalidInputError("video", f"{path}: OpenCV cannot open it")
    fps = cap.get(cv2.CAP_PROP_FPS)
    frames, size = [], None
    try:
        while max_frames is None or len(frames) < max_frames:
            ok, bgr = cap.read()
            if not ok:
                break
            size = (bgr.shape[1], bgr.shape[0])
            people = landmarker(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
            doc = [[{"x": x, "y": y, "visibility": v} for x, y, v in person] for person in people]
            where = f"{path}: frame {len(frames)}"
            frames.append((len(frames), landmark_detections(doc, where, size) if doc else [], str(path)))
    finally:
        cap.release()
    if not frames:
        raise InvalidInputError("video", f"{path}: no frame could be read")
    return tracks_from_frames(frames, "blazepose33", None, size, str(path), min_confidence=min_confidence,
                              fps=fps if fps and fps > 0 else None)


def mediapipe_landmarker(model_complexity: int = 1) -> Landmarker:
    """MediaPipe's legacy ``solutions.pose`` as a :data:`Landmarker` (one person per frame).

    Raises:
        DependencyMissingError: when MediaPipe is not installed or cannot start.
    """
    try:
        import mediapipe as mp

        pose = mp.solutions.pose.Pose(static_image_mode=False, model_complexity=model_complexity)
    except Exception as exc:  # ImportError, or the protobuf >= 7 incompatibility described above
        raise DependencyMissingError("detector", f"MediaPipe Pose is not usable here ({type(exc).__name__}: "
                                                 f"{str(exc).splitlines()[0] if str(exc) else ''}); see "
                                                 "docs/KEYPOINTS.md, 'Detector'") from None

    def landmark(rgb: np.ndarray):
        result = pose.process(rgb)
        if result.pose_landmarks is None:
            return []
        return [[(m.x, m.y, m.visibility) for m in result.pose_landmarks.landmark]]

    return landmark
