"""``armpose keypoints``: turn OpenPose / COCO-17 (MMPose, RTMPose) / MediaPipe output into
an ``armpose solve`` request (docs/JSON.md), one frame per file."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from armpose.camera import Camera
from armpose.cli._input import check_number, check_path, read_json, read_text
from armpose.errors import InvalidInputError
from armpose.keypoints import FORMATS, frames_from_files


def register(sub) -> None:
    p = sub.add_parser("keypoints", help="convert pose-estimator JSON (OpenPose, COCO-17, MediaPipe) to a solve request")
    p.add_argument("format", choices=FORMATS)
    p.add_argument("inputs", nargs="+", help="JSON files, one per image, or folders of them (sorted by name)")
    cam = p.add_mutually_exclusive_group(required=True)
    cam.add_argument("--camera-file", help="OpenCV FileStorage calibration (README: Calibration files)")
    cam.add_argument("--camera", nargs=4, type=float, metavar=("FX", "FY", "CX", "CY"), help="pinhole intrinsics [px]")
    depth = p.add_mutually_exclusive_group(required=True)
    depth.add_argument("--shoulder-depth-m", type=float, help="the shoulder's distance along the optical axis [m]")
    depth.add_argument("--scale-free", action="store_true", help="depth 1; give lengths in the same unit")
    p.add_argument("--side", choices=["right", "left"], default="right", help="the person's arm (default right)")
    p.add_argument("--person", type=int, default=0, help="which detected person (default 0)")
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
    paths: list[Path] = []
    for name in args.inputs:
        check_path(name, "inputs")
        path = Path(name)
        if path.is_dir():
            paths += sorted(path.glob("*.json"))
        elif path.is_file():
            paths.append(path)
        else:
            raise InvalidInputError("inputs", f"{name}: no such file or folder")
    if not paths:
        raise InvalidInputError("inputs", "no JSON file found")
    for path in paths:  # refuse what the readers cannot name (non-UTF-8, deep, huge numbers) up front
        read_json(str(path), field=str(path))
    frames, missing = frames_from_files(paths, args.format, args.side, args.person, args.fps,
                                        tuple(args.image_size) if args.image_size else None)
    if not frames:
        raise InvalidInputError("inputs", f"person {args.person} is in none of the {len(paths)} file(s)")
    for frame in frames:
        if args.scale_free:
            frame["shoulder"]["scale_free"] = True
        else:
            if not args.shoulder_depth_m > 0:
                raise InvalidInputError("shoulder_depth_m", f"must be > 0, got {args.shoulder_depth_m!r}")
            frame["shoulder"]["depth_m"] = args.shoulder_depth_m
    request = {"side": args.side, "frames": frames}
    if args.camera_file:
        read_text(args.camera_file, "--camera-file")  # a missing, empty or non-text file, named
        request["camera_file"] = str(Path(args.camera_file).resolve())
        Camera.load(args.camera_file)  # fail now, naming the file, rather than at solve time
    else:
        fx, fy, cx, cy = args.camera
        request["camera"] = {"fx": fx, "fy": fy, "cx": cx, "cy": cy}
    for key in ("upper_arm_m", "forearm_m"):
        if getattr(args, key) is not None:
            request[key] = getattr(args, key)
    if args.sigma_px is not None:
        request["options"] = {"pixel_sigma_px": args.sigma_px}
    json.dump(request, sys.stdout)
    sys.stdout.write("\n")
    if missing:
        print(f"armpose keypoints: person {args.person} absent from {len(missing)} file(s) (skipped)", file=sys.stderr)
    return 0
