"""``armpose calibrate``: OpenCV's own chessboard images (samples/data/left0[1-7].jpg) against
OpenCV's own result for them (samples/data/left_intrinsics.yml), a rendered ChArUco board
with a known camera, and the refusal of bad views."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armpose import CalibrationFileError, Camera, InvalidInputError
from armpose.calibration import BoardSpec, calibrate_from_images, load_calibration
from helpers import run_cli

DATA = Path(__file__).parent / "data" / "opencv"
IMAGES = sorted(DATA.glob("left0*.jpg"))
BOARD = BoardSpec("chessboard", 9, 6, 0.025)


def test_opencv_chessboard_images_match_opencvs_own_calibration():
    result = calibrate_from_images(IMAGES, BOARD, max_error_px=1.0)
    reference = load_calibration(DATA / "left_intrinsics.yml").camera  # OpenCV's sample, 13 views
    assert result.rms_px < 1.0
    refused = {Path(v.path).name: v for v in result.views if not v.used}
    # left02 is also OpenCV's worst view (1.18 px in left_intrinsics.yml's per-view errors).
    assert list(refused) == ["left02.jpg"] and "reprojection error" in refused["left02.jpg"].reason
    assert all(v.error_px < 1.0 for v in result.views if v.used)
    k, ref = result.camera.matrix, reference.matrix
    assert k[0, 0] == pytest.approx(ref[0, 0], rel=0.01) and k[1, 1] == pytest.approx(ref[1, 1], rel=0.01)
    assert abs(k[0, 2] - ref[0, 2]) < 5 and abs(k[1, 2] - ref[1, 2]) < 5


def test_cli_calibrate_reports_every_image_and_writes_a_loadable_file(tmp_path, capsys):
    import cv2

    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640), 200, np.uint8))
    out_file = tmp_path / "cal.yaml"
    code, out, err = run_cli(["calibrate", *IMAGES, blank, "--cols", "9", "--rows", "6", "--square-m", "0.025",
                              "--out", out_file], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == len(IMAGES) + 2
    assert "blank.png: refused: chessboard of 9x6 inner corners not found" in lines
    assert any(line.startswith("left02.jpg: refused: reprojection error") for line in lines)
    assert lines[-1].startswith(f"calibrated from {len(IMAGES) - 1} of {len(IMAGES) + 1} image(s)")
    written = load_calibration(out_file).camera
    again = calibrate_from_images(IMAGES + [blank], BOARD).camera
    assert written == again


def _render_charuco(camera: Camera, n_views: int, seed: int = 0):
    """Views of a 7x5 ChArUco board (4 cm squares) through a pinhole camera, by homography."""
    import cv2

    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    board = cv2.aruco.CharucoBoard((7, 5), 0.04, 0.03, dictionary)
    ppm = 4000.0  # texture pixels per metre
    texture = board.generateImage((int(7 * 0.04 * ppm), int(5 * 0.04 * ppm)), marginSize=0)
    rng = np.random.default_rng(seed)
    images = []
    for _ in range(n_views):
        rvec = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)])
        R = cv2.Rodrigues(rvec)[0]
        centre = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.04), rng.uniform(0.45, 0.6)])
        t = centre - R @ np.array([0.14, 0.10, 0.0])  # board centre in front of the camera
        H = camera.matrix @ np.column_stack([R[:, 0], R[:, 1], t]) @ np.diag([1 / ppm, 1 / ppm, 1.0])
        img = cv2.warpPerspective(texture, H, (camera.width_px, camera.height_px), flags=cv2.INTER_AREA,
                                  borderValue=128)
        images.append(img)
    return images


def test_charuco_rendered_with_a_known_camera_is_recovered(tmp_path):
    import cv2

    truth = Camera(800.0, 800.0, 330.0, 245.0, 0.0, (), 640, 480)
    paths = []
    for i, img in enumerate(_render_charuco(truth, 6)):
        paths.append(tmp_path / f"view{i}.png")
        cv2.imwrite(str(paths[-1]), img)
    result = calibrate_from_images(paths, BoardSpec("charuco", 7, 5, 0.04, 0.03, "DICT_4X4_50"))
    k = result.camera.matrix
    assert result.rms_px < 0.5 and all(v.used for v in result.views), [v.reason for v in result.views]
    assert k[0, 0] == pytest.approx(800, rel=0.01) and k[1, 1] == pytest.approx(800, rel=0.01)
    assert abs(k[0, 2] - 330) < 5 and abs(k[1, 2] - 245) < 5


def test_too_few_views_lists_every_reason(tmp_path):
    with pytest.raises(CalibrationFileError) as info:
        calibrate_from_images(IMAGES[:3], BOARD, max_error_px=0.17)
    message = str(info.value)
    assert "need at least 3" in message and "left02.jpg: reprojection error" in message


@pytest.mark.parametrize("args, key", [
    (("charuco", 7, 5, 0.04, None), "marker_m"),
    (("charuco", 7, 5, 0.04, 0.05), "marker_m"),
    (("chessboard", 1, 6, 0.025), "cols"),
    (("chessboard", 9, 6, -1.0), "square_m"),
    (("hexagon", 9, 6, 0.025), "board"),
    (("charuco", 7, 5, 0.04, 0.03, "DICT_9X9_1"), "dictionary"),
])
def test_bad_boards_name_the_field(args, key):
    with pytest.raises(InvalidInputError) as info:
        BoardSpec(*args)
    assert info.value.field == key


@pytest.mark.parametrize("extra, needle", [
    (["--square-m", "0"], "square_m"),
    (["--square-m", "0.025", "--max-error-px", "0"], "max_error_px"),
    (["--square-m", "0.025", "--board", "charuco"], "marker_m"),
    (["--square-m", "0.025", "--out", "/nonexistent/c.yaml"], "out: /nonexistent/c.yaml: no such folder"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, extra, needle):
    code, _, err = run_cli(["calibrate", IMAGES[0], "--cols", "9", "--rows", "6", "--out", tmp_path / "c.yaml", *extra],
                           capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_cli_unreadable_image_names_it(tmp_path, capsys):
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"not a jpeg")
    code, _, err = run_cli(["calibrate", bad, "--cols", "9", "--rows", "6", "--square-m", "0.025",
                            "--out", tmp_path / "c.yaml"], capsys)
    assert code == 2 and "broken.jpg" in err and len(err.strip().splitlines()) == 1
