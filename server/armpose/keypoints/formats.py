"""Decode the JSON that pose estimators write into frames of raw detections.

Formats (``fmt``; ``None`` = recognised from the document's shape):

- ``openpose``: one file per image, ``{"people": [{"person_id": [id], "pose_keypoints_2d":
  [x, y, c, …]}]}`` (OpenPose ``--write_json``, Pose2Sim, RTMLib's OpenPose-style output).
  ``person_id`` ``-1`` (or ``[-1]``) means "not tracked".
- ``mmpose``: MMPose / RTMPose / YOLO-pose style instances ``{"keypoints": [[x, y], …] or
  [x, y, v, …], "keypoint_scores": [...], "track_id"?}`` (or Ultralytics'
  ``Results.to_json()``: ``"keypoints": {"x": [...], "y": [...], "visible": [...]}``) as
  * a per-image file: a list of instances (``MMPoseInferencer(pred_out_dir=…)`` on images),
    or ``{"predictions": [[instance, …], …]}`` (one list per image, the inferencer's result),
  * a per-video file: ``[{"frame_id": k, "instances": [...]}, …]`` (the inferencer on a video),
  * the demo scripts' ``{"meta_info": {...}, "instance_info": <either of the above>}``;
    ``meta_info.dataset_name`` then names the skeleton.
- ``mediapipe``: 33 landmarks ``{"x", "y", "visibility"}`` normalised to the image
  (a list, or ``{"landmarks": [...]}``; a list of such lists for several people; or
  ``[{"frame_id": k, "landmarks": [...]}]`` for a video); needs the image size.

Coordinates are pixels with the origin at the top-left corner, as the estimators write them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armpose.errors import InvalidInputError

FORMATS = ("openpose", "mmpose", "mediapipe")

#: MMPose ``meta_info.dataset_name`` -> skeleton name.
MMPOSE_DATASETS = {"coco": "coco17", "halpe": "halpe26", "halpe26": "halpe26", "coco_wholebody": "wholebody133",
                   "h36m": "h36m17", "body25": "body25"}


@dataclass
class Detection:
    """One person in one frame, as the file gives it.

    Attributes:
        points_px: (K, 2) pixels in the layout's order.
        scores: (K,) confidences as written (clipped to [0, 1] later).
        person_id: the source's id, or None when it does not track.
    """

    points_px: np.ndarray
    scores: np.ndarray
    person_id: int | None = None


@dataclass
class RawFrame:
    """The detections of one image; ``number`` is the frame number the source states
    (``frame_id``), or None for a per-image file (its name gives it)."""

    detections: list[Detection]
    number: int | None = None


@dataclass
class Decoded:
    """A decoded file: its frames, and the skeleton its metadata names (or None)."""

    frames: list[RawFrame]
    skeleton: str | None = None


def detect_format(doc: Any) -> str | None:
    """The format ``doc`` looks like, or None."""
    if isinstance(doc, dict):
        if "people" in doc:
            return "openpose"
        if "instance_info" in doc or "predictions" in doc or "instances" in doc or "keypoints" in doc:
            return "mmpose"
        if "landmarks" in doc or "pose_landmarks" in doc:
            return "mediapipe"
        return None
    if isinstance(doc, list):
        if not doc:
            return None  # an empty list: no person, any format
        first = doc[0]
        while isinstance(first, list) and first:
            first = first[0]
        if isinstance(first, dict):
            if "instances" in first or "keypoints" in first:
                return "mmpose"
            if "landmarks" in first or ("x" in first and "y" in first):
                return "mediapipe"
    return None


def decode(doc: Any, fmt: str | None, source: str, image_size_px: tuple[int, int] | None = None) -> Decoded:
    """Frames of detections in one decoded JSON document.

    Raises:
        InvalidInputError: naming ``source`` and the key when the document is not as expected.
    """
    if fmt is not None and fmt not in FORMATS:
        raise InvalidInputError("format", f"must be one of {FORMATS}, got {fmt!r}")
    found = detect_format(doc)
    if found is None and doc == []:
        return Decoded([RawFrame([])])
    if fmt is None:
        if found is None:
            raise InvalidInputError(source, "not a known keypoint format (OpenPose 'people', MMPose instances, "
                                            "MediaPipe landmarks)")
        fmt = found
    if fmt == "openpose":
        return Decoded([RawFrame(_openpose(doc, source))])
    if fmt == "mmpose":
        return _mmpose(doc, source)
    return _mediapipe(doc, source, image_size_px)


def _openpose(doc: Any, source: str) -> list[Detection]:
    people = doc.get("people") if isinstance(doc, dict) else None
    if not isinstance(people, list):
        raise InvalidInputError(f"{source}: people", "OpenPose JSON needs a 'people' list")
    out = []
    for k, p in enumerate(people):
        key = f"{source}: people[{k}].pose_keypoints_2d"
        flat = _floats(p.get("pose_keypoints_2d") if isinstance(p, dict) else None, key)
        if flat.size % 3:
            raise InvalidInputError(key, f"length {flat.size} is not a multiple of 3 ([x, y, c, ...])")
        table = flat.reshape(-1, 3)
        out.append(Detection(table[:, :2], table[:, 2], _person_id(p.get("person_id"), f"{source}: people[{k}]")))
    return out


def _mmpose(doc: Any, source: str) -> Decoded:
    skeleton = None
    if isinstance(doc, dict) and "instance_info" in doc:
        meta = doc.get("meta_info") or {}
        name = str(meta.get("dataset_name", "")).lower() if isinstance(meta, dict) else ""
        skeleton = MMPOSE_DATASETS.get(name)
        doc = doc["instance_info"]
    if isinstance(doc, dict) and "predictions" in doc:
        preds = doc["predictions"]
        if not isinstance(preds, list):
            raise InvalidInputError(f"{source}: predictions", "must be a list (one list of instances per image)")
        if preds and all(isinstance(p, list) for p in preds):
            frames = [RawFrame(_instances(p, f"{source}: predictions[{i}]")) for i, p in enumerate(preds)]
        else:
            frames = [RawFrame(_instances(preds, f"{source}: predictions"))]
        return Decoded(frames, skeleton)
    if isinstance(doc, dict) and "instances" in doc and "frame_id" not in doc:  # one image: {"instances": [...]}
        return Decoded([RawFrame(_instances(doc["instances"], f"{source}: instances"))], skeleton)
    if isinstance(doc, dict) and ("instances" in doc or "keypoints" in doc):
        doc = [doc]  # one frame of a video file, or one instance
    if not isinstance(doc, list):
        raise InvalidInputError(f"{source}: instances", "MMPose output must be a list of instances or of frames")
    if doc and isinstance(doc[0], dict) and "instances" in doc[0]:
        frames = []
        for i, entry in enumerate(doc):
            where = f"{source}: [{i}]"
            if not isinstance(entry, dict) or "instances" not in entry:
                raise InvalidInputError(f"{where}.instances", "missing (a per-video file is [{frame_id, instances}])")
            number = entry.get("frame_id", i)
            if isinstance(number, bool) or not isinstance(number, (int, float)) or number != int(number):
                raise InvalidInputError(f"{where}.frame_id", f"must be an integer, got {number!r}")
            frames.append(RawFrame(_instances(entry["instances"], f"{where}.instances"), int(number)))
        return Decoded(frames, skeleton)
    return Decoded([RawFrame(_instances(doc, source))], skeleton)


def _instances(items: Any, where: str) -> list[Detection]:
    if not isinstance(items, list):
        raise InvalidInputError(where, "must be a list of instances")
    out = []
    for k, p in enumerate(items):
        key = f"{where}[{k}].keypoints"
        if not isinstance(p, dict) or "keypoints" not in p:
            raise InvalidInputError(key, "missing")
        if isinstance(p["keypoints"], dict):  # Ultralytics YOLO-pose to_json(): {x: [...], y: [...], visible: [...]}
            p = _ultralytics(p, key)
        try:
            raw = np.asarray(p["keypoints"], dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(key, f"must be numbers: {exc}") from None
        if raw.ndim == 1:
            if raw.size % 3:
                raise InvalidInputError(key, "a flat list must be [x, y, v, ...]")
            raw = raw.reshape(-1, 3)
        if raw.ndim == 3 and raw.shape[0] == 1:  # MMPose sometimes keeps a batch axis of 1
            raw = raw[0]
        if raw.ndim != 2 or raw.shape[1] not in (2, 3):
            raise InvalidInputError(key, f"expected [[x, y], ...], got shape {raw.shape}")
        if "keypoint_scores" in p:
            scores = _floats(p["keypoint_scores"], f"{where}[{k}].keypoint_scores")
            if scores.size != len(raw):
                raise InvalidInputError(f"{where}[{k}].keypoint_scores", f"{scores.size} scores for {len(raw)} keypoints")
        elif raw.shape[1] == 3:
            scores = raw[:, 2]  # COCO visibility v (0 = not labelled) or a score
        else:
            raise InvalidInputError(f"{where}[{k}].keypoint_scores", "missing (every keypoint needs a confidence)")
        pid = next((p[key2] for key2 in ("track_id", "person_id") if key2 in p), None)
        out.append(Detection(raw[:, :2], scores, _person_id(pid, f"{where}[{k}]")))
    return out


def _ultralytics(p: dict, key: str) -> dict:
    kp = p["keypoints"]
    if not all(isinstance(kp.get(c), list) for c in ("x", "y")):
        raise InvalidInputError(key, "a keypoints object needs lists 'x' and 'y' (and 'visible')")
    xs, ys = kp["x"], kp["y"]
    scores = kp.get("visible")
    if scores is None or len(xs) != len(ys) or len(scores) != len(xs):
        raise InvalidInputError(key, "x, y and visible must be lists of one length")
    return {"keypoints": [[x, y] for x, y in zip(xs, ys)], "keypoint_scores": scores,
            **{k: p[k] for k in ("track_id",) if k in p}}


def _mediapipe(doc: Any, source: str, image_size_px: tuple[int, int] | None) -> Decoded:
    if isinstance(doc, list) and doc and isinstance(doc[0], dict) and "landmarks" in doc[0] and "frame_id" in doc[0]:
        frames = []
        for i, entry in enumerate(doc):
            number = entry.get("frame_id", i) if isinstance(entry, dict) else None
            if not isinstance(number, int):
                raise InvalidInputError(f"{source}: [{i}].frame_id", f"must be an integer, got {number!r}")
            frames.append(RawFrame(landmark_detections(entry.get("landmarks"), f"{source}: [{i}]", image_size_px), number))
        return Decoded(frames, "blazepose33")
    return Decoded([RawFrame(landmark_detections(doc, source, image_size_px))], "blazepose33")


def landmark_detections(doc: Any, source: str, image_size_px: tuple[int, int] | None) -> list[Detection]:
    """Detections from MediaPipe-style normalised landmarks (one list per person)."""
    marks = doc.get("landmarks", doc.get("pose_landmarks")) if isinstance(doc, dict) else doc
    if not isinstance(marks, list):
        raise InvalidInputError(f"{source}: landmarks", "must be a list of {x, y, visibility} objects")
    people = marks if marks and isinstance(marks[0], list) else ([marks] if marks else [])
    if image_size_px is None:
        raise InvalidInputError("image_size_px", f"{source}: MediaPipe landmarks are normalised: give the image "
                                                 "width and height (--image-size W H)")
    width, height = image_size_px
    out = []
    for k, lm in enumerate(people):
        if not isinstance(lm, list) or not all(isinstance(m, dict) and "x" in m and "y" in m for m in lm):
            raise InvalidInputError(f"{source}: landmarks[{k}]", "needs a list of {x, y[, visibility]} objects")
        try:
            xy = np.array([[m["x"] * width, m["y"] * height] for m in lm], dtype=float)
            vis = np.array([m.get("visibility", 1.0) for m in lm], dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{source}: landmarks[{k}]", f"x, y, visibility must be numbers: {exc}") from None
        out.append(Detection(xy, vis))
    return out


def _person_id(value: Any, where: str) -> int | None:
    if isinstance(value, list):  # OpenPose writes [id]
        value = value[0] if len(value) == 1 else None
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise InvalidInputError(f"{where}.person_id", f"must be an integer, got {value!r}")
    return None if int(value) < 0 else int(value)


def _floats(value: Any, key: str) -> np.ndarray:
    if value is None:
        raise InvalidInputError(key, "missing")
    try:
        return np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(key, f"must be numbers: {exc}") from None
