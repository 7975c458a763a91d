"""Calibration files: OpenCV FileStorage (both key spellings, YAML and XML), Pose2Sim
Calib.toml, ROS camera_info, Kalibr camchain — real files from their projects where we
have them (tests/data/SOURCES.md) — and every bad file naming its key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armpose import CalibrationFileError, Camera
from armpose.calibration import load_calibration, save_calibration
from helpers import assert_close, run_cli

DATA = Path(__file__).parent / "data"
POSE2SIM = DATA / "pose2sim" / "Calib_scene.toml"
CAM = Camera(1412.5, 1409.0, 958.2, 541.7, 0.5, (-0.1, 0.02, 0.001, 0.002, -0.003), 1920, 1080)


def _fs_text(matrix_key: str, dist_key: str, size: str, extra: str = "") -> str:
    k = CAM.matrix.ravel().tolist()
    return (f"%YAML:1.0\n---\n{size}\n{matrix_key}: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
            f"   data: {k}\n{dist_key}: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
            f"   data: {list(CAM.distortion)}\n{extra}")


@pytest.mark.parametrize("name", ["calib.yaml", "calib.xml", "calib.json"])
def test_filestorage_round_trip_and_opencv_reads_it(tmp_path, name):
    import cv2

    path = tmp_path / name
    save_calibration(path, CAM)
    cal = load_calibration(path)
    assert cal.camera == CAM and cal.R_camera_world is None and cal.t_camera_world_m is None
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert_close(fs.getNode("camera_matrix").mat(), CAM.matrix, 0, "OpenCV reads the matrix")
    fs.release()


@pytest.mark.parametrize("matrix_key, dist_key, size", [
    ("camera_matrix", "distortion_coefficients", "image_width: 1920\nimage_height: 1080"),
    ("cameraMatrix", "distCoeffs", "imageSize: [1920, 1080]"),
    ("cameraMatrix", "distCoeffs", "cameraResolution: [1920, 1080]"),
])
def test_filestorage_key_spellings(tmp_path, matrix_key, dist_key, size):
    path = tmp_path / "c.yml"
    path.write_text(_fs_text(matrix_key, dist_key, size))
    assert load_calibration(path).camera == CAM


def test_filestorage_xml_with_extrinsics_agrees_with_opencv_projection(tmp_path):
    import cv2

    cam = Camera(1412.5, 1409.0, 958.2, 541.7, 0.0, CAM.distortion, 1920, 1080)  # cv2.projectPoints has no skew
    rvec, tvec = np.array([0.1, -0.4, 0.05]), np.array([0.2, -0.1, 3.0])
    xml = tmp_path / "c.xml"
    fs = cv2.FileStorage(str(xml), cv2.FILE_STORAGE_WRITE)
    fs.write("cameraMatrix", cam.matrix)
    fs.write("distCoeffs", np.asarray(cam.distortion).reshape(1, -1))
    fs.write("image_width", 1920)
    fs.write("image_height", 1080)
    fs.write("rvec", rvec.reshape(3, 1))
    fs.write("tvec", tvec.reshape(3, 1))
    fs.release()
    cal = load_calibration(xml)
    assert cal.camera == cam
    world = np.random.default_rng(1).uniform(-0.5, 0.5, (20, 3))
    ours = cal.camera.project(cal.world_to_camera(world))
    theirs, _ = cv2.projectPoints(world, rvec, tvec, cam.matrix, np.asarray(cam.distortion))
    assert_close(ours, theirs.reshape(-1, 2), 1e-6, "world -> pixels, armpose vs cv2.projectPoints")


def test_opencv_sample_calibration_file():
    """OpenCV's own samples/data/left_intrinsics.yml (written by its calibration sample)."""
    cal = load_calibration(DATA / "opencv" / "left_intrinsics.yml")
    k = cal.camera.matrix
    assert (k[0, 0], k[1, 1], k[0, 2], k[1, 2]) == pytest.approx(
        (535.91573396163199, 535.91573396163199, 342.28315473308373, 235.57082909788173), rel=1e-14)
    assert len(cal.camera.distortion) == 5 and cal.camera.distortion[0] == pytest.approx(-0.26637260909660682)
    assert cal.camera.matrix.shape == (3, 3) and (640, 480) == _size(cal.camera)


def _size(camera) -> tuple[int, int]:
    return camera.width_px, camera.height_px


def test_pose2sim_calib_toml_every_camera_and_its_extrinsics():
    """Pose2Sim's demo Calib_scene.toml: the rotation is Rodrigues world -> camera; projecting
    world points through armpose agrees with cv2.projectPoints on the file's raw numbers."""
    import cv2
    import tomllib

    doc = tomllib.loads(POSE2SIM.read_text())
    names = [k for k in doc if k != "metadata"]
    assert len(names) == 4
    world = np.random.default_rng(0).uniform([-1, -1, 0], [1, 1, 1.8], (30, 3))
    for i, name in enumerate(names):
        by_index, by_name = load_calibration(POSE2SIM, i), load_calibration(POSE2SIM, name)
        raw = doc[name]
        assert by_index.name == by_name.name == raw["name"] and by_index.camera == by_name.camera
        assert _size(by_name.camera) == tuple(int(v) for v in raw["size"])
        ours = by_name.camera.project(by_name.world_to_camera(world))
        theirs, _ = cv2.projectPoints(world, np.array(raw["rotation"]), np.array(raw["translation"]),
                                      np.array(raw["matrix"]), np.array(raw["distortions"]))
        assert_close(ours, theirs.reshape(-1, 2), 1e-6, f"{name}: pixels")
        R = by_name.R_camera_world
        assert_close(R @ R.T, np.eye(3), 1e-12, "orthonormal")


@pytest.mark.parametrize("choice, needle", [
    (None, "4 cameras"), (-1, "index -1 out of range"), (4, "index 4 out of range"),
    ("cam9", "no camera named 'cam9'"), (True, "name or an index"),
])
def test_camera_choice_refusals_list_the_cameras(choice, needle):
    with pytest.raises(CalibrationFileError) as info:
        load_calibration(POSE2SIM, choice)
    assert info.value.field == "camera" and needle in str(info.value)
    if needle != "name or an index":
        assert "int_cam01_img" in str(info.value)


def test_ros_camera_info_from_camera_info_manager():
    cal = load_calibration(DATA / "ros" / "test_calibration.yaml")
    assert cal.name == "08144361026320a0" and _size(cal.camera) == (640, 480)
    assert_close(cal.camera.matrix, [[1168.68, 0, 295.015], [0, 1169.01, 252.247], [0, 0, 1]], 0, "K")
    assert cal.camera.distortion == (-1.04482, 1.59252, -0.0196308, 0.0287906, 0.0)


def test_ros_camera_info_message_form(tmp_path):
    """``ros2 topic echo`` form: lower-case k, d, width, height."""
    path = tmp_path / "info.yaml"
    path.write_text("header: {frame_id: cam}\nheight: 480\nwidth: 640\ndistortion_model: plumb_bob\n"
                    "d: [0.1, -0.2, 0.0, 0.0, 0.0]\nk: [500.0, 0.0, 320.0, 0.0, 501.0, 240.0, 0.0, 0.0, 1.0]\n")
    cal = load_calibration(path)
    assert cal.camera.matrix[1, 1] == 501.0 and _size(cal.camera) == (640, 480)
    assert cal.camera.distortion == (0.1, -0.2, 0.0, 0.0, 0.0)


def test_kalibr_radtan_stereo_chain():
    path = DATA / "kalibr" / "camchain-stereo-radtan.yaml"
    cam0, cam1 = load_calibration(path, "cam0"), load_calibration(path, 1)
    assert_close(cam0.R_camera_world, np.eye(3), 0, "cam0 is the world")
    assert cam0.camera.distortion == (-0.28, 0.072, 0.0002, 0.00002) and _size(cam0.camera) == (752, 480)
    # cam1 = T_cn_cnm1 applied to cam0 points: its centre sits 0.12 m along cam0's x axis.
    centre = -cam1.R_camera_world.T @ cam1.t_camera_world_m
    assert centre[0] == pytest.approx(0.12, abs=3e-3) and abs(centre[1]) < 3e-3
    with pytest.raises(CalibrationFileError, match="2 cameras"):
        load_calibration(path)


@pytest.mark.parametrize("name", ["camchain-camera.yaml", "camchain-imucam-camera_imu.yaml"])
def test_kalibr_equidistant_is_refused_naming_the_key(name):
    with pytest.raises(CalibrationFileError) as info:
        load_calibration(DATA / "kalibr" / name)
    assert info.value.field == "cam0.distortion_model" and "equidistant" in str(info.value)


GOOD_TOML = ('[cam01]\nname = "cam01"\nsize = [640.0, 480.0]\nmatrix = [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], '
             '[0.0, 0.0, 1.0]]\ndistortions = [0.0, 0.0, 0.0, 0.0]\nrotation = [0.0, 0.0, 0.0]\n'
             'translation = [0.0, 0.0, 3.0]\nfisheye = false\n')
ROS = ("image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\n"
       "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n")
KALIBR = ("cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n  distortion_model: radtan\n"
          "  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n")
BAD_FILES = [
    ("missing.yaml", None, "<file>"),
    ("a.yaml", "%YAML:1.0\n---\nimage_width: 10\n", "camera_matrix"),
    ("b.yaml", _fs_text("camera_matrix", "distortion_coefficients", "image_width: 1920\nimage_height: 1080")
     .replace("rows: 5", "rows: 3"), "distortion_coefficients"),
    ("c.yaml", "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
               "   data: [0, 0, 320, 0, 500, 240, 0, 0, 1]\n", "camera_matrix"),
    ("d.yaml", "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
               "   data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\nrvec: [0.1, 0.2, 0.3]\n", "tvec"),
    ("e.yaml", "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
               "   data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistCoeffs: [0.1, 0.2, 0.3]\n", "distCoeffs"),
    ("f.toml", "[cam01\nmatrix = 1", "<file>"),
    ("g.toml", "[metadata]\nerror = 0.0\n", "<tables>"),
    ("h.toml", GOOD_TOML.replace("matrix = [[500.0, 0.0, 320.0], ", "matrix = [[500.0, 0.0], "), "cam01.matrix"),
    ("i.toml", GOOD_TOML.replace("rotation = [0.0, 0.0, 0.0]", "rotation = [0.0, 0.0]"), "cam01.rotation"),
    ("j.toml", GOOD_TOML.replace("translation = [0.0, 0.0, 3.0]", 'translation = "far"'), "cam01.translation"),
    ("k.toml", GOOD_TOML.replace("fisheye = false", "fisheye = true"), "cam01.fisheye"),
    ("l.toml", GOOD_TOML.replace("size = [640.0, 480.0]\n", ""), "cam01.size"),
    ("m.toml", GOOD_TOML.replace("distortions = [0.0, 0.0, 0.0, 0.0]", "distortions = [0.0, 0.0, 0.0]"),
     "cam01.distortions"),
    ("n.yaml", ROS.replace("data: [500, 0, 320, 0, 500, 240, 0, 0, 1]", "data: [500, 0, 320]"), "camera_matrix.data"),
    ("o.yaml", ROS.replace("plumb_bob", "equidistant"), "distortion_model"),
    ("p.yaml", ROS.replace("data: [0, 0, 0, 0, 0]", "data: [0, x, 0, 0, 0]"), "distortion_coefficients.data"),
    ("q.yaml", ROS.replace("image_width: 640", "image_width: wide"), "image_width"),
    ("r.yaml", KALIBR.replace("pinhole", "omni"), "cam0.camera_model"),
    ("s.yaml", KALIBR.replace("[500, 500, 320, 240]", "[500, 500, 320]"), "cam0.intrinsics"),
    ("t.yaml", KALIBR.replace("  resolution: [640, 480]\n", ""), "cam0.resolution"),
    ("u.yaml", KALIBR + "cam1:\n  T_cn_cnm1: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
               + KALIBR.replace("cam0:\n", "").replace("\n  ", "\n  ").replace("camera_model", "camera_model", 1),
     "cam1.T_cn_cnm1"),
    ("v.yaml", "just: [an, unrelated, file]\n", "<file>"),
    ("w.yaml", "key: [unclosed\n", "<file>"),
]


@pytest.mark.parametrize("name, text, key", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_every_bad_file_names_the_file_and_key(tmp_path, name, text, key):
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    with pytest.raises(CalibrationFileError) as info:
        load_calibration(path, 1 if name == "u.yaml" else None)
    assert info.value.field == key, str(info.value)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_save_into_a_missing_folder_names_the_file(tmp_path):
    with pytest.raises(CalibrationFileError, match="no such folder"):
        save_calibration(tmp_path / "nope" / "c.yaml", CAM)


@pytest.mark.parametrize("name, text, key", [BAD_FILES[1], BAD_FILES[11], BAD_FILES[15]])
def test_cli_prints_one_line_and_exits_2_on_a_bad_calibration(tmp_path, capsys, name, text, key):
    path = tmp_path / name
    path.write_text(text)
    (tmp_path / "f_1.json").write_text('{"people": []}')
    code, _, err = run_cli(["keypoints", "openpose", tmp_path / "f_1.json", "--camera-file", path, "--scale-free"],
                           capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and name in lines[0], err
