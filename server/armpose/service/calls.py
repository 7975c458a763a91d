"""Per-call bookkeeping: one INFO log line per call, errors mapped to status codes.

Every rpc of the servicer is wrapped by :func:`unary` or :func:`stream`, which time the
call, count its frames, turn exceptions into statuses through :mod:`armpose.service.status`
and never let a stack trace reach the client (INTERNAL errors are logged with their
trace here, and the client gets a generic message).
"""

from __future__ import annotations

import functools
import logging
import time

import grpc

from armpose.service.status import DeadlineExceeded, abort, to_status

log = logging.getLogger("armpose.service")


class Call:
    """State of one running call.

    Attributes:
        method: rpc name.
        frames: frames handled so far (for the log line).
    """

    def __init__(self, method: str, context: grpc.ServicerContext) -> None:
        self.method = method
        self.context = context
        self.frames = 0
        self.start = time.perf_counter()

    def check_deadline(self) -> None:
        """Raise :class:`DeadlineExceeded` when the client's deadline has passed."""
        remaining = self.context.time_remaining()
        if remaining is not None and remaining <= 0:
            raise DeadlineExceeded(f"deadline exceeded after {self.frames} frame(s)")

    def log(self, code: grpc.StatusCode, detail: str = "") -> None:
        """Write the call's log line."""
        ms = 1e3 * (time.perf_counter() - self.start)
        log.info("rpc=%s frames=%d status=%s time_ms=%.3f%s", self.method, self.frames, code.name, ms,
                 f" detail={detail!r}" if detail else "")

    def fail(self, exc: BaseException):
        """Log and end the call with the status that ``exc`` maps to (raises)."""
        if not self.context.is_active() and not isinstance(exc, DeadlineExceeded):
            self.log(grpc.StatusCode.CANCELLED)
            raise exc
        code, status = to_status(exc)
        if code == grpc.StatusCode.INTERNAL:
            log.error("rpc=%s failed with an unexpected error", self.method, exc_info=exc)
        self.log(code, status.message)
        abort(self.context, status)


def unary(method):
    """Wrap a unary servicer method ``method(self, request, context, call)``."""

    @functools.wraps(method)
    def wrapper(self, request, context):
        call = Call(method.__name__, context)
        try:
            response = method(self, request, context, call)
        except Exception as exc:  # noqa: BLE001 - mapped, never sent as a trace
            call.fail(exc)
        call.log(grpc.StatusCode.OK)
        return response

    return wrapper


def stream(method):
    """Wrap a response-streaming servicer method (a generator) the same way."""

    @functools.wraps(method)
    def wrapper(self, request_iterator, context):
        call = Call(method.__name__, context)
        try:
            yield from method(self, request_iterator, context, call)
        except GeneratorExit:
            call.log(grpc.StatusCode.CANCELLED)
            raise
        except Exception as exc:  # noqa: BLE001
            call.fail(exc)
        call.log(grpc.StatusCode.OK)

    return wrapper
