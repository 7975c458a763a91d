"""``armpose eval``: the robustness study, the comparison with iterative fitting, or both
with the results page (``armpose eval all`` writes docs/RESULTS.md)."""

from __future__ import annotations

import os
import shlex
from pathlib import Path

from armpose.cli._input import check_number, check_output_path, check_path, json_model
from armpose.errors import InvalidInputError


def register(sub) -> None:
    p = sub.add_parser("eval", help="reproduce the paper's robustness study and compare with iterative fitting")
    which = p.add_subparsers(dest="study", required=True, metavar="STUDY")
    for name, help_text in (("robustness", "paper §4.3 / fig. 7: error vs uniform noise 1…64 px"),
                            ("compare", "ArmPose vs the iterative LM baseline on seeded sequences"),
                            ("all", "both, and the results page")):
        q = which.add_parser(name, help=help_text)
        q.add_argument("--out", default="docs/results", help="output folder (default docs/results)")
        q.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        q.add_argument("--model", help="model file (default: embedded human-arm model)")
        q.add_argument("--no-progress", action="store_true", help="hide the progress bars")
        if name in ("robustness", "all"):
            q.add_argument("--postures", type=int, default=1000, help="postures (default 1000)")
            q.add_argument("--trials", type=int, default=50, help="noise draws per posture and amplitude (default 50)")
        if name in ("compare", "all"):
            q.add_argument("--sequences", type=int, default=10, help="sequences (default 10)")
            q.add_argument("--frames", type=int, default=150, help="frames per sequence (default 150)")
            q.add_argument("--sigmas", default="0,1,2,5,10", help="Gaussian σ list [px] (default 0,1,2,5,10)")
        if name == "all":
            q.add_argument("--page", default="docs/RESULTS.md", help="results page (default docs/RESULTS.md)")
        q.set_defaults(run=run)


def _sigmas(text: str) -> tuple[float, ...]:
    """``--sigmas``: comma-separated noise levels [px], each finite and >= 0."""
    try:
        sigmas = tuple(float(s) for s in text.split(","))
    except ValueError:
        raise InvalidInputError("--sigmas", f"must be comma-separated numbers, got {text!r}") from None
    for s in sigmas:
        check_number(s, "--sigmas", 0, 1e4)
    return sigmas


def _check(args) -> tuple[float, ...] | None:
    for flag in ("postures", "trials", "sequences", "frames"):
        value = getattr(args, flag, None)
        if value is not None and not 1 <= value <= 10_000_000:
            raise InvalidInputError(f"--{flag}", f"must be in 1..10000000, got {value}")
    if not 0 <= args.seed < 2**32:
        raise InvalidInputError("--seed", f"must be in 0..2^32-1, got {args.seed}")
    check_path(args.out, "--out")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InvalidInputError("--out", f"{args.out} is a file, not a folder")
    try:  # now, rather than after a study of minutes
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError("--out", f"cannot create {args.out}: {exc.strerror or exc}") from None
    if not os.access(out, os.W_OK):
        raise InvalidInputError("--out", f"{args.out} is not writable")
    if getattr(args, "page", None):
        check_output_path(args.page, "--page")
    return _sigmas(args.sigmas) if getattr(args, "sigmas", None) is not None else None


def run(args) -> int:
    from armpose.evaluation import compare, report, robustness
    from armpose.model.spec import load_model

    sigmas = _check(args)
    json_model(args.model)
    spec = load_model(args.model)
    out = Path(args.out)
    progress = not args.no_progress
    rob = cmp = None
    if args.study in ("robustness", "all"):
        rob = robustness.run_robustness(spec, args.postures, args.trials, seed=args.seed, progress=progress)
        for path in report.write_robustness(rob, out):
            print(f"wrote {path}")
        print(robustness.markdown(rob))
    if args.study in ("compare", "all"):
        cmp = compare.run_compare(spec, args.sequences, args.frames, sigmas, seed=args.seed, progress=progress)
        for path in report.write_compare(cmp, out):
            print(f"wrote {path}")
        print(compare.markdown(cmp))
        for note in cmp.notes:
            print(f"note: {note}")
    if args.study == "all":
        command = f"armpose eval all --out {shlex.quote(args.out)} --page {shlex.quote(args.page)}"
        if args.seed:
            command += f" --seed {args.seed}"
        print(f"wrote {report.write_page(Path(args.page), out, rob, cmp, command)}")
    return 0
