"""`armpose serve` as a process (flags, environment, SIGTERM) and graceful shutdown with
a call in flight."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

import grpc
import numpy as np
import pytest

from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera

CAM = Camera(1400, 1400, 960, 540)


def test_serve_process_env_and_sigterm():
    env = dict(os.environ, ARMPOSE_PORT="0", ARMPOSE_WORKERS="2", ARMPOSE_LOG_LEVEL="INFO")
    proc = subprocess.Popen([sys.executable, "-m", "armpose.cli", "serve", "--grace-s", "1"], env=env,
                            stderr=subprocess.PIPE, text=True)
    try:
        lines = []  # log lines (the kernels' warm-up) may come first
        while not (match := re.search(r"listening on ([\d.]+):(\d+)", line := proc.stderr.readline())):
            assert line and len(lines) < 20, lines
            lines.append(line)
        assert any("kernels warmed up" in x for x in lines), lines
        with ArmPoseClient(f"127.0.0.1:{match.group(2)}", timeout_s=10) as client:
            assert client.health() == "SERVING"
            assert client.forward_kinematics([3.6, 1.3, 1.57, 1.2])[0].shape == (3,)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(15) == 0
        log = proc.stderr.read()
        assert re.search(r"rpc=ForwardKinematics frames=0 status=OK time_ms=", log), log
        assert "stopped" in log
    finally:
        if proc.poll() is None:
            proc.kill()


def test_graceful_stop_lets_in_flight_stream_finish():
    from armpose.service import create_server, stop

    server, port = create_server("127.0.0.1:0", max_workers=4)
    started = threading.Event()

    def chunks():
        for i in range(6):
            if i == 1:
                started.set()
            time.sleep(0.1)
            yield dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[float(i)],
                       shoulder_in_camera_m=[-0.1, 0.05, 2.5])

    with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=10) as client:
        out = {}
        th = threading.Thread(target=lambda: out.setdefault("r", list(client.track(CAM, chunks(), decoder="single"))))
        th.start()
        assert started.wait(5)
        stopper = threading.Thread(target=stop, args=(server, 5.0))
        stopper.start()
        time.sleep(0.1)
        with pytest.raises(ArmPoseRpcError) as info:
            client.solve_batch(CAM, np.full((1, 2), 900.0), np.full((1, 2), 880.0),
                               shoulder_in_camera_m=[-0.1, 0.05, 2.5], timeout_s=2)
        assert info.value.code == grpc.StatusCode.UNAVAILABLE
        th.join(10)
        stopper.join(10)
        finals = np.concatenate([a.frame_index[a.is_final] for a in out["r"]])
        assert list(finals) == list(range(6)), "the in-flight stream ran to its end"
