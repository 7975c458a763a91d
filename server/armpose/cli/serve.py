"""``armpose serve``: run the gRPC server until SIGTERM/SIGINT (graceful shutdown).

Every flag has an environment variable (``ARMPOSE_`` + the flag's name in capitals with
underscores, e.g. ``ARMPOSE_MAX_STREAMS``); a flag wins over its variable. The limits
and their defaults are those of :class:`armpose.service.ServiceLimits`
(docs/SERVICE.md, "Limits").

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


def _env(name: str, cast, default):
    value = os.environ.get(f"ARMPOSE_{name.upper()}")
    if value is None or value == "":
        return default
    try:
        return cast(value)
    except ValueError:
        raise SystemExit(f"armpose serve: ARMPOSE_{name.upper()}={value!r} is not a valid {cast.__name__}") from None


def _flag(p, name: str, cast, default, text: str) -> None:
    shown = "embedded" if default is None else default
    p.add_argument("--" + name.replace("_", "-"), type=cast, default=_env(name, cast, default),
                   help=f"{text} [ARMPOSE_{name.upper()}] (default {shown})")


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
    p.set_defaults(run=run)


def server_kwargs(args) -> dict:
    """create_server's keyword arguments from the parsed flags (also used by the
    security helper's flags, which add ``interceptors`` / ``server_credentials``)."""
    from armpose.service import ServiceLimits

    try:
        limits = ServiceLimits(**{f.name: getattr(args, f.name) for f in fields(ServiceLimits)})
        if args.workers < 1 or not args.grace_s >= 0 or not args.drain_s >= 0:
            raise ValueError("--workers must be >= 1, --grace-s and --drain-s >= 0")
    except ValueError as exc:
        print(f"armpose serve: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    return dict(model=args.model, max_workers=args.workers, limits=limits, reflection_enabled=args.reflection)


def run(args) -> int:
    from armpose.runtime import tune_allocator
    from armpose.service import create_server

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
    server, port = create_server(f"{args.host}:{args.port}", **server_kwargs(args))
    print(f"armpose serve: listening on {args.host}:{port}", file=sys.stderr, flush=True)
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
