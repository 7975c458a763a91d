"""``armpose corpus``: solve and decode many sequences on Dask into a Parquet dataset."""

from __future__ import annotations

import sys

from armpose.errors import InvalidInputError


def register(sub) -> None:
    p = sub.add_parser("corpus", help="solve + decode many sequences (Dask) into Parquet (docs/CORPUS.md)")
    p.add_argument("sources", nargs="+", help="JSON solve requests (one sequence each) or directories of them; "
                                              "with --camera-file: keypoint files or folders, one sequence each")
    p.add_argument("--out", required=True,
                   help="output Parquet dataset: a directory, one file per sequence (existing ones are skipped)")
    p.add_argument("--scheduler", help="tcp://host:port of a Dask scheduler (default: an embedded LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: CPU count)")
    p.add_argument("--sequences-per-task", type=int,
                   help="whole sequences per Dask task (default: ~8 tasks per worker, <= 32 each)")
    p.add_argument("--method", default="viterbi", choices=["viterbi", "greedy", "single"], help="decoder")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate of sources without timestamp_s")
    p.add_argument("--model", help="model file (default: embedded human-arm model)")
    kp = p.add_argument_group("keypoint sources (as armpose track reads them; docs/TRACK.md)")
    kp.add_argument("--camera-file", help="calibration of every keypoint source: the sources are keypoint files")
    kp.add_argument("--camera-name", help="camera name or index in a multi-camera calibration file")
    kp.add_argument("--skeleton", help="keypoint layout (armpose.keypoints.SKELETONS); default from the files")
    kp.add_argument("--person", type=int, help="keep only this person id (default: every person, rows by person_id)")
    kp.add_argument("--image-size", nargs=2, type=int, metavar=("W", "H"), help="image size [px] (MediaPipe)")
    kp.add_argument("--sides", default="right,left", help="arms to solve (default right,left)")
    scale = kp.add_mutually_exclusive_group()
    scale.add_argument("--shoulder-width-m", type=float, help="distance between the shoulder joint centres [m]")
    scale.add_argument("--height-m", type=float, help="the people's height [m]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def _keypoint_options(args):
    """KeypointOptions from the flags, or None for solve-request sources."""
    from armpose.corpus.keypoints import KeypointOptions

    if args.camera_file is None:
        given = [flag for flag, value in (("--camera-name", args.camera_name), ("--skeleton", args.skeleton),
                                          ("--person", args.person), ("--image-size", args.image_size),
                                          ("--shoulder-width-m", args.shoulder_width_m),
                                          ("--height-m", args.height_m)) if value is not None]
        if given:
            raise InvalidInputError(given[0], "applies to keypoint sources only: give --camera-file")
        return None
    sides = tuple(s.strip() for s in args.sides.split(",") if s.strip())
    if not sides or any(s not in ("right", "left") for s in sides) or len(set(sides)) != len(sides):
        raise InvalidInputError("--sides", f"must be right, left or right,left; got {args.sides!r}")
    for flag, value in (("--shoulder-width-m", args.shoulder_width_m), ("--height-m", args.height_m)):
        if value is not None and not value > 0:
            raise InvalidInputError(flag, f"must be > 0, got {value}")
    name = int(args.camera_name) if args.camera_name is not None and args.camera_name.isdigit() else args.camera_name
    # the calibration is read here once, so a bad file is one error, not one per sequence
    from armpose.calibration import load_calibration

    load_calibration(args.camera_file, name)
    return KeypointOptions(camera_file=str(args.camera_file), camera_name=name, skeleton=args.skeleton,
                           person=args.person, image_size_px=tuple(args.image_size) if args.image_size else None,
                           sides=sides, shoulder_width_m=args.shoulder_width_m, height_m=args.height_m)


def run(args) -> int:
    from armpose.corpus import run_corpus  # dask is imported only by this command

    if args.workers is not None and args.workers < 1:
        raise InvalidInputError("--workers", f"must be >= 1, got {args.workers}")
    keypoints = _keypoint_options(args)
    try:
        report = run_corpus(args.sources, args.out, scheduler=args.scheduler, workers=args.workers, model=args.model,
                            method=args.method, fps=args.fps, sequences_per_task=args.sequences_per_task,
                            keypoints=keypoints, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"armpose corpus: interrupted; the sequences written so far stay in {args.out}, "
              "run the same command again to resume", file=sys.stderr)
        return 130
    except OSError as exc:  # e.g. a scheduler address that does not answer
        raise InvalidInputError("--scheduler" if args.scheduler else "--out", str(exc)) from exc
    print(f"armpose corpus: {len(report.solved)} solved ({report.frames} frames), {len(report.skipped)} skipped "
          f"(already in {args.out}), {len(report.failed)} failed", file=sys.stderr)
    for sequence_id, message in report.failed:
        print(f"armpose: error: {sequence_id}: {message}", file=sys.stderr)
    return 2 if report.failed else 0
