"""``armpose corpus``: solve and decode many sequences on Dask into a Parquet dataset."""

from __future__ import annotations

import sys

from armpose.errors import InvalidInputError


def register(sub) -> None:
    p = sub.add_parser("corpus", help="solve + decode many sequences (Dask) into Parquet (docs/CORPUS.md)")
    p.add_argument("sources", nargs="+", help="JSON solve requests (one sequence each) or directories of them")
    p.add_argument("--out", required=True,
                   help="output Parquet dataset: a directory, one file per sequence (existing ones are skipped)")
    p.add_argument("--scheduler", help="tcp://host:port of a Dask scheduler (default: an embedded LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: CPU count)")
    p.add_argument("--sequences-per-task", type=int,
                   help="whole sequences per Dask task (default: ~8 tasks per worker, <= 32 each)")
    p.add_argument("--method", default="viterbi", choices=["viterbi", "greedy", "single"], help="decoder")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate of sources without timestamp_s")
    p.add_argument("--model", help="model file (default: embedded human-arm model)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    from armpose.corpus import run_corpus  # dask is imported only by this command

    if args.workers is not None and args.workers < 1:
        raise InvalidInputError("--workers", f"must be >= 1, got {args.workers}")
    try:
        report = run_corpus(args.sources, args.out, scheduler=args.scheduler, workers=args.workers, model=args.model,
                            method=args.method, fps=args.fps, sequences_per_task=args.sequences_per_task,
                            progress=not args.no_progress)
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
