"""The arm-only path: one arm of one person per frame, as ``armpose solve`` frames
(docs/JSON.md), built on :func:`armpose.keypoints.read_body_tracks`.

A frame whose shoulder, elbow or wrist is absent (confidence at or below the threshold)
is refused with a reason rather than solved from a made-up pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from armpose.body2d import BodyTrack
from armpose.errors import InvalidInputError
from armpose.keypoints.formats import decode
from armpose.keypoints.reader import _canonical, read_body_tracks
from armpose.keypoints.skeletons import SKELETONS, skeleton_for

#: Command-line format names -> (file format, skeleton implied or None = --skeleton / count).
CLI_FORMATS: dict[str, tuple[str | None, str | None]] = {
    "openpose": ("openpose", None), "coco17": ("mmpose", "coco17"), "mmpose": ("mmpose", None),
    "mediapipe": ("mediapipe", "blazepose33"), "auto": (None, None),
}
FORMATS = tuple(CLI_FORMATS)

#: (shoulder, elbow, wrist) indices per legacy format and side (BODY_25 for openpose).
ARM_INDICES = {fmt: {side: tuple(SKELETONS[sk].index[f"{side}_{j}"] for j in ("shoulder", "elbow", "wrist"))
                     for side in ("right", "left")}
               for fmt, sk in (("openpose", "body25"), ("coco17", "coco17"), ("mediapipe", "blazepose33"))}


@dataclass
class ArmKeypoints:
    """One arm in one image.

    Attributes:
        shoulder_px, elbow_px, wrist_px: (2,) pixels (origin at the top-left corner), NaN if absent.
        shoulder_confidence, elbow_confidence, wrist_confidence: detector scores in [0, 1] (0 = absent).
    """

    shoulder_px: np.ndarray
    elbow_px: np.ndarray
    wrist_px: np.ndarray
    shoulder_confidence: float
    elbow_confidence: float
    wrist_confidence: float


def read_arm(doc: Any, fmt: str, side: str = "right", person: int = 0, image_size_px: tuple[int, int] | None = None,
             source: str = "<input>", skeleton: str | None = None, min_confidence: float = 0.0) -> ArmKeypoints | None:
    """The arm of the ``person``-th detection in one decoded document; None when absent.

    Raises:
        InvalidInputError: naming ``source`` and the key when the layout is not as expected
            (including a point count that two skeletons share and no ``skeleton``).
    """
    file_fmt, implied = _cli_format(fmt)
    _check_side(side)
    frames = decode(doc, file_fmt, source, image_size_px).frames
    dets = frames[0].detections if frames else []
    if person >= len(dets):
        return None
    det = dets[person]
    layout = skeleton_for(len(det.points_px), skeleton or implied, source)
    pts, conf = _canonical(det, layout, min_confidence)
    cols = [layout.joints.index(f"{side}_{j}") for j in ("shoulder", "elbow", "wrist")]
    return ArmKeypoints(*(pts[c] for c in cols), *(float(conf[c]) for c in cols))


def frames_from_files(paths: Iterable[str | Path], fmt: str, side: str = "right", person: int = 0,
                      fps: float = 30.0, image_size_px: tuple[int, int] | None = None, skeleton: str | None = None,
                      min_confidence: float = 0.0) -> tuple[list[dict], list[str]]:
    """``armpose solve`` frames for one arm of one person, one per frame where it is whole.

    Returns:
        The frames (timestamps ``frame_index / fps`` [s], the shoulder pixel to be given a
        depth by the caller) and one reason per refused frame.
    """
    if not fps > 0:
        raise InvalidInputError("fps", f"must be > 0, got {fps!r}")
    file_fmt, implied = _cli_format(fmt)
    _check_side(side)
    tracks = read_body_tracks(paths, skeleton or implied, person, image_size_px, fmt=file_fmt,
                              min_confidence=min_confidence, fps=fps)
    return arm_frames(tracks[0], side)


def arm_frames(track: BodyTrack, side: str = "right") -> tuple[list[dict], list[str]]:
    """Solve frames of one arm of ``track``, and the reason for each frame left out."""
    names = [f"{side}_{j}" for j in ("shoulder", "elbow", "wrist")]
    missing = [n for n in names if not track.has(n)]
    if missing:
        raise InvalidInputError("skeleton", f"{track.source}: layout {track.skeleton} has no {missing}")
    (s, e, w), (cs, ce, cw) = [track.point(n) for n in names], [track.score(n) for n in names]
    frames, refused = [], []
    times = track.timestamps_s if track.timestamps_s is not None else track.frame_index.astype(float)
    for i in range(track.n):
        absent = [n.replace("_", " ") for n, c in zip(names, (cs[i], ce[i], cw[i])) if c <= 0.0]
        if absent:
            refused.append(f"frame {track.frame_index[i]}: {', '.join(absent)} absent (confidence 0 or below "
                           f"the threshold)")
            continue
        frames.append({"elbow_px": e[i].tolist(), "wrist_px": w[i].tolist(),
                       "elbow_confidence": float(ce[i]), "wrist_confidence": float(cw[i]),
                       "shoulder": {"pixel_px": s[i].tolist()}, "timestamp_s": float(times[i])})
    return frames, refused


def _cli_format(fmt: str) -> tuple[str | None, str | None]:
    if fmt not in CLI_FORMATS:
        raise InvalidInputError("format", f"must be one of {FORMATS}, got {fmt!r}")
    return CLI_FORMATS[fmt]


def _check_side(side: str) -> None:
    if side not in ("right", "left"):
        raise InvalidInputError("side", f"must be 'right' or 'left', got {side!r}")
