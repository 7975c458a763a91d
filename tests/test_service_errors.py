"""Every error path of the service: status codes, BadRequest field paths, size limits,
deadlines, unknown methods, and no stack trace sent to a client."""

from __future__ import annotations

import time

import grpc
import numpy as np
import pytest
from google.rpc import error_details_pb2
from grpc_status import rpc_status

from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera
from armpose_proto.v1 import armpose_service_pb2 as api
from armpose_proto.v1 import armpose_service_pb2_grpc as api_grpc
from test_service_support import client, server_port  # noqa: F401 - fixtures

CAM = Camera(1400, 1400, 960, 540)
SHOULDER = [-0.1, 0.05, 2.5]


def _fails(code: grpc.StatusCode, field: str | None, fn, *args, **kwargs) -> ArmPoseRpcError:
    with pytest.raises(ArmPoseRpcError) as info:
        fn(*args, **kwargs)
    err = info.value
    assert err.code == code, f"expected {code.name}, got {err.code.name}: {err.message}"
    if field is not None:
        assert [f for f, _ in err.field_violations] == [field], err.field_violations
    assert "Traceback" not in err.message
    return err


@pytest.mark.parametrize("kwargs, field", [
    (dict(elbow_px=[900, np.nan]), "elbow"),
    (dict(wrist_px=[np.inf, 1]), "wrist"),
    (dict(elbow_confidence=2.0), "elbow.confidence"),
    (dict(upper_arm_m=-0.3), "upper_arm_m"),
    (dict(shoulder_in_camera_m=None, shoulder_px=[900, 500], shoulder_depth_m=-2.0), "shoulder.depth.depth_m"),
    (dict(shoulder_in_camera_m=[0, 0, -1.0]), "shoulder"),
    (dict(rotation_camera_body=np.eye(3) * 2), "rotation_camera_body.row_major"),
    (dict(camera=Camera(-1, 1400, 960, 540)), "camera.fx_px"),
    (dict(camera=Camera(1400, 1400, 960, 540, distortion=(0.1,))), "camera.distortion"),
])
def test_solve_frame_invalid_argument_names_the_field(client, kwargs, field):
    args = dict(camera=CAM, elbow_px=[900, 700], wrist_px=[880, 860], shoulder_in_camera_m=SHOULDER)
    args.update(kwargs)
    _fails(grpc.StatusCode.INVALID_ARGUMENT, field, client.solve_frame, args.pop("camera"), args.pop("elbow_px"),
           args.pop("wrist_px"), **args)


def test_solve_frame_missing_parts(server_port):
    with grpc.insecure_channel(f"127.0.0.1:{server_port}") as channel:
        stub = api_grpc.ArmPoseStub(channel)
        for request, field in ((api.SolveFrameRequest(), "camera"),
                               (api.SolveFrameRequest(camera=CAM.to_proto()), "elbow"),
                               (api.SolveFrameRequest(camera=CAM.to_proto(), elbow={}, wrist={}), "shoulder")):
            with pytest.raises(grpc.RpcError) as info:
                stub.SolveFrame(request, timeout=5)
            assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT
            status = rpc_status.from_call(info.value)
            bad = error_details_pb2.BadRequest()
            assert status.details[0].Unpack(bad)
            assert bad.field_violations[0].field == field


@pytest.mark.parametrize("kwargs, field", [
    (dict(wrist_px=np.zeros((3, 2))), "frames.wrist_px.shape"),
    (dict(shoulder_in_camera_m=np.zeros((4, 3))), "frames.shoulder_in_camera_m.shape"),
    (dict(shoulder_in_camera_m=None), "frames.shoulder_in_camera_m"),
    (dict(upper_arm_m=np.ones(2)), "frames.upper_arm_m.shape"),
])
def test_solve_batch_request_wide_errors(client, kwargs, field):
    args = dict(elbow_px=np.full((5, 2), 900.0), wrist_px=np.full((5, 2), 880.0), shoulder_in_camera_m=SHOULDER)
    args.update(kwargs)
    _fails(grpc.StatusCode.INVALID_ARGUMENT, field, client.solve_batch, CAM, args.pop("elbow_px"),
           args.pop("wrist_px"), **args)


def test_size_limits_resource_exhausted(client):
    # The fixture server allows 5000 frames and 4 MiB messages.
    n = 5001
    _fails(grpc.StatusCode.RESOURCE_EXHAUSTED, None, client.solve_batch, CAM, np.full((n, 2), 900.0),
           np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER)
    # 4000 frames x 4 candidates would not fit in 4 MiB; the best candidate alone does.
    n = 4000
    err = _fails(grpc.StatusCode.RESOURCE_EXHAUSTED, None, client.solve_batch, CAM, np.full((n, 2), 900.0),
                 np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER)
    assert "BEST_ONLY" in err.message
    ok = client.solve_batch(CAM, np.full((n, 2), 900.0), np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER,
                            best_only=True)
    assert ok.n == n
    # A request above the 4 MiB message limit is refused by gRPC itself, before parsing.
    n = 300_000  # 4.8 MB of elbow pixels
    err = _fails(grpc.StatusCode.RESOURCE_EXHAUSTED, None, client.solve_batch, CAM, np.full((n, 2), 900.0),
                 np.full((n, 2), 880.0), shoulder_in_camera_m=SHOULDER, best_only=True)
    assert "max_batch_frames" not in err.message, err.message


def test_unknown_method_is_unimplemented(server_port):
    with grpc.insecure_channel(f"127.0.0.1:{server_port}") as channel:
        call = channel.unary_unary("/armpose.v1.ArmPose/NoSuchCall")
        with pytest.raises(grpc.RpcError) as info:
            call(b"", timeout=5)
        assert info.value.code() == grpc.StatusCode.UNIMPLEMENTED


def test_deadlines(client):
    _fails(grpc.StatusCode.DEADLINE_EXCEEDED, None, client.solve_batch, CAM, np.full((4000, 2), 900.0),
           np.full((4000, 2), 880.0), shoulder_in_camera_m=SHOULDER, best_only=True, timeout_s=1e-4)

    def slow_chunks():
        for i in range(20):
            time.sleep(0.1)
            yield dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[float(i)],
                       shoulder_in_camera_m=SHOULDER)

    start = time.perf_counter()
    _fails(grpc.StatusCode.DEADLINE_EXCEEDED, None, lambda: list(client.track(CAM, slow_chunks(), timeout_s=0.5)))
    assert time.perf_counter() - start < 1.9, "the stream stopped at its deadline"


def test_track_sequence_errors(client, server_port):
    one = dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]], timestamps_s=[0.0], shoulder_in_camera_m=SHOULDER)
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "config.decoder", lambda: list(client.track(CAM, [one], decoder="magic")))
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "config.decoder", lambda: list(client.track(CAM, [one], decoder="greedy")))
    again = dict(one, timestamps_s=[0.0])
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "frames.timestamps_s[0]", lambda: list(client.track(CAM, [one, again])))
    no_times = {k: v for k, v in one.items() if k != "timestamps_s"}
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "frames.timestamps_s", lambda: list(client.track(CAM, [no_times])))
    with grpc.insecure_channel(f"127.0.0.1:{server_port}") as channel:
        stub = api_grpc.ArmPoseStub(channel)
        config = api.TrackConfig(camera=CAM.to_proto())
        for requests, field in (([api.TrackSequenceRequest()], "config"),
                                ([api.TrackSequenceRequest(config=config), api.TrackSequenceRequest(config=config)],
                                 "config"),
                                ([api.TrackSequenceRequest(config=api.TrackConfig())], "config.camera")):
            with pytest.raises(grpc.RpcError) as info:
                list(stub.TrackSequence(iter(requests), timeout=5))
            assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT
            bad = error_details_pb2.BadRequest()
            rpc_status.from_call(info.value).details[0].Unpack(bad)
            assert bad.field_violations[0].field == field


def test_track_sequence_bad_frame_does_not_end_the_stream(client):
    chunk = dict(elbow_px=[[900.0, 700.0], [np.nan, 1.0], [900.0, 700.0]], wrist_px=[[880.0, 860.0]] * 3,
                 timestamps_s=[0.0, 0.1, 0.2], shoulder_in_camera_m=SHOULDER)
    later = dict(chunk, elbow_px=[[900.0, 700.0]] * 3, timestamps_s=[0.3, 0.4, 0.5])
    answers = list(client.track(CAM, [chunk, later], lag_frames=1))
    errors = [e for a in answers for e in a.errors]
    assert [(e.frame_index, e.field) for e in errors] == [(1, "elbow_px")]
    finals = np.concatenate([a.frame_index[a.is_final] for a in answers])
    assert list(finals) == list(range(6))


def test_other_calls_invalid_argument(client):
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "joint_angles_rad", client.forward_kinematics, [1.0, 2.0])
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "joint_angles_rad", client.jacobian, [1.0, 2.0, np.nan, 0.0])
    _fails(grpc.StatusCode.INVALID_ARGUMENT, "upper_arm_m", client.forward_kinematics, [1.0] * 4, upper_arm_m=0.0)
    try:
        import armpose.motion  # noqa: F401
    except ImportError:
        return
    t = np.arange(10) / 30.0
    with pytest.raises(ArmPoseRpcError) as info:
        client.check_motion(t[::-1], np.zeros((10, 4)))
    assert info.value.code == grpc.StatusCode.INVALID_ARGUMENT and info.value.field_violations
    with pytest.raises(ArmPoseRpcError) as info:
        client.check_motion(t)
    assert info.value.code == grpc.StatusCode.INVALID_ARGUMENT


def test_internal_errors_send_no_trace(caplog):
    from armpose import ArmPose
    from armpose.service import create_server, stop

    class Broken(ArmPose):
        def solve_arrays(self, *args, **kwargs):
            raise RuntimeError("secret internal detail")

    server, port = create_server("127.0.0.1:0", model=Broken(), max_workers=2)
    try:
        with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=5) as c:
            err = _fails(grpc.StatusCode.INTERNAL, None, c.solve_batch, CAM, np.full((2, 2), 900.0),
                         np.full((2, 2), 880.0), shoulder_in_camera_m=SHOULDER)
        assert "secret" not in err.message and "RuntimeError" not in err.message
        assert "secret internal detail" in caplog.text, "the trace is logged on the server"
    finally:
        stop(server, 0.1)


def test_graceful_shutdown_refuses_new_calls():
    from armpose.service import create_server, stop

    server, port = create_server("127.0.0.1:0", max_workers=2)
    with ArmPoseClient(f"127.0.0.1:{port}", timeout_s=2) as c:
        assert c.health() == "SERVING"
        stop(server, 0.5)
        with pytest.raises(ArmPoseRpcError) as info:
            c.health()
        assert info.value.code == grpc.StatusCode.UNAVAILABLE
