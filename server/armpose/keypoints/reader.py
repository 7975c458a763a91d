"""Keypoint files -> :class:`armpose.body2d.BodyTrack`, one per person.

Frame order is numeric: a per-image file's frame number is the last group of digits in
its name (``frame_2`` before ``frame_10``; ``cam01.0012.json`` is frame 12); a per-video
file states ``frame_id``. Every keypoint's confidence is used: at or below
``min_confidence`` (0 by default) the joint is absent (NaN, confidence 0), never (0, 0).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Iterable

import numpy as np

from armpose.body2d import BodyTrack
from armpose.errors import InvalidInputError
from armpose.keypoints.formats import Decoded, Detection, decode
from armpose.keypoints.skeletons import Skeleton, skeleton_for
from armpose.keypoints.tracking import track

_DIGITS = re.compile(r"(\d+)")


def frame_number(path: Path) -> int | None:
    """The last group of digits in the file's stem, or None."""
    groups = _DIGITS.findall(Path(path).stem)
    return int(groups[-1]) if groups else None


def expand_paths(paths: str | Path | Iterable[str | Path]) -> list[Path]:
    """Files given, with each folder replaced by its ``*.json`` files; in numeric frame order.

    Raises:
        InvalidInputError: on ``inputs`` for a path that does not exist or when no file is found.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    files: list[Path] = []
    for name in paths:
        path = Path(name)
        if path.is_dir():
            files += sorted(path.glob("*.json"), key=_numeric_key)
        elif path.is_file():
            files.append(path)
        else:
            raise InvalidInputError("inputs", f"{name}: no such file or folder")
    if not files:
        raise InvalidInputError("inputs", "no JSON file found")
    return sorted(files, key=_numeric_key) if len(files) > 1 else files


def _numeric_key(path: Path) -> tuple:
    n = frame_number(path)
    return (str(path.parent), n is None, n if n is not None else 0, path.name)


def read_body_tracks(paths: str | Path | Iterable[str | Path], skeleton: str | None = None, person: int | None = None,
                     image_size_px: tuple[int, int] | None = None, *, fmt: str | None = None,
                     min_confidence: float = 0.0, fps: float | None = None) -> list[BodyTrack]:
    """Read keypoint files (see :mod:`armpose.keypoints.formats`) as one track per person.

    Args:
        paths: files and folders of ``*.json`` (one file per image, or per-video files).
        skeleton: layout name (``armpose.keypoints.SKELETONS``); None = from the file's
            metadata, else from the point count when only one layout has it.
        person: keep only this person id (the source's ``person_id`` / ``track_id`` when every
            detection has one, else the tracker's, numbered by first appearance); None = all.
        image_size_px: (width, height) [px]; needed for MediaPipe's normalised landmarks.
        fmt: ``openpose`` | ``mmpose`` | ``mediapipe``; None = recognised per file.
        min_confidence: a joint scored at or below this is absent.
        fps: frame rate [1/s]; gives ``timestamps_s = frame_index / fps``.

    Returns:
        Tracks in person-id order, each spanning every frame read (NaN where the person is absent).

    Raises:
        InvalidInputError: naming the file and key of any bad input.
    """
    if not 0.0 <= min_confidence < 1.0:
        raise InvalidInputError("min_confidence", f"must be in [0, 1), got {min_confidence!r}")
    if fps is not None and not fps > 0:
        raise InvalidInputError("fps", f"must be > 0, got {fps!r}")
    files = expand_paths(paths)
    frames: list[tuple[int | None, list[Detection], str]] = []
    named: set[str] = set()
    for path in files:
        decoded = _read(path, fmt, image_size_px)
        if decoded.skeleton:
            named.add(decoded.skeleton)
        per_image = len(decoded.frames) == 1 and decoded.frames[0].number is None
        for raw in decoded.frames:
            number = frame_number(path) if per_image else raw.number
            frames.append((number, raw.detections, str(path)))
    if skeleton is None and len(named) == 1:
        skeleton = next(iter(named))
    source = str(files[0]) if len(files) == 1 else f"{files[0]} … ({len(files)} files)"
    return tracks_from_frames(frames, skeleton, person, image_size_px, source, min_confidence=min_confidence,
                              fps=fps)


def tracks_from_frames(frames: list[tuple[int | None, list[Detection], str]], skeleton: str | None,
                       person: int | None, image_size_px: tuple[int, int] | None, source: str, *,
                       min_confidence: float = 0.0, fps: float | None = None) -> list[BodyTrack]:
    """Tracks from decoded frames ``(frame number or None, detections, source)``; the
    second half of :func:`read_body_tracks`, shared with the video detector."""
    layout = _layout(frames, skeleton)
    numbers = [n for n, _, _ in frames]
    if None not in numbers and len(set(numbers)) == len(numbers):
        order = sorted(range(len(frames)), key=lambda i: numbers[i])
        frame_index = np.array([numbers[i] for i in order], dtype=np.int64)
    else:  # some name has no number, or two sources share one: keep the file order
        order, frame_index = list(range(len(frames))), np.arange(len(frames))
    frames = [frames[i] for i in order]
    people = [[_canonical(d, layout, min_confidence) for d in dets] for _, dets, _ in frames]
    groups = _groups(frames, people)
    timestamps = frame_index / fps if fps else None
    tracks = []
    for pid, members in groups:
        pts = np.full((len(frames), len(layout.joints), 2), np.nan)
        conf = np.zeros((len(frames), len(layout.joints)))
        for pos, k in members.items():
            pts[pos], conf[pos] = people[pos][k]
        tracks.append(BodyTrack(layout.joints, pts, conf, frame_index, timestamps, image_size_px,
                                layout.name, source, pid))
    if person is not None:
        chosen = [t for t in tracks if t.person_id == person]
        if not chosen:
            raise InvalidInputError("person", f"no person {person} in {source}; "
                                              f"person ids: {[t.person_id for t in tracks]}")
        return chosen
    return tracks


def _read(path: Path, fmt: str | None, image_size_px) -> Decoded:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InvalidInputError(str(path), f"cannot read JSON: {exc}") from None
    return decode(doc, fmt, str(path), image_size_px)


def _layout(frames, skeleton: str | None) -> Skeleton:
    """The one layout of every detection (checked), from the argument, metadata or count."""
    layout = None
    for _, dets, source in frames:
        for k, d in enumerate(dets):
            if layout is None:
                layout = skeleton_for(len(d.points_px), skeleton, source)
            elif len(d.points_px) != layout.n_points:
                raise InvalidInputError(f"{source}: person {k} keypoints",
                                        f"{len(d.points_px)} points, the others have {layout.n_points} ({layout.name})")
    if layout is None:
        raise InvalidInputError("inputs", f"no person in any of the {len(frames)} frame(s)")
    return layout


def _canonical(d: Detection, layout: Skeleton, min_confidence: float) -> tuple[np.ndarray, np.ndarray]:
    """(J, 2) pixels and (J,) confidences of the layout's canonical joints; absent = NaN, 0."""
    idx = [layout.index[j] for j in layout.joints]
    pts = np.array(d.points_px[idx], dtype=float)
    conf = np.clip(np.nan_to_num(np.asarray(d.scores[idx], dtype=float), nan=0.0), 0.0, 1.0)
    absent = (conf <= min_confidence) | ~np.isfinite(pts).all(axis=1)
    pts[absent] = np.nan
    conf[absent] = 0.0
    return pts, conf


def _groups(frames, people) -> list[tuple[int, dict[int, int]]]:
    """(person id, {frame position: detection index}) per person: the source's ids when
    every detection has one, else the tracker's."""
    dets = [d for _, ds, _ in frames for d in ds]
    if dets and all(d.person_id is not None for d in dets):
        by_id: dict[int, dict[int, int]] = {}
        for pos, (_, ds, source) in enumerate(frames):
            for k, d in enumerate(ds):
                if pos in by_id.setdefault(d.person_id, {}):
                    raise InvalidInputError(f"{source}: person_id", f"id {d.person_id} appears twice in one frame")
                by_id[d.person_id][pos] = k
        return sorted(by_id.items())
    linked = track([[p for p, _ in frame] for frame in people])
    return list(enumerate(linked))
