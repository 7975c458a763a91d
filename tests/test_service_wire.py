"""The hand-encoded answers (armpose.service.wire) are byte for byte the protobuf
serialization of the message with the same content (SolveBatch, SolveFrame,
TrackSequence), and the SolveFrame fast path answers as the SolveRequest path."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from armpose import ArmPose, Frame, Shoulder, SolveRequest
from armpose.service import arrays as ar
from armpose.service import messages as mg
from armpose.service import wire
from armpose.service.servicer import ArmPoseServicer
from armpose_client.arrays import from_proto
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import types_pb2 as pb


class _Ctx:
    def time_remaining(self):
        return None


def _unary(servicer, method: str, req):
    """The answer object of a servicer method (wire.Wire or a message), no gRPC."""
    return asyncio.run(getattr(servicer, method)(req.SerializeToString(), _Ctx()))


def _stream(servicer, requests):
    async def messages():
        for r in requests:
            yield r.SerializeToString()

    async def run():
        return [a async for a in servicer.TrackSequence(messages(), _Ctx())]
    return asyncio.run(run())


def _batch_request(n: int, selection, bad=()):
    rng = np.random.default_rng(3)
    req = api_pb.SolveBatchRequest(selection=selection, response_encoding=pb.ARRAY_ENCODING_BYTES)
    req.camera.fx_px = req.camera.fy_px = 1400.0
    req.camera.cx_px, req.camera.cy_px = 960.0, 540.0
    elbow = rng.normal([900, 700], 20, (n, 2))
    wrist = rng.normal([880, 860], 40, (n, 2))
    for i in bad:
        elbow[i, 0] = np.nan
    ar.write_array(req.frames.elbow_px, elbow)
    ar.write_array(req.frames.wrist_px, wrist)
    ar.write_array(req.frames.shoulder_in_camera_m, np.array([-0.1, 0.05, 2.5]))
    return req


@pytest.mark.parametrize("selection", [pb.CANDIDATE_SELECTION_BEST_ONLY, pb.CANDIDATE_SELECTION_ALL])
@pytest.mark.parametrize("n, bad, chunk", [(1, (), 32768), (257, (0, 5, 256), 32768), (257, (0, 100, 256), 100)])
def test_wire_answer_equals_protobuf_answer(selection, n, bad, chunk):
    """Byte for byte, also when the batch is solved in chunks (the arrays' buffers of
    every chunk follow each other under one header)."""
    from armpose.service.limits import ServiceLimits
    from armpose.service.requests import PartCache
    from armpose.service.solving import read_setup, solve_message

    limits = ServiceLimits(chunk_frames=chunk)
    servicer = ArmPoseServicer(limits=limits)
    req = _batch_request(n, selection, bad)
    answer = _unary(servicer, "SolveBatch", req)
    data = answer.SerializeToString()
    assert answer.ByteSize() == len(data)
    # the reference: the whole batch solved at once, written through protobuf
    setup = read_setup(req, servicer.arm, PartCache())
    solution, errors, names = solve_message(servicer.arm, req.frames, setup, n)
    ref = api_pb.SolveBatchResponse(frame_count=n)
    ar.write_array(ref.status, ar.status_to_proto(solution.status))
    rows = np.arange(n)
    ar.fill_candidate_arrays(ref.candidates, ar.candidate_arrays(solution, rows, ar.ranked_slots(solution, rows, setup.k)),
                             setup.k, False)
    for err in errors:
        ar.error_to_proto(err, ref.errors.add(), names)
    assert data == ref.SerializeToString()
    assert len(api_pb.SolveBatchResponse.FromString(data).errors) == len(bad)


def test_wire_varint_and_empty_fields():
    assert wire._varint(0) == b"\x00" and wire._varint(300) == b"\xac\x02"
    assert wire._varint(2 ** 32 - 1) == b"\xff\xff\xff\xff\x0f"
    msg = pb.Float64Array.FromString(wire.array_wire(np.zeros((0, 1, 3)), "<f8").SerializeToString())
    assert list(msg.shape) == [0, 1, 3] and msg.data == b""
    for arr in (np.zeros((0, 1, 3)), np.arange(6.0).reshape(2, 3), np.array(2.5)):
        ref = pb.Float64Array()
        ar.write_array(ref, arr)
        assert wire.array_wire(arr, "<f8").SerializeToString() == ref.SerializeToString()


def _solve_frame(servicer, req, ref: api_pb.SolveFrameResponse | None = None) -> api_pb.SolveFrameResponse:
    answer = _unary(servicer, "SolveFrame", req)
    data = answer.SerializeToString()
    assert answer.ByteSize() == len(data)
    if ref is not None:
        assert data == ref.SerializeToString(), "byte for byte as protobuf"
    return api_pb.SolveFrameResponse.FromString(data)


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
    resp = _solve_frame(servicer, req)
    lib = arm.solve(SolveRequest(mg.camera_from_proto(req.camera),
                                 [Frame(np.array([900.0, 700.0]), np.array([880.0, 860.0]), shoulder,
                                        elbow_confidence=0.9)], upper_arm_m=0.3, forearm_m=0.27))[0]
    assert resp.status == int(lib.status) + 1
    assert len(resp.candidates) == len(lib.candidates)
    for got, want in zip(resp.candidates, lib.candidates):
        ref = pb.Candidate()
        mg.candidate_to_proto(want, ref)
        assert got == ref


@pytest.mark.parametrize("covariance", [False, True])
@pytest.mark.parametrize("selection", [pb.CANDIDATE_SELECTION_BEST_ONLY, pb.CANDIDATE_SELECTION_ALL])
def test_solve_frame_wire_answer_equals_protobuf_answer(selection, covariance):
    """Random frames (flags of one and two varint bytes, no candidate, covariances):
    the hand-encoded answer parses as the message built from the library's candidates."""
    from armpose import SolveOptions

    arm = ArmPose()
    servicer = ArmPoseServicer(arm)
    rng = np.random.default_rng(5)
    seen_flags = set()
    for _ in range(60):
        req = api_pb.SolveFrameRequest(selection=selection, upper_arm_m=0.3, forearm_m=0.27)
        req.camera.fx_px = req.camera.fy_px = 1400.0
        req.camera.cx_px, req.camera.cy_px = 960.0, 540.0
        req.options.covariance = covariance
        elbow, wrist = rng.normal([900, 700], 30), rng.normal([880, 860], 60)
        req.elbow.u_px, req.elbow.v_px = elbow
        req.wrist.u_px, req.wrist.v_px = wrist
        p = req.shoulder.position_in_camera_m
        p.x, p.y, p.z = -0.1, 0.05, 2.5
        lib = arm.solve(SolveRequest(mg.camera_from_proto(req.camera), [Frame(
            elbow, wrist, Shoulder("position", position_in_camera_m=np.array([-0.1, 0.05, 2.5])))],
            upper_arm_m=0.3, forearm_m=0.27, options=SolveOptions(covariance=covariance)))[0]
        ref = api_pb.SolveFrameResponse(status=int(lib.status) + 1)
        k = 1 if selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4
        for want in lib.candidates[:k]:
            mg.candidate_to_proto(want, ref.candidates.add())
            seen_flags.add(want.flags >= 128)
        assert _solve_frame(servicer, req, ref) == ref
    assert seen_flags == {False, True}


@pytest.mark.parametrize("decoder, lag", [("single", 0), ("viterbi", 3)])
@pytest.mark.parametrize("selection", [pb.CANDIDATE_SELECTION_BEST_ONLY, pb.CANDIDATE_SELECTION_ALL])
def test_track_wire_answers_equal_protobuf_answers(selection, decoder, lag):
    """TrackSequence answers with raw-bytes arrays (hand-encoded) hold the same values as
    the packed ones (built through protobuf): session info, rows, candidates, errors."""
    rng = np.random.default_rng(7)
    elbow = rng.normal([900, 700], 20, (50, 2))
    wrist = rng.normal([880, 860], 40, (50, 2))
    elbow[[3, 31]] = np.nan

    def answers(encoding):
        config = api_pb.TrackConfig(decoder=decoder, lag_frames=lag, selection=selection, response_encoding=encoding)
        config.camera.fx_px = config.camera.fy_px = 1400.0
        config.camera.cx_px, config.camera.cy_px = 960.0, 540.0
        requests = [api_pb.TrackSequenceRequest(config=config)]
        for a, b in ((0, 20), (20, 20), (20, 50)):  # the middle message holds no frames
            req = api_pb.TrackSequenceRequest()
            if b > a:
                ar.write_array(req.frames.elbow_px, elbow[a:b])
                ar.write_array(req.frames.wrist_px, wrist[a:b])
                ar.write_array(req.frames.shoulder_in_camera_m, np.array([-0.1, 0.05, 2.5]))
                ar.write_array(req.frames.timestamps_s, np.arange(a, b) / 30)
            requests.append(req)
        out = []
        for a in _stream(ArmPoseServicer(), requests):
            data = a.SerializeToString()
            msg = api_pb.TrackSequenceResponse.FromString(data)
            # canonical bytes: protobuf writes the parsed message back identically
            assert msg.SerializeToString() == data
            out.append(msg)
        return out

    got, want = answers(pb.ARRAY_ENCODING_BYTES), answers(pb.ARRAY_ENCODING_PACKED)
    assert len(got) == len(want) == 5
    for g, w in zip(got, want):
        assert g.session == w.session and list(g.errors) == list(w.errors)
        for name in ("frame_index", "timestamps_s", "is_final", "status", "chosen_slot"):
            np.testing.assert_array_equal(from_proto(getattr(g, name)), from_proto(getattr(w, name)), name)
        assert g.candidates.candidates_per_frame == w.candidates.candidates_per_frame
        for f in pb.CandidateArrays.DESCRIPTOR.fields:
            if f.message_type is not None:
                np.testing.assert_array_equal(from_proto(getattr(g.candidates, f.name)),
                                              from_proto(getattr(w.candidates, f.name)), f.name)
    assert got[0].session.decoder and sum(len(a.errors) for a in got) == 2
    assert sum(int(from_proto(a.is_final).sum()) for a in got) == 50
