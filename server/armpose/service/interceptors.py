"""Cross-cutting concerns of the ArmPose calls as ``grpc.aio`` server interceptors.

- :class:`CallLog`: one log line per call (rpc, frames, status, time), exceptions mapped
  to statuses by :mod:`armpose.service.status` (a trace only for INTERNAL, never sent).
- :class:`ConcurrencyLimit`: at most N calls of a kind at once; one more is answered
  RESOURCE_EXHAUSTED at once (never queued), so that idle streams or slow batches
  cannot take the capacity of the quick calls. Health and reflection are not counted.

Both wrap only ``armpose.v1.ArmPose`` methods (other services pass through). The
handlers they wrap are ``async`` (unary) or async generators (TrackSequence).
"""

from __future__ import annotations

import asyncio
import contextvars
import logging
import time

import grpc
from grpc_status import rpc_status

from armpose.service.status import ResourceLimitError, to_status

log = logging.getLogger("armpose.service")
PREFIX = "/armpose.v1.ArmPose/"


class Call:
    """State of one running call, reachable from its handler by :func:`current`.

    Attributes:
        method: rpc name.
        frames: frames handled so far (for the log line).
    """

    __slots__ = ("method", "frames", "start")

    def __init__(self, method: str) -> None:
        self.method, self.frames, self.start = method, 0, time.perf_counter()

    def log(self, code: grpc.StatusCode, detail: str = "") -> None:
        ms = 1e3 * (time.perf_counter() - self.start)
        level = logging.INFO if code in _QUIET else logging.WARNING
        log.log(level, "rpc=%s frames=%d status=%s time_ms=%.3f%s", self.method, self.frames, code.name, ms,
                f" detail={detail!r}" if detail else "")


_QUIET = (grpc.StatusCode.OK, grpc.StatusCode.CANCELLED, grpc.StatusCode.DEADLINE_EXCEEDED)
_CURRENT: contextvars.ContextVar[Call | None] = contextvars.ContextVar("armpose_call", default=None)


def current() -> Call:
    """The running call (a detached one outside the interceptors, e.g. in tests)."""
    return _CURRENT.get() or Call("?")


def _wrap(handler: grpc.RpcMethodHandler, unary, stream) -> grpc.RpcMethodHandler:
    """``handler`` with its behaviour wrapped by ``unary`` or ``stream``."""
    if handler.unary_unary is not None:
        return handler._replace(unary_unary=unary(handler.unary_unary))
    if handler.stream_stream is not None:
        return handler._replace(stream_stream=stream(handler.stream_stream))
    return handler  # (no other kinds in armpose.v1)


class _Cached(grpc.aio.ServerInterceptor):
    """An interceptor whose wrapped handler is built once per method: the handlers after
    it (the service's own interceptors and the servicer) are the same for every call,
    so the per-call cost is one dict lookup."""

    def __init__(self) -> None:
        self._handlers: dict[str, grpc.RpcMethodHandler] = {}

    async def intercept_service(self, continuation, details: grpc.HandlerCallDetails):
        method = details.method
        if not method.startswith(PREFIX):
            return await continuation(details)
        handler = self._handlers.get(method)
        if handler is None:
            handler = await continuation(details)
            if handler is None:
                return None
            handler = self._handlers[method] = self.wrap(handler, method[len(PREFIX):])
        return handler

    def wrap(self, handler: grpc.RpcMethodHandler, name: str) -> grpc.RpcMethodHandler:
        raise NotImplementedError


class CallLog(_Cached):
    """Log line, timing and error mapping for every ArmPose call."""

    def wrap(self, handler: grpc.RpcMethodHandler, name: str) -> grpc.RpcMethodHandler:

        def unary(behavior):
            async def run(request, context):
                call = Call(name)
                _CURRENT.set(call)
                try:
                    response = await behavior(request, context)
                except asyncio.CancelledError:
                    call.log(grpc.StatusCode.CANCELLED)
                    raise
                except Exception as exc:  # noqa: BLE001 - mapped, never sent as a trace
                    await _fail(call, context, exc)
                call.log(grpc.StatusCode.OK)
                return response
            return run

        def stream(behavior):
            async def run(request_iterator, context):
                call = Call(name)
                _CURRENT.set(call)
                try:
                    async for answer in behavior(request_iterator, context):
                        yield answer
                except (asyncio.CancelledError, GeneratorExit):
                    call.log(grpc.StatusCode.CANCELLED)
                    raise
                except Exception as exc:  # noqa: BLE001
                    await _fail(call, context, exc)
                call.log(grpc.StatusCode.OK)
            return run

        return _wrap(handler, unary, stream)


async def _fail(call: Call, context: grpc.aio.ServicerContext, exc: BaseException):
    """Log ``exc`` and end the call with its status (raises)."""
    if isinstance(exc, grpc.aio.AbortError):  # the handler aborted itself
        raise exc
    code, status = to_status(exc)
    if code == grpc.StatusCode.INTERNAL:
        log.error("rpc=%s failed with an unexpected error", call.method, exc_info=exc)
    call.log(code, status.message)
    grpc_status = rpc_status.to_status(status)
    await context.abort(grpc_status.code, grpc_status.details, grpc_status.trailing_metadata)


# Which concurrency slot each ArmPose method takes (limits.ServiceLimits fields).
SLOTS = {"TrackSequence": "max_streams", "SolveBatch": "max_batch_calls", "CheckMotion": "max_batch_calls"}


class ConcurrencyLimit(_Cached):
    """At most ``limits.<slot>`` calls per slot at once (see :data:`SLOTS`; other ArmPose
    methods share ``max_unary_calls``). Counts live on the server's event loop: no lock."""

    def __init__(self, limits) -> None:
        super().__init__()
        self.maximum = {slot: getattr(limits, slot) for slot in ("max_streams", "max_batch_calls",
                                                                 "max_unary_calls")}
        self.running = dict.fromkeys(self.maximum, 0)

    def _enter(self, slot: str) -> None:
        if self.running[slot] >= self.maximum[slot]:
            raise ResourceLimitError(slot, self.running[slot] + 1, self.maximum[slot], "try again later")
        self.running[slot] += 1

    def wrap(self, handler: grpc.RpcMethodHandler, name: str) -> grpc.RpcMethodHandler:
        slot = SLOTS.get(name, "max_unary_calls")

        def unary(behavior):
            async def run(request, context):
                self._enter(slot)
                try:
                    return await behavior(request, context)
                finally:
                    self.running[slot] -= 1
            return run

        def stream(behavior):
            async def run(request_iterator, context):
                self._enter(slot)
                try:
                    async for answer in behavior(request_iterator, context):
                        yield answer
                finally:
                    self.running[slot] -= 1
            return run

        return _wrap(handler, unary, stream)
