"""The video path of the detector: frames through cv2.VideoCapture, a landmarker per frame,
tracks through the keypoint readers' code. MediaPipe itself cannot run beside ArmPose's
protobuf (docs/KEYPOINTS.md, "Detector"), so the landmarker here reads a marker painted in
each frame: what it finds must come back as the track, frame by frame."""

from __future__ import annotations

import numpy as np
import pytest

from armpose import InvalidInputError
from armpose.errors import DependencyMissingError
from armpose.keypoints.detect import detect_video, mediapipe_landmarker

W, H, FPS = 96, 64, 12.0


def _clip(path, n=6):
    import cv2

    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (W, H))
    centres = []
    for k in range(n):
        frame = np.zeros((H, W, 3), np.uint8)
        cx, cy = 20 + 8 * k, 30 + 2 * k
        frame[cy - 4:cy + 4, cx - 4:cx + 4] = 255  # the "person"
        writer.write(frame)
        centres.append((cx, cy))
    writer.release()
    return np.array(centres, float)


def _marker_landmarker(rgb):
    """33 landmarks at the bright square's centre (normalised), visibility 0.9; none if absent."""
    ys, xs = np.nonzero(rgb[..., 0] > 128)
    if not len(xs):
        return []
    x, y = (xs.mean() + 0.5) / rgb.shape[1], (ys.mean() + 0.5) / rgb.shape[0]
    return [[(x, y, 0.9)] * 33]


def test_detect_video_tracks_what_the_landmarker_sees(tmp_path):
    centres = _clip(tmp_path / "clip.avi")
    (track,) = detect_video(tmp_path / "clip.avi", _marker_landmarker)
    assert track.skeleton == "blazepose33" and track.image_size_px == (W, H)
    assert list(track.frame_index) == list(range(len(centres)))
    assert track.timestamps_s == pytest.approx(np.arange(len(centres)) / FPS)
    assert np.abs(track.point("left_wrist") - centres).max() < 1.0  # JPEG blur moves the centroid < 1 px
    assert (track.score("right_hip") == pytest.approx(0.9))


def test_detect_video_frames_without_anyone_are_absent(tmp_path):
    _clip(tmp_path / "clip.avi")
    calls = []

    def every_other(rgb):
        calls.append(1)
        return _marker_landmarker(rgb) if len(calls) % 2 else []

    (track,) = detect_video(tmp_path / "clip.avi", every_other, max_frames=4)
    assert track.n == 4 and np.isnan(track.point("nose")[1::2]).all() and np.isfinite(track.point("nose")[::2]).all()


def test_detect_video_bad_inputs(tmp_path):
    with pytest.raises(InvalidInputError, match="cannot open"):
        detect_video(tmp_path / "missing.mp4", _marker_landmarker)
    _clip(tmp_path / "clip.avi")
    with pytest.raises(InvalidInputError, match="no person"):
        detect_video(tmp_path / "clip.avi", lambda rgb: [])


def test_mediapipe_unusable_is_one_clear_error():
    try:
        mediapipe_landmarker()
    except DependencyMissingError as exc:
        assert "MediaPipe Pose is not usable" in str(exc) and "\n" not in str(exc)
    else:  # pragma: no cover - only where a compatible MediaPipe is installed
        pytest.skip("MediaPipe Pose is usable here")
