"""Keypoint files from real pipelines (tests/data/SOURCES.md): Pose2Sim's OpenPose-format
BODY_25B and HALPE_26 JSON, COCO annotations in MMPose's output layouts; skeleton choice,
numeric frame order, person ids and tracking, confidences, and every bad input."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpose import InvalidInputError
from armpose.keypoints import SKELETONS, read_body_tracks, skeleton_for, skeleton_named
from armpose.keypoints.tracking import assign
from helpers import run_cli

DATA = Path(__file__).parent / "data"
BODY25B = DATA / "pose2sim" / "body25b"
HALPE = DATA / "pose2sim" / "halpe26"
MMPOSE = DATA / "mmpose"


@pytest.fixture
def cli(capsys):
    """``cli("keypoints", ...)`` -> (exit code, stdout, stderr), in this process."""
    return lambda *args, stdin=None: run_cli(args, capsys, stdin)


def _raw(path: Path, person: int) -> np.ndarray:
    return np.array(json.loads(path.read_text())["people"][person]["pose_keypoints_2d"]).reshape(-1, 3)


def test_every_skeleton_maps_distinct_indices_inside_its_layout():
    for s in SKELETONS.values():
        assert len(set(s.index.values())) == len(s.index) and max(s.index.values()) < s.n_points, s.name
        for side in ("left", "right"):
            assert all(f"{side}_{j}" in s.index for j in ("shoulder", "elbow", "wrist", "hip")), s.name


@pytest.mark.parametrize("n, needle", [(25, "body25 or body25b"), (17, "coco17 or h36m17"), (135, "fit no known")])
def test_ambiguous_or_unknown_point_counts_are_refused(n, needle):
    with pytest.raises(InvalidInputError, match=needle):
        skeleton_for(n, source="f.json")


def test_unambiguous_counts_and_aliases():
    assert skeleton_for(26).name == "halpe26" and skeleton_for(133).name == "wholebody133"
    assert skeleton_for(33).name == "blazepose33" and skeleton_for(18).name == "coco18"
    assert skeleton_named("BODY_25B").name == "body25b" and skeleton_named("HALPE_26").name == "halpe26"
    with pytest.raises(InvalidInputError, match="points per person, skeleton body25b has 25"):
        skeleton_for(26, "body25b", "f.json")


def test_pose2sim_body25b_needs_the_skeleton_and_reads_the_anatomy():
    with pytest.raises(InvalidInputError, match="--skeleton"):
        read_body_tracks(BODY25B)
    tracks = read_body_tracks(BODY25B, skeleton="body25b")
    files = sorted(BODY25B.glob("*.json"))
    assert len(tracks) == 2 and [t.person_id for t in tracks] == [0, 1]  # person_id -1: tracked
    main = tracks[0]
    assert list(main.frame_index) == list(range(6)) and main.skeleton == "body25b"
    # The file's values at BODY_25B's indices (Pose2Sim skeletons.py: RShoulder 6, RWrist 10, LHip 11).
    for i, f in enumerate(files):
        raw = _raw(f, 0)
        assert np.array_equal(main.point("right_shoulder")[i], raw[6, :2])
        assert np.array_equal(main.point("right_wrist")[i], raw[10, :2]) and main.score("left_hip")[i] == raw[11, 2]
    # Anatomy (image y grows downwards): nose above the shoulders above the hips, every frame.
    nose, hips = main.point("nose")[:, 1], main.point("left_hip")[:, 1]
    shoulders = (main.point("left_shoulder")[:, 1] + main.point("right_shoulder")[:, 1]) / 2
    assert (nose < shoulders).all() and (shoulders < hips).all()
    # The tracker kept one person: the torso moves a few pixels per frame, not across the image.
    # (Pose2Sim's file has a glitch of its own: the nose jumps 521 px at frame 4; read as written.)
    assert main.point("nose")[4, 0] - main.point("nose")[3, 0] == pytest.approx(-521.0, abs=0.1)
    torso = [main.joints.index(j) for j in ("left_shoulder", "right_shoulder", "left_hip", "right_hip")]
    centre = main.points_px[:, torso].mean(axis=1)
    assert np.linalg.norm(np.diff(centre, axis=0), axis=1).max() < 20


def test_confidence_zero_is_absent_never_pixel_zero():
    other = read_body_tracks(BODY25B, skeleton="body25b", person=1)[0]
    raw = _raw(sorted(BODY25B.glob("*.json"))[0], 1)
    assert raw[6, 2] == 0  # Pose2Sim's file: this person's right shoulder undetected
    assert np.isnan(other.point("right_shoulder")).all() and (other.score("right_shoulder") == 0).all()
    assert not (other.points_px == 0).any()
    strict = read_body_tracks(BODY25B, skeleton="body25b", person=1, min_confidence=0.45)[0]
    weak = other.confidence <= 0.45
    assert np.isnan(strict.points_px[weak]).all() and np.array_equal(strict.points_px[~weak], other.points_px[~weak])


def test_pose2sim_halpe26_detected_by_count():
    (track,) = read_body_tracks(HALPE, fps=30)
    assert track.skeleton == "halpe26" and list(track.frame_index) == [1, 2, 3, 4, 5, 6]
    assert track.timestamps_s == pytest.approx(np.arange(1, 7) / 30)
    raw = _raw(HALPE / "frame_00001.json", 0)
    assert np.array_equal(track.point("neck")[0], raw[18, :2])
    assert np.array_equal(track.point("mid_hip")[0], raw[19, :2])
    # HALPE's hip centre (detected on its own) lies near the middle of its two hips.
    hips = (track.point("left_hip") + track.point("right_hip")) / 2
    width = np.linalg.norm(track.point("left_hip") - track.point("right_hip"), axis=1)
    assert (np.linalg.norm(track.point("mid_hip") - hips, axis=1) < 0.25 * width).all()
    assert (track.point("neck")[:, 1] < track.point("mid_hip")[:, 1]).all()


def test_numeric_frame_order_not_text_order(tmp_path):
    doc = json.loads((HALPE / "frame_00001.json").read_text())
    for k in (10, 2, 1):
        for p in doc["people"]:
            p["pose_keypoints_2d"][0] = float(k)  # nose x carries the frame number
        (tmp_path / f"frame_{k}.json").write_text(json.dumps(doc))
    (track,) = read_body_tracks(tmp_path)
    assert list(track.frame_index) == [1, 2, 10] and list(track.point("nose")[:, 0]) == [1.0, 2.0, 10.0]


def test_person_ids_from_the_file_are_used(tmp_path):
    doc = json.loads((BODY25B / "cam01.0000.json").read_text())
    a, b = doc["people"]
    for k, order in enumerate([(a, b), (b, a), (a, b)]):  # the file lists them in changing order
        people = [dict(p, person_id=[7 if p is a else 3]) for p in order]
        (tmp_path / f"f{k}.json").write_text(json.dumps({"people": people}))
    tracks = read_body_tracks(tmp_path, skeleton="body25b")
    assert [t.person_id for t in tracks] == [3, 7]
    expected = np.array(a["pose_keypoints_2d"]).reshape(-1, 3)[6, :2]
    assert (tracks[1].point("right_shoulder") == expected).all()
    with pytest.raises(InvalidInputError, match=r"person ids: \[3, 7\]"):
        read_body_tracks(tmp_path, skeleton="body25b", person=5)


def test_tracker_follows_people_whose_order_changes(tmp_path):
    """No ids: two people walking past each other's list position, one leaving for a frame."""
    base = _raw(BODY25B / "cam01.0000.json", 0)
    frames = []
    for k in range(8):
        p1 = base.copy(); p1[:, 0] += 6 * k          # walks right
        p2 = base.copy(); p2[:, 0] += 700 - 6 * k    # walks left, far away
        people = [p2, p1] if k % 2 else [p1, p2]
        if k == 4:
            people = [p2]                            # p1 not detected
        frames.append({"people": [{"pose_keypoints_2d": p.ravel().tolist()} for p in people]})
    for k, doc in enumerate(frames):
        (tmp_path / f"img_{k}.json").write_text(json.dumps(doc))
    t1, t2 = read_body_tracks(tmp_path, skeleton="body25b")
    x1, x2 = t1.point("nose")[:, 0], t2.point("nose")[:, 0]
    assert np.isnan(x1[4]) and np.allclose(np.delete(x1, 4), np.delete(base[0, 0] + 6 * np.arange(8), 4))
    assert np.allclose(x2, base[0, 0] + 700 - 6 * np.arange(8))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(1, 5), st.integers(0, 2 ** 31 - 1))
def test_hungarian_matches_brute_force(n, m, seed):
    cost = np.random.default_rng(seed).uniform(0, 100, (n, m))
    pairs = assign(cost)
    assert len(pairs) == min(n, m) and len({r for r, _ in pairs}) == len({c for _, c in pairs}) == len(pairs)
    best = min(sum(cost[r, c] for r, c in zip(rows, cols))
               for rows in itertools.permutations(range(n), min(n, m))
               for cols in itertools.permutations(range(m), min(n, m)))
    assert sum(cost[r, c] for r, c in pairs) == pytest.approx(best)


def test_mmpose_layouts_agree():
    """Per-image files, the inferencer's per-video file and the demo's file with meta_info
    hold the same people: they read to the same tracks."""
    with pytest.raises(InvalidInputError, match="coco17 or h36m17"):
        read_body_tracks(MMPOSE / "per_image")
    per_image = read_body_tracks(MMPOSE / "per_image", skeleton="coco17")
    video = read_body_tracks(MMPOSE / "video_inferencer.json", skeleton="coco17")
    demo = read_body_tracks(MMPOSE / "video_demo_predictions.json")  # meta_info names COCO
    assert list(per_image[0].frame_index) == [785, 40083, 196141, 197388]
    assert list(video[0].frame_index) == [0, 1, 2, 3] and list(demo[0].frame_index) == [1, 2, 3, 4]
    assert len(per_image) == len(video) == len(demo) and demo[0].skeleton == "coco17"
    for a, b, c in zip(per_image, video, demo):
        assert np.array_equal(a.points_px, b.points_px, equal_nan=True)
        assert np.array_equal(a.points_px, c.points_px, equal_nan=True)
    raw = json.loads((MMPOSE / "per_image" / "000000000785.json").read_text())[0]
    assert np.array_equal(per_image[0].point("right_elbow")[0], raw["keypoints"][8])


def test_mmpose_predictions_and_flat_keypoints(tmp_path):
    inst = json.loads((MMPOSE / "per_image" / "000000040083.json").read_text())
    (tmp_path / "p_3.json").write_text(json.dumps({"predictions": [inst]}))
    flat = [{"keypoints": [v for (x, y), s in zip(i["keypoints"], i["keypoint_scores"]) for v in (x, y, 2 * s)]}
            for i in inst]
    (tmp_path / "p_4.json").write_text(json.dumps(flat))
    tracks = read_body_tracks(tmp_path, skeleton="coco17")
    assert list(tracks[0].frame_index) == [3, 4]
    for t in tracks:
        assert np.array_equal(t.points_px[0], t.points_px[1], equal_nan=True)


def test_mediapipe_landmarks(tmp_path):
    marks = [{"x": 0.5 + i / 100, "y": 0.25 + i / 200, "visibility": 0.9 if i != 14 else 0.0} for i in range(33)]
    (tmp_path / "m_0.json").write_text(json.dumps({"landmarks": marks}))
    with pytest.raises(InvalidInputError, match="image"):
        read_body_tracks(tmp_path)
    (track,) = read_body_tracks(tmp_path, image_size_px=(640, 480))
    assert track.skeleton == "blazepose33" and track.image_size_px == (640, 480)
    assert track.point("left_elbow")[0] == pytest.approx([(0.5 + 13 / 100) * 640, (0.25 + 13 / 200) * 480])
    assert np.isnan(track.point("right_elbow")).all()


def test_cli_refuses_pose2sim_body25b_without_skeleton_and_solves_with_it(cli):
    code, out, err = cli("keypoints", "openpose", BODY25B, "--camera", "1400", "1400", "540", "960", "--scale-free")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--skeleton" in err
    code, out, err = cli("keypoints", "openpose", BODY25B, "--skeleton", "body25b", "--camera", "1400", "1400",
                         "540", "960", "--scale-free", "--side", "left")
    assert code == 0, err
    frames = json.loads(out)["frames"]
    raw = _raw(BODY25B / "cam01.0003.json", 0)
    assert len(frames) == 6 and frames[3]["elbow_px"] == raw[7, :2].tolist()  # BODY_25B LElbow = 7
    code, _, err = cli("solve", "-", stdin=out)
    assert code == 0, err


def test_cli_refuses_frames_whose_arm_is_absent_with_a_reason(cli):
    code, out, err = cli("keypoints", "openpose", BODY25B, "--skeleton", "body25b", "--person", "1", "--side",
                         "right", "--camera", "1400", "1400", "540", "960", "--scale-free")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "right shoulder absent" in err


BAD = [
    ("a.json", "{not json", {}, "a.json"),
    ("b.json", '{"people": [{"pose_keypoints_2d": [1, 2]}]}', {}, "pose_keypoints_2d"),
    ("c.json", '{"people": [{"pose_keypoints_2d": "x"}]}', {}, "pose_keypoints_2d"),
    ("d.json", '{"people": [{"person_id": "me", "pose_keypoints_2d": [0, 0, 0]}]}', {}, "person_id"),
    ("e.json", '{"people": []}', {}, "no person"),
    ("f.json", '{"hello": 1}', {}, "not a known keypoint format"),
    ("g.json", '[{"frame_id": 0, "instances": [{"keypoints": [[1, 2]]}]}]', {}, "keypoint_scores"),
    ("h.json", '[{"frame_id": "zero", "instances": []}]', {}, "frame_id"),
    ("i.json", '[{"keypoints": [[1, 2], [3, 4]], "keypoint_scores": [1]}]', {}, "keypoint_scores"),
    ("j.json", '{"people": [{"pose_keypoints_2d": [0, 0, 1]}]}', {"skeleton": "nope"}, "unknown skeleton"),
    ("k.json", '{"people": [{"pose_keypoints_2d": [0, 0, 1]}]}', {"min_confidence": 1.5}, "min_confidence"),
    ("l.json", '{"people": [{"pose_keypoints_2d": [0, 0, 1]}]}', {"fps": 0}, "fps"),
]


@pytest.mark.parametrize("name, text, kwargs, needle", BAD, ids=[b[0] for b in BAD])
def test_every_bad_keypoint_file_names_the_file_or_key(tmp_path, name, text, kwargs, needle):
    (tmp_path / name).write_text(text)
    with pytest.raises(InvalidInputError) as info:
        read_body_tracks(tmp_path / name, **kwargs)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_mixed_point_counts_are_refused(tmp_path):
    (tmp_path / "a_1.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": [1.0] * 78}]}))
    (tmp_path / "a_2.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": [1.0] * 75}]}))
    with pytest.raises(InvalidInputError, match="a_2.json: person 0 keypoints: 25 points, the others have 26"):
        read_body_tracks(tmp_path)


def test_missing_input_path():
    with pytest.raises(InvalidInputError, match="no such file or folder"):
        read_body_tracks("/nonexistent/keypoints")


def test_cli_camera_from_a_multi_camera_file_goes_inline(cli):
    calib = DATA / "pose2sim" / "Calib_scene.toml"
    code, out, err = cli("keypoints", "auto", HALPE, "--camera-file", calib, "--scale-free")
    assert code == 2 and "4 cameras" in err and len(err.strip().splitlines()) == 1
    code, out, err = cli("keypoints", "auto", HALPE, "--camera-file", calib, "--camera-name", "int_cam03_img",
                         "--scale-free")
    assert code == 0, err
    request = json.loads(out)
    assert request["camera"]["fx_px"] == 1678.7524092974595 and len(request["camera"]["distortion"]) == 4
    code, _, err = cli("solve", "-", stdin=out)
    assert code == 0, err


@pytest.mark.parametrize("extra, needle", [
    (["--skeleton", "nope"], "unknown skeleton 'nope'"),
    (["--skeleton", "halpe26"], "skeleton halpe26 has 26"),
    (["--skeleton", "body25b", "--min-confidence", "1.5"], "min_confidence"),
    (["--skeleton", "body25b", "--person", "9"], "no person 9"),
    (["--skeleton", "body25b", "--fps", "0"], "fps"),
    (["--skeleton", "body25b", "--camera-name", "cam01"], "camera_name: needs --camera-file"),
])
def test_cli_bad_options_are_one_line_exit_2(cli, extra, needle):
    code, out, err = cli("keypoints", "openpose", BODY25B, "--camera", "1400", "1400", "540", "960", "--scale-free",
                         *extra)
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_cli_mediapipe_without_image_size_and_missing_input(cli, tmp_path):
    (tmp_path / "m_0.json").write_text(json.dumps([{"x": 0.5, "y": 0.5, "visibility": 1.0}] * 33))
    code, out, err = cli("keypoints", "mediapipe", tmp_path, "--camera", "1400", "1400", "540", "960", "--scale-free")
    assert code == 2 and "--image-size" in err and len(err.strip().splitlines()) == 1
    code, out, err = cli("keypoints", "auto", tmp_path / "none", "--camera", "1400", "1400", "540", "960",
                         "--scale-free")
    assert code == 2 and "no such file or folder" in err


def test_ultralytics_json_reads_like_mmpose(tmp_path):
    inst = json.loads((MMPOSE / "per_image" / "000000040083.json").read_text())
    yolo = [{"name": "person", "class": 0, "confidence": 0.9, "track_id": 4 + k,
             "keypoints": {"x": [x for x, _ in i["keypoints"]], "y": [y for _, y in i["keypoints"]],
                           "visible": i["keypoint_scores"]}} for k, i in enumerate(inst)]
    (tmp_path / "y_1.json").write_text(json.dumps(yolo))
    ours = read_body_tracks(tmp_path, skeleton="coco17")
    mm = read_body_tracks(MMPOSE / "per_image" / "000000040083.json", skeleton="coco17")
    assert [t.person_id for t in ours] == [4 + k for k in range(len(inst))]
    assert all(np.array_equal(a.points_px, b.points_px, equal_nan=True) for a, b in zip(ours, mm))
    (tmp_path / "y_1.json").write_text(json.dumps([{"keypoints": {"x": [1.0], "y": []}}]))
    with pytest.raises(InvalidInputError, match="one length"):
        read_body_tracks(tmp_path, skeleton="coco17")


def test_the_docs_table_is_the_code_table():
    """docs/KEYPOINTS.md's skeleton table says what SKELETONS holds."""
    from armpose.body2d import JOINTS

    lines = (Path(__file__).parents[1] / "docs" / "KEYPOINTS.md").read_text().splitlines()
    rows = {}
    for line in lines:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 + len(JOINTS) and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = (int(cells[1]), cells[3:])
    assert set(rows) == set(SKELETONS)
    for name, (n, cells) in rows.items():
        s = SKELETONS[name]
        assert n == s.n_points and cells == [str(s.index.get(j, "–")) for j in JOINTS], name


def test_one_image_instances_object_takes_the_file_number(tmp_path):
    inst = json.loads((MMPOSE / "per_image" / "000000000785.json").read_text())
    for k in (12, 3):
        (tmp_path / f"img_{k}.json").write_text(json.dumps({"instances": inst}))
    (track,) = read_body_tracks(tmp_path, skeleton="coco17")
    assert list(track.frame_index) == [3, 12]


def test_cli_names_refused_frames_on_stderr_and_counts_the_rest(cli, tmp_path):
    doc = json.loads((HALPE / "frame_00001.json").read_text())
    for k in range(14):
        flat = doc["people"][0]["pose_keypoints_2d"]
        if k >= 2:
            flat = flat[:18] + [0.0, 0.0, 0.0] + flat[21:]  # HALPE right shoulder (6) undetected
        (tmp_path / f"f_{k}.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": flat}]}))
    code, out, err = cli("keypoints", "auto", tmp_path, "--camera", "1400", "1400", "540", "960", "--scale-free")
    assert code == 0 and len(json.loads(out)["frames"]) == 2
    lines = err.strip().splitlines()
    assert len(lines) == 11 and lines[0].endswith("refused frame 2: right shoulder absent (confidence 0 or below the "
                                                  "threshold)")
    assert lines[-1] == "armpose keypoints: refused 2 more frame(s) (shoulder, elbow or wrist absent)"
