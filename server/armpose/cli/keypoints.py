"""``armpose keypoints``: turn OpenPose / MMPose (RTMPose, YOLO-pose) / MediaPipe output into
an ``armpose solve`` request (docs/JSON.md) for one arm of one person (docs/KEYPOINTS.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from armpose.calibration import load_calibration
from armpose.cli._input import check_number, check_path, read_json, read_text
from armpose.errors import InvalidInputError
from armpose.keypoints import FORMATS, SKELETONS, expand_paths, frames_from_files


MAX_REASONS = 10  # refused frames named one per line on stderr; the rest counted


def register(sub) -> None:
    p = sub.add_parser("keypoints", help="convert pose-estimator JSON (OpenPose, MMPose, MediaPipe) to a solve request")
    p.add_argument("format", choices=FORMATS, help="file format (coco17 = MMPose files in COCO-17; auto = recognise)")
    p.add_argument("inputs", nargs="+", help="JSON files (per image or per video), or folders of them "
                                            "(numeric frame order: frame_2 before frame_10)")
    p.add_argument("--skeleton", help=f"keypoint layout: {', '.join(SKELETONS)} (needed when the point count "
                                      "is ambiguous: 25 = body25 or body25b, 17 = coco17 or h36m17)")
    p.add_argument("--min-confidence", type=float, default=0.0,
                   help="a keypoint scored at or below this is absent (default 0)")
    cam = p.add_mutually_exclusive_group(required=True)
    cam.add_argument("--camera-file", help="calibration file: OpenCV FileStorage, Pose2Sim Calib.toml, ROS "
                                           "camera_info, Kalibr camchain (docs/CALIBRATION.md)")
    cam.add_argument("--camera", nargs=4, type=float, metavar=("FX", "FY", "CX", "CY"), help="pinhole intrinsics [px]")
    depth = p.add_mutually_exclusive_group(required=True)
    depth.add_argument("--shoulder-depth-m", type=float, help="the shoulder's distance along the optical axis [m]")
    depth.add_argument("--scale-free", action="store_true", help="depth 1; give lengths in the same unit")
    p.add_argument("--camera-name", help="camera name or index in a multi-camera --camera-file (Pose2Sim, Kalibr)")
    p.add_argument("--side", choices=["right", "left"], default="right", help="the person's arm (default right)")
    p.add_argument("--person", type=int, default=0,
                   help="person id: the file's person_id / track_id, else the tracker's by first appearance (default 0)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate for the timestamps [1/s]")
    p.add_argument("--image-size", nargs=2, type=int, metavar=("W", "H"), help="image size [px] (MediaPipe)")
    p.add_argument("--upper-arm-m", type=float)
    p.add_argument("--forearm-m", type=float)
    p.add_argument("--sigma-px", type=float, help="keypoint noise for the solver (options.pixel_sigma_px)")
    p.set_defaults(run=run)


def _check_flags(args) -> None:
    """Refuse impossible numbers before reading anything."""
    if args.person < 0:
        raise InvalidInputError("--person", f"must be >= 0 (people are counted from 0), got {args.person}")
    if args.camera:
        for name, value in zip(("FX", "FY", "CX", "CY"), args.camera):
            check_number(value, f"--camera {name}", 0 if name in ("FX", "FY") else None, 1e7,
                         low_open=name in ("FX", "FY"))
    check_number(args.shoulder_depth_m, "--shoulder-depth-m", 0, 1e4, low_open=True)
    check_number(args.fps, "--fps", 0, 1e6, low_open=True)
    check_number(args.upper_arm_m, "--upper-arm-m", 0, 1e3, low_open=True)
    check_number(args.forearm_m, "--forearm-m", 0, 1e3, low_open=True)
    check_number(args.sigma_px, "--sigma-px", 0, 1e4)
    if args.image_size and not all(0 < v <= 1_000_000 for v in args.image_size):
        raise InvalidInputError("--image-size", f"W and H must be in 1..1000000 px, got {args.image_size}")


def run(args) -> int:
    _check_flags(args)
    for name in args.inputs:
        check_path(name, "inputs")
    for path in expand_paths(args.inputs):  # what the readers cannot name (non-UTF-8, deep, 1e400), named here
        read_json(str(path), field=str(path))
    calibrated = None
    if args.camera_file:  # fail first, naming the file and key, before reading any keypoint
        read_text(args.camera_file, "--camera-file")  # missing, a folder, empty or not text: one line
        calibrated = load_calibration(args.camera_file, args.camera_name)
    elif args.camera_name is not None:
        raise InvalidInputError("camera_name", "needs --camera-file")
    frames, refused = frames_from_files(args.inputs, args.format, args.side, args.person, args.fps,
                                        tuple(args.image_size) if args.image_size else None,
                                        skeleton=args.skeleton, min_confidence=args.min_confidence)
    if not frames:
        first = refused[0] if refused else "no frame"
        raise InvalidInputError("inputs", f"no frame has the whole {args.side} arm of person {args.person} "
                                          f"({len(refused)} refused; {first})")
    for frame in frames:
        if args.scale_free:
            frame["shoulder"]["scale_free"] = True
        else:
            if not args.shoulder_depth_m > 0:
                raise InvalidInputError("shoulder_depth_m", f"must be > 0, got {args.shoulder_depth_m!r}")
            frame["shoulder"]["depth_m"] = args.shoulder_depth_m
    request = {"side": args.side, "frames": frames}
    if calibrated is not None and args.camera_name is None:
        request["camera_file"] = str(Path(args.camera_file).resolve())
    elif calibrated is not None:  # one camera of several: its intrinsics inline
        c = calibrated.camera
        request["camera"] = {"fx_px": c.fx_px, "fy_px": c.fy_px, "cx_px": c.cx_px, "cy_px": c.cy_px,
                             "skew_px": c.skew_px, "distortion": list(c.distortion), "width_px": c.width_px,
                             "height_px": c.height_px}
    else:
        fx, fy, cx, cy = args.camera
        request["camera"] = {"fx_px": fx, "fy_px": fy, "cx_px": cx, "cy_px": cy}
    for key in ("upper_arm_m", "forearm_m"):
        if getattr(args, key) is not None:
            request[key] = getattr(args, key)
    if args.sigma_px is not None:
        request["options"] = {"pixel_sigma_px": args.sigma_px}
    json.dump(request, sys.stdout)
    sys.stdout.write("\n")
    for reason in refused[:MAX_REASONS]:
        print(f"armpose keypoints: refused {reason}", file=sys.stderr)
    if len(refused) > MAX_REASONS:
        print(f"armpose keypoints: refused {len(refused) - MAX_REASONS} more frame(s) (shoulder, elbow or wrist absent)",
              file=sys.stderr)
    return 0
