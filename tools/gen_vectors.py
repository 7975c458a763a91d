#!/usr/bin/env python3
"""Generate the shared test vectors (tests/vectors/*.json) from the reference library.

    python tools/gen_vectors.py [--out tests/vectors] [--check]

Every client (Python, C++, Go) sends these inputs to a live server and compares the
answers with the outputs stored here, which the in-process library computed. The format
is described in ``tests/vectors/README.md``. ``tests/test_vectors.py`` regenerates the
vectors in memory and fails when the files are out of date (``--check`` does the same
from the command line).

Everything is seeded: the same library gives byte-identical files.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO / "server") not in sys.path:  # runnable without `pip install -e .`
    sys.path.insert(0, str(REPO / "server"))

from armpose import ArmPose, Camera, Frame, InvalidInputError, Shoulder, SolveOptions, SolveRequest  # noqa: E402
from armpose import synthetic  # noqa: E402
from armpose.io_json import frame_to_dict  # noqa: E402

FORMAT_VERSION = 1
DEFAULT_OUT = REPO / "tests" / "vectors"
GRPC_INVALID_ARGUMENT = "INVALID_ARGUMENT"
FACING_CAMERA = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]


# --------------------------------------------------------------------------- JSON helpers
def encode_number(x: float) -> float | str:
    """JSON has no NaN/inf: they are written as the strings "NaN", "Infinity", "-Infinity"."""
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    return x


def decode_number(x: Any) -> float:
    """Inverse of :func:`encode_number`."""
    if isinstance(x, str):
        return {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}[x]
    return float(x)


def _nums(values) -> list:
    return [encode_number(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def _rows(matrix) -> list:
    return [_nums(row) for row in np.asarray(matrix, dtype=float)]


def camera_dict(cam: Camera) -> dict:
    """A camera in the vectors' (= the JSON CLI's) schema."""
    return {"fx": cam.fx_px, "fy": cam.fy_px, "cx": cam.cx_px, "cy": cam.cy_px, "skew": cam.skew_px,
            "distortion": list(cam.distortion), "width": cam.width_px, "height": cam.height_px}


# --------------------------------------------------------------------------- request dict -> library
def request_from_dict(doc: dict) -> SolveRequest:
    """Build a :class:`SolveRequest` from a vector's ``request`` (NaN/inf strings allowed).

    Unlike :func:`armpose.io_json.parse_request` this lets non-finite numbers through so
    that the solver's own validation names the bad field, as the service's does.
    """
    c = doc["camera"]
    camera = Camera(fx_px=decode_number(c["fx"]), fy_px=decode_number(c["fy"]), cx_px=decode_number(c["cx"]),
                    cy_px=decode_number(c["cy"]), skew_px=decode_number(c.get("skew", 0.0)),
                    distortion=tuple(decode_number(v) for v in c.get("distortion", [])),
                    width_px=int(c.get("width", 0)), height_px=int(c.get("height", 0)))
    frames = []
    for f in doc["frames"]:
        s = f["shoulder"]
        if "position_in_camera_m" in s:
            shoulder = Shoulder("position", position_in_camera_m=_arr(s["position_in_camera_m"]))
        elif s.get("scale_free", False):
            shoulder = Shoulder("scale_free", pixel_px=_arr(s["pixel_px"]))
        else:
            shoulder = Shoulder("depth", pixel_px=_arr(s["pixel_px"]), depth_m=decode_number(s["depth_m"]))
        frames.append(Frame(
            elbow_px=_arr(f["elbow_px"]), wrist_px=_arr(f["wrist_px"]), shoulder=shoulder,
            elbow_confidence=decode_number(f.get("elbow_confidence", 1.0)),
            wrist_confidence=decode_number(f.get("wrist_confidence", 1.0)),
            upper_arm_m=_opt(f, "upper_arm_m"), forearm_m=_opt(f, "forearm_m"),
            R_camera_body=_mat(f["torso_rotation"]) if "torso_rotation" in f else None,
            timestamp_s=_opt(f, "timestamp_s")))
    options = SolveOptions(**{k: v if isinstance(v, bool) else decode_number(v)
                              for k, v in doc.get("options", {}).items()})
    return SolveRequest(camera=camera, frames=frames, side=doc.get("side", "right"),
                        upper_arm_m=_opt(doc, "upper_arm_m"), forearm_m=_opt(doc, "forearm_m"),
                        R_camera_body=_mat(doc["torso_rotation"]) if "torso_rotation" in doc else None,
                        options=options)


def _arr(values) -> np.ndarray:
    return np.array([decode_number(v) for v in values])


def _mat(rows) -> np.ndarray:
    return np.array([[decode_number(v) for v in row] for row in rows])


def _opt(obj: dict, key: str) -> float | None:
    return decode_number(obj[key]) if key in obj else None


# --------------------------------------------------------------------------- vector builders
# Core field name -> (SolveFrameRequest field path prefix, FrameArrays / FrameError field
# prefix) as armpose.v1 names them (proto/armpose/v1/armpose_service.proto, "Errors").
GRPC_FIELDS = {
    "elbow_px": ("elbow", "elbow_px"), "wrist_px": ("wrist", "wrist_px"),
    "elbow_confidence": ("elbow.confidence", "elbow_confidence"),
    "wrist_confidence": ("wrist.confidence", "wrist_confidence"),
    "shoulder": ("shoulder", "shoulder"), "upper_arm_m": ("upper_arm_m", "upper_arm_m"),
    "forearm_m": ("forearm_m", "forearm_m"), "R_camera_body": ("rotation_camera_body", "rotation_camera_body"),
    "camera": ("camera", "camera"), "options": ("options", "options"), "side": ("side", "side"),
}


def grpc_fields(core_field: str) -> tuple[str, str]:
    """The wire field prefixes of a core field path (``frames[3].shoulder.depth_m`` -> shoulder)."""
    name = core_field.split("].", 1)[1] if core_field.startswith("frames[") else core_field
    head = name.split(".", 1)[0]
    frame_prefix, batch_prefix = GRPC_FIELDS.get(name, GRPC_FIELDS.get(head, (name, name)))
    if head in ("camera", "options"):  # camera.fx_px -> camera.fx_px (the wire says camera.fx_px)
        frame_prefix = batch_prefix = name
    return frame_prefix, batch_prefix


def error_dict(exc: InvalidInputError) -> dict:
    """The expected error of a vector: gRPC code, the core's field path and reason, and the
    wire field prefixes a client can check (BadRequest field of SolveFrame, FrameError.field
    of SolveBatch / TrackSequence)."""
    frame_prefix, batch_prefix = grpc_fields(exc.path)
    return {"grpc_code": GRPC_INVALID_ARGUMENT, "field": exc.path, "frame": exc.frame, "reason": exc.reason,
            "solve_frame_field": frame_prefix, "batch_field": batch_prefix}

def solve_vector(arm: ArmPose, name: str, description: str, request: dict, tags: list[str]) -> dict:
    """Run the library on ``request`` and record its answer (or its error)."""
    vec: dict[str, Any] = {"format": FORMAT_VERSION, "name": name, "kind": "solve", "description": description,
                           "tags": tags, "request": request}
    try:
        solution = arm.solve_batch(request_from_dict(request))
    except InvalidInputError as exc:  # a request-level field: no frame is answered
        vec["expected_error"] = error_dict(exc)
        return vec
    frames = [frame_to_dict(f) for f in solution.frames()]
    for f in frames:
        f.pop("index")  # the position in the list
    vec["expected"] = {"frames": frames}
    if solution.errors:
        vec["expected_error"] = error_dict(solution.errors[0])
    return vec


def fk_vector(arm: ArmPose, name: str, description: str, q: np.ndarray,
              upper_arm_m: float | None = None, forearm_m: float | None = None) -> dict:
    """Forward kinematics and point Jacobian of the model for ``q``."""
    pin_arm = arm.kinematics.arm(upper_arm_m, forearm_m)
    elbow, wrist = pin_arm.elbow_wrist_in_torso(q)
    jac = pin_arm.point_jacobian(q)
    request: dict[str, Any] = {"joint_angles_rad": _nums(q)}
    if upper_arm_m is not None:
        request["upper_arm_m"] = float(upper_arm_m)
    if forearm_m is not None:
        request["forearm_m"] = float(forearm_m)
    return {"format": FORMAT_VERSION, "name": name, "kind": "forward_kinematics", "description": description,
            "tags": ["forward_kinematics"], "request": request,
            "expected": {"elbow_in_torso_m": _nums(elbow), "wrist_in_torso_m": _nums(wrist),
                         "point_jacobian": _rows(jac), "within_limits": pin_arm.within_limits(q),
                         "limit_distance_rad": _nums(pin_arm.limit_distance(q))}}


def scene_request(scene: synthetic.Scene, elbow_px: np.ndarray, wrist_px: np.ndarray, mode: str = "position",
                  with_rotation: bool = True, with_lengths: bool = True, timestamps=None) -> dict:
    """Request dict for keypoints of a synthetic scene, shoulder given in ``mode``."""
    req: dict[str, Any] = {"camera": camera_dict(scene.camera), "side": scene.side}
    p1 = scene.shoulder_in_camera_m
    scale = 1.0
    if mode == "scale_free":
        scale = 1.0 / p1[2]
    if with_lengths:
        req["upper_arm_m"] = scene.upper_arm_m * scale
        req["forearm_m"] = scene.forearm_m * scale
    if with_rotation:
        req["torso_rotation"] = _rows(scene.R_camera_body)
    shoulder_px = scene.camera.project(p1[None])[0]
    frames = []
    for i, (e, w) in enumerate(zip(np.atleast_2d(elbow_px), np.atleast_2d(wrist_px))):
        if mode == "position":
            shoulder = {"position_in_camera_m": _nums(p1)}
        elif mode == "depth":
            shoulder = {"pixel_px": _nums(shoulder_px), "depth_m": float(p1[2])}
        else:
            shoulder = {"pixel_px": _nums(shoulder_px), "scale_free": True}
        frame = {"elbow_px": _nums(e), "wrist_px": _nums(w), "shoulder": shoulder,
                 "elbow_confidence": 1.0, "wrist_confidence": 1.0}
        if timestamps is not None:
            frame["timestamp_s"] = float(timestamps[i])
        frames.append(frame)
    req["frames"] = frames
    return req


def project_posture(arm: ArmPose, scene: synthetic.Scene, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (..., 2) of the elbow and wrist of posture(s) q (..., 4)."""
    elbow, wrist = scene.points_in_camera(arm.spec, q)
    return scene.camera.project(elbow), scene.camera.project(wrist)


def _solve_count(arm: ArmPose, req: dict) -> tuple[int, list[str]]:
    f = arm.solve(request_from_dict(req))[0]
    return len(f.candidates), sorted({flag for c in f.candidates for flag in c.flag_names})


def _search(seed_base: int, tries: int, make: Callable[[np.random.Generator], dict | None]) -> tuple[int, dict]:
    """First seed in ``seed_base + range(tries)`` for which ``make`` returns a request."""
    for k in range(tries):
        req = make(np.random.default_rng(seed_base + k))
        if req is not None:
            return seed_base + k, req
    raise RuntimeError(f"no seed in {seed_base}..{seed_base + tries} gives the wanted case")


# --------------------------------------------------------------------------- the catalogue
def build_vectors(arm: ArmPose | None = None) -> list[dict]:
    """Every vector, in a fixed order (names are unique)."""
    arm = arm or ArmPose()
    spec = arm.spec
    out: list[dict] = []

    def add(name: str, description: str, request: dict, tags: list[str]) -> None:
        out.append(solve_vector(arm, name, description, request, tags))

    # --- normal frames, noise-free and noisy, right and left arms, shoulder in 3D
    for side in ("right", "left"):
        for k in range(4):
            seed = (100 if side == "right" else 200) + k
            rng = np.random.default_rng(seed)
            scene = synthetic.random_scene(rng, side=side)
            q = synthetic.gesture_targets(rng, spec, 1)[0]
            e, w = project_posture(arm, scene, q)
            sigma = 0.0 if k < 2 else 1.0
            e, w = synthetic.add_noise(rng, e, sigma), synthetic.add_noise(rng, w, sigma)
            add(f"normal_{side}_{k}", f"{side} arm, gesture posture, seed {seed}, Gaussian noise {sigma} px, "
                f"shoulder given in 3D, torso yawed", scene_request(scene, e, w), ["normal", side, "position"])

    # --- shoulder modes: depth and scale-free (lengths in units of the shoulder depth)
    for mode in ("depth", "scale_free"):
        for k in range(3):
            seed = (300 if mode == "depth" else 400) + k
            rng = np.random.default_rng(seed)
            side = "right" if k != 1 else "left"
            scene = synthetic.random_scene(rng, side=side)
            q = synthetic.gesture_targets(rng, spec, 1)[0]
            e, w = project_posture(arm, scene, q)
            add(f"shoulder_{mode}_{k}", f"{side} arm, shoulder given as pixel + {mode.replace('_', '-')}, "
                f"seed {seed}", scene_request(scene, e, w, mode=mode), ["shoulder_mode", mode, side])

    # --- default torso (facing the camera) and default (model) lengths
    rng = np.random.default_rng(500)
    scene = synthetic.random_scene(rng, yaw_deg=0.0)
    scene = synthetic.Scene(scene.camera, scene.shoulder_in_camera_m, np.array(FACING_CAMERA),
                            spec.upper_arm_m, spec.forearm_m, "right")
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    add("defaults_torso_and_lengths", "no torso_rotation and no lengths: facing the camera, model lengths",
        scene_request(scene, e, w, with_rotation=False, with_lengths=False), ["defaults"])

    # --- per-frame lengths and torso rotation override the request's
    rng = np.random.default_rng(510)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    req = scene_request(scene, e, w, with_rotation=False, with_lengths=False)
    req["upper_arm_m"], req["forearm_m"] = 0.25, 0.22  # overridden below
    req["frames"][0].update({"upper_arm_m": scene.upper_arm_m, "forearm_m": scene.forearm_m,
                             "torso_rotation": _rows(scene.R_camera_body)})
    add("per_frame_overrides", "per-frame lengths and torso rotation override the request's", req, ["overrides"])

    # --- distortion
    for k in range(3):
        seed = 600 + k
        rng = np.random.default_rng(seed)
        side = "right" if k != 2 else "left"
        scene = synthetic.random_scene(rng, side=side, distortion=True)
        q = synthetic.gesture_targets(rng, spec, 1)[0]
        e, w = project_posture(arm, scene, q)
        mode = ("position", "depth", "position")[k]
        add(f"distortion_{k}", f"{side} arm, camera with 5 OpenCV distortion coefficients, shoulder {mode}, "
            f"seed {seed}", scene_request(scene, e, w, mode=mode), ["distortion", side, mode])

    # --- camera with skew
    rng = np.random.default_rng(620)
    scene = synthetic.random_scene(rng)
    cam = scene.camera
    scene = synthetic.Scene(Camera(cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px, skew_px=2.5, width_px=1920, height_px=1080),
                            scene.shoulder_in_camera_m, scene.R_camera_body, scene.upper_arm_m,
                            scene.forearm_m)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    add("camera_skew", "camera with skew 2.5 px", scene_request(scene, e, w), ["camera"])

    # --- options: larger noise, other weights
    rng = np.random.default_rng(700)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    e, w = synthetic.add_noise(rng, e, 3.0), synthetic.add_noise(rng, w, 3.0)
    req = scene_request(scene, e, w)
    req["options"] = {"pixel_sigma_px": 3.0, "limit_margin_sigmas": 2.0, "weight_limit": 5.0,
                      "weight_comfort": 2.0, "weight_geometry": 0.5}
    add("options_noise_and_weights", "3 px noise with pixel_sigma_px = 3 and non-default cost weights", req,
        ["options"])

    # --- covariance (SPEC §10): first-order propagation of pixel_sigma_px
    for k, side in enumerate(("right", "left")):
        rng = np.random.default_rng(710 + k)
        scene = synthetic.random_scene(rng, side=side)
        q = synthetic.gesture_targets(rng, spec, 1)[0]
        e, w = project_posture(arm, scene, q)
        req = scene_request(scene, synthetic.add_noise(rng, e, 2.0), synthetic.add_noise(rng, w, 2.0))
        req["options"] = {"pixel_sigma_px": 2.0, "covariance": True}
        add(f"covariance_{side}", f"{side} arm, 2 px noise, options.covariance = true: 3x3 elbow and wrist "
            "covariances per candidate", req, ["options", "covariance", side])

    # --- special cases --------------------------------------------------------------
    # Elbow double root: upper arm perpendicular to the elbow's ray (tangent ray).
    def tangent_case(rng: np.random.Generator, segment: str) -> dict:
        scene = synthetic.random_scene(rng)
        p1 = scene.shoulder_in_camera_m
        q = synthetic.gesture_targets(rng, spec, 1)[0]
        elbow_true, wrist_true = scene.points_in_camera(spec, q)
        if segment == "elbow":
            # put the elbow where the ray from the camera is tangent to the sphere (P1, l1)
            ray = elbow_true / np.linalg.norm(elbow_true)
            lam = ray @ p1
            foot = lam * ray                                  # point of the ray closest to P1
            scene = synthetic.Scene(scene.camera, p1, scene.R_camera_body,
                                    float(np.linalg.norm(foot - p1)), scene.forearm_m)
            elbow_true = foot
            wrist_true = elbow_true + (wrist_true - elbow_true)
            return scene_request(scene, scene.camera.project(elbow_true[None]),
                                 scene.camera.project(wrist_true[None]))
        ray = wrist_true / np.linalg.norm(wrist_true)
        foot = (ray @ elbow_true) * ray
        scene = synthetic.Scene(scene.camera, p1, scene.R_camera_body, scene.upper_arm_m,
                                float(np.linalg.norm(foot - elbow_true)))
        return scene_request(scene, scene.camera.project(elbow_true[None]), scene.camera.project(foot[None]))

    for segment, flag in (("elbow", "ELBOW_DOUBLE_ROOT"), ("wrist", "WRIST_DOUBLE_ROOT")):
        def make(rng, segment=segment, flag=flag):
            req = tangent_case(rng, segment)
            _, flags = _solve_count(arm, req)
            return req if flag in flags else None
        seed, req = _search(800 if segment == "elbow" else 820, 20, make)
        add(f"double_root_{segment}", f"{segment} ray tangent to its sphere (segment perpendicular to the ray, "
            f"Δ = 0): one root for both branches, flag {flag}; seed {seed}", req, ["special", "double_root"])

    # Wrist branch eliminated: noise-free, the wrist ray built on the wrong elbow misses.
    def eliminated(rng):
        scene = synthetic.random_scene(rng)
        q = synthetic.gesture_targets(rng, spec, 1)[0]
        e, w = project_posture(arm, scene, q)
        req = scene_request(scene, e, w)
        count, _ = _solve_count(arm, req)
        return req if count < 4 else None
    seed, req = _search(900, 50, eliminated)
    add("wrist_branch_eliminated", f"noise-free: the wrist ray from the wrong elbow misses its sphere, that "
        f"branch is eliminated (fewer than 4 candidates); seed {seed}", req, ["special", "eliminated"])

    # Noise-free straight arm: θ3 unobservable.
    rng = np.random.default_rng(950)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    q[3] = 0.0
    e, w = project_posture(arm, scene, q)
    add("straight_arm", "elbow fully extended (q4 = 0): STRAIGHT_ARM, q3 chosen mid-range",
        scene_request(scene, e, w), ["special", "straight_arm"])

    # Elbow Δ<0 with noise: a near-tangent elbow ray pushed outside the sphere.
    for kind, push_px, seed0 in (("graze", 0.4, 1000), ("gross", 25.0, 1020)):
        def missed(rng, push_px=push_px, kind=kind):
            req = tangent_case(rng, "elbow")
            p1 = np.array(req["frames"][0]["shoulder"]["position_in_camera_m"])
            cam = request_from_dict(req).camera
            e = np.array(req["frames"][0]["elbow_px"])
            away = e - cam.project(p1[None])[0]
            e = e + push_px * away / np.linalg.norm(away)     # move the elbow pixel away from the shoulder
            req["frames"][0]["elbow_px"] = _nums(e)
            req["options"] = {"pixel_sigma_px": 1.0}
            _, flags = _solve_count(arm, req)
            want = "ELBOW_RAY_MISSED" in flags and (("GROSS_MISS" in flags) == (kind == "gross"))
            return req if want else None
        seed, req = _search(seed0, 20, missed)
        add(f"elbow_ray_missed_{kind}", f"elbow ray passes outside the sphere (Δ < 0, noise {push_px} px): "
            f"closest point used, ELBOW_RAY_MISSED{' + GROSS_MISS' if kind == 'gross' else ''}; seed {seed}",
            req, ["special", "ray_missed"])

    # Implausible only: a posture outside the joint limits (upper arm straight backwards).
    rng = np.random.default_rng(1100)
    scene = synthetic.random_scene(rng, yaw_deg=0.0)
    elbow_t = scene.shoulder_in_camera_m + np.array([0.0, 0.0, scene.upper_arm_m])  # straight back, away
    wrist_t = elbow_t + np.array([0.0, scene.forearm_m * 0.2, scene.forearm_m * 0.98])
    wrist_t = elbow_t + (wrist_t - elbow_t) / np.linalg.norm(wrist_t - elbow_t) * scene.forearm_m
    add("outside_limits", "upper arm pointing straight backwards and forearm further back: candidates "
        "flagged OUTSIDE_LIMITS / implausible",
        scene_request(scene, scene.camera.project(elbow_t[None]) + [[0.3, 0.0]], scene.camera.project(wrist_t[None])),
        ["special", "limits"])

    # Low confidence keypoint: frame status LOW_CONFIDENCE, no candidate.
    rng = np.random.default_rng(1200)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    req = scene_request(scene, e, w)
    req["frames"][0]["wrist_confidence"] = 0.01
    add("low_confidence", "wrist confidence 0.01 < min_confidence 0.05: status LOW_CONFIDENCE, no candidate",
        req, ["special", "status"])

    # No candidate: the elbow pixel far from where the arm can reach (gross miss everywhere
    # does not eliminate the elbow), so take a wrist far outside: every wrist branch eliminated.
    rng = np.random.default_rng(1300)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    add("no_candidate", "wrist pixel 600 px away from any reachable point: every wrist branch eliminated, "
        "status NO_CANDIDATE", scene_request(scene, e, w + [[600.0, 0.0]]), ["special", "status"])

    # --- multi-frame: a gesture sequence (batch / stream), and a batch with a bad frame
    rng = np.random.default_rng(1400)
    scene = synthetic.random_scene(rng)
    times, qs = synthetic.gesture_sequence(rng, spec, 24, jitter_timestamps=True)
    e, w = project_posture(arm, scene, qs)
    e, w = synthetic.add_noise(rng, e, 1.0), synthetic.add_noise(rng, w, 1.0)
    add("sequence_gesture_24", "24 frames of a minimum-jerk gesture, 1 px noise, jittered timestamps: "
        "for SolveBatch and TrackSequence (each frame equals its single-frame solve)",
        scene_request(scene, e, w, timestamps=times), ["multi_frame", "sequence"])
    rng = np.random.default_rng(1410)
    scene = synthetic.random_scene(rng, side="left", distortion=True)
    times, qs = synthetic.gesture_sequence(rng, spec, 12)
    e, w = project_posture(arm, scene, qs)
    add("sequence_left_distorted_12", "12 frames, left arm, distorted camera, shoulder by depth",
        scene_request(scene, e, w, mode="depth", timestamps=times), ["multi_frame", "sequence", "left"])
    rng = np.random.default_rng(1420)
    scene = synthetic.random_scene(rng)
    qs = synthetic.gesture_targets(rng, spec, 4)
    e, w = project_posture(arm, scene, qs)
    req = scene_request(scene, e, w)
    req["frames"][2]["elbow_px"][1] = "NaN"
    add("batch_one_bad_frame", "4 frames, frame 2 has a NaN elbow pixel: reported by index, the other "
        "frames answered", req, ["multi_frame", "error_in_batch"])

    # --- errors: each a one-frame request with one bad field --------------------------
    rng = np.random.default_rng(1500)
    scene = synthetic.random_scene(rng)
    q = synthetic.gesture_targets(rng, spec, 1)[0]
    e, w = project_posture(arm, scene, q)
    base = scene_request(scene, e, w)

    def broken(name: str, description: str, edit: Callable[[dict], None]) -> None:
        req = json.loads(json.dumps(base))
        edit(req)
        vec = solve_vector(arm, f"error_{name}", description, req, ["error"])
        if "expected_error" not in vec:
            raise RuntimeError(f"error_{name}: the library accepted it")
        out.append(vec)

    def frame0(**kw):
        return lambda r: r["frames"][0].update(kw)

    broken("nan_elbow", "NaN elbow pixel", lambda r: r["frames"][0]["elbow_px"].__setitem__(0, "NaN"))
    broken("inf_wrist", "infinite wrist pixel", lambda r: r["frames"][0]["wrist_px"].__setitem__(1, "Infinity"))
    broken("nan_shoulder", "NaN shoulder coordinate",
           lambda r: r["frames"][0]["shoulder"]["position_in_camera_m"].__setitem__(2, "NaN"))
    broken("zero_upper_arm", "zero upper-arm length (request level)", lambda r: r.update(upper_arm_m=0.0))
    broken("zero_forearm_frame", "zero forearm length (per frame)", frame0(forearm_m=0.0))
    broken("negative_upper_arm", "negative upper-arm length (request level)", lambda r: r.update(upper_arm_m=-0.3))
    broken("shoulder_behind_camera", "shoulder 0.5 m behind the camera (z < 0)",
           lambda r: r["frames"][0]["shoulder"]["position_in_camera_m"].__setitem__(2, -0.5))
    broken("shoulder_at_camera", "shoulder in the camera plane (z = 0)",
           lambda r: r["frames"][0]["shoulder"]["position_in_camera_m"].__setitem__(2, 0.0))
    broken("shoulder_negative_depth", "shoulder given by pixel and a negative depth",
           frame0(shoulder={"pixel_px": [900.0, 400.0], "depth_m": -2.0}))
    broken("confidence_above_one", "elbow confidence 1.5 (must be in [0, 1])", frame0(elbow_confidence=1.5))
    broken("torso_not_rotation", "torso_rotation scaled by 2 (not orthonormal)",
           lambda r: r.update(torso_rotation=[[2 * v for v in row] for row in r["torso_rotation"]]))
    broken("torso_reflection", "torso_rotation with det = -1",
           lambda r: r.update(torso_rotation=[[-v for v in row] for row in r["torso_rotation"]]))
    broken("zero_focal", "camera fx = 0", lambda r: r["camera"].update(fx=0.0))
    broken("negative_option", "options.pixel_sigma_px < 0", lambda r: r.update(options={"pixel_sigma_px": -1.0}))

    # --- forward kinematics / Jacobians ------------------------------------------------
    rng = np.random.default_rng(1600)
    qs = synthetic.random_postures(rng, spec, 4)
    for k, q in enumerate(qs):
        lengths = (None, None) if k < 2 else (0.32, 0.25)
        out.append(fk_vector(arm, f"fk_random_{k}", f"random q within limits, lengths {lengths}", q, *lengths))
    out.append(fk_vector(arm, "fk_comfort", "the comfort posture of the model", spec.comfort_q_rad))
    out.append(fk_vector(arm, "fk_zero", "q = 0 (outside the limits of q1, q2)", np.zeros(4)))
    out.append(fk_vector(arm, "fk_straight", "straight arm (q4 = 0)",
                         np.array([np.radians(210), np.radians(75), np.radians(90), 0.0])))

    names = [v["name"] for v in out]
    assert len(names) == len(set(names)), "vector names must be unique"
    return out


# --------------------------------------------------------------------------- files
def render(vec: dict) -> str:
    """The file content of one vector (stable formatting, floats round-trip exactly)."""
    return json.dumps(vec, indent=1, allow_nan=False) + "\n"


def index_of(vectors: list[dict]) -> dict:
    """``index.json``: every vector's file, kind and tags, in order."""
    return {"format": FORMAT_VERSION,
            "generator": "tools/gen_vectors.py",
            "vectors": [{"file": f"{v['name']}.json", "name": v["name"], "kind": v["kind"], "tags": v["tags"]}
                        for v in vectors]}


def write_vectors(out_dir: Path, vectors: list[dict]) -> None:
    """Write every vector and ``index.json``; delete stale vector files."""
    out_dir.mkdir(parents=True, exist_ok=True)
    keep = {f"{v['name']}.json" for v in vectors} | {"index.json"}
    for old in out_dir.glob("*.json"):
        if old.name not in keep:
            old.unlink()
    for v in vectors:
        (out_dir / f"{v['name']}.json").write_text(render(v), encoding="utf-8")
    (out_dir / "index.json").write_text(json.dumps(index_of(vectors), indent=1) + "\n", encoding="utf-8")


CHECK_TOL = 1e-12


def differences(a, b, path: str, out: list[str]) -> None:
    """Append to ``out`` every place where the stored ``a`` and fresh ``b`` differ: numbers
    beyond :data:`CHECK_TOL` (absolute, or relative for large values), anything else at all.
    Bytes are not compared: the last digit of a float may differ between CPUs."""
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str) or a is None or b is None:
        if a != b:
            out.append(f"{path}: stored {a!r} != fresh {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not math.isclose(a, b, rel_tol=CHECK_TOL, abs_tol=CHECK_TOL):
            out.append(f"{path}: stored {a!r} != fresh {b!r} (|Δ| = {abs(a - b):.3g} > {CHECK_TOL})")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: stored length {len(a)} != fresh length {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            differences(x, y, f"{path}[{i}]", out)
    elif isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'stored' if k in a else 'fresh'}")
            else:
                differences(a[k], b[k], f"{path}.{k}", out)
    else:
        out.append(f"{path}: stored {type(a).__name__} != fresh {type(b).__name__}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default tests/vectors)")
    parser.add_argument("--check", action="store_true", help="only check that the files are up to date")
    args = parser.parse_args(argv)
    vectors = build_vectors()
    if args.check:
        stale = []
        for v in vectors:
            path, found = args.out / f"{v['name']}.json", []
            if path.exists():
                differences(json.loads(path.read_text(encoding="utf-8")), json.loads(render(v)), v["name"], found)
            if not path.exists() or found:
                stale.append(v["name"])
        if stale:
            print(f"gen_vectors: {len(stale)} vector(s) out of date: {', '.join(stale)}", file=sys.stderr)
            return 1
        print(f"gen_vectors: {len(vectors)} vectors up to date in {args.out}")
        return 0
    write_vectors(args.out, vectors)
    kinds: dict[str, int] = {}
    for v in vectors:
        kinds[v["kind"]] = kinds.get(v["kind"], 0) + 1
    print(f"gen_vectors: wrote {len(vectors)} vectors to {args.out} ({kinds})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
