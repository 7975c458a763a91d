"""Shutdown of ``armpose serve`` (issue 13): NOT_SERVING first, a drain window, in-flight
calls finish within the grace, then cancel; the process exits within grace + 1 s, also
after undecodable messages (20 runs in a row)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import grpc
import numpy as np
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera
from armpose_proto.v1 import armpose_service_pb2 as api

CAM = Camera(1400, 1400, 960, 540)
SHOULDER = [-0.1, 0.05, 2.5]
CONFIG = api.TrackSequenceRequest(config=api.TrackConfig(camera=CAM.to_proto())).SerializeToString()


class Serve:
    """``armpose serve`` in a child process on an ephemeral port (log read to the end)."""

    def __init__(self, *flags: str) -> None:
        env = dict(os.environ, ARMPOSE_LOG_LEVEL="INFO")
        self.proc = subprocess.Popen([sys.executable, "-m", "armpose.cli", "serve", "--port", "0", *flags], env=env,
                                     stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        while not (m := re.search(r"listening on [\d.]+:(\d+)", line := self.proc.stderr.readline())):
            assert line, "".join(self.lines)
            self.lines.append(line)
        self.port = int(m.group(1))
        self.reader = threading.Thread(target=lambda: self.lines.extend(self.proc.stderr), daemon=True)
        self.reader.start()

    def sigterm_and_wait(self, timeout: float) -> float:
        """Send SIGTERM; the seconds until the process exited (asserts exit code 0)."""
        start = time.perf_counter()
        self.proc.send_signal(signal.SIGTERM)
        assert self.proc.wait(timeout) == 0
        self.reader.join(5)
        return time.perf_counter() - start

    def log(self) -> str:
        return "".join(self.lines)

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)


def _raw_stream(channel, messages, timeout=5):
    return list(channel.stream_stream("/armpose.v1.ArmPose/TrackSequence")(iter(messages), timeout=timeout))


def _one_run(_: int) -> tuple[float, str]:
    """One server: an undecodable stream message and an undecodable unary request, an
    idle stream left open, then SIGTERM. Returns (seconds to exit, log)."""
    serve = Serve("--grace-s", "1", "--drain-s", "0.2")
    try:
        with grpc.insecure_channel(f"127.0.0.1:{serve.port}") as channel:
            for messages in ([CONFIG, b"\xff\xff\xff"], [b"\x0a\x05\x0a"]):
                with pytest.raises(grpc.RpcError) as info:
                    _raw_stream(channel, messages)
                assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT, info.value.details()
            with pytest.raises(grpc.RpcError) as info:
                channel.unary_unary("/armpose.v1.ArmPose/SolveFrame")(b"\x08", timeout=5)
            assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT
            release = threading.Event()

            def idle():
                yield CONFIG
                release.wait(10)

            idle_call = channel.stream_stream("/armpose.v1.ArmPose/TrackSequence")(idle(), timeout=10)
            next(idle_call)  # the stream is open on the server
            seconds = serve.sigterm_and_wait(10)
            release.set()
        return seconds, serve.log()
    finally:
        serve.kill()


def test_sigterm_after_undecodable_messages_exits_within_grace_20_runs():
    with ThreadPoolExecutor(5) as pool:  # five servers at a time: 20 runs in ~4 start-up times
        runs = list(pool.map(_one_run, range(20)))
    for seconds, log in runs:
        assert seconds < 1.0 + 1.0, f"exit took {seconds:.2f} s (grace 1 s)"
        assert "Traceback" not in log, log
        bad = [line for line in log.splitlines() if "status=INVALID_ARGUMENT" in line]
        assert len(bad) == 3, log  # one line per undecodable call
        assert all("is not a valid armpose.v1." in line for line in bad), bad
    print("exit after SIGTERM [s]: max %.2f, median %.2f" % (max(s for s, _ in runs),
                                                             float(np.median([s for s, _ in runs]))))


def test_sigterm_under_load_drains():
    """Under load: NOT_SERVING at once, calls still served during the drain window, then
    refused (UNAVAILABLE); the in-flight stream runs to its end; exit 0 within grace + 1 s."""
    serve = Serve("--grace-s", "6", "--drain-s", "1.5")
    try:
        target = f"127.0.0.1:{serve.port}"
        frames = 30

        def chunks():
            for i in range(frames):
                time.sleep(0.1)
                yield dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[i / 30],
                           shoulder_in_camera_m=SHOULDER)

        out: dict = {}
        stop_load = threading.Event()

        def stream():
            with ArmPoseClient(target, timeout_s=20) as c:
                out["finals"] = [int(f) for a in c.track(CAM, chunks(), decoder="single") for f in a.frame_index]

        def load():
            with ArmPoseClient(target, timeout_s=5) as c:
                while not stop_load.is_set():
                    try:
                        c.solve_batch(CAM, np.full((2000, 2), 900.0), np.full((2000, 2), 880.0),
                                      shoulder_in_camera_m=SHOULDER, best_only=True)
                    except ArmPoseRpcError as err:
                        out.setdefault("load_errors", set()).add(err.code)

        threads = [threading.Thread(target=stream), threading.Thread(target=load)]
        for th in threads:
            th.start()
        time.sleep(0.5)
        start = time.perf_counter()
        serve.proc.send_signal(signal.SIGTERM)
        with grpc.insecure_channel(target) as channel:
            health = health_pb2_grpc.HealthStub(channel)
            while health.Check(health_pb2.HealthCheckRequest(), timeout=2).status == \
                    health_pb2.HealthCheckResponse.SERVING:
                assert time.perf_counter() - start < 1.0, "NOT_SERVING at once"
            with ArmPoseClient(target, timeout_s=2) as c:
                assert c.forward_kinematics([3.6, 1.3, 1.57, 1.2])[0].shape == (3,), "served while draining"
                time.sleep(max(0.0, 1.5 + 0.3 - (time.perf_counter() - start)))
                with pytest.raises(ArmPoseRpcError) as info:
                    c.forward_kinematics([3.6, 1.3, 1.57, 1.2])
                assert info.value.code == grpc.StatusCode.UNAVAILABLE, "refused after the drain window"
        assert serve.proc.wait(6 + 1) == 0
        seconds = time.perf_counter() - start
        stop_load.set()
        for th in threads:
            th.join(10)
        assert out["finals"] == list(range(frames)), "the in-flight stream ran to its end"
        assert seconds < 6 + 1
        assert "Traceback" not in serve.log()
    finally:
        stop_load.set()
        serve.kill()
