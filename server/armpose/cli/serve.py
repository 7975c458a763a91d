"""``armpose serve``: run the gRPC server until SIGTERM/SIGINT (graceful shutdown).

Every flag has an environment variable (``ARMPOSE_HOST``, ``ARMPOSE_PORT``,
``ARMPOSE_MODEL``, ``ARMPOSE_WORKERS``, ``ARMPOSE_MAX_MESSAGE_BYTES``,
``ARMPOSE_MAX_BATCH_FRAMES``, ``ARMPOSE_GRACE_S``, ``ARMPOSE_LOG_LEVEL``, ``ARMPOSE_TLS_CERT``,
``ARMPOSE_TLS_KEY``, ``ARMPOSE_TLS_CLIENT_CA``, ``ARMPOSE_TOKEN_FILE``, ``ARMPOSE_INSECURE``);
a flag wins over its variable.

Security (docs/SECURITY.md): ``--tls-cert``/``--tls-key`` serve TLS, ``--tls-client-ca``
adds mutual TLS, ``--token-file`` requires ``authorization: Bearer <token>`` on every call
but health. A non-loopback ``--host`` without TLS is refused (exit 2) unless ``--insecure``.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading

from armpose.errors import InvalidInputError

DEFAULTS = {"host": "127.0.0.1", "port": 50051, "model": None, "workers": 16,
            "max_message_bytes": 64 * 1024 * 1024, "max_batch_frames": 200_000, "grace_s": 5.0,
            "log_level": "INFO", "tls_cert": None, "tls_key": None, "tls_client_ca": None, "token_file": None,
            "insecure": False}
LOG_LEVELS = ("CRITICAL", "ERROR", "WARNING", "INFO", "DEBUG")


def _flag(value: str) -> bool:
    """An on/off environment value: 1/true/yes/on or 0/false/no/off."""
    v = value.strip().lower()
    if v in ("1", "true", "yes", "on"):
        return True
    if v in ("0", "false", "no", "off"):
        return False
    raise ValueError(value)


def _env(name: str, cast):
    """The default of a flag from ``ARMPOSE_<NAME>``. A value that ``cast`` refuses is kept
    as its string: argparse then converts it with the flag's type and reports the flag
    (exit 2), or :func:`_check` does, so a bad variable never breaks another subcommand."""
    value = os.environ.get(f"ARMPOSE_{name.upper()}")
    if value is None or value == "":
        return DEFAULTS[name]
    try:
        return cast(value)
    except ValueError:
        return value


def register(sub) -> None:
    p = sub.add_parser("serve", help="run the gRPC server (armpose.v1.ArmPose + health + reflection)")
    p.add_argument("--host", default=_env("host", str), help="bind address [ARMPOSE_HOST] (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=_env("port", int), help="port, 0 = any free one [ARMPOSE_PORT] (50051)")
    p.add_argument("--model", default=_env("model", str), help="model file [ARMPOSE_MODEL] (default: embedded)")
    p.add_argument("--workers", type=int, default=_env("workers", int), help="worker threads [ARMPOSE_WORKERS] (16)")
    p.add_argument("--max-message-bytes", type=int, default=_env("max_message_bytes", int),
                   help="largest message in or out [ARMPOSE_MAX_MESSAGE_BYTES] (64 MiB)")
    p.add_argument("--max-batch-frames", type=int, default=_env("max_batch_frames", int),
                   help="most frames per SolveBatch request or stream chunk [ARMPOSE_MAX_BATCH_FRAMES] (200000)")
    p.add_argument("--grace-s", type=float, default=_env("grace_s", float),
                   help="seconds in-flight calls get at shutdown [ARMPOSE_GRACE_S] (5)")
    p.add_argument("--log-level", default=_env("log_level", str), help="logging level [ARMPOSE_LOG_LEVEL] (INFO)")
    p.add_argument("--tls-cert", default=_env("tls_cert", str), metavar="PEM",
                   help="server certificate chain: serve TLS [ARMPOSE_TLS_CERT]")
    p.add_argument("--tls-key", default=_env("tls_key", str), metavar="PEM",
                   help="private key of --tls-cert [ARMPOSE_TLS_KEY]")
    p.add_argument("--tls-client-ca", default=_env("tls_client_ca", str), metavar="PEM",
                   help="CA of client certificates: require mutual TLS [ARMPOSE_TLS_CLIENT_CA]")
    p.add_argument("--token-file", default=_env("token_file", str), metavar="FILE",
                   help="bearer tokens, one per line: every call but health needs one [ARMPOSE_TOKEN_FILE]")
    p.add_argument("--insecure", action="store_true", default=_env("insecure", _flag),
                   help="allow plaintext on a non-loopback --host [ARMPOSE_INSECURE=1]")
    p.set_defaults(run=run)


def _check(args) -> None:
    """Refuse impossible settings before anything starts (one line, exit 2)."""
    from armpose.cli._input import json_model
    from armpose.service.security import is_loopback

    if isinstance(args.insecure, str):
        raise InvalidInputError("ARMPOSE_INSECURE", f"must be 1/true/yes/on or 0/false/no/off, got {args.insecure!r}")
    if not 0 <= args.port <= 65535:
        raise InvalidInputError("--port", f"must be in 0..65535, got {args.port}")
    for flag, value, low in (("--workers", args.workers, 1), ("--max-batch-frames", args.max_batch_frames, 1),
                             ("--max-message-bytes", args.max_message_bytes, 1024)):
        if not low <= value <= 2**31 - 1:
            raise InvalidInputError(flag, f"must be in {low}..{2**31 - 1}, got {value}")
    if not 0 <= args.grace_s <= 3600:  # also refuses nan
        raise InvalidInputError("--grace-s", f"must be in 0..3600 s, got {args.grace_s}")
    if args.log_level.upper() not in LOG_LEVELS:
        raise InvalidInputError("--log-level", f"must be one of {', '.join(LOG_LEVELS)}, got {args.log_level!r}")
    json_model(args.model)
    if not args.tls_cert and not args.insecure and not is_loopback(args.host):
        raise InvalidInputError("--host", f"refusing plaintext on non-loopback address {args.host!r}: "
                                          "give --tls-cert and --tls-key, or --insecure")


def run(args) -> int:
    from armpose.service.security import server_security

    _check(args)
    try:
        credentials, interceptors = server_security(args.tls_cert, args.tls_key, args.tls_client_ca, args.token_file)
    except InvalidInputError as exc:  # name the flag, not the parameter
        raise InvalidInputError("--" + exc.field.replace("_", "-"), exc.reason) from None

    from armpose.runtime import tune_allocator
    from armpose.service import create_server, stop

    tune_allocator()  # keep the solver's large temporaries in the heap (armpose.runtime)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    server, port = create_server(f"{args.host}:{args.port}", model=args.model, max_workers=args.workers,
                                 max_message_bytes=args.max_message_bytes, max_batch_frames=args.max_batch_frames,
                                 interceptors=interceptors, server_credentials=credentials)
    mode = ("mutual TLS" if args.tls_client_ca else "TLS") if credentials else "plaintext"
    auth = ", bearer tokens required" if interceptors else ""
    print(f"armpose serve: listening on {args.host}:{port} ({mode}{auth})", file=sys.stderr, flush=True)
    done = threading.Event()

    def on_signal(signum, frame):
        logging.getLogger("armpose.service").info("signal %s: shutting down (grace %.1f s)", signum, args.grace_s)
        done.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    done.wait()
    stop(server, args.grace_s)
    print("armpose serve: stopped", file=sys.stderr, flush=True)
    return 0
