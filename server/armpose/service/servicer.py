"""The armpose.v1.ArmPose servicer (``grpc.aio``): bytes in, parse, core call, answer out.

Each method parses its request from raw bytes (:mod:`armpose.service.requests`),
checks the size limits before any work, runs the work inline or on the solver threads
(:mod:`armpose.service.work`) and returns a protobuf message or pre-encoded wire bytes
(:mod:`armpose.service.wire`). Logging, error mapping and concurrency limits are
interceptors (:mod:`armpose.service.interceptors`); the conversions live in
``messages`` / ``arrays``, the call logic in ``solving`` / ``tracking`` / ``kinematics``.
Bad-frame policy per call: docs/SERVICE.md ("Errors").
"""

from __future__ import annotations

import asyncio

import grpc

from armpose.api import ArmPose
from armpose.errors import InvalidInputError
from armpose.service import arrays as ar
from armpose.service import kinematics as km
from armpose.service import solving as sv
from armpose.service.interceptors import current
from armpose.service.limits import ServiceLimits
from armpose.service.requests import PartCache, parse
from armpose.service.status import DeadlineExceeded
from armpose.service.tracking import TrackSession
from armpose.service.work import Worker
from armpose_proto.v1 import armpose_service_pb2 as api_pb


class ArmPoseServicer:
    """Serves one :class:`armpose.ArmPose` (one instance per server, on its event loop).

    Args:
        arm: the solver (default: the embedded model).
        limits: the service limits.
        worker: where large work runs (default: 2 solver threads).
    """

    def __init__(self, arm: ArmPose | None = None, limits: ServiceLimits = ServiceLimits(),
                 worker: Worker | None = None) -> None:
        self.arm = arm or ArmPose()
        self.limits = limits
        self.worker = worker or Worker(2, limits.inline_frames)
        self.cache = PartCache()
        self._model = km.model_response(self.arm)

    # --- model ---------------------------------------------------------------------

    async def GetModel(self, data: bytes, context):
        parse(api_pb.GetModelRequest, data)
        return self._model

    async def ForwardKinematics(self, data: bytes, context):
        return km.forward_kinematics(self.arm, parse(api_pb.ForwardKinematicsRequest, data))

    async def Jacobian(self, data: bytes, context):
        return km.jacobian(self.arm, parse(api_pb.JacobianRequest, data))

    async def CheckMotion(self, data: bytes, context):
        request = parse(api_pb.CheckMotionRequest, data)
        t, n = km.motion_frames(request, self.limits)
        current().frames = n
        stop = self.worker.stop_for(context)
        return await self.worker.run(n, stop, km.check_motion, self.arm, request, t, stop)

    # --- solving -------------------------------------------------------------------

    async def SolveFrame(self, data: bytes, context):
        current().frames = 1
        return sv.solve_frame(self.arm, self.cache, parse(api_pb.SolveFrameRequest, data))

    async def SolveBatch(self, data: bytes, context):
        request = parse(api_pb.SolveBatchRequest, data)
        n = ar.frame_count(request.frames)
        current().frames = n
        setup = sv.read_setup(request, self.arm, self.cache)
        sv.check_batch(n, setup, self.limits)
        stop = self.worker.stop_for(context)
        stop.check()
        parts, status, errors, names = await self.worker.run(n, stop, sv.solve_chunks, self.arm, request.frames,
                                                             setup, n, self.limits, stop)
        stop.check(n)
        return sv.batch_answer(parts, status, errors, names, setup, self.limits)

    # --- sequences -----------------------------------------------------------------

    async def TrackSequence(self, request_iterator, context):
        """Config first, then chunks; one answer per message and one at half-close.
        A stream silent for ``stream_idle_timeout_s`` ends with DEADLINE_EXCEEDED."""
        call = current()
        session: TrackSession | None = None
        stop = self.worker.stop_for(context)
        watchdog = _Idle(self.limits.stream_idle_timeout_s)
        messages = request_iterator.__aiter__()
        index = 0
        while True:
            try:
                with watchdog:
                    data = await messages.__anext__()
            except StopAsyncIteration:
                break
            stop.check(call.frames)
            request = parse(api_pb.TrackSequenceRequest, data, f"message {index} of the stream")
            index += 1
            info = session is None  # the first answer carries the session info
            if info:
                if not request.HasField("config"):
                    raise InvalidInputError("config", "required in the first message of the stream")
                session = TrackSession(self.arm, self.cache, self.limits, request.config)
            elif request.HasField("config"):
                raise InvalidInputError("config", "only allowed in the first message of the stream")
            if request.HasField("frames"):
                n = session.check(request.frames)
                answer = await self.worker.run(n, stop, session.push, request.frames, n, stop, info)
                call.frames += n
            else:
                answer = session.empty(info)
            yield answer
        if session is not None:
            yield session.finish()


class _Idle:
    """``with watchdog: await <next message>``: raises :class:`DeadlineExceeded` when no
    message came within ``timeout_s`` (0: never). One timer per wait (``call_later``),
    not a task per message as ``asyncio.wait_for`` would create (10-15 % of a stream's
    throughput)."""

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self.timer: asyncio.TimerHandle | None = None
        self.fired = False

    def __enter__(self) -> None:
        if self.timeout_s:
            task = asyncio.current_task()
            self.timer = asyncio.get_running_loop().call_later(self.timeout_s, self._fire, task)

    def _fire(self, task: asyncio.Task) -> None:
        self.fired = True
        task.cancel()

    def __exit__(self, kind, exc, tb) -> bool:
        if self.timer is not None:
            self.timer.cancel()
        if self.fired and kind is asyncio.CancelledError:
            asyncio.current_task().uncancel()
            raise DeadlineExceeded(f"stream idle for more than {self.timeout_s:g} s (the server's "
                                   f"stream_idle_timeout_s)") from None
        return False


def _serialize(response) -> bytes:
    # A protobuf message, or a wire.Wire (an answer already laid out as wire bytes).
    return response.SerializeToString()


def add_servicer(servicer: ArmPoseServicer, server: grpc.aio.Server) -> None:
    """Register ``servicer`` as ``armpose.v1.ArmPose`` with raw-bytes requests (no
    deserializer: each handler parses its request) and a serializer that also takes the
    pre-encoded answers."""
    handlers = {}
    for method in api_pb.DESCRIPTOR.services_by_name["ArmPose"].methods:
        kind = (grpc.stream_stream_rpc_method_handler if method.client_streaming
                else grpc.unary_unary_rpc_method_handler)
        handlers[method.name] = kind(getattr(servicer, method.name), request_deserializer=None,
                                     response_serializer=_serialize)
    name = api_pb.DESCRIPTOR.services_by_name["ArmPose"].full_name
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler(name, handlers),))
