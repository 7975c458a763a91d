"""The sequences of a corpus: discovered from paths, loaded one at a time (on a worker).

A source is one file holding the frames of one sequence:

- ``*.json``: a solve request in the JSON schema of ``armpose solve`` (docs/JSON.md);
  the frames are one sequence in time order, with ``timestamp_s`` on every frame or on
  none (then frame i is at ``i / fps``).

The sequence id is the file's path relative to the directory it was found under, without
its suffix (``subject3/take02``), so ids stay unique across folders.

With keypoint sources (``keypoints=True``: ``armpose corpus --camera-file``) each path
given is one sequence as ``armpose track`` reads it, a keypoint file or a folder of
per-frame files; its id is its name (:mod:`armpose.corpus.keypoints`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armpose.errors import InvalidInputError
from armpose.io_json import loads_request
from armpose.request import SolveRequest

SUFFIXES = (".json",)


@dataclass(frozen=True)
class SequenceSource:
    """Where one sequence comes from: its id, file (or folder) and kind
    (``"request"``: a JSON solve request; ``"keypoints"``: keypoint files)."""

    sequence_id: str
    path: Path
    kind: str = "request"


@dataclass
class Sequence:
    """One loaded sequence: the request (camera, frames, options) and its timestamps [s]."""

    sequence_id: str
    request: SolveRequest
    timestamps_s: np.ndarray  # (N,)


def discover(paths: list[str | Path], keypoints: bool = False) -> list[SequenceSource]:
    """Sources of ``paths`` (files, or directories searched recursively), sorted by id;
    with ``keypoints``, each path is one keypoint sequence.

    Raises:
        InvalidInputError: a path that does not exist (field ``sources``), a file of an
            unknown kind, no sequence at all, or two sources with the same id.
    """
    found: dict[str, SequenceSource] = {}
    for raw in paths:
        path = Path(raw)
        if keypoints:
            if not path.exists():
                raise InvalidInputError("sources", f"{path}: no such file or directory")
            pairs = [(path.stem if path.is_file() else path.name, path)]
        elif path.is_dir():
            files = sorted(p for p in path.rglob("*") if p.suffix in SUFFIXES and p.is_file())
            pairs = [(p.relative_to(path).with_suffix("").as_posix(), p) for p in files]
        elif path.is_file():
            if path.suffix not in SUFFIXES:
                raise InvalidInputError("sources", f"{path}: unknown kind of file (expected {', '.join(SUFFIXES)})")
            pairs = [(path.stem, path)]
        else:
            raise InvalidInputError("sources", f"{path}: no such file or directory")
        for sequence_id, file in pairs:
            if sequence_id in found and found[sequence_id].path != file:
                raise InvalidInputError("sources", f"sequence id {sequence_id!r} given twice: "
                                                   f"{found[sequence_id].path} and {file}")
            found[sequence_id] = SequenceSource(sequence_id, file, "keypoints" if keypoints else "request")
    if not found:
        raise InvalidInputError("sources", f"no sequence ({', '.join(SUFFIXES)} files) in {', '.join(map(str, paths))}")
    return [found[k] for k in sorted(found)]


def load_sequence(source: SequenceSource, fps: float = 30.0) -> Sequence:
    """Read one source.

    Raises:
        InvalidInputError: unreadable file, bad request (the field named as by
            ``armpose solve``), or timestamps on some frames only.
    """
    try:
        text = source.path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError("sources", f"cannot read {source.path}: {exc}") from exc
    request = loads_request(text)
    given = [f.timestamp_s is not None for f in request.frames]
    if all(given):
        t = np.array([float(f.timestamp_s) for f in request.frames])
    elif not any(given):
        t = np.arange(len(request.frames)) / float(fps)
    else:
        raise InvalidInputError("timestamp_s", "given on some frames only: give it on every frame or on none",
                                frame=given.index(False))
    return Sequence(source.sequence_id, request, t)
