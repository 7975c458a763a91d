"""Keypoint sources of a corpus: whole-body 2D keypoint files, through ``armpose track``'s
library call (:func:`armpose.track.run_track`: scene from 2D, each arm solved, decoded).

Each source is one sequence as ``armpose track`` reads it: a keypoint file, or a folder
of per-frame files (OpenPose). Every person found in it and every requested arm becomes
rows of that sequence, told apart by the ``person_id`` and ``side`` columns. One
calibration (``--camera-file``) serves the whole corpus.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import pyarrow as pa

from armpose.corpus.table import sequence_table
from armpose.errors import InvalidInputError


@dataclass(frozen=True)
class KeypointOptions:
    """What every keypoint source shares (sent to the workers with each task).

    Attributes:
        camera_file: calibration file (any format of :func:`armpose.calibration.load_calibration`).
        camera_name: camera name or index in a multi-camera calibration file.
        skeleton: keypoint layout (``armpose.keypoints.SKELETONS``); None = from the files.
        person: keep only this person id; None = every person found.
        image_size_px: (width, height) [px] (MediaPipe's normalised landmarks).
        sides: the arms to solve.
        shoulder_width_m, height_m: the scale hint of :class:`armpose.scene.SceneHints` [m].
    """

    camera_file: str
    camera_name: str | int | None = None
    skeleton: str | None = None
    person: int | None = None
    image_size_px: tuple[int, int] | None = None
    sides: tuple[str, ...] = ("right", "left")
    shoulder_width_m: float | None = None
    height_m: float | None = None


@lru_cache(maxsize=4)
def _calibration(camera_file: str, camera_name: str | int | None):
    """One calibration per worker process and file."""
    from armpose.calibration import load_calibration

    return load_calibration(camera_file, camera_name)


def keypoint_table(sequence_id: str, path: Path, options: KeypointOptions, model: str | None, method: str,
                   fps: float) -> pa.Table:
    """Rows of every person and arm of one keypoint source.

    Raises:
        InvalidInputError: bad calibration or keypoint file, or no person in the source.
    """
    from armpose.keypoints import read_body_tracks
    from armpose.scene import SceneHints
    from armpose.track import TrackOptions, run_track

    calibration = _calibration(options.camera_file, options.camera_name)
    tracks = read_body_tracks([path], skeleton=options.skeleton, person=options.person,
                              image_size_px=options.image_size_px, fps=fps)
    if not tracks:
        raise InvalidInputError("sources", f"{path}: no person found"
                                + (f" with id {options.person}" if options.person is not None else ""))
    hints = SceneHints(shoulder_width_m=options.shoulder_width_m, height_m=options.height_m, fps=fps)
    track_options = TrackOptions(hints=hints, sides=options.sides, method=method, model=model)
    tables = []
    for track in tracks:
        result = run_track(track, calibration, track_options)
        person = None if track.person_id is None else str(track.person_id)
        for side, arm in result.arms.items():
            tables.append(sequence_table(sequence_id, arm.solution, result.timestamps_s, arm.chosen,
                                         side=side, person_id=person, frame_index=result.frame_index))
    return pa.concat_tables(tables)
