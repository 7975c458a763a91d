"""The hand-encoded SolveBatch answer (armpose.service.convert.Wire) parses as the
protobuf-built message, and the SolveFrame fast path answers as the SolveRequest path."""

from __future__ import annotations

import numpy as np
import pytest

from armpose import ArmPose, Frame, Shoulder, SolveRequest
from armpose.service import convert as cv
from armpose.service.servicer import ArmPoseServicer
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import types_pb2 as pb


class _Ctx:
    def time_remaining(self):
        return None

    def is_active(self):
        return True


def _batch_request(n: int, selection, bad=()):
    rng = np.random.default_rng(3)
    req = api_pb.SolveBatchRequest(selection=selection, response_encoding=pb.ARRAY_ENCODING_BYTES)
    req.camera.fx_px = req.camera.fy_px = 1400.0
    req.camera.cx_px, req.camera.cy_px = 960.0, 540.0
    elbow = rng.normal([900, 700], 20, (n, 2))
    wrist = rng.normal([880, 860], 40, (n, 2))
    for i in bad:
        elbow[i, 0] = np.nan
    cv.write_array(req.frames.elbow_px, elbow)
    cv.write_array(req.frames.wrist_px, wrist)
    cv.write_array(req.frames.shoulder_in_camera_m, np.array([-0.1, 0.05, 2.5]))
    return req


@pytest.mark.parametrize("selection", [pb.CANDIDATE_SELECTION_BEST_ONLY, pb.CANDIDATE_SELECTION_ALL])
@pytest.mark.parametrize("n, bad", [(1, ()), (257, (0, 5, 256))])
def test_wire_answer_equals_protobuf_answer(selection, n, bad):
    servicer = ArmPoseServicer()
    req = _batch_request(n, selection, bad)
    wire = ArmPoseServicer.SolveBatch.__wrapped__(servicer, req, _Ctx(), type("C", (), {"frames": 0,
                                                  "check_deadline": lambda self: None})())
    got = api_pb.SolveBatchResponse.FromString(wire.SerializeToString())
    assert wire.ByteSize() == len(wire.SerializeToString())
    # the reference: the same arrays written through protobuf
    solution, errors, names = servicer._solve_arrays(req.frames, cv.camera_from_proto(req.camera), "right",
                                                     cv.options_from_proto(req.options), n, None, None, None)
    k = 1 if selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4
    ref = api_pb.SolveBatchResponse(frame_count=n)
    cv.write_array(ref.status, cv.status_to_proto(solution.status))
    rows = np.arange(n)
    cv.fill_candidate_arrays(ref.candidates, cv.candidate_arrays(solution, rows, cv.ranked_slots(solution, rows, k)),
                             k, False)
    for err in errors:
        cv.error_to_proto(err, ref.errors.add(), names)
    assert got == ref
    assert len(got.errors) == len(bad)


def test_wire_varint_and_empty_fields():
    assert cv._varint(0) == b"\x00" and cv._varint(300) == b"\xac\x02"
    msg = pb.Float64Array.FromString(cv.array_wire(np.zeros((0, 1, 3)), "<f8").SerializeToString())
    assert list(msg.shape) == [0, 1, 3] and msg.data == b""


@pytest.mark.parametrize("mode", ["position", "depth", "scale_free"])
def test_solve_frame_fast_path_matches_library(mode):
    arm = ArmPose()
    servicer = ArmPoseServicer(arm)
    req = api_pb.SolveFrameRequest(selection=pb.CANDIDATE_SELECTION_ALL, upper_arm_m=0.3, forearm_m=0.27)
    req.camera.fx_px = req.camera.fy_px = 1400.0
    req.camera.cx_px, req.camera.cy_px = 960.0, 540.0
    req.elbow.u_px, req.elbow.v_px, req.elbow.confidence = 900.0, 700.0, 0.9
    req.wrist.u_px, req.wrist.v_px = 880.0, 860.0
    if mode == "position":
        p = req.shoulder.position_in_camera_m
        p.x, p.y, p.z = -0.1, 0.05, 2.5
        shoulder = Shoulder("position", position_in_camera_m=np.array([-0.1, 0.05, 2.5]))
    elif mode == "depth":
        req.shoulder.depth.u_px, req.shoulder.depth.v_px, req.shoulder.depth.depth_m = 920.0, 560.0, 2.5
        shoulder = Shoulder("depth", pixel_px=np.array([920.0, 560.0]), depth_m=2.5)
    else:
        req.shoulder.scale_free.u_px, req.shoulder.scale_free.v_px = 920.0, 560.0
        shoulder = Shoulder("scale_free", pixel_px=np.array([920.0, 560.0]))
    call = type("C", (), {"frames": 0})()
    resp = ArmPoseServicer.SolveFrame.__wrapped__(servicer, req, _Ctx(), call)
    lib = arm.solve(SolveRequest(cv.camera_from_proto(req.camera),
                                 [Frame(np.array([900.0, 700.0]), np.array([880.0, 860.0]), shoulder,
                                        elbow_confidence=0.9)], upper_arm_m=0.3, forearm_m=0.27))[0]
    assert resp.status == int(lib.status) + 1
    assert len(resp.candidates) == len(lib.candidates)
    for got, want in zip(resp.candidates, lib.candidates):
        ref = pb.Candidate()
        cv.candidate_to_proto(want, ref)
        assert got == ref
