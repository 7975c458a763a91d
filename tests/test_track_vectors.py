"""The shared TrackBody vectors (tests/vectors/track_body, made by tools/gen_track_vectors.py).

Each vector is a ``TrackBodyRequest`` in proto3 JSON and either the server's answer with
tolerances or the INVALID_ARGUMENT field it names. Here: the Python client writes exactly
the committed request; a live server (127.0.0.1, port 0) answers it within the
tolerances (or refuses it naming the field); the answers recomputed in process from the
committed requests are within the tolerances of the committed ones (the vectors are up to
date: else ``python tools/gen_track_vectors.py``); and the comparison sees the mistakes a
client could make (a side, a frame, a transposed rotation). The C++ and Go clients read
the same files (client/cpp/tests/track_vectors_test.cpp, client/go/armpose/track_vectors_test.go).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import load_tool
from test_service_support import client, server_port  # noqa: F401 - fixtures

REPO = Path(__file__).resolve().parents[1]
VECTORS = REPO / "tests" / "vectors" / "track_body"
INDEX = json.loads((VECTORS / "index.json").read_text(encoding="utf-8"))
NAMES = [e["name"] for e in INDEX["vectors"]]


gen = load_tool("gen_track_vectors")


def load(name: str) -> dict:
    return json.loads((VECTORS / f"{name}.json").read_text(encoding="utf-8"))


def client_arguments(request_json: dict) -> tuple[tuple, dict]:
    """The Python client's ``track_body`` arguments that send this request."""
    from google.protobuf import json_format

    from armpose_client import Camera
    from armpose_proto.v1 import scene_service_pb2 as scene_pb

    msg = json_format.ParseDict(request_json, scene_pb.TrackBodyRequest())
    c, body, h = msg.camera, msg.body, msg.hints
    camera = Camera(c.fx_px, c.fy_px, c.cx_px, c.cy_px, c.skew_px, tuple(c.distortion), c.width_px, c.height_px)
    points = np.asarray(body.points_px).reshape(body.frame_count, len(body.joints), 2)
    kw = {name: getattr(h, name) for name in ("height_m", "shoulder_width_m", "depth_m", "reference_frame",
                                              "pixel_sigma_px", "fps") if h.HasField(name)}
    kw.update(on_floor=h.on_floor, up_in_camera=list(h.up_in_camera) or None, method=msg.method,
              lengths_m={s: (getattr(h, s).upper_arm_m, getattr(h, s).forearm_m) for s in ("right", "left")
                         if h.HasField(s)} or None,
              sides=tuple(gen.SIDE_NAMES[s].removeprefix("ARM_SIDE_").lower() for s in msg.sides))
    if msg.HasField("camera_pose"):
        kw.update(R_camera_world=list(msg.camera_pose.r_camera_world),
                  t_camera_world_m=list(msg.camera_pose.t_camera_world_m),
                  up_in_world=list(msg.camera_pose.up_in_world) or None)
    args = (camera, list(body.joints), points, np.asarray(body.confidence), list(body.timestamps_s) or None)
    return args, kw


def answer_of_result(res) -> dict:
    """The Python client's ``BodyTrackResult`` in the generator's answer layout."""
    arms = [dict(side=f"ARM_SIDE_{side.upper()}", shoulder_in_camera_m=a.shoulder_in_camera_m,
                 upper_arm_m=a.upper_arm_m, forearm_m=a.forearm_m, status=a.status,
                 elbow_in_camera_m=a.elbow_in_camera_m, wrist_in_camera_m=a.wrist_in_camera_m)
            for side, a in res.arms.items()]
    return dict(frame_count=len(res.timestamps_s), r_camera_body=res.R_camera_body, swapped=res.swapped, arms=arms)


def test_index_lists_every_file_and_the_cases():
    assert sorted(f"{n}.json" for n in NAMES) == sorted(p.name for p in VECTORS.glob("*.json") if p.name != "index.json")
    vectors = [load(n) for n in NAMES]
    answered = [v for v in vectors if "expected" in v]
    errors = {v["expected_error"]["field"] for v in vectors if "expected_error" in v}
    assert len(answered) >= 3 and len(errors) >= 8, errors
    statuses = {s for v in answered for a in v["expected"]["arms"] for s in a["status"]}
    assert statuses == {0, 2}, "an OK and a LOW_CONFIDENCE (missing keypoint) frame"
    assert any(any(p is None for p in a["elbow_in_camera_m"]) for v in answered for a in v["expected"]["arms"])
    assert any(any(v["expected"]["swapped"]) for v in answered)
    for v in answered:  # the tolerances are far below the estimate's own error (the physics)
        acc, tol = v["accuracy_vs_truth"], v["tolerance"]
        assert tol["rotation_deg"] < acc["rotation_deg_median"] / 10
        assert all(tol["shoulder_m"] < a["shoulder_m_max"] / 10 for k, a in acc.items() if k in ("right", "left"))


@pytest.mark.parametrize("name", NAMES)
def test_python_client_writes_the_vector_request(name):
    from google.protobuf import json_format

    from armpose_client.scene import track_body_request
    from armpose_proto.v1 import scene_service_pb2 as scene_pb

    v = load(name)
    args, kw = client_arguments(v["request"])
    assert track_body_request(*args, **kw) == json_format.ParseDict(v["request"], scene_pb.TrackBodyRequest())


@pytest.mark.parametrize("name", NAMES)
def test_live_server_answers_the_vector(client, name):  # noqa: F811
    from armpose_client import ArmPoseRpcError

    v = load(name)
    args, kw = client_arguments(v["request"])
    if "expected_error" in v:
        with pytest.raises(ArmPoseRpcError) as info:
            client.track_body(*args, **kw)
        want = v["expected_error"]
        assert info.value.code.name == want["grpc_code"], info.value
        assert info.value.field_violations[0][0] == want["field"], info.value
        return
    problems = gen.compare(v, answer_of_result(client.track_body(*args, **kw)))
    assert not problems, "\n".join(problems[:20])


def test_recomputed_answers_are_within_the_tolerances():
    problems = gen.check(VECTORS)
    assert not problems, "out of date (run python tools/gen_track_vectors.py):\n" + "\n".join(problems[:20])


def test_the_comparison_sees_a_wrong_side_frame_or_rotation():
    v = load("turning_width_hint")
    answer, _ = gen.run_request(v["request"])
    assert gen.compare(v, answer) == []
    r = answer["r_camera_body"]
    cases = {
        "sides": dict(answer, arms=[dict(answer["arms"][0], side=answer["arms"][1]["side"]), answer["arms"][1]]),
        "shoulders": dict(answer, arms=[dict(a, shoulder_in_camera_m=b["shoulder_in_camera_m"])
                                        for a, b in zip(answer["arms"], answer["arms"][::-1])]),
        "transposed": dict(answer, r_camera_body=np.transpose(r, (0, 2, 1))),
        "one entry": dict(answer, r_camera_body=r + np.where(np.arange(r.size).reshape(r.shape) == 37, 1e-3, 0.0)),
        "frame shift": dict(answer, arms=[dict(a, elbow_in_camera_m=np.roll(a["elbow_in_camera_m"], 1, axis=0))
                                          for a in answer["arms"]]),
        "length": dict(answer, arms=[dict(answer["arms"][0], upper_arm_m=answer["arms"][0]["upper_arm_m"] + 1e-3),
                                     answer["arms"][1]]),
    }
    for what, wrong in cases.items():
        assert gen.compare(v, wrong), what
