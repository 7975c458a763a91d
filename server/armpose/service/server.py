"""The gRPC server: the ArmPose servicer, grpc.health.v1 and server reflection.

Example:
    >>> from armpose.service import create_server
    >>> server, port = create_server("127.0.0.1:0")   # started; port chosen by the OS
    >>> server.stop(grace=1.0).wait()
    True
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from concurrent import futures
from pathlib import Path

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from armpose.api import ArmPose
from armpose.model.spec import ArmModelSpec
from armpose.runtime import warm_up
from armpose.service.servicer import ArmPoseServicer, ServiceLimits
from armpose_proto.v1 import armpose_service_pb2 as api_pb

SERVICE_NAME = api_pb.DESCRIPTOR.services_by_name["ArmPose"].full_name  # "armpose.v1.ArmPose"
DEFAULT_ADDRESS = "127.0.0.1:50051"
DEFAULT_MAX_WORKERS = 16


def create_server(address: str = "127.0.0.1:0", model: str | Path | ArmModelSpec | ArmPose | None = None,
                  max_workers: int = DEFAULT_MAX_WORKERS,
                  max_message_bytes: int = ServiceLimits.max_message_bytes,
                  max_batch_frames: int = ServiceLimits.max_batch_frames,
                  start: bool = True, grpc_options: Iterable[tuple[str, object]] = (),
                  warm: bool = True, interceptors: Sequence[grpc.ServerInterceptor] = (),
                  server_credentials: grpc.ServerCredentials | None = None) -> tuple[grpc.Server, int]:
    """Build (and by default start) the ArmPose gRPC server.

    Args:
        address: ``host:port`` to bind; port 0 lets the OS choose.
        model: model file, spec or solver; ``None`` = the embedded human-arm model.
        max_workers: threads serving calls (each open stream holds one).
        max_message_bytes: largest message received or sent [bytes]; bigger requests
            get RESOURCE_EXHAUSTED from gRPC itself, bigger answers from the servicer.
        max_batch_frames: most frames in a SolveBatch request or a stream chunk.
        start: start the server before returning.
        grpc_options: extra gRPC server arguments, e.g. ``[("grpc.optimization_target",
            "latency")]``; they override the message limits and ``grpc.so_reuseport=0``.
        warm: run the compiled kernels once before serving (:func:`armpose.runtime.warm_up`),
            so that the first call is not the one that loads them.
        interceptors: server interceptors, outermost first (e.g. the token check of
            :mod:`armpose.service.security`).
        server_credentials: TLS/mTLS credentials (:func:`armpose.service.security.load_server_credentials`);
            None = a plaintext port.

    Returns:
        The server and the bound port. Health status is SERVING once started; call
        :func:`stop` (or ``server.stop(grace)``) to shut down.
    """
    arm = model if isinstance(model, ArmPose) else ArmPose(model)
    limits = ServiceLimits(max_batch_frames=max_batch_frames, max_message_bytes=max_message_bytes)
    # so_reuseport 0: binding a port that another server holds fails instead of sharing it.
    options = {"grpc.max_receive_message_length": max_message_bytes,
               "grpc.max_send_message_length": max_message_bytes,
               "grpc.so_reuseport": 0}
    options.update(dict(grpc_options))
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=max_workers, thread_name_prefix="armpose-rpc"),
                         options=list(options.items()), interceptors=list(interceptors))
    add_servicer(ArmPoseServicer(arm, limits), server)
    health_servicer = health.HealthServicer()
    health_pb2_grpc.add_HealthServicer_to_server(health_servicer, server)
    reflection.enable_server_reflection((SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), server)
    port = (server.add_secure_port(address, server_credentials) if server_credentials is not None
            else server.add_insecure_port(address))
    if port == 0:
        raise OSError(f"cannot bind {address}")
    server.health_servicer = health_servicer  # type: ignore[attr-defined]
    if warm:
        logging.getLogger("armpose.service").info("kernels warmed up in %.2f s", warm_up(arm.spec))
    if start:
        server.start()
        for name in ("", SERVICE_NAME):
            health_servicer.set(name, health_pb2.HealthCheckResponse.SERVING)
    return server, port


def _serialize(response) -> bytes:
    # A protobuf message, or a convert.Wire (an answer already laid out as wire bytes).
    return response.SerializeToString()


def add_servicer(servicer: ArmPoseServicer, server: grpc.Server) -> None:
    """Register ``servicer`` as ``armpose.v1.ArmPose`` (as the generated
    ``add_ArmPoseServicer_to_server`` does, but with a serializer that also takes the
    pre-encoded answers of SolveBatch)."""
    handlers = {}
    for method in api_pb.DESCRIPTOR.services_by_name["ArmPose"].methods:
        request_type = getattr(api_pb, method.input_type.name)
        kind = {(False, False): grpc.unary_unary_rpc_method_handler,
                (False, True): grpc.unary_stream_rpc_method_handler,
                (True, False): grpc.stream_unary_rpc_method_handler,
                (True, True): grpc.stream_stream_rpc_method_handler}[(method.client_streaming, method.server_streaming)]
        handlers[method.name] = kind(getattr(servicer, method.name), request_deserializer=request_type.FromString,
                                     response_serializer=_serialize)
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler(SERVICE_NAME, handlers),))
    server.add_registered_method_handlers(SERVICE_NAME, handlers)


def stop(server: grpc.Server, grace_s: float = 5.0) -> None:
    """Graceful shutdown: health NOT_SERVING, new calls refused, in-flight ones get
    ``grace_s`` seconds to finish."""
    health_servicer = getattr(server, "health_servicer", None)
    if health_servicer is not None:
        health_servicer.enter_graceful_shutdown()
    server.stop(grace_s).wait()
