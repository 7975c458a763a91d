"""The gRPC server: the ArmPose servicer, grpc.health.v1 and (optionally) reflection on a
``grpc.aio`` server that runs on its own event-loop thread.

Why asyncio: a sync grpcio server holds one worker thread per open stream, so a few
idle TrackSequence streams took the whole capacity (issue 13). Here a call is a
coroutine; CPU work runs inline when small or on a few solver threads
(:mod:`armpose.service.work`), and every kind of call has a concurrency limit
(:mod:`armpose.service.interceptors`).

Example:
    >>> from armpose.service import create_server, stop
    >>> server, port = create_server("127.0.0.1:0")   # started; port chosen by the OS
    >>> stop(server, grace_s=1.0)
"""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Iterable, Sequence
from pathlib import Path

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from armpose.api import ArmPose
from armpose.model.spec import ArmModelSpec
from armpose.runtime import warm_up
from armpose.service.interceptors import CallLog, ConcurrencyLimit
from armpose.service.limits import ServiceLimits
from armpose.service.servicer import ArmPoseServicer, add_servicer
from armpose.service.work import Worker
from armpose_proto.v1 import armpose_service_pb2 as api_pb

SERVICE_NAME = api_pb.DESCRIPTOR.services_by_name["ArmPose"].full_name  # "armpose.v1.ArmPose"
DEFAULT_ADDRESS = "127.0.0.1:50051"
DEFAULT_MAX_WORKERS = 2
DEFAULT_DRAIN_S = 1.0
log = logging.getLogger("armpose.service")


class _Stopped:
    """What :meth:`Server.stop` returns: ``wait()`` as ``grpc.Server.stop(...).wait()``."""

    def __init__(self, future) -> None:
        self._future = future

    def wait(self, timeout: float | None = None) -> bool:
        try:
            self._future.result(timeout)
        except TimeoutError:
            return False
        return True


class Server:
    """A started ArmPose server (``grpc.aio`` on its own thread), driven from sync code.

    Attributes:
        port: the bound port.
        servicer: the :class:`ArmPoseServicer`.
        health_servicer: the grpc.health.v1 servicer (``grpc_health.v1.health.aio``).
    """

    def __init__(self, loop: asyncio.AbstractEventLoop, thread: threading.Thread, server: grpc.aio.Server,
                 port: int, servicer: ArmPoseServicer, health_servicer, worker: Worker) -> None:
        self._loop, self._thread, self._server = loop, thread, server
        self.port, self.servicer, self.health_servicer, self._worker = port, servicer, health_servicer, worker
        self._stopped: _Stopped | None = None

    def _run(self, coro):
        return asyncio.run_coroutine_threadsafe(coro, self._loop)

    def set_serving(self, serving: bool) -> None:
        """Health status of every served name (SERVING / NOT_SERVING)."""
        status = health_pb2.HealthCheckResponse.SERVING if serving else health_pb2.HealthCheckResponse.NOT_SERVING

        async def set_all():
            for name in ("", SERVICE_NAME):
                await self.health_servicer.set(name, status)
        self._run(set_all()).result()

    def stop(self, grace: float | None = None, drain_s: float = 0.0) -> _Stopped:
        """Shut down (idempotent): health NOT_SERVING; for ``drain_s`` (taken from the
        grace) calls are still accepted, so that load balancers see the status first; then
        new calls are refused and in-flight ones get the rest of ``grace`` seconds; then
        they are cancelled (their work stops at its next check) and the loop ends."""
        if self._stopped is None:
            grace = 0.0 if grace is None else max(0.0, float(grace))
            drain = min(max(0.0, drain_s), grace)
            self._stopped = _Stopped(self._run(self._shutdown(drain, grace - drain)))
        return self._stopped

    async def _shutdown(self, drain_s: float, grace_s: float) -> None:
        await self.health_servicer.enter_graceful_shutdown()
        if drain_s:
            await asyncio.sleep(drain_s)
        stopping = asyncio.ensure_future(self._server.stop(grace_s))
        # At the end of the grace the server cancels the calls: stop their thread work too.
        self._loop.call_later(grace_s, self._worker.close)
        await stopping
        self._worker.close()
        self._loop.call_soon(self._loop.stop)

    def wait_for_termination(self, timeout: float | None = None) -> bool:
        """Block until the server has stopped (True) or ``timeout`` passed (False)."""
        self._thread.join(timeout)
        return not self._thread.is_alive()


def create_server(address: str = "127.0.0.1:0", model: str | Path | ArmModelSpec | ArmPose | None = None,
                  max_workers: int = DEFAULT_MAX_WORKERS,
                  max_message_bytes: int = ServiceLimits.max_message_bytes,
                  max_batch_frames: int = ServiceLimits.max_batch_frames,
                  start: bool = True, grpc_options: Iterable[tuple[str, object]] = (),
                  warm: bool = True, *, limits: ServiceLimits | None = None, reflection_enabled: bool = True,
                  interceptors: Sequence[grpc.aio.ServerInterceptor] = (),
                  server_credentials: grpc.ServerCredentials | None = None) -> tuple[Server, int]:
    """Build and start the ArmPose gRPC server.

    Args:
        address: ``host:port`` to bind; port 0 lets the OS choose.
        model: model file, spec or solver; ``None`` = the embedded human-arm model.
        max_workers: solver threads for work larger than ``limits.inline_frames``.
        max_message_bytes, max_batch_frames: shortcuts for those two ``limits`` fields
            (used when ``limits`` is None).
        start: kept for compatibility; the server is always started.
        grpc_options: extra gRPC server arguments; they override the message limits and
            ``grpc.so_reuseport=0``.
        warm: run the compiled kernels once before serving (:func:`armpose.runtime.warm_up`).
        limits: every service limit (:class:`ServiceLimits`, docs/SERVICE.md).
        reflection_enabled: serve grpc.reflection (``armpose serve --no-reflection``).
        interceptors: extra ``grpc.aio.ServerInterceptor`` s, applied first (before the
            service's own logging/error mapping and concurrency limits), e.g.
            authentication (armpose.service.security).
        server_credentials: ``grpc.ssl_server_credentials(...)`` for a TLS port; None =
            an insecure port.

    Returns:
        The :class:`Server` (health SERVING) and the bound port. Stop it with
        :func:`stop` (or ``server.stop(grace)``).
    """
    arm = model if isinstance(model, ArmPose) else ArmPose(model)
    if limits is None:
        limits = ServiceLimits(max_batch_frames=max_batch_frames, max_message_bytes=max_message_bytes)
    if warm:
        log.info("kernels warmed up in %.2f s", warm_up(arm.spec))
    worker = Worker(max_workers, limits.inline_frames)
    servicer = ArmPoseServicer(arm, limits, worker)
    # so_reuseport 0: binding a port that another server holds fails instead of sharing it.
    options = {"grpc.max_receive_message_length": limits.max_message_bytes,
               "grpc.max_send_message_length": limits.max_message_bytes,
               "grpc.so_reuseport": 0}
    options.update(dict(grpc_options))
    loop = asyncio.new_event_loop()
    ready: dict = {}

    async def build():
        server = grpc.aio.server(interceptors=[*interceptors, CallLog(), ConcurrencyLimit(limits)],
                                 options=list(options.items()))
        add_servicer(servicer, server)
        health_servicer = health.aio.HealthServicer()
        health_pb2_grpc.add_HealthServicer_to_server(health_servicer, server)
        if reflection_enabled:
            reflection.enable_server_reflection((SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), server)
        port = (server.add_insecure_port(address) if server_credentials is None
                else server.add_secure_port(address, server_credentials))
        if port == 0:
            raise OSError(f"cannot bind {address}")
        await server.start()
        for name in ("", SERVICE_NAME):
            await health_servicer.set(name, health_pb2.HealthCheckResponse.SERVING)
        return server, port, health_servicer

    def main():
        asyncio.set_event_loop(loop)
        try:
            ready["value"] = loop.run_until_complete(build())
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            ready["error"] = exc
            return
        finally:
            ready_event.set()
        loop.run_forever()
        loop.close()

    ready_event = threading.Event()
    thread = threading.Thread(target=main, name="armpose-grpc", daemon=True)
    thread.start()
    ready_event.wait()
    if "error" in ready:
        worker.close()
        raise ready["error"]
    server, port, health_servicer = ready["value"]
    return Server(loop, thread, server, port, servicer, health_servicer, worker), port


def stop(server: Server, grace_s: float = 5.0, drain_s: float = 0.0) -> None:
    """Graceful shutdown (see :meth:`Server.stop`); returns when the server has stopped."""
    server.stop(grace_s, drain_s).wait()
