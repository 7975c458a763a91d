"""``armpose calibrate``: intrinsics from chessboard or ChArUco images (docs/CALIBRATION.md),
with the reprojection error of every image and the reason each refused one was refused."""

from __future__ import annotations

import sys
from pathlib import Path

from armpose.calibration import BoardSpec, calibrate_from_images, save_calibration
from armpose.errors import InvalidInputError


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="calibrate a camera from chessboard or ChArUco images (OpenCV)")
    p.add_argument("images", nargs="+", help="images of the board in varied poses (files or folders)")
    p.add_argument("--board", choices=["chessboard", "charuco"], default="chessboard")
    p.add_argument("--cols", type=int, required=True,
                   help="chessboard: inner corners per row (e.g. 9); charuco: squares per row")
    p.add_argument("--rows", type=int, required=True,
                   help="chessboard: inner corners per column (e.g. 6); charuco: squares per column")
    p.add_argument("--square-m", type=float, required=True, help="side of one square [m]")
    p.add_argument("--marker-m", type=float, help="ChArUco marker side [m]")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="ChArUco ArUco dictionary (default DICT_4X4_50)")
    p.add_argument("--max-error-px", type=float, default=1.0,
                   help="refuse a view whose RMS reprojection error exceeds this [px] (default 1)")
    p.add_argument("--out", required=True, help="calibration to write (OpenCV FileStorage YAML)")
    p.set_defaults(run=run)


def run(args) -> int:
    if not Path(args.out).parent.is_dir():  # before the work, not after
        raise InvalidInputError("out", f"{args.out}: no such folder")
    images: list[Path] = []
    for name in args.images:
        path = Path(name)
        if path.is_dir():
            images += sorted(q for q in path.iterdir() if q.suffix.lower() in (".jpg", ".jpeg", ".png", ".bmp", ".tif"))
        elif path.is_file():
            images.append(path)
        else:
            raise InvalidInputError("images", f"{name}: no such file or folder")
    board = BoardSpec(args.board, args.cols, args.rows, args.square_m, args.marker_m, args.dictionary)
    result = calibrate_from_images(images, board, args.max_error_px)
    for view in result.views:
        name = Path(view.path).name
        if view.used:
            print(f"{name}: {view.error_px:.3f} px")
        else:
            print(f"{name}: refused: {view.reason}")
    used = sum(v.used for v in result.views)
    save_calibration(args.out, result.camera, {"avg_reprojection_error": result.rms_px, "views_used": used})
    k = result.camera.matrix
    print(f"calibrated from {used} of {len(result.views)} image(s): RMS {result.rms_px:.3f} px; "
          f"fx {k[0, 0]:.1f} fy {k[1, 1]:.1f} cx {k[0, 2]:.1f} cy {k[1, 2]:.1f} px; wrote {args.out}")
    sys.stdout.flush()
    return 0
