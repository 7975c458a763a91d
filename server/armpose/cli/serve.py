"""``armpose serve``: run the gRPC server until SIGTERM/SIGINT (graceful shutdown).

Every flag has an environment variable (``ARMPOSE_`` + the flag's name in capitals with
underscores, e.g. ``ARMPOSE_MAX_STREAMS``); a flag wins over its variable. The limits
and their defaults are those of :class:`armpose.service.ServiceLimits`
(docs/SERVICE.md, "Limits").

Security (docs/SECURITY.md): ``--tls-cert``/``--tls-key`` serve TLS, ``--tls-client-ca``
adds mutual TLS, ``--token-file`` requires ``authorization: Bearer <token>`` on every call
but health. A non-loopback ``--host`` without TLS is refused (exit 2) unless ``--insecure``.

Shutdown: at the signal health turns NOT_SERVING; for ``--drain-s`` calls are still
accepted (load balancers see the status first); then new calls are refused, in-flight
ones get the rest of ``--grace-s``, then they are cancelled; the process exits within
``--grace-s`` + 1 s.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from dataclasses import fields

from armpose.errors import InvalidInputError

_LIMIT_HELP = {
    "max_message_bytes": "largest message in or out [bytes]",
    "max_batch_frames": "most frames per SolveBatch request or TrackSequence chunk",
    "max_motion_frames": "most frames per CheckMotion request",
    "max_lag_frames": "largest TrackSequence lag_frames",
    "max_frame_errors": "FrameErrors listed per answer (the first ones)",
    "max_streams": "open TrackSequence streams at once (one more: RESOURCE_EXHAUSTED)",
    "max_batch_calls": "SolveBatch + CheckMotion + TrackBody calls at once (one more: RESOURCE_EXHAUSTED)",
    "max_unary_calls": "other ArmPose calls at once (one more: RESOURCE_EXHAUSTED)",
    "stream_idle_timeout_s": "end a stream silent for this long [s] (0: never)",
    "inline_frames": "work on at most this many frames runs on the event loop",
    "chunk_frames": "SolveBatch chunk size; deadline and cancellation checked between chunks",
}
DEFAULTS = {"host": "127.0.0.1", "port": 50051, "model": None, "workers": 2, "grace_s": 5.0, "drain_s": 1.0,
            "log_level": "INFO", "reflection": True}


LOG_LEVELS = ("CRITICAL", "ERROR", "WARNING", "INFO", "DEBUG")


def _env(name: str, cast, default):
    """The default of a flag from ``ARMPOSE_<NAME>``. A value that ``cast`` refuses is kept
    as its string: argparse then converts it with the flag's type and reports the flag
    (one line, exit 2), or :func:`_check` does; a bad variable never breaks another
    subcommand."""
    value = os.environ.get(f"ARMPOSE_{name.upper()}")
    if value is None or value == "":
        return default
    try:
        return cast(value)
    except ValueError:
        return value


def _flag(p, name: str, cast, default, text: str, **kw) -> None:
    shown = "embedded" if default is None else default
    p.add_argument("--" + name.replace("_", "-"), type=cast, default=_env(name, cast, default),
                   help=f"{text} [ARMPOSE_{name.upper()}] (default {shown})", **kw)


def _bool(value: str) -> bool:
    if value.lower() in ("1", "true", "yes", "on"):
        return True
    if value.lower() in ("0", "false", "no", "off"):
        return False
    raise ValueError(value)


def register(sub) -> None:
    from armpose.service import ServiceLimits

    p = sub.add_parser("serve", help="run the gRPC server (armpose.v1.ArmPose + health + reflection)")
    _flag(p, "host", str, DEFAULTS["host"], "bind address")
    _flag(p, "port", int, DEFAULTS["port"], "port, 0 = any free one")
    _flag(p, "model", str, DEFAULTS["model"], "model file")
    _flag(p, "workers", int, DEFAULTS["workers"], "solver threads for large work")
    _flag(p, "grace_s", float, DEFAULTS["grace_s"], "seconds in-flight calls get at shutdown (drain included)")
    _flag(p, "drain_s", float, DEFAULTS["drain_s"], "seconds of NOT_SERVING before new calls are refused")
    _flag(p, "log_level", str, DEFAULTS["log_level"], "logging level")
    for f in fields(ServiceLimits):
        _flag(p, f.name, float if f.name.endswith("_s") else int, f.default, _LIMIT_HELP[f.name])
    p.add_argument("--no-reflection", dest="reflection", action="store_false",
                   default=_env("reflection", _bool, DEFAULTS["reflection"]),
                   help="do not serve grpc.reflection [ARMPOSE_REFLECTION=0]")
    _flag(p, "tls_cert", str, None, "server certificate chain (PEM): serve TLS", metavar="PEM")
    _flag(p, "tls_key", str, None, "private key of --tls-cert (PEM)", metavar="PEM")
    _flag(p, "tls_client_ca", str, None, "CA of client certificates (PEM): require mutual TLS", metavar="PEM")
    _flag(p, "token_file", str, None, "bearer tokens, one per line: every call but health needs one", metavar="FILE")
    p.add_argument("--insecure", action="store_true", default=_env("insecure", _bool, False),
                   help="allow plaintext on a non-loopback --host [ARMPOSE_INSECURE=1]")
    p.set_defaults(run=run)


def _check(args) -> None:
    """Refuse impossible settings before anything starts (one line naming the flag, exit 2)."""
    from armpose.cli._input import json_model
    from armpose.service.security import is_loopback

    for name in ("reflection", "insecure"):
        if isinstance(getattr(args, name), str):
            raise InvalidInputError(f"ARMPOSE_{name.upper()}", "must be 1/true/yes/on or 0/false/no/off, "
                                                                f"got {getattr(args, name)!r}")
    if not 0 <= args.port <= 65535:
        raise InvalidInputError("--port", f"must be in 0..65535, got {args.port}")
    if not 1 <= args.workers <= 1024:
        raise InvalidInputError("--workers", f"must be in 1..1024, got {args.workers}")
    for flag, value in (("--grace-s", args.grace_s), ("--drain-s", args.drain_s)):
        if not 0 <= value <= 3600:  # also refuses nan
            raise InvalidInputError(flag, f"must be in 0..3600 s, got {value}")
    if args.log_level.upper() not in LOG_LEVELS:
        raise InvalidInputError("--log-level", f"must be one of {', '.join(LOG_LEVELS)}, got {args.log_level!r}")
    json_model(args.model)
    if not args.tls_cert and not args.insecure and not is_loopback(args.host):
        raise InvalidInputError("--host", f"refusing plaintext on non-loopback address {args.host!r}: "
                                          "give --tls-cert and --tls-key, or --insecure")


def security_kwargs(args) -> dict:
    """create_server's ``server_credentials`` and ``interceptors`` from the TLS/token flags."""
    from armpose.service.security import server_security

    try:
        credentials, interceptors = server_security(args.tls_cert, args.tls_key, args.tls_client_ca,
                                                    args.token_file, aio=True)
    except InvalidInputError as exc:  # name the flag, not the parameter
        raise InvalidInputError("--" + exc.field.replace("_", "-"), exc.reason) from None
    return dict(server_credentials=credentials, interceptors=interceptors)


def server_kwargs(args) -> dict:
    """create_server's keyword arguments from the parsed flags (also used by the
    security helper's flags, which add ``interceptors`` / ``server_credentials``)."""
    from armpose.service import ServiceLimits

    for f in fields(ServiceLimits):
        try:
            ServiceLimits(**{f.name: getattr(args, f.name)})
        except ValueError as exc:
            raise InvalidInputError("--" + f.name.replace("_", "-"), str(exc)) from None
    limits = ServiceLimits(**{f.name: getattr(args, f.name) for f in fields(ServiceLimits)})
    if limits.max_message_bytes > 2**31 - 1:  # gRPC's message-size arguments are C ints
        raise InvalidInputError("--max-message-bytes", f"must be <= {2**31 - 1}, got {limits.max_message_bytes}")
    return dict(model=args.model, max_workers=args.workers, limits=limits, reflection_enabled=args.reflection)


def run(args) -> int:
    from armpose.runtime import tune_allocator
    from armpose.service import create_server

    _check(args)
    kwargs = server_kwargs(args) | security_kwargs(args)  # every refusal before anything starts
    tune_allocator()  # keep the solver's large temporaries in the heap (armpose.runtime)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    done = threading.Event()

    def on_signal(signum, frame):
        logging.getLogger("armpose.service").info("signal %s: shutting down (drain %.1f s, grace %.1f s)",
                                                  signum, args.drain_s, args.grace_s)
        done.set()

    # Handlers first: a signal that comes as soon as the port is printed is a clean stop.
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    server, port = create_server(f"{args.host}:{args.port}", **kwargs)
    mode = ("mutual TLS" if args.tls_client_ca else "TLS") if kwargs["server_credentials"] else "plaintext"
    auth = ", bearer tokens required" if kwargs["interceptors"] else ""
    print(f"armpose serve: listening on {args.host}:{port} ({mode}{auth})", file=sys.stderr, flush=True)
    while not done.wait(3600):
        pass
    stopped = server.stop(args.grace_s, args.drain_s).wait(args.grace_s + 0.5)
    print("armpose serve: stopped" if stopped else "armpose serve: stopped (calls cancelled)", file=sys.stderr,
          flush=True)
    logging.shutdown()
    sys.stdout.flush()
    # Exit now: a solver thread still finishing its chunk must not hold the process
    # beyond grace + 1 s (its call is already cancelled).
    os._exit(0)
