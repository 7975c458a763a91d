"""armpose.track.run_track and the ``armpose track`` command (issue 12 item 4)."""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armpose.cli import main
from armpose.solver.flags import FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.scene import SceneHints
from armpose.scene.synthetic import synthetic_body_track
from armpose.track import TrackOptions, run_track
from armpose.track.reasons import frame_reasons

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "track"
BASE = [str(EXAMPLE / "keypoints"), "--camera-file", str(EXAMPLE / "camera.yaml"), "--skeleton", "body25", "--quiet"]


def test_run_track_recovers_the_arms(spec):
    track, truth = synthetic_body_track(np.random.default_rng(5), spec, n_frames=150, sigma_px=2.0, swap_rate=0.02)
    # The synthetic gestures are drawn around the comfort posture (armpose.synthetic), so
    # this checks the geometry with the ranking they were drawn for; the real-motion ranking
    # is checked on real motion (tests/test_prior_rankings.py).
    options = TrackOptions(hints=SceneHints(shoulder_width_m=0.36), ranking="comfort")
    result = run_track(track, truth.camera, options)
    for side, arm in result.arms.items():
        elbow, wrist, q = arm.chosen_points()
        assert (arm.chosen >= 0).all() and np.isfinite(q).all()
        e = np.linalg.norm(elbow - truth.points_in_camera_m[f"{side}_elbow"], axis=1)
        w = np.linalg.norm(wrist - truth.points_in_camera_m[f"{side}_wrist"], axis=1)
        assert np.median(e) < 0.05 and np.median(w) < 0.08, (side, np.median(e), np.median(w))


def test_an_absent_wrist_says_so(spec):
    track, truth = synthetic_body_track(np.random.default_rng(5), spec, n_frames=40)
    j = track.joints.index("left_wrist")
    px, conf = track.points_px.copy(), track.confidence.copy()
    px[7, j], conf[7, j] = np.nan, 0.0
    conf[9, track.joints.index("left_elbow")] = 0.02
    result = run_track(replace(track, points_px=px, confidence=conf), truth.camera,
                       TrackOptions(hints=SceneHints(shoulder_width_m=0.36), sides=("left",)))
    reasons = result.arms["left"].reasons
    assert reasons[7] == "LOW_CONFIDENCE: wrist absent"
    assert reasons[9] == "LOW_CONFIDENCE: elbow confidence 0.02 < 0.05"
    assert sum(bool(r) for r in reasons) == 2


def test_no_candidate_reason_gives_the_miss_in_mm(spec):
    from armpose.solver import solve_batch
    from armpose.camera import Camera

    cam = Camera(1400.0, 1400.0, 960.0, 540.0)
    shoulder = np.array([[0.0, 0.0, 2.0]])
    elbow_px = cam.project(np.array([[0.5, 0.0, 2.0]]))    # 0.5 m from the shoulder's ray: l1 0.3 misses by 200 mm
    inp = BatchInput.build(cam, elbow_px, elbow_px + 50, shoulder, 0.3, 0.25)
    options = SolveOptions(pixel_sigma_px=2.0)
    sol = solve_batch(spec, inp, options)
    sol.status[0] = FrameStatus.NO_CANDIDATE                 # as if every branch had been eliminated
    d = np.linalg.norm(np.cross(shoulder[0], cam.pixels_to_rays(elbow_px[0]))) / np.linalg.norm(cam.pixels_to_rays(elbow_px[0]))
    reason = frame_reasons(inp, sol, np.array([-1]), options)[0]
    assert reason.startswith("NO_CANDIDATE: the elbow ray misses the upper-arm sphere (l1 300 mm) by "
                             f"{1000 * (d - 0.3):.0f} mm"), reason


def test_run_track_refuses_bad_options(spec):
    from armpose.errors import InvalidInputError

    track, truth = synthetic_body_track(np.random.default_rng(5), spec, n_frames=10)
    for options, field in ((TrackOptions(sides=("middle",)), "options.sides"), (TrackOptions(method="best"), "options.method"),
                           (TrackOptions(pixel_sigma_px=-1.0), "options.pixel_sigma_px")):
        with pytest.raises(InvalidInputError) as info:
            run_track(track, truth.camera, options)
        assert info.value.field == field


def test_armpose_track_on_the_committed_example(tmp_path, capsys):
    out = tmp_path / "out"
    profile = tmp_path / "subject.toml"
    code = main(["track", *BASE, "--shoulder-width-m", "0.36", "--every", "30", "--out", str(out),
                 "--save-profile", str(profile)])
    assert code == 0, capsys.readouterr().err
    rows = list(csv.DictReader(open(out / "track.csv", encoding="utf-8")))
    assert len(rows) == 120 and {r["side"] for r in rows} == {"right", "left"}
    ok = [r for r in rows if r["status"] == "OK"]
    assert len(ok) == 119 and all(r["reason"] == "" for r in ok)
    assert all(float(r["elbow_z_m"]) > 1.5 for r in ok)
    (absent,) = [r for r in rows if r["status"] != "OK"]
    assert absent["frame_index"] == "33" and absent["side"] == "right" and absent["reason"] == "LOW_CONFIDENCE: wrist absent"
    lines = (out / "track.trc").read_text().splitlines()
    assert lines[0].startswith("PathFileType\t4\t(X/Y/Z)")
    header = dict(zip(lines[1].split("\t"), lines[2].split("\t")))
    assert header["NumFrames"] == "60" and header["NumMarkers"] == "6" and header["Units"] == "m"
    assert lines[3].split("\t")[:3] == ["Frame#", "Time", "R_Shoulder"] and len(lines[4].split("\t")) == 2 + 18
    data = [line.split("\t") for line in lines[6:]]
    assert len(data) == 60 and all(len(r) == 20 for r in data) and data[1][0] == "2"
    doc = json.loads((out / "track.json").read_text())
    assert len(doc["frames"]) == 60 and doc["scene"]["swapped_frames"] == 2
    frame = doc["frames"][10]["arms"]["left"]
    assert frame["candidates"] and 0 <= frame["chosen_slot"] < 4
    assert sorted(p.name for p in (out / "frames").iterdir()) == ["frame_000000.png", "frame_000030.png"]
    assert (out / "trajectory.png").stat().st_size > 10_000
    # The profile it saved gives the same lengths when reused.
    again = tmp_path / "again"
    assert main(["track", *BASE, "--profile", str(profile), "--no-pictures", "--out", str(again)]) == 0
    first, second = (json.loads((d / "track.json").read_text())["scene"]["lengths"] for d in (out, again))
    for side in ("right", "left"):
        assert abs(first[side]["upper_arm_m"] - second[side]["upper_arm_m"]) < 1e-6
    assert "profile" in json.loads((again / "track.json").read_text())["scene"]["used"]["depth"]
    assert "upper arm" in capsys.readouterr().out


def write(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("extra, needle", [
    (["--height-m", "-1"], "hints.height_m"),
    (["--sides", "middle"], "--sides"),
    (["--every", "0"], "--every"),
    (["--person", "5"], "person"),
    (["--images", "/nonexistent/folder"], "--images"),
    (["--video", "/nonexistent/clip.mp4"], "--video"),
    (["--depth-m", "2", "--reference-frame", "999"], "hints.reference_frame"),
    (["--height-m", "1.7", "--on-floor"], "hints.on_floor"),
    (["--on-floor"], "--on-floor"),
    (["--fps", "0"], "fps"),
    (["--sigma-px", "-2"], "options.pixel_sigma_px"),
    (["--profile", "/nonexistent/subject.toml"], "subject.toml"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, needle):
    code = main(["track", *BASE, *extra, "--no-pictures", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and needle in err, err


def test_bad_files_are_one_line_and_exit_2(tmp_path, capsys):
    bad_profile = write(tmp_path / "p.toml", "[right]\nupper_arm_m = 'long'\n")
    cases = [
        (["track", *BASE, "--profile", bad_profile], "right.upper_arm_m"),
        (["track", str(EXAMPLE / "keypoints"), "--camera-file", str(tmp_path / "none.yaml"), "--quiet"], "none.yaml"),
        (["track", *BASE[:3], "--skeleton", "body99", "--quiet"], "body99"),
        (["track", str(tmp_path), "--camera-file", str(EXAMPLE / "camera.yaml"), "--quiet"], "no JSON file"),
    ]
    for argv, needle in cases:
        code = main([*argv, "--no-pictures", "--out", str(tmp_path / "out")])
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1 and needle in err, (argv, err)


def test_pictures_on_the_users_video_and_as_mp4(tmp_path, capsys):
    import cv2

    video = tmp_path / "clip.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (1920, 1080))
    frame = np.full((1080, 1920, 3), 90, np.uint8)
    for _ in range(60):
        writer.write(frame)
    writer.release()
    out = tmp_path / "out"
    assert main(["track", *BASE, "--height-m", "1.79", "--video", str(video), "--every", "30", "--out", str(out)]) == 0
    picture = cv2.imread(str(out / "frames" / "frame_000030.png"))
    assert picture.shape[0] == 1080 and picture.shape[1] > 1920        # the whole video frame + the top view
    assert abs(float(np.median(picture[:, :1920])) - 90) < 8             # drawn on the (compressed) video, not on white
    assert main(["track", *BASE, "--height-m", "1.79", "--mp4", "--every", "10", "--out", str(tmp_path / "m")]) == 0
    cap = cv2.VideoCapture(str(tmp_path / "m" / "frames" / "overlay.mp4"))
    assert cap.isOpened() and int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 6
    capsys.readouterr()


def test_parquet_is_optional(tmp_path, spec):
    from armpose.track import outputs

    written = outputs.write_parquet(tmp_path / "t.parquet", {"a": [1.0, 2.0], "b": ["x", "y"]})
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert written is False and not (tmp_path / "t.parquet").exists()
    else:
        assert written and pq.read_table(tmp_path / "t.parquet").num_rows == 2


def test_scene_benchmark_smoke(capsys):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "scene_estimation.py"
    module_spec = importlib.util.spec_from_file_location("scene_estimation", path)
    bench = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(bench)
    assert bench.main(["--scenes", "1", "--frames", "60", "--sigmas", "2"]) == 0
    out = capsys.readouterr().out
    assert "width exact" in out and "scale-aligned" in out


@pytest.mark.parametrize("folder, skeleton, camera, person", [
    ("body25b", "body25b", "0", ["--person", "0"]), ("halpe26", "halpe26", "2", [])])
def test_armpose_track_on_real_pose2sim_files(tmp_path, capsys, folder, skeleton, camera, person):
    # Real OpenPose-format output of Pose2Sim's demos with its own calibration (extrinsics,
    # world z up, floor at 0; tests/data/SOURCES.md): the monocular estimate with a height
    # of 1.70 m puts the shoulders 1.2–1.6 m above that floor.
    data = Path(__file__).resolve().parent / "data" / "pose2sim"
    out = tmp_path / "out"
    argv = ["track", str(data / folder), "--camera-file", str(data / "Calib_scene.toml"), "--camera-name", camera,
            "--skeleton", skeleton, "--height-m", "1.70", *person, "--no-pictures", "--quiet", "--out", str(out)]
    assert main(argv) == 0, capsys.readouterr().err
    lines = (out / "track.trc").read_text().splitlines()
    data_rows = np.array([[float(v) for v in line.split("\t")] for line in lines[6:]])
    names = lines[3].split("\t")
    for marker in ("R_Shoulder", "L_Shoulder"):
        z = data_rows[:, names.index(marker) + 2]
        assert np.all((z > 1.2) & (z < 1.6)), (marker, z)
    rows = list(csv.DictReader(open(out / "track.csv", encoding="utf-8")))
    assert len(rows) == 12 and all(r["status"] == "OK" for r in rows)
    assert json.loads((out / "track.json").read_text())["scene"]["used"]["up"] == "extrinsics (up_in_world)"
