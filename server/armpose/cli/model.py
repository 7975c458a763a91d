"""``armpose model``: print the model (DH table, limits) or its URDF."""

from __future__ import annotations

import json
import math
import sys

from armpose.cli._input import check_number, json_model
from armpose.model.spec import load_model
from armpose.model.urdf import generate_urdf


def register(sub) -> None:
    p = sub.add_parser("model", help="print the arm model or its URDF")
    p.add_argument("what", choices=["show", "urdf", "json"], help="show: human-readable table; urdf; json")
    p.add_argument("--model", help="model file (default: embedded models/human_arm.toml)")
    p.add_argument("--upper-arm-m", type=float, help="override the upper-arm length [m]")
    p.add_argument("--forearm-m", type=float, help="override the forearm length [m]")
    p.add_argument("--side", choices=["right", "left"], default="right")
    p.set_defaults(run=run)


def model_description(spec) -> dict:
    """The model as a JSON-ready dict (degrees where keys say so)."""
    return {
        "name": spec.name,
        "source": spec.source,
        "upper_arm_m": spec.upper_arm_m,
        "forearm_m": spec.forearm_m,
        "R_torso_base": spec.R_torso_base.tolist(),
        "comfort_q_rad": spec.comfort_q_rad.tolist(),
        "dh": [
            {"name": r.name, "alpha_rad": r.alpha_rad, "a_m": r.a_m, "r": r.r_segment,
             "theta_offset_rad": r.theta_offset_rad,
             **({"lower_rad": r.lower_rad, "upper_rad": r.upper_rad,
                 "velocity_limit_rad_s": r.velocity_limit_rad_s,
                 "acceleration_limit_rad_s2": r.acceleration_limit_rad_s2} if i < 4 else {})}
            for i, r in enumerate(spec.rows)
        ],
    }


def run(args) -> int:
    check_number(args.upper_arm_m, "--upper-arm-m", 0, 10, low_open=True)
    check_number(args.forearm_m, "--forearm-m", 0, 10, low_open=True)
    json_model(args.model)
    spec = load_model(args.model)
    if args.what == "urdf":
        sys.stdout.write(generate_urdf(spec, args.upper_arm_m, args.forearm_m, args.side))
        return 0
    if args.what == "json":
        print(json.dumps(model_description(spec), indent=2))
        return 0
    print(f"model {spec.name} ({spec.source})")
    print(f"segments: upper arm {spec.upper_arm_m} m, forearm {spec.forearm_m} m")
    print("modified DH: T_i = Rx(alpha) Tx(a) Rz(q + offset) Tz(r)")
    print(f"{'i':>2} {'joint':<18} {'alpha°':>7} {'a m':>5} {'r':>10} {'offset°':>8} {'limits°':>15} {'v rad/s':>8} {'a rad/s²':>9}")
    for i, r in enumerate(spec.rows, start=1):
        limits = f"[{math.degrees(r.lower_rad):.0f}, {math.degrees(r.upper_rad):.0f}]" if i <= 4 else "fixed"
        vel = f"{r.velocity_limit_rad_s:g}" if i <= 4 else "-"
        acc = f"{r.acceleration_limit_rad_s2:g}" if i <= 4 else "-"
        print(f"{i:>2} {r.name:<18} {math.degrees(r.alpha_rad):>7.1f} {r.a_m:>5.2f} {r.r_segment:>10} "
              f"{math.degrees(r.theta_offset_rad):>8.1f} {limits:>15} {vel:>8} {acc:>9}")
    print("comfort q° =", [round(math.degrees(v), 1) for v in spec.comfort_q_rad])
    return 0
