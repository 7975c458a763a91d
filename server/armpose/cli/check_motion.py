"""``armpose check-motion``: joint velocities, accelerations and limit violations of a
trajectory given as JSON (SPEC §9).

Input (file or ``-`` for stdin)::

    {"timestamps_s": [0.0, 0.033, ...],                     # (T,) strictly increasing [s]
     "q_rad": [[q1, q2, q3, q4], ...]}                      # (T, 4) joint angles [rad]
    # or, instead of q_rad, 3D points in the arm's torso frame (origin at the shoulder):
     "elbow_in_torso_m": [[x, y, z], ...], "wrist_in_torso_m": [[x, y, z], ...]
    # optional: "smoothing_window" (frames), "singular_threshold" [m/rad],
    #           "upper_arm_m", "forearm_m" [m]

Output: JSON with per-frame ``velocity_rad_s``, ``acceleration_rad_s2``, violation flags,
``singular`` and ``min_singular_value``, and the list of ``violations``. Exit 0 (also when
there are violations; ``--fail-on-violation`` makes that exit 1), 2 on bad input.
"""

from __future__ import annotations

import json
import sys

from armpose.errors import InvalidInputError
from armpose.model.spec import load_model
from armpose.motion import check_motion

KEYS = ("timestamps_s", "q_rad", "elbow_in_torso_m", "wrist_in_torso_m", "smoothing_window",
        "singular_threshold", "upper_arm_m", "forearm_m")


def register(sub) -> None:
    p = sub.add_parser("check-motion", help="joint velocities/accelerations of a trajectory vs the model's limits")
    p.add_argument("input", nargs="?", default="-", help="JSON file, or - for stdin (default)")
    p.add_argument("--model", help="model file (default: embedded human-arm model)")
    p.add_argument("--indent", type=int, default=2, help="JSON indentation (0: one line)")
    p.add_argument("--fail-on-violation", action="store_true", help="exit 1 when a limit is exceeded")
    p.add_argument("--plot", metavar="PNG", help="also draw velocities and accelerations against the limits")
    p.set_defaults(run=run)


def run(args) -> int:
    try:
        text = sys.stdin.read() if args.input == "-" else open(args.input, encoding="utf-8").read()
    except OSError as exc:
        raise InvalidInputError("input", f"cannot read {args.input}: {exc.strerror}") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidInputError("input", f"not valid JSON: {exc}") from exc
    if not isinstance(doc, dict):
        raise InvalidInputError("input", "must be a JSON object")
    unknown = sorted(set(doc) - set(KEYS))
    if unknown:
        raise InvalidInputError(unknown[0], f"unknown field (expected one of {', '.join(KEYS)})")
    if "timestamps_s" not in doc:
        raise InvalidInputError("timestamps_s", "missing")
    try:
        report = _check(args, doc)
    except InvalidInputError as exc:
        if exc.field == "q":  # the JSON calls it q_rad
            raise InvalidInputError("q_rad", exc.reason, exc.frame) from exc
        raise
    if args.plot:
        from armpose.motion_plot import plot_motion

        plot_motion(load_model(args.model), doc["timestamps_s"], report, args.plot)
    json.dump(report.to_dict(), sys.stdout, indent=args.indent or None)
    sys.stdout.write("\n")
    return 1 if (args.fail_on_violation and report.violations) else 0


def _check(args, doc):
    return check_motion(
        load_model(args.model), doc["timestamps_s"], q=doc.get("q_rad"),
        elbow_in_torso_m=doc.get("elbow_in_torso_m"), wrist_in_torso_m=doc.get("wrist_in_torso_m"),
        smoothing_window=doc.get("smoothing_window", 0), singular_threshold=doc.get("singular_threshold", 1e-3),
        upper_arm_m=doc.get("upper_arm_m"), forearm_m=doc.get("forearm_m"))
