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
from pathlib import Path

import numpy as np

from armpose.cli._input import check_output_path, json_array, json_model, json_number, read_json, require_object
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
    if not 0 <= args.indent <= 16:
        raise InvalidInputError("--indent", f"must be in 0..16, got {args.indent}")
    check_output_path(args.plot, "--plot")  # before the work, not after it
    if args.plot:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        if Path(args.plot).suffix.lower().lstrip(".") not in kinds:
            raise InvalidInputError("--plot", f"{args.plot}: the name must end in one of "
                                              f"{', '.join('.' + k for k in sorted(kinds))}")
    json_model(args.model)
    doc = require_object(read_json(args.input))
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

        try:
            plot_motion(load_model(args.model), doc["timestamps_s"], report, args.plot)
        except OSError as exc:
            raise InvalidInputError("--plot", f"cannot write {args.plot}: {exc.strerror or exc}") from None
    json.dump(report.to_dict(), sys.stdout, indent=args.indent or None)
    sys.stdout.write("\n")
    return 1 if (args.fail_on_violation and report.violations) else 0


# Physical ranges of the inputs (beyond them differences overflow into inf/NaN answers).
RANGES = {"timestamps_s": 1e9, "q_rad": 1e3, "elbow_in_torso_m": 1e3, "wrist_in_torso_m": 1e3,
          "singular_threshold": 1e3, "upper_arm_m": 1e3, "forearm_m": 1e3}


def _in_range(key: str, value):
    bad = np.flatnonzero(np.abs(np.atleast_1d(value)).reshape(-1) > RANGES[key])
    if bad.size:
        raise InvalidInputError(key, f"values must be within ±{RANGES[key]:g} (element {int(bad[0])})")
    return value


def _check(args, doc):
    arrays = {key: _in_range(key, json_array(doc[key], key)) for key in KEYS[:4] if doc.get(key) is not None}
    numbers = {key: _in_range(key, json_number(doc[key], key)) for key in KEYS[5:] if doc.get(key) is not None}
    window = doc.get("smoothing_window", 0)
    if isinstance(window, bool) or not isinstance(window, int) or not 0 <= window < 2**31:
        raise InvalidInputError("smoothing_window", f"must be an integer in 0..2^31-1, got {json.dumps(window)[:40]}")
    return check_motion(
        load_model(args.model), arrays["timestamps_s"], q=arrays.get("q_rad"),
        elbow_in_torso_m=arrays.get("elbow_in_torso_m"), wrist_in_torso_m=arrays.get("wrist_in_torso_m"),
        smoothing_window=window, singular_threshold=numbers.get("singular_threshold", 1e-3),
        upper_arm_m=numbers.get("upper_arm_m"), forearm_m=numbers.get("forearm_m"))
