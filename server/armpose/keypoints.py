"""Read 2D keypoints from the pose estimators users already run, as ArmPose frames.

Supported layouts (the shoulder, elbow and wrist of one arm, with confidences):

- ``openpose``: OpenPose's per-image JSON (``--write_json``): ``people[k].pose_keypoints_2d``
  = flat ``[x, y, c, …]`` in pixels, BODY_25 or COCO-18 (right arm 2, 3, 4; left 5, 6, 7).
- ``coco17``: COCO-17 keypoints as written by MMPose / RTMPose and most COCO tools:
  an object (or a list of them, one per person) with ``keypoints`` as ``[[x, y], …]`` or a
  flat ``[x, y, v, …]`` list, and optional ``keypoint_scores`` (right arm 6, 8, 10; left
  5, 7, 9). MMPose's inferencer output ``{"predictions": [[person, …]]}`` is accepted.
- ``mediapipe``: MediaPipe Pose landmarks, normalised to the image: a list of 33
  ``{"x", "y", "visibility"}`` (or ``{"landmarks": [...]}``); needs the image size
  (right arm 12, 14, 16; left 11, 13, 15).

"Right" is the person's right arm in all three (as the estimators label it).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armpose.errors import InvalidInputError

# (shoulder, elbow, wrist) indices per layout and side.
ARM_INDICES = {
    "openpose": {"right": (2, 3, 4), "left": (5, 6, 7)},
    "coco17": {"right": (6, 8, 10), "left": (5, 7, 9)},
    "mediapipe": {"right": (12, 14, 16), "left": (11, 13, 15)},
}
FORMATS = tuple(ARM_INDICES)


@dataclass
class ArmKeypoints:
    """One arm in one image.

    Attributes:
        shoulder_px, elbow_px, wrist_px: (2,) pixels (origin at the top-left corner).
        shoulder_confidence, elbow_confidence, wrist_confidence: detector scores in [0, 1].
    """

    shoulder_px: np.ndarray
    elbow_px: np.ndarray
    wrist_px: np.ndarray
    shoulder_confidence: float
    elbow_confidence: float
    wrist_confidence: float


def read_arm(doc: Any, fmt: str, side: str = "right", person: int = 0,
             image_size_px: tuple[int, int] | None = None, source: str = "<input>") -> ArmKeypoints | None:
    """The arm of ``person`` in one decoded document; None when that person is absent.

    Raises:
        InvalidInputError: naming ``source`` and the field when the layout is not as expected.
    """
    if fmt not in ARM_INDICES:
        raise InvalidInputError("format", f"must be one of {FORMATS}, got {fmt!r}")
    if side not in ("right", "left"):
        raise InvalidInputError("side", f"must be 'right' or 'left', got {side!r}")
    points = _people(doc, fmt, source, image_size_px)
    if person >= len(points):
        return None
    table, scores = points[person]
    idx = ARM_INDICES[fmt][side]
    if table.shape[0] <= max(idx):
        raise InvalidInputError(f"{source}: keypoints", f"has {table.shape[0]} points, the {side} arm needs index {max(idx)}")
    s, e, w = (table[i] for i in idx)
    cs, ce, cw = (float(np.clip(scores[i], 0.0, 1.0)) for i in idx)
    return ArmKeypoints(s, e, w, cs, ce, cw)


def _people(doc: Any, fmt: str, source: str, image_size_px) -> list[tuple[np.ndarray, np.ndarray]]:
    """[(points (K, 2) px, scores (K,))] for every person in the document."""
    if fmt == "openpose":
        people = doc.get("people") if isinstance(doc, dict) else None
        if not isinstance(people, list):
            raise InvalidInputError(f"{source}: people", "OpenPose JSON needs a 'people' list")
        out = []
        for k, p in enumerate(people):
            flat = _floats(p.get("pose_keypoints_2d") if isinstance(p, dict) else None,
                           f"{source}: people[{k}].pose_keypoints_2d")
            if flat.size % 3:
                raise InvalidInputError(f"{source}: people[{k}].pose_keypoints_2d", "length must be a multiple of 3")
            table = flat.reshape(-1, 3)
            out.append((table[:, :2], table[:, 2]))
        return out
    if fmt == "coco17":
        if isinstance(doc, dict) and "predictions" in doc:
            doc = doc["predictions"][0] if doc["predictions"] and isinstance(doc["predictions"][0], list) else doc["predictions"]
        people = doc if isinstance(doc, list) else [doc]
        out = []
        for k, p in enumerate(people):
            if not isinstance(p, dict) or "keypoints" not in p:
                raise InvalidInputError(f"{source}: [{k}].keypoints", "missing")
            raw = _floats(p["keypoints"], f"{source}: [{k}].keypoints", flat=False)
            if raw.ndim not in (1, 2) or (raw.ndim == 2 and raw.shape[1] not in (2, 3)):
                raise InvalidInputError(f"{source}: [{k}].keypoints", "must be [[x, y(, score)], ...] or [x, y, v, ...]")
            if raw.ndim == 1:
                if raw.size % 3:
                    raise InvalidInputError(f"{source}: [{k}].keypoints", "a flat list must be [x, y, v, ...]")
                raw = raw.reshape(-1, 3)
            scores = _floats(p.get("keypoint_scores", raw[:, 2] if raw.shape[1] > 2 else np.ones(len(raw))),
                             f"{source}: [{k}].keypoint_scores")
            if scores.shape != (len(raw),):
                raise InvalidInputError(f"{source}: [{k}].keypoint_scores", f"needs one score per keypoint ({len(raw)})")
            out.append((raw[:, :2], scores))
        return out
    # mediapipe
    marks = doc.get("landmarks", doc.get("pose_landmarks")) if isinstance(doc, dict) else doc
    if marks and isinstance(marks[0], list):  # one list per person
        people = marks
    else:
        people = [marks]
    if image_size_px is None:
        raise InvalidInputError("image_size_px", "MediaPipe landmarks are normalised: give the image width and height")
    width, height = image_size_px
    out = []
    for k, lm in enumerate(people):
        if not isinstance(lm, list) or not all(isinstance(m, dict) and "x" in m and "y" in m for m in lm):
            raise InvalidInputError(f"{source}: landmarks[{k}]", "needs a list of {x, y[, visibility]} objects")
        field = f"{source}: landmarks[{k}]"
        xy = _floats([[m["x"], m["y"]] for m in lm], field, flat=False) * np.array([width, height], float)
        vis = _floats([m.get("visibility", 1.0) for m in lm], f"{field}.visibility")
        out.append((xy, vis))
    return out


def _floats(value: Any, field: str, flat: bool = True) -> np.ndarray:
    if value is None:
        raise InvalidInputError(field, "missing")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(field, "must be numbers in a regular (not ragged) list") from None
    return arr.ravel() if flat else arr


def frames_from_files(paths: list[Path], fmt: str, side: str = "right", person: int = 0, fps: float = 30.0,
                      image_size_px: tuple[int, int] | None = None) -> tuple[list[dict], list[int]]:
    """JSON frame objects (docs/JSON.md) for the images in ``paths`` (sorted by name, one
    file per image), with timestamps ``i / fps`` [s] and a shoulder pixel to be given a
    depth by the caller; also the indices of files where the person was absent (skipped).

    A frame whose keypoints have zero confidence keeps them with that confidence: the
    solver marks it LOW_CONFIDENCE and the sequence decoders bridge it.
    """
    if not fps > 0:
        raise InvalidInputError("fps", f"must be > 0, got {fps!r}")
    frames, missing = [], []
    for i, path in enumerate(sorted(paths)):
        try:
            doc = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InvalidInputError(str(path), f"cannot read JSON: {exc}") from exc
        arm = read_arm(doc, fmt, side, person, image_size_px, source=str(path))
        if arm is None:
            missing.append(i)
            continue
        frames.append({"elbow_px": arm.elbow_px.tolist(), "wrist_px": arm.wrist_px.tolist(),
                       "elbow_confidence": arm.elbow_confidence, "wrist_confidence": arm.wrist_confidence,
                       "shoulder": {"pixel_px": arm.shoulder_px.tolist()}, "timestamp_s": i / fps})
    return frames, missing
