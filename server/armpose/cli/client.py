"""``armpose client``: talk to a running server (model, solve, batch, check-motion, health).

Inputs are JSON; arrays are nested lists. Output is JSON on stdout.
"""

from __future__ import annotations

import enum
import json
import os
import sys

import numpy as np

from armpose.errors import InvalidInputError


def register(sub) -> None:
    p = sub.add_parser("client", help="call a running ArmPose server")
    p.add_argument("--target", default="127.0.0.1:50051", help="server host:port (default %(default)s)")
    p.add_argument("--timeout-s", type=float, default=30.0, help="deadline per call [s]")
    p.add_argument("--tls", action="store_true", help="TLS with the system's CA roots (implied by --tls-ca)")
    p.add_argument("--tls-ca", metavar="PEM", help="CA that the server's certificate must chain to (TLS)")
    p.add_argument("--tls-cert", metavar="PEM", help="client certificate, for servers requiring mutual TLS")
    p.add_argument("--tls-key", metavar="PEM", help="private key of --tls-cert")
    p.add_argument("--token-file", metavar="FILE", help="file whose first line is the bearer token")
    what = p.add_subparsers(dest="call", required=True, metavar="CALL")
    what.add_parser("health", help="print the server's health status")
    what.add_parser("model", help="print the server's arm model")
    s = what.add_parser("solve", help="solve one frame: JSON {camera, elbow_px, wrist_px, shoulder_in_camera_m | "
                                      "shoulder_px [+ shoulder_depth_m], side?, best_only?}")
    s.add_argument("input", nargs="?", default="-", help="JSON file or - (stdin)")
    b = what.add_parser("batch", help="solve frames: JSON with the same keys holding arrays (N, ...)")
    b.add_argument("input", nargs="?", default="-")
    m = what.add_parser("check-motion",
                        help="JSON {timestamps_s, joint_angles_rad | elbow_in_torso_m + wrist_in_torso_m}")
    m.add_argument("input", nargs="?", default="-")
    p.set_defaults(run=run)


def _read(path: str) -> dict:
    text = sys.stdin.read() if path == "-" else open(path, encoding="utf-8").read()
    return json.loads(text)


def _jsonable(value):
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {k: _jsonable(getattr(value, k)) for k in value.__dataclass_fields__}
    return value


def _security(args):
    """(channel credentials or None, token or None) from the TLS/token flags."""
    from armpose_client.credentials import read_token, tls_credentials

    if bool(args.tls_cert) != bool(args.tls_key):
        raise InvalidInputError("--tls-key" if args.tls_cert else "--tls-cert", "a client certificate needs its key")
    for flag, path in (("--tls-ca", args.tls_ca), ("--tls-cert", args.tls_cert), ("--tls-key", args.tls_key),
                       ("--token-file", args.token_file)):
        if path is not None and not os.path.isfile(path):
            raise InvalidInputError(flag, f"{path}: no such file")
    try:
        tls = args.tls or args.tls_ca or args.tls_cert
        credentials = tls_credentials(args.tls_ca, args.tls_cert, args.tls_key) if tls else None
        token = read_token(args.token_file) if args.token_file else None
    except (OSError, ValueError) as exc:
        raise InvalidInputError("--token-file" if isinstance(exc, ValueError) else "--tls-ca", str(exc)) from None
    return credentials, token


def run(args) -> int:
    from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera

    credentials, token = _security(args)
    try:
        with ArmPoseClient(args.target, timeout_s=args.timeout_s, credentials=credentials, token=token) as client:
            if args.call == "health":
                out = {"status": client.health()}
            elif args.call == "model":
                out = _jsonable(client.get_model())
            elif args.call in ("solve", "batch"):
                doc = _read(args.input)
                camera = Camera(**doc.pop("camera"))
                fn = client.solve_frame if args.call == "solve" else client.solve_batch
                if args.call == "batch":
                    doc = {k: (np.asarray(v, float) if isinstance(v, list) else v) for k, v in doc.items()}
                out = _jsonable(fn(camera, **doc))
            else:
                doc = _read(args.input)
                out = _jsonable(client.check_motion(**{k: np.asarray(v, float) for k, v in doc.items()}))
    except ArmPoseRpcError as exc:
        fields = "".join(f"\n  field {f}: {d}" for f, d in exc.field_violations)
        print(f"armpose client: {exc}{fields}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0
