"""``armpose eval``: the robustness study, the comparison with iterative fitting, or both
with the results page (``armpose eval all`` writes docs/RESULTS.md)."""

from __future__ import annotations

import shlex
from pathlib import Path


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


def run(args) -> int:
    from armpose.evaluation import compare, report, robustness
    from armpose.model.spec import load_model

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
        sigmas = tuple(float(s) for s in args.sigmas.split(","))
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
