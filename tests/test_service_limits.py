"""Bounded resources (issue 13): capacity independent of idle streams, concurrency and
size limits answered before the work, idle timeout, cooperative cancellation.

All servers on 127.0.0.1, ephemeral ports, started here."""

from __future__ import annotations

import asyncio
import threading
import time

import grpc
import numpy as np
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from armpose.service import ServiceLimits, create_server, stop
from armpose.service import limits as lm
from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera, SolveOptions
from armpose_proto.v1 import armpose_service_pb2 as api
from armpose_proto.v1 import armpose_service_pb2_grpc as api_grpc

CAM = Camera(1400, 1400, 960, 540)
SHOULDER = [-0.1, 0.05, 2.5]
CONFIG = api.TrackSequenceRequest(config=api.TrackConfig(camera=CAM.to_proto()))


class IdleStreams:
    """``n`` TrackSequence streams that send their config and then nothing, held open
    by a client event loop on its own thread."""

    def __init__(self, port: int, n: int, channels: int = 4) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.port, self.n, self.n_channels = port, n, channels
        self.first = self._run(self._open()).result(120)

    def _run(self, coro):
        return asyncio.run_coroutine_threadsafe(coro, self.loop)

    async def _open(self):
        self.hold = asyncio.Event()
        self.channels = [grpc.aio.insecure_channel(f"127.0.0.1:{self.port}") for _ in range(self.n_channels)]

        async def messages():
            yield CONFIG
            await self.hold.wait()

        self.calls = [self.channels[i % self.n_channels].stream_stream(
            "/armpose.v1.ArmPose/TrackSequence", request_serializer=api.TrackSequenceRequest.SerializeToString,
            response_deserializer=api.TrackSequenceResponse.FromString)(messages()) for i in range(self.n)]
        return await asyncio.gather(*(c.read() for c in self.calls), return_exceptions=True)

    def close(self) -> None:
        async def close():
            for c in self.calls:
                c.cancel()
            self.hold.set()
            await asyncio.sleep(0.05)  # (the request generators end)
            for ch in self.channels:
                await ch.close()
        self._run(close()).result(30)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(10)


def test_health_answers_while_1000_streams_idle():
    """The issue's acceptance test: 1000 idle streams do not take the capacity. The p99
    is printed (measured ~6 ms on the loaded 2-core machine); the bound asserted is a
    generous 0.5 s, far below the former behaviour (time-outs)."""
    server, port = create_server("127.0.0.1:0", warm=False)
    streams = IdleStreams(port, 1000)
    try:
        assert all(isinstance(a, api.TrackSequenceResponse) and a.session.decoder == "viterbi"
                   for a in streams.first), "every stream is open and answered"
        latencies = []
        with grpc.insecure_channel(f"127.0.0.1:{port}") as channel:
            stub = health_pb2_grpc.HealthStub(channel)
            for _ in range(200):
                start = time.perf_counter()
                assert stub.Check(health_pb2.HealthCheckRequest(), timeout=5).status == \
                    health_pb2.HealthCheckResponse.SERVING
                latencies.append(time.perf_counter() - start)
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=5) as c:
            assert c.get_model().name  # and the quick calls are served too
            c.solve_frame(CAM, [900, 700], [880, 860], shoulder_in_camera_m=SHOULDER)
        p50, p99 = np.percentile(np.array(latencies) * 1e3, [50, 99])
        print(f"health with 1000 idle streams: p50 {p50:.2f} ms, p99 {p99:.2f} ms")
        assert p99 < 500
    finally:
        streams.close()
        stop(server, 0.5)


def test_stream_slots_full_answer_resource_exhausted_and_free_again():
    server, port = create_server("127.0.0.1:0", warm=False, limits=ServiceLimits(max_streams=3))
    streams = IdleStreams(port, 4, channels=1)
    try:
        errors = [a for a in streams.first if isinstance(a, grpc.aio.AioRpcError)]
        assert [e.code() for e in errors] == [grpc.StatusCode.RESOURCE_EXHAUSTED], [e.details() for e in errors]
        assert "max_streams" in errors[0].details()
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=5) as c:
            assert c.health() == "SERVING"
    finally:
        streams.close()
    try:
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=5) as c:  # the slots are free again
            one = dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[0.0],
                       shoulder_in_camera_m=SHOULDER)
            deadline = time.monotonic() + 10  # (the server sees the cancellations a moment later)
            while server.servicer and time.monotonic() < deadline:
                try:
                    results = [sum(int(a.is_final.sum()) for a in c.track(CAM, [one])) for _ in range(4)]
                    break
                except ArmPoseRpcError as err:
                    assert err.code == grpc.StatusCode.RESOURCE_EXHAUSTED
                    time.sleep(0.1)
            assert results == [1, 1, 1, 1]
    finally:
        stop(server, 0.5)


def test_idle_stream_ends_with_deadline_exceeded():
    server, port = create_server("127.0.0.1:0", warm=False, limits=ServiceLimits(stream_idle_timeout_s=0.3))
    try:
        with grpc.insecure_channel(f"127.0.0.1:{port}") as channel:
            release = threading.Event()

            def messages():
                yield CONFIG
                release.wait(10)

            call = channel.stream_stream("/armpose.v1.ArmPose/TrackSequence",
                                         request_serializer=api.TrackSequenceRequest.SerializeToString,
                                         response_deserializer=api.TrackSequenceResponse.FromString)
            start = time.perf_counter()
            with pytest.raises(grpc.RpcError) as info:
                list(call(messages(), timeout=10))
            release.set()
            assert info.value.code() == grpc.StatusCode.DEADLINE_EXCEEDED
            assert "idle" in info.value.details()
            assert time.perf_counter() - start < 5
    finally:
        stop(server, 0.5)


@pytest.fixture(scope="module")
def small():
    """A server with small limits and one solver thread (so that a stuck work is seen)."""
    limits = ServiceLimits(max_batch_frames=12_000, max_motion_frames=60_000, max_lag_frames=50,
                           max_message_bytes=4 * 1024 * 1024, max_batch_calls=2)
    server, port = create_server("127.0.0.1:0", max_workers=1, limits=limits, warm=False)
    yield server, port
    stop(server, 0.5)


def test_lag_and_frame_limits(small):
    _, port = small
    one = dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[0.0], shoulder_in_camera_m=SHOULDER)
    with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=10) as c:
        for lag in (51, 2 ** 32 - 1):
            with pytest.raises(ArmPoseRpcError) as info:
                list(c.track(CAM, [one], lag_frames=lag))
            assert info.value.code == grpc.StatusCode.INVALID_ARGUMENT
            assert [f for f, _ in info.value.field_violations] == ["config.lag_frames"]
        assert sum(int(a.is_final.sum()) for a in c.track(CAM, [one], lag_frames=50)) == 1
        t = np.arange(60_001) / 30
        with pytest.raises(ArmPoseRpcError) as info:
            c.check_motion(t, np.zeros((t.size, 4)))
        assert info.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED and "max_motion_frames" in info.value.message
        # With covariances a BEST_ONLY answer of 12,000 frames (~400 B each) exceeds 4 MiB and is
        # refused before the work; without them (~260 B each) it is served.
        n = 12_000
        with pytest.raises(ArmPoseRpcError) as info:
            c.solve_batch(CAM, np.full((n, 2), 900.0), np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER,
                          best_only=True, options=SolveOptions(covariance=True))
        assert info.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED and "max_message_bytes" in info.value.message
        ok = c.solve_batch(CAM, np.full((n, 2), 900.0), np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER,
                           best_only=True)
        assert ok.n == n


def test_check_motion_past_its_deadline_stops():
    """A 50,000-frame CheckMotion (about 3 s of work) with a 0.2 s deadline ends with
    DEADLINE_EXCEEDED soon after the deadline, and its work stops: the server's only
    solver thread is free again at once (a stuck work would hold it for seconds)."""
    server, port = create_server("127.0.0.1:0", max_workers=1, warm=False)
    t = np.arange(50_000) / 30
    q = np.tile([3.6, 1.3, 1.57, 1.2], (t.size, 1)) + np.sin(t)[:, None] * 0.1
    try:
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=30) as c:
            start = time.perf_counter()
            with pytest.raises(ArmPoseRpcError) as info:
                c.check_motion(t, q, timeout_s=0.2)
            assert info.value.code == grpc.StatusCode.DEADLINE_EXCEEDED
            assert time.perf_counter() - start < 2.0
            free = time.perf_counter()
            server.servicer.worker.pool.submit(lambda: None).result(10)
            waited = time.perf_counter() - free
            assert waited < 1.0, f"the solver thread was busy for {waited:.2f} s after the deadline"
            assert c.check_motion(t[:10], q[:10]).velocity_rad_s.shape == (10, 4)
    finally:
        stop(server, 0.5)


def _answer_size(servicer, request) -> int:
    data = request.SerializeToString()
    return len(asyncio.run(servicer.SolveBatch(data, _Ctx())).SerializeToString())


class _Ctx:
    def time_remaining(self):
        return None


@pytest.mark.parametrize("best, covariance, packed", [(True, False, False), (False, False, False),
                                                      (True, True, False), (False, True, True)])
def test_answer_bound_holds_and_is_tight(best, covariance, packed):
    """The size computed before the work bounds the real answer (also with bad frames and
    covariances) and, apart from the room kept for FrameErrors, is within 5 % + 2 kB of
    it (the former estimate ignored covariances and refused the documented maximum)."""
    from armpose.service.servicer import ArmPoseServicer
    from armpose_client.client import _frames_proto
    from armpose_proto.v1 import types_pb2 as pb

    servicer = ArmPoseServicer()
    rng = np.random.default_rng(1)
    for n in (1, 37, 1000):
        elbow = rng.normal([900, 700], 20, (n, 2))
        elbow[rng.random(n) < 0.1] = np.nan
        req = api.SolveBatchRequest(camera=CAM.to_proto(), selection=pb.CANDIDATE_SELECTION_BEST_ONLY if best else 0,
                                    response_encoding=pb.ARRAY_ENCODING_PACKED if packed else 0)
        req.options.covariance = covariance
        _frames_proto(req.frames, elbow_px=elbow, wrist_px=rng.normal([880, 860], 40, (n, 2)),
                      shoulder_in_camera_m=SHOULDER)
        size = _answer_size(servicer, req)
        bound = lm.batch_answer_bytes(n, 1 if best else 4, covariance, servicer.limits.max_frame_errors)
        assert size <= bound
        if not packed:
            reserved = min(n, servicer.limits.max_frame_errors) * lm.FRAME_ERROR_BYTES  # for the errors
            assert bound - reserved <= 1.05 * size + 2048


def test_documented_maximum_batch_passes_the_size_check():
    """200,000 frames with BEST_ONLY (the documented maximum) fit the default 64 MiB."""
    limits = ServiceLimits()
    bound = lm.batch_answer_bytes(limits.max_batch_frames, 1, False, limits.max_frame_errors)
    assert bound <= limits.max_message_bytes
    assert lm.batch_answer_bytes(limits.max_batch_frames, 1, True, limits.max_frame_errors) > limits.max_message_bytes


def test_reflection_switchable_and_no_paths_in_answers():
    from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

    def services(port: int):
        with grpc.insecure_channel(f"127.0.0.1:{port}") as channel:
            stub = reflection_pb2_grpc.ServerReflectionStub(channel)
            request = reflection_pb2.ServerReflectionRequest(list_services="")
            answer = next(iter(stub.ServerReflectionInfo(iter([request]), timeout=5)))
            return {s.name for s in answer.list_services_response.service}

    on, port_on = create_server("127.0.0.1:0", warm=False)
    off, port_off = create_server("127.0.0.1:0", warm=False, reflection_enabled=False)
    try:
        assert "armpose.v1.ArmPose" in services(port_on)
        with pytest.raises(grpc.RpcError) as info:
            services(port_off)
        assert info.value.code() == grpc.StatusCode.UNIMPLEMENTED
        with ArmPoseClient(f"127.0.0.1:{port_on}", timeout_s=5) as c:
            source = c.stub.GetModel(api.GetModelRequest(), timeout=5).model.source
        assert source.endswith(".toml") and "/" not in source and "\\" not in source, source
    finally:
        stop(on, 0.2)
        stop(off, 0.2)


def _violation(call, *args) -> str:
    from google.rpc import error_details_pb2
    from grpc_status import rpc_status

    with pytest.raises(grpc.RpcError) as info:
        call(*args)
    assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT, info.value.details()
    bad = error_details_pb2.BadRequest()
    rpc_status.from_call(info.value).details[0].Unpack(bad)
    return bad.field_violations[0].field


def test_magnitudes_enums_and_field_paths():
    """Issue 13 items 4-5: huge finite values, unknown enum values, the exact paths."""
    import service_fuzz_cases as fc

    server, port = create_server("127.0.0.1:0", warm=False)
    try:
        with grpc.insecure_channel(f"127.0.0.1:{port}") as channel:
            stub = api_grpc.ArmPoseStub(channel)

            def frame(**changes):
                req = fc.base("SolveFrame")
                for path, value in changes.items():
                    msg = req
                    *parents, leaf = path.split(".")
                    for p in parents:
                        msg = getattr(msg, p)
                    setattr(msg, leaf, value)
                return req

            cases = [(dict(side=7), "side"), (dict(selection=9), "selection"),
                     (dict(**{"options.double_root_tol_m": 1e200}), "options.double_root_tol_m"),
                     (dict(upper_arm_m=1e200), "upper_arm_m"), (dict(**{"camera.fx_px": 1e-300}), "camera.fx_px"),
                     (dict(**{"elbow.u_px": 1e300}), "elbow")]
            for changes, field in cases:
                assert _violation(stub.SolveFrame, frame(**changes)) == field, changes
            config = fc.base("TrackSequence")
            config[0].config.camera.fx_px = -1.0
            assert _violation(lambda r: list(stub.TrackSequence(iter(r), timeout=5)), config) == "config.camera.fx_px"
            config = fc.base("TrackSequence")
            config[0].config.response_encoding = 5
            assert _violation(lambda r: list(stub.TrackSequence(iter(r), timeout=5)), config) == \
                "config.response_encoding"
            motion = fc.base("CheckMotion")
            t = np.arange(40) / 30
            t[3] = 1e308
            fc._array(motion.timestamps_s, t)
            assert _violation(stub.CheckMotion, motion) == "timestamps_s"  # not frames[3].timestamps_s
            t[3] = t[2]
            fc._array(motion.timestamps_s, t)
            assert _violation(stub.CheckMotion, motion) == "timestamps_s"
    finally:
        stop(server, 0.2)
