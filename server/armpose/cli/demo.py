"""``armpose demo``: the main job (server + client end to end on a synthetic sequence)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("demo", help="start the server, send a synthetic gesture sequence through the client, summarise")
    p.add_argument("--frames", type=int, default=600, help="frames in the sequence (default %(default)s)")
    p.add_argument("--sigma-px", type=float, default=2.0, help="Gaussian keypoint noise [px] (default %(default)s)")
    p.add_argument("--seed", type=int, default=7, help="random seed (default %(default)s)")
    p.add_argument("--single-frames", type=int, default=200,
                   help="how many of the frames also go one by one through SolveFrame (default %(default)s)")
    p.add_argument("--chunk", type=int, default=30, help="frames per TrackSequence message (default %(default)s)")
    p.set_defaults(run=run)


def run(args) -> int:
    from armpose.cli._input import check_number
    from armpose.demo import run_demo
    from armpose.errors import InvalidInputError

    for flag, value, low in (("--frames", args.frames, 1), ("--single-frames", args.single_frames, 0),
                             ("--chunk", args.chunk, 1), ("--seed", args.seed, 0)):
        if not low <= value <= 10_000_000:
            raise InvalidInputError(flag, f"must be in {low}..10000000, got {value}")
    check_number(args.sigma_px, "--sigma-px", 0, 1e4)

    run_demo(frames=args.frames, sigma_px=args.sigma_px, seed=args.seed, single_frames=args.single_frames,
             chunk=args.chunk)
    return 0
