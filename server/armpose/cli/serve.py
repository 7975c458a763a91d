"""``armpose serve``: run the gRPC server until SIGTERM/SIGINT (graceful shutdown).

Every flag has an environment variable (``ARMPOSE_HOST``, ``ARMPOSE_PORT``,
``ARMPOSE_MODEL``, ``ARMPOSE_WORKERS``, ``ARMPOSE_MAX_MESSAGE_BYTES``,
``ARMPOSE_MAX_BATCH_FRAMES``, ``ARMPOSE_GRACE_S``, ``ARMPOSE_LOG_LEVEL``); a flag wins
over its variable.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading

DEFAULTS = {"host": "127.0.0.1", "port": 50051, "model": None, "workers": 16,
            "max_message_bytes": 64 * 1024 * 1024, "max_batch_frames": 200_000, "grace_s": 5.0,
            "log_level": "INFO"}


def _env(name: str, cast):
    value = os.environ.get(f"ARMPOSE_{name.upper()}")
    default = DEFAULTS[name]
    if value is None or value == "":
        return default
    try:
        return cast(value)
    except ValueError:
        raise SystemExit(f"armpose serve: ARMPOSE_{name.upper()}={value!r} is not a valid {cast.__name__}") from None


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
    p.set_defaults(run=run)


def run(args) -> int:
    from armpose.runtime import tune_allocator
    from armpose.service import create_server, stop

    tune_allocator()  # keep the solver's large temporaries in the heap (armpose.runtime)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    server, port = create_server(f"{args.host}:{args.port}", model=args.model, max_workers=args.workers,
                                 max_message_bytes=args.max_message_bytes, max_batch_frames=args.max_batch_frames)
    print(f"armpose serve: listening on {args.host}:{port}", file=sys.stderr, flush=True)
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
