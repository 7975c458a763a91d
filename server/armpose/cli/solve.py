"""``armpose solve``: JSON request in (file or stdin), JSON candidates out, best first."""

from __future__ import annotations

import json
import sys

from armpose.api import ArmPose
from armpose.errors import InvalidInputError
from armpose.cli._input import json_model, read_json
from armpose.io_json import frame_to_dict, parse_request


def register(sub) -> None:
    p = sub.add_parser("solve", help="solve frames given as JSON (schema: docs/JSON.md)")
    p.add_argument("input", nargs="?", default="-", help="JSON file, or - for stdin (default)")
    p.add_argument("--model", help="model file (default: embedded human-arm model)")
    p.add_argument("--best", action="store_true", help="print only the best candidate of each frame")
    p.add_argument("--strict", action="store_true", help="fail (exit 2) on the first bad frame instead of reporting it")
    p.add_argument("--indent", type=int, default=2, help="JSON indentation (0: one line)")
    p.set_defaults(run=run)


def run(args) -> int:
    if not 0 <= args.indent <= 16:
        raise InvalidInputError("--indent", f"must be in 0..16, got {args.indent}")
    json_model(args.model)
    request = parse_request(read_json(args.input))
    solver = ArmPose(args.model)
    frames = solver.solve_strict(request) if args.strict else solver.solve(request)
    out = []
    for f in frames:
        d = frame_to_dict(f)
        if args.best:
            d["candidates"] = d["candidates"][:1]
        out.append(d)
    json.dump({"frames": out}, sys.stdout, indent=args.indent or None)
    sys.stdout.write("\n")
    bad = sum(1 for f in frames if f.error is not None)
    if bad:
        print(f"armpose: {bad} frame(s) had invalid input; see their 'error'", file=sys.stderr)
    return 1 if bad else 0
