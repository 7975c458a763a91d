"""armpose corpus over keypoint sources: rows equal armpose.track.run_track's answer."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from armpose.calibration import load_calibration
from armpose.corpus import run_corpus
from armpose.corpus.keypoints import KeypointOptions
from armpose.corpus.run import output_file
from armpose.keypoints import read_body_tracks
from armpose.scene import SceneHints
from armpose.track import TrackOptions, run_track

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "track"


def test_keypoint_sources_equal_run_track(tmp_path):
    shutil.copytree(EXAMPLE / "keypoints", tmp_path / "clip_b")
    options = KeypointOptions(camera_file=str(EXAMPLE / "camera.yaml"), skeleton="body25")
    report = run_corpus([EXAMPLE / "keypoints", tmp_path / "clip_b"], tmp_path / "out", keypoints=options,
                        workers=1, processes=False, progress=False)
    assert report.solved == ["clip_b", "keypoints"] and not report.failed
    # what `armpose track KEYPOINTS --camera-file … --skeleton body25` computes (fps 30 as its default)
    (track,) = read_body_tracks([EXAMPLE / "keypoints"], skeleton="body25", fps=30.0)
    expected = run_track(track, load_calibration(EXAMPLE / "camera.yaml"), TrackOptions(hints=SceneHints(fps=30.0)))
    for sequence_id in report.solved:
        table = pq.read_table(output_file(tmp_path / "out", sequence_id))
        for side, arm in expected.arms.items():
            rows = table.filter(pc.equal(table.column("side"), side))
            assert rows.column("frame").to_pylist() == expected.frame_index.tolist()
            np.testing.assert_array_equal(rows.column("chosen_slot").to_numpy(), arm.chosen)
            ok = arm.chosen >= 0
            q = np.array([v for v in rows.column("joint_angles_rad").to_pylist() if v is not None])
            np.testing.assert_array_equal(q, arm.solution.joint_angles_rad[np.flatnonzero(ok), arm.chosen[ok]])
            np.testing.assert_array_equal(rows.column("timestamp_s").to_numpy(), expected.timestamps_s)


@pytest.mark.parametrize(("extra", "needle"), [
    (["--skeleton", "body25"], "--skeleton"),                       # a keypoint flag without --camera-file
    (["--camera-file", "/nonexistent/cal.yaml"], "cal.yaml"),
    (["--camera-file", str(EXAMPLE / "camera.yaml"), "--sides", "up"], "--sides"),
])
def test_bad_keypoint_arguments_one_line_exit_2(extra, needle, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "armpose.cli", "corpus", str(EXAMPLE / "keypoints"), "--out",
                           str(tmp_path / "o"), *extra], capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], proc.stderr
