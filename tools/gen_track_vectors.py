#!/usr/bin/env python3
"""Generate the shared TrackBody test vectors (tests/vectors/track_body/*.json).

    python tools/gen_track_vectors.py [--out tests/vectors/track_body] [--check]

``armpose.v1.ArmPoseScene/TrackBody`` takes one person's whole-body 2D keypoints and
hints and answers the estimated scene and both arms' chosen postures. Each vector holds
the request in the canonical proto3 JSON form of ``TrackBodyRequest`` (every client
parses it with its protobuf library: Python ``json_format``, C++
``JsonStringToMessage``, Go ``protojson``), written by the Python client's
``track_body_request`` from a seeded synthetic person, and either the answer of the
server's own handler (``armpose.service.scene.SceneServicer.track_body``, in process)
with tolerances, or the INVALID_ARGUMENT field the server names. The format is in
``tests/vectors/README.md`` ("TrackBody vectors").

``--check`` recomputes every vector's answer from its committed request and exits 1 when
one differs from the committed answer by more than the vector's tolerances (after a
change of ``armpose.scene`` / ``armpose.track``: run this script without ``--check`` and
commit the files). The generation is seeded: the same library writes the same files.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for root in ("server", "proto/python", "client/python"):  # runnable without `pip install -e .`
    if str(REPO / root) not in sys.path:
        sys.path.insert(0, str(REPO / root))

from google.protobuf import json_format  # noqa: E402

from armpose_client import Camera  # noqa: E402
from armpose_client.scene import track_body_request  # noqa: E402
from armpose_proto.v1 import scene_service_pb2 as scene_pb  # noqa: E402
from armpose_proto.v1 import types_pb2  # noqa: E402

FORMAT_VERSION = 1
DEFAULT_OUT = REPO / "tests" / "vectors" / "track_body"
SIDE_NAMES = {types_pb2.ARM_SIDE_RIGHT: "ARM_SIDE_RIGHT", types_pb2.ARM_SIDE_LEFT: "ARM_SIDE_LEFT"}
# Tolerances are this fraction of what one pixel of keypoint error moves at the person's
# distance: far above float noise, far below any change of the estimate that matters.
PIXEL_FRACTION = 0.05
# A level camera 0.9 m above the floor (world z up, y forward): x_camera = R_CAMERA_WORLD
# · x_world + T_CAMERA_WORLD; a person with the shoulders 0.55 m above the optical axis
# has them 1.45 m above the floor (0.80 of a 1.81 m height, armpose.scene.depth), seen
# 12° above the horizon (the floor route needs 10°).
R_CAMERA_WORLD = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
T_CAMERA_WORLD = [0.0, 0.9, 0.0]


# --------------------------------------------------------------------------- answers
def answer_of_response(res: scene_pb.TrackBodyResponse) -> dict:
    """The compared part of a ``TrackBodyResponse`` as numpy arrays: ``r_camera_body``
    (N, 3, 3), ``swapped`` (N,), per arm (request order) the side name, shoulders (N, 3)
    [m], lengths [m], ``status`` (N,) (FrameStatus numbers of scene_service.proto),
    chosen elbow and wrist (N, 3) [m], NaN where none."""
    n = res.frame_count
    arms = [dict(side=SIDE_NAMES[a.side], shoulder_in_camera_m=np.reshape(a.shoulder_in_camera_m, (n, 3)),
                 upper_arm_m=a.upper_arm_m, forearm_m=a.forearm_m, status=np.asarray(a.status, int),
                 elbow_in_camera_m=np.reshape(a.elbow_in_camera_m, (n, 3)),
                 wrist_in_camera_m=np.reshape(a.wrist_in_camera_m, (n, 3))) for a in res.arms]
    return dict(frame_count=n, r_camera_body=np.reshape(res.r_camera_body, (n, 3, 3)),
                swapped=np.asarray(res.swapped, int), arms=arms)


def _points(p: np.ndarray) -> list:
    """(N, 3) -> lists, ``null`` for a frame without a posture (NaN row)."""
    return [None if np.isnan(row).any() else row.tolist() for row in p]


def expected_of(answer: dict) -> dict:
    """The ``expected`` block of a vector (JSON: no NaN, ``null`` where no posture)."""
    return {"frame_count": answer["frame_count"], "swapped": answer["swapped"].tolist(),
            "r_camera_body": answer["r_camera_body"].reshape(-1, 9).tolist(),
            "arms": [{"side": a["side"], "upper_arm_m": a["upper_arm_m"], "forearm_m": a["forearm_m"],
                      "shoulder_in_camera_m": a["shoulder_in_camera_m"].tolist(), "status": a["status"].tolist(),
                      "elbow_in_camera_m": _points(a["elbow_in_camera_m"]),
                      "wrist_in_camera_m": _points(a["wrist_in_camera_m"])} for a in answer["arms"]]}


def rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The distance of two rotations as an angle [deg]: ``|a - b|_F / sqrt(2)`` [rad] (=
    2 sin(θ/2) ≈ θ for the rotation θ between them; a norm, so any entry's change counts)."""
    return math.degrees(float(np.linalg.norm(np.asarray(a) - np.asarray(b))) / math.sqrt(2))


def compare(vector: dict, answer: dict) -> list[str]:
    """Every way ``answer`` (:func:`answer_of_response` layout) differs from the vector's
    ``expected`` beyond its ``tolerance`` (statuses, swaps, which frames have a posture:
    exactly)."""
    want, tol, out = vector["expected"], vector["tolerance"], []
    n = want["frame_count"]
    if answer["frame_count"] != n or len(answer["arms"]) != len(want["arms"]):
        return [f"frames {answer['frame_count']} arms {len(answer['arms'])}, want {n} and {len(want['arms'])}"]
    if answer["swapped"].tolist() != want["swapped"]:
        out.append(f"swapped {answer['swapped'].tolist()} != {want['swapped']}")
    for i, r in enumerate(want["r_camera_body"]):
        if (d := rotation_angle_deg(answer["r_camera_body"][i], np.reshape(r, (3, 3)))) > tol["rotation_deg"]:
            out.append(f"frame {i}: r_camera_body {d:.3g} deg off > {tol['rotation_deg']}")
    for got, w in zip(answer["arms"], want["arms"]):
        side = w["side"]
        if got["side"] != side:
            out.append(f"arm {got['side']}, want {side}")
            continue
        for key in ("upper_arm_m", "forearm_m"):
            if abs(got[key] - w[key]) > tol["length_m"]:
                out.append(f"{side} {key} {got[key]} != {w[key]} (tolerance {tol['length_m']})")
        if got["status"].tolist() != w["status"]:
            out.append(f"{side} status {got['status'].tolist()} != {w['status']}")
        for key, limit in (("shoulder_in_camera_m", tol["shoulder_m"]), ("elbow_in_camera_m", tol["point_m"]),
                           ("wrist_in_camera_m", tol["point_m"])):
            for i, p in enumerate(w[key]):
                g = got[key][i]
                if p is None or np.isnan(g).any():
                    if (p is None) != bool(np.isnan(g).any()):
                        out.append(f"{side} frame {i}: {key} {g.tolist()}, want {p}")
                elif (d := float(np.linalg.norm(g - np.asarray(p)))) > limit:
                    out.append(f"{side} frame {i}: {key} {d:.3g} m off > {limit}")
    return out


# --------------------------------------------------------------------------- the server's handler
def run_request(request_json: dict) -> tuple[dict | None, dict | None]:
    """(answer, None), or (None, expected error) when the server's handler refuses the
    request (INVALID_ARGUMENT naming ``field``: the service maps InvalidInputError so)."""
    from armpose.errors import InvalidInputError
    from armpose.service.scene import SceneServicer

    request = json_format.ParseDict(request_json, scene_pb.TrackBodyRequest())
    try:
        return answer_of_response(SceneServicer(_solver()).track_body(request)), None
    except InvalidInputError as exc:
        return None, {"grpc_code": "INVALID_ARGUMENT", "field": exc.field, "reason": exc.reason}


_SOLVERS: list = []


def _solver():
    """One ``ArmPose`` (the embedded model) for every vector."""
    if not _SOLVERS:
        from armpose.api import ArmPose

        _SOLVERS.append(ArmPose())
    return _SOLVERS[0]


# --------------------------------------------------------------------------- vectors
def tolerance_for(depth_m: float, fx_px: float, shoulder_width_m: float) -> dict:
    """Tolerances from the physics of the scene: one pixel at the person's depth is
    ``depth / fx`` metres, and turns the shoulder line by ``depth / fx / width`` rad; the
    tolerances are :data:`PIXEL_FRACTION` of those (2 significant digits)."""
    pixel_m = depth_m / fx_px
    r = lambda x: float(f"{x:.2g}")  # noqa: E731
    return {"shoulder_m": r(PIXEL_FRACTION * pixel_m), "length_m": r(PIXEL_FRACTION * pixel_m),
            "point_m": r(PIXEL_FRACTION * pixel_m),
            "rotation_deg": r(PIXEL_FRACTION * math.degrees(pixel_m / shoulder_width_m)),
            "why": f"{PIXEL_FRACTION} of what 1 px of keypoint error moves at {depth_m:.2f} m with fx "
                   f"{fx_px:g} px ({pixel_m * 1000:.2f} mm; {math.degrees(pixel_m / shoulder_width_m):.3f} deg "
                   f"of the {shoulder_width_m:.2f} m shoulder line)"}


def _person(seed: int, n: int, camera=None, **kw):
    """A seeded synthetic person (armpose.scene.synthetic) and its truth."""
    from armpose.model.spec import load_model
    from armpose.scene.synthetic import synthetic_body_track

    return synthetic_body_track(np.random.default_rng(seed), load_model(), n_frames=n, camera=camera, **kw)


def _client_camera(cam) -> Camera:
    return Camera(cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px, cam.skew_px, tuple(cam.distortion), cam.width_px,
                  cam.height_px)


def _request(track, truth, joints=None, timestamps=True, **hints) -> dict:
    """The proto3 JSON of the Python client's request for ``track`` (joints: a subset)."""
    cols = [track.joints.index(j) for j in (joints or track.joints)]
    req = track_body_request(_client_camera(truth.camera), [track.joints[c] for c in cols],
                             track.points_px[:, cols], track.confidence[:, cols],
                             track.timestamps_s if timestamps else None, **hints)
    return json_format.MessageToDict(req, preserving_proto_field_name=True)


def _accuracy(answer: dict, truth) -> dict:
    """How far the expected answer is from the synthetic truth (for the reader: the
    tolerances are far smaller)."""
    rot = [rotation_angle_deg(a, b) for a, b in zip(answer["r_camera_body"], truth.R_camera_body)]
    true_swaps = np.flatnonzero(truth.swapped.any(axis=1)).tolist()
    out = {"rotation_deg_median": round(float(np.median(rot)), 3), "rotation_deg_max": round(max(rot), 3),
           "swapped_frames": np.flatnonzero(answer["swapped"]).tolist(), "swapped_frames_truth": true_swaps}
    for arm in answer["arms"]:
        side = arm["side"].removeprefix("ARM_SIDE_").lower()
        k = 0 if side == "right" else 1
        sh = np.linalg.norm(arm["shoulder_in_camera_m"] - truth.shoulder_in_camera_m[side], axis=1)
        el = np.linalg.norm(arm["elbow_in_camera_m"] - truth.points_in_camera_m[f"{side}_elbow"], axis=1)
        out[side] = {"shoulder_m_max": round(float(sh.max()), 4),
                     "upper_arm_m_error": round(arm["upper_arm_m"] - truth.template.upper_arm_m[k], 4),
                     "forearm_m_error": round(arm["forearm_m"] - truth.template.forearm_m[k], 4),
                     "elbow_m_median": round(float(np.nanmedian(el)), 4) if np.isfinite(el).any() else None}
    return out


def track_vector(name: str, description: str, tags: list[str], request: dict, truth) -> dict:
    """Run the server's handler on ``request`` and record its answer with tolerances."""
    answer, error = run_request(request)
    assert error is None, f"{name}: {error}"
    depth = float(np.median([truth.shoulder_in_camera_m[s][:, 2] for s in ("right", "left")]))
    return {"format": FORMAT_VERSION, "name": name, "description": description, "kind": "track_body",
            "tags": tags, "request": request, "expected": expected_of(answer),
            "tolerance": tolerance_for(depth, truth.camera.fx_px, truth.template.shoulder_width_m),
            "accuracy_vs_truth": _accuracy(answer, truth)}


def error_vector(name: str, description: str, request: dict) -> dict:
    """A request the server refuses: the INVALID_ARGUMENT field it must name."""
    answer, error = run_request(request)
    assert answer is None, f"{name}: answered"
    return {"format": FORMAT_VERSION, "name": name, "description": description, "kind": "track_body",
            "tags": ["error"], "request": request, "expected_error": error}


def _drop(track, frames, joint: str, confidence: float = 0.0) -> None:
    """Mark ``joint`` absent (NaN, confidence 0) or low-confidence in ``frames``."""
    j = track.joints.index(joint)
    track.confidence[frames, j] = confidence
    if confidence == 0.0:
        track.points_px[frames, j] = np.nan


def build_vectors() -> list[dict]:
    """Every vector, in a fixed order."""
    out = []
    track, truth = _person(21, 40, sigma_px=1.0, swap_rate=0.05, yaw_amplitude_deg=30.0, yaw_offset_deg=10.0)
    out.append(track_vector(
        "turning_width_hint", "40 frames at 30 fps, the torso turning from 10 to 39 deg, 1 px noise, left/right "
        "label swaps, both arms, the shoulder width given (0.36 m), Viterbi", ["width", "swaps", "both_arms"],
        _request(track, truth, shoulder_width_m=0.36), truth))
    base = _request(track, truth)  # the bad-input vectors edit a short copy of it
    n, j, body = 6, len(track.joints), base["body"]
    short = dict(base, body=dict(body, frame_count=n, points_px=body["points_px"][:n * j * 2],
                                 confidence=body["confidence"][:n * j], timestamps_s=body["timestamps_s"][:n]))

    track, truth = _person(22, 36, sigma_px=1.0, yaw_amplitude_deg=20.0, yaw_offset_deg=-15.0,
                           centre_offset_m=(0.05, -0.55))
    _drop(track, slice(8, 12), "left_wrist")
    _drop(track, [15], "right_elbow", confidence=0.02)
    _drop(track, slice(20, 26), "nose")
    out.append(track_vector(
        "extrinsics_on_floor_missing_keypoints", "36 frames, the torso turning from -15 to +4 deg, the camera's pose given (level, 0.9 m above the "
        "floor), the body height (1.81 m) on the floor; left wrist absent in frames 8-11 (NaN, confidence 0), "
        "right elbow at confidence 0.02 in frame 15, nose absent in frames 20-25; greedy decoder",
        ["extrinsics", "height", "on_floor", "missing_keypoints", "low_confidence"],
        _request(track, truth, height_m=1.81, on_floor=True, R_camera_world=R_CAMERA_WORLD,
                 t_camera_world_m=T_CAMERA_WORLD, method="greedy"), truth))

    from armpose.camera import Camera as CoreCamera

    cam = CoreCamera(fx_px=1100.0, fy_px=1105.0, cx_px=640.0, cy_px=360.0, distortion=(-0.12, 0.05, 0.0, 0.0, 0.0),
                     width_px=1280, height_px=720)
    track, truth = _person(23, 30, camera=cam, fps=25.0, sigma_px=0.5, yaw_amplitude_deg=25.0, yaw_offset_deg=5.0,
                           depth_m=3.0)
    joints = ["right_shoulder", "left_shoulder", "right_elbow", "right_wrist", "right_hip", "left_hip"]
    out.append(track_vector(
        "right_arm_lengths_depth_distorted", "30 frames without timestamps (fps 25), the torso turning from 5 to 28 "
        "deg, a distorted 1280x720 "
        "camera, six joints sent (no nose, neck, mid_hip, left elbow and wrist), both arms' measured lengths, "
        "the right arm alone solved, the shoulder-midpoint depth 3.0 m at frame 0, the keypoint sigma given "
        "(0.5 px), single-frame decoder",
        ["depth", "lengths", "distortion", "right_only", "joint_subset", "no_timestamps"],
        _request(track, truth, joints=joints, timestamps=False, depth_m=3.0, reference_frame=0, fps=25.0,
                 pixel_sigma_px=0.5, lengths_m={"right": (0.30, 0.26), "left": (0.295, 0.265)}, sides=("right",),
                 method="single"), truth))

    def bad(name: str, description: str, change) -> None:
        req = json.loads(json.dumps(short))
        change(req)
        out.append(error_vector(f"error_{name}", description, req))

    bad("confidence_count", "body.confidence holds 3 values fewer than frame_count x joints",
        lambda r: r["body"].update(confidence=r["body"]["confidence"][:-3]))
    bad("points_infinite", "an infinite pixel (absent keypoints are NaN, never inf)",
        lambda r: r["body"]["points_px"].__setitem__(7, "Infinity"))
    bad("timestamps_decreasing", "body.timestamps_s not increasing",
        lambda r: r["body"].update(timestamps_s=r["body"]["timestamps_s"][::-1]))
    bad("no_hips", "the joints lack both hips and mid_hip (the torso needs them)",
        lambda r: _without_joints(r, ("right_hip", "left_hip", "mid_hip")))
    bad("height_negative", "hints.height_m = -1", lambda r: r.setdefault("hints", {}).update(height_m=-1.0))
    bad("two_scale_hints", "height and shoulder width both given",
        lambda r: r.setdefault("hints", {}).update(height_m=1.7, shoulder_width_m=0.36))
    bad("method_unknown", "method = \"best\"", lambda r: r.update(method="best"))
    bad("camera_pose_short", "camera_pose.r_camera_world with 6 values",
        lambda r: r.update(camera_pose={"r_camera_world": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
                                        "t_camera_world_m": [0.0, 0.0, 0.0]}))
    bad("focal_zero", "camera.fx_px = 0", lambda r: r["camera"].update(fx_px=0.0))
    names = [v["name"] for v in out]
    assert len(names) == len(set(names))
    return out


def _without_joints(req: dict, drop: tuple[str, ...]) -> None:
    """Remove joints (their columns of points and confidences) from a request."""
    body = req["body"]
    joints, n = body["joints"], body["frame_count"]
    keep = [k for k, j in enumerate(joints) if j not in drop]
    j = len(joints)
    body["points_px"] = [body["points_px"][(i * j + k) * 2 + c] for i in range(n) for k in keep for c in (0, 1)]
    body["confidence"] = [body["confidence"][i * j + k] for i in range(n) for k in keep]
    body["joints"] = [joints[k] for k in keep]


# --------------------------------------------------------------------------- files
def render(vec: dict) -> str:
    """The file content of one vector (stable formatting, floats round-trip exactly)."""
    return json.dumps(vec, indent=1, allow_nan=False) + "\n"


def index_of(vectors: list[dict]) -> dict:
    """``index.json``: every vector's file, name and tags, in order."""
    return {"format": FORMAT_VERSION, "generator": "tools/gen_track_vectors.py",
            "vectors": [{"file": f"{v['name']}.json", "name": v["name"], "kind": v["kind"], "tags": v["tags"],
                         "error": "expected_error" in v} for v in vectors]}


def check(out_dir: Path) -> list[str]:
    """Problems of the committed vectors: the index, and each answer recomputed from its
    committed request against its committed answer (within its tolerances) or error."""
    index = json.loads((out_dir / "index.json").read_text(encoding="utf-8"))
    problems = []
    listed = {e["file"] for e in index["vectors"]}
    stored = {p.name for p in out_dir.glob("*.json")} - {"index.json"}
    if listed != stored:
        problems.append(f"index.json lists {sorted(listed ^ stored)} differently from the files")
    for e in index["vectors"]:
        vec = json.loads((out_dir / e["file"]).read_text(encoding="utf-8"))
        answer, error = run_request(vec["request"])
        if "expected_error" in vec:
            want = vec["expected_error"]
            if error is None or (error["grpc_code"], error["field"]) != (want["grpc_code"], want["field"]):
                problems.append(f"{e['name']}: got {error or 'an answer'}, want {want['grpc_code']} {want['field']}")
        elif answer is None:
            problems.append(f"{e['name']}: refused: {error}")
        else:
            problems += [f"{e['name']}: {p}" for p in compare(vec, answer)[:10]]
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default tests/vectors/track_body)")
    parser.add_argument("--check", action="store_true",
                        help="recompute the committed vectors' answers; exit 1 if one is outside its tolerances")
    args = parser.parse_args(argv)
    if args.check:
        problems = check(args.out)
        if problems:
            print("gen_track_vectors: out of date (run python tools/gen_track_vectors.py and commit):\n  "
                  + "\n  ".join(problems[:30]), file=sys.stderr)
            return 1
        print(f"gen_track_vectors: the vectors in {args.out} are up to date (within their tolerances)")
        return 0
    vectors = build_vectors()
    args.out.mkdir(parents=True, exist_ok=True)
    keep = {f"{v['name']}.json" for v in vectors} | {"index.json"}
    for old in args.out.glob("*.json"):
        if old.name not in keep:
            old.unlink()
    for v in vectors:
        (args.out / f"{v['name']}.json").write_text(render(v), encoding="utf-8")
    (args.out / "index.json").write_text(json.dumps(index_of(vectors), indent=1) + "\n", encoding="utf-8")
    print(f"gen_track_vectors: wrote {len(vectors)} vectors to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
