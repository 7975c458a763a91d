"""``armpose client``: talk to a running server (model, solve, batch, check-motion, health).

Inputs are JSON; arrays are nested lists. Output is JSON on stdout.
"""

from __future__ import annotations

import enum
import json
import os
import sys

import numpy as np

from armpose.cli._input import check_number, read_json, read_text, require_object
from armpose.cli.client_input import batch_kwargs, motion_kwargs, solve_kwargs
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
    what.add_parser("health", help="print the server's health status (exit 1 unless SERVING: a probe)")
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
    for flag, path, marker in (("--tls-ca", args.tls_ca, "-----BEGIN CERTIFICATE"),
                               ("--tls-cert", args.tls_cert, "-----BEGIN CERTIFICATE"),
                               ("--tls-key", args.tls_key, "PRIVATE KEY-----"), ("--token-file", args.token_file, "")):
        if path is None:
            continue
        if not os.path.isfile(path):
            raise InvalidInputError(flag, f"{path}: no such file")
        # checked here: gRPC's own complaint about a bad PEM is several log lines on stderr
        if marker not in read_text(path, flag):
            raise InvalidInputError(flag, f"{path} holds no PEM '{marker.strip('-')}' block")
    from armpose.service.security import check_pem

    check_pem(args.tls_cert, args.tls_key, args.tls_ca, names=("--tls-cert", "--tls-key", "--tls-ca"))
    try:
        tls = args.tls or args.tls_ca or args.tls_cert
        credentials = tls_credentials(args.tls_ca, args.tls_cert, args.tls_key) if tls else None
        token = read_token(args.token_file) if args.token_file else None
    except (OSError, ValueError) as exc:
        raise InvalidInputError("--token-file" if isinstance(exc, ValueError) else "--tls-ca", str(exc)) from None
    return credentials, token


def _rpc_field(exc) -> str:
    """The flag or request field an RPC error is about (for the one-line message)."""
    import grpc

    if exc.field_violations:
        return exc.field_violations[0][0]
    return {grpc.StatusCode.UNAUTHENTICATED: "--token-file", grpc.StatusCode.UNAVAILABLE: "--target",
            grpc.StatusCode.DEADLINE_EXCEEDED: "--timeout-s"}.get(exc.code, "request")


def run(args) -> int:
    from armpose_client import ArmPoseClient, ArmPoseRpcError

    check_number(args.timeout_s, "--timeout-s", 0, 86400, low_open=True)
    credentials, token = _security(args)
    call, kwargs = args.call, {}
    if call in ("solve", "batch", "check-motion"):
        doc = require_object(read_json(args.input))
        kwargs = {"solve": solve_kwargs, "batch": batch_kwargs, "check-motion": motion_kwargs}[call](doc)
    try:
        with ArmPoseClient(args.target, timeout_s=args.timeout_s, credentials=credentials, token=token) as client:
            if call == "health":
                out = {"status": client.health()}
            elif call == "model":
                out = _jsonable(client.get_model())
            else:
                fn = {"solve": client.solve_frame, "batch": client.solve_batch,
                      "check-motion": client.check_motion}[call]
                out = _jsonable(fn(**kwargs))
    except ArmPoseRpcError as exc:
        details = "".join(f"; field {f}: {d}" for f, d in exc.field_violations[1:])
        print(f"armpose client: error: {_rpc_field(exc)}: {exc}{details}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    # health is a probe (deploy/Dockerfile HEALTHCHECK): exit 1 unless SERVING
    return 1 if args.call == "health" and out["status"] != "SERVING" else 0
