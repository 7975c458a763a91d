"""``armpose track``: keypoint files → scene estimation → solve → Viterbi → CSV / Parquet,
JSON, OpenSim TRC, pictures and a 3D plot (docs/TRACK.md)."""

from __future__ import annotations

import sys
from pathlib import Path

from armpose.errors import InvalidInputError
from armpose.prior.rankings import RANKINGS
from armpose.scene import SceneHints
from armpose.scene.types import SIDES
from armpose.sequence import METHODS


def register(sub) -> None:
    p = sub.add_parser("track", help="whole-body keypoint files to arm postures over the sequence (docs/TRACK.md)")
    p.add_argument("inputs", nargs="+", help="keypoint JSON files or folders (OpenPose, MMPose, MediaPipe)")
    p.add_argument("--camera-file", required=True, help="calibration (OpenCV, Pose2Sim Calib.toml, ROS, Kalibr)")
    p.add_argument("--camera-name", help="camera name or index in a multi-camera calibration file")
    p.add_argument("--skeleton", help="keypoint layout (armpose.keypoints.SKELETONS); default from the file")
    p.add_argument("--person", type=int, help="person id to track (needed when the files hold several)")
    p.add_argument("--image-size", nargs=2, type=int, metavar=("W", "H"), help="image size [px] (MediaPipe)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate when the files have no times [1/s]")
    scale = p.add_mutually_exclusive_group()
    scale.add_argument("--height-m", type=float, help="the person's height [m]")
    scale.add_argument("--shoulder-width-m", type=float, help="distance between the shoulder joint centres [m]")
    scale.add_argument("--depth-m", type=float, help="shoulder depth at the reference frame [m] (1 = scale-free)")
    p.add_argument("--reference-frame", type=int, help="frame (index from 0) of --depth-m (default median size)")
    p.add_argument("--on-floor", action="store_true", help="with --height-m and extrinsics: the person stands on the floor")
    p.add_argument("--profile", help="subject profile (TOML/JSON) to reuse: lengths and widths")
    p.add_argument("--save-profile", help="write the estimated subject profile here (TOML or JSON)")
    p.add_argument("--sides", default="right,left", help="arms to solve (default right,left)")
    p.add_argument("--method", choices=METHODS, default="viterbi", help="sequence decoder (default viterbi)")
    p.add_argument("--ranking", choices=RANKINGS, default="adapted",
                   help="candidate ranking: the shipped posture prior adapted to the clip (default), "
                        "the prior alone, or the paper's comfort posture (docs/REAL_MOTION.md)")
    p.add_argument("--sigma-px", type=float, help="keypoint noise for the solver [px] (default: estimated)")
    frames = p.add_mutually_exclusive_group()
    frames.add_argument("--images", help="folder of the frames' images to draw on (sorted by name)")
    frames.add_argument("--video", help="the video the keypoints come from, to draw on")
    p.add_argument("--mp4", action="store_true", help="one overlay.mp4 instead of a PNG per frame")
    p.add_argument("--every", type=int, default=1, help="draw every N-th frame (default 1)")
    p.add_argument("--no-pictures", action="store_true", help="write the tables only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.set_defaults(run=run)


def _hints(args) -> SceneHints:
    return SceneHints(height_m=args.height_m, shoulder_width_m=args.shoulder_width_m, depth_m=args.depth_m,
                      reference_frame=args.reference_frame, on_floor=args.on_floor, profile=args.profile,
                      fps=args.fps)


def _sides(text: str) -> tuple[str, ...]:
    sides = tuple(s.strip() for s in text.split(",") if s.strip())
    if not sides or any(s not in SIDES for s in sides):
        raise InvalidInputError("--sides", f"must be right, left or right,left; got {text!r}")
    return sides


def run(args) -> int:
    from armpose.calibration import load_calibration
    from armpose.keypoints import read_body_tracks
    from armpose.track import TrackOptions, run_track
    from armpose.track import drawing, outputs

    if args.every < 1:
        raise InvalidInputError("--every", f"must be >= 1, got {args.every}")
    if args.fps is not None and not args.fps > 0:
        raise InvalidInputError("--fps", f"must be > 0, got {args.fps}")
    if args.on_floor and args.height_m is None:
        raise InvalidInputError("--on-floor", "needs --height-m")
    camera_name = args.camera_name
    if camera_name is not None and camera_name.isdigit():
        camera_name = int(camera_name)
    calibration = load_calibration(args.camera_file, camera_name)
    tracks = read_body_tracks(args.inputs, skeleton=args.skeleton, person=args.person,
                              image_size_px=tuple(args.image_size) if args.image_size else None, fps=args.fps)
    if not tracks:
        raise InvalidInputError("inputs", "no person found" + (f" with id {args.person}" if args.person is not None else ""))
    if len(tracks) > 1:
        ids = [t.person_id for t in tracks]
        raise InvalidInputError("--person", f"the files hold {len(tracks)} people (ids {ids}): choose one")
    track = tracks[0]
    options = TrackOptions(hints=_hints(args), sides=_sides(args.sides), method=args.method, ranking=args.ranking,
                           pixel_sigma_px=args.sigma_px, progress=not args.quiet)
    images = None
    if args.images:
        folder = Path(args.images)
        if not folder.is_dir():
            raise InvalidInputError("--images", f"{folder}: no such folder")
        images = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp"))
        if len(images) < track.n:
            raise InvalidInputError("--images", f"{folder}: {len(images)} image(s) for {track.n} frames")
    if args.video and not Path(args.video).is_file():
        raise InvalidInputError("--video", f"{args.video}: no such file")
    result = run_track(track, calibration, options)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cols = outputs.table(result)
    written = [out / "track.csv", out / "track.json", out / "track.trc"]
    outputs.write_csv(written[0], cols)
    outputs.write_json(written[1], result)
    outputs.write_trc(written[2], result)
    if outputs.write_parquet(out / "track.parquet", cols):
        written.append(out / "track.parquet")
    if args.save_profile:
        result.scene.profile.save(args.save_profile)
        written.append(Path(args.save_profile))
    if not args.no_pictures:
        bar = None
        if not args.quiet:
            from tqdm import tqdm

            bar = tqdm(total=track.n, desc="drawing", unit="frame")
        written += drawing.write_pictures(result, out / "frames", images, Path(args.video) if args.video else None,
                                          args.every, args.mp4, bar)
        if bar is not None:
            bar.close()
        drawing.plot_trajectory(result, out / "trajectory.png")
        written.append(out / "trajectory.png")
    _report(result, written)
    return 0


def _report(result, written: list[Path]) -> None:
    """Summary on stdout; frames without a posture, with their reasons, on stderr."""
    scene = result.scene
    for side, lengths in scene.lengths.items():
        if side in result.arms:
            print(f"{side} arm: upper arm {lengths.upper_arm_m:.3f} ± {lengths.upper_arm_std_m:.3f} m, forearm "
                  f"{lengths.forearm_m:.3f} ± {lengths.forearm_std_m:.3f} m ({lengths.method})")
    print(f"depth: {scene.used['depth']}; torso ± {float(sorted(scene.R_std_deg)[len(scene.R_std_deg) // 2]):.1f}° "
          f"(median); {scene.used['swaps']}")
    missing = 0
    for side, arm in result.arms.items():
        for i, reason in enumerate(arm.reasons):
            if reason:
                missing += 1
                if missing <= 20:
                    print(f"armpose track: frame {int(result.frame_index[i])} {side}: {reason}", file=sys.stderr)
    if missing > 20:
        print(f"armpose track: … {missing - 20} more frame(s) without a posture (column 'reason' of track.csv)",
              file=sys.stderr)
    print("wrote " + ", ".join(str(p) for p in written[:6]) + (f" and {len(written) - 6} more" if len(written) > 6 else ""))
