"""Three `armpose serve` replicas behind one round_robin client: unary calls spread over
all of them; one replica killed mid-run: unary calls succeed by retry, the stream on it
ends with UNAVAILABLE, the streams elsewhere and every other call complete."""

from __future__ import annotations

import json
import re
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import grpc
import numpy as np
import pytest

from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera
from armpose_client.balancing import IDEMPOTENT_METHODS, replicas_target, service_config
from server_procs import start_server

CAM = Camera(1400, 1400, 960, 540)
Q = [3.6, 1.3, 1.57, 1.2]
CHUNKS = 12


def _count(server, method: str, status: str = "OK") -> int:
    pattern = re.compile(rf"rpc={method} frames=\d+ status={status} ")
    return sum(1 for line in list(server.lines) if pattern.search(line))


def _slow_chunks(started: threading.Event):
    for i in range(CHUNKS):
        if i == 2:
            started.set()
        time.sleep(0.15)
        yield dict(elbow_px=[[900.0 + i, 700.0]], wrist_px=[[880.0, 860.0 + i]], timestamps_s=[i / 30],
                   shoulder_in_camera_m=[-0.1, 0.05, 2.5])


def test_round_robin_retry_and_streams_across_a_replica_kill():
    with ThreadPoolExecutor(3) as pool:
        servers = list(pool.map(lambda _: start_server(workers=4), range(3)))
    try:
        with ArmPoseClient.replicas([s.target for s in servers], timeout_s=20) as client:
            reference = client.forward_kinematics(Q)
            for _ in range(30):
                np.testing.assert_array_equal(client.forward_kinematics(Q)[1], reference[1])
            time.sleep(0.3)  # the log pump threads
            spread = [_count(s, "ForwardKinematics") for s in servers]
            assert sum(spread) == 31 and min(spread) >= 5, spread  # round_robin: ~10 each

            # Three streams (round_robin puts one on each replica), then replica 0 dies.
            outcomes: list[object] = [None] * 3
            started = [threading.Event() for _ in range(3)]

            def stream(k: int) -> None:
                try:
                    answers = list(client.track(CAM, _slow_chunks(started[k]), decoder="single"))
                    outcomes[k] = np.concatenate([a.frame_index[a.is_final] for a in answers]).tolist()
                except ArmPoseRpcError as exc:
                    outcomes[k] = exc.code

            threads = [threading.Thread(target=stream, args=(k,)) for k in range(3)]
            for th in threads:
                th.start()
            assert all(ev.wait(10) for ev in started)
            servers[0].proc.kill()
            unary_ok = 0
            for _ in range(40):  # during and after the kill: every call answered, by retry if needed
                np.testing.assert_array_equal(client.forward_kinematics(Q)[0], reference[0])
                unary_ok += 1
            for th in threads:
                th.join(20)
            assert unary_ok == 40
            failed = [o for o in outcomes if not isinstance(o, list)]
            done = [o for o in outcomes if isinstance(o, list)]
            assert failed == [grpc.StatusCode.UNAVAILABLE], outcomes
            assert all(o == list(range(CHUNKS)) for o in done), outcomes
            time.sleep(0.3)
            assert sum(_count(s, "TrackSequence") for s in servers[1:]) == 2, "the two other streams ran there"
            # After the kill every unary call was served by a survivor.
            assert sum(_count(s, "ForwardKinematics") for s in servers[1:]) >= 40 + sum(spread[1:])
    finally:
        for s in servers:
            s.stop()


def test_targets_and_service_config():
    assert replicas_target(["127.0.0.1:1", "127.0.0.1:2"]) == "ipv4:127.0.0.1:1,127.0.0.1:2"
    assert replicas_target(["[::1]:7"]) == "ipv6:[::1]:7"
    assert replicas_target("dns:///armpose:50051") == "dns:///armpose:50051"
    for bad in ([], ["127.0.0.1"], ["armpose:50051"], ["127.0.0.1:1", "[::1]:2"]):
        with pytest.raises(ValueError, match="replicas"):
            replicas_target(bad)
    config = json.loads(service_config())
    assert config["loadBalancingConfig"] == [{"round_robin": {}}]
    (method,) = config["methodConfig"]
    assert {n["method"] for n in method["name"]} == {*IDEMPOTENT_METHODS, "Check"}
    assert "TrackSequence" not in json.dumps(config), "a stream is never retried"
    assert method["retryPolicy"]["retryableStatusCodes"] == ["UNAVAILABLE"]
    with pytest.raises(ValueError, match="max_attempts"):
        service_config(max_attempts=6)


def test_idempotent_methods_are_the_unary_methods_of_the_proto():
    from armpose_proto.v1 import armpose_service_pb2

    service = armpose_service_pb2.DESCRIPTOR.services_by_name["ArmPose"]
    unary = {m.name for m in service.methods if not m.client_streaming and not m.server_streaming}
    assert unary == set(IDEMPOTENT_METHODS)
