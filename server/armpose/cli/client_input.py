"""The JSON inputs of ``armpose client solve|batch|check-motion`` turned into keyword
arguments of :class:`armpose_client.ArmPoseClient`, every key and value checked so that
a bad document is one error naming the key (the server checks the physics)."""

from __future__ import annotations

import dataclasses
from typing import Any

from armpose.cli._input import json_array as _array
from armpose.cli._input import json_number as _number
from armpose.errors import InvalidInputError

# key -> number of values in one frame (None: any; the server checks the shapes)
FRAME_ARRAYS = {"elbow_px": 2, "wrist_px": 2, "shoulder_in_camera_m": 3, "shoulder_px": 2,
                "rotation_camera_body": 9}
FRAME_SCALARS = ("shoulder_depth_m", "elbow_confidence", "wrist_confidence", "upper_arm_m", "forearm_m")
BATCH_ARRAYS = tuple(FRAME_ARRAYS) + FRAME_SCALARS
MOTION_ARRAYS = ("timestamps_s", "joint_angles_rad", "elbow_in_torso_m", "wrist_in_torso_m")
MOTION_SCALARS = ("upper_arm_m", "forearm_m", "singular_threshold")


def _flag(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise InvalidInputError(key, f"must be true or false, got {value!r}")
    return value


def _record(cls, value: Any, key: str, ints=()):
    """A dataclass (Camera, SolveOptions) from a JSON object with its field names."""
    if not isinstance(value, dict):
        raise InvalidInputError(key, "must be a JSON object")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    required = [n for n, f in fields.items() if f.default is dataclasses.MISSING]
    for name in value:
        if name not in fields:
            raise InvalidInputError(f"{key}.{name}", f"unknown field (expected one of {', '.join(fields)})")
    for name in required:
        if name not in value:
            raise InvalidInputError(f"{key}.{name}", "missing")
    out = {}
    for name, v in value.items():
        path = f"{key}.{name}"
        if name == "distortion":
            out[name] = tuple(_array(v, path).ravel().tolist())
        elif fields[name].type in ("bool", bool):
            out[name] = _flag(v, path)
        elif v is None and fields[name].default is None:
            out[name] = None
        else:
            out[name] = _number(v, path)
            if name in ints:
                if out[name] != int(out[name]) or not 0 <= out[name] < 2**31:
                    raise InvalidInputError(path, f"must be an integer in 0..2^31-1, got {v!r}")
                out[name] = int(out[name])
    return cls(**out)


def _common(doc: dict, out: dict) -> None:
    from armpose_client import Camera, SolveOptions

    out["camera"] = _record(Camera, doc.get("camera"), "camera", ints=("width_px", "height_px"))
    if "side" in doc and doc["side"] not in ("right", "left"):
        raise InvalidInputError("side", f"must be 'right' or 'left', got {doc['side']!r}")
    if "side" in doc:
        out["side"] = doc["side"]
    if "options" in doc:
        out["options"] = _record(SolveOptions, doc["options"], "options")
    for key in ("best_only", "packed"):
        if key in doc:
            out[key] = _flag(doc[key], key)


def _known(doc: dict, keys) -> None:
    for key in doc:
        if key not in keys:
            raise InvalidInputError(key, f"unknown field (expected one of {', '.join(sorted(keys))})")


def solve_kwargs(doc: dict) -> dict:
    """Keyword arguments of ``solve_frame`` (the camera included)."""
    _known(doc, {"camera", "side", "options", "best_only", *FRAME_ARRAYS, *FRAME_SCALARS})
    out: dict = {}
    _common(doc, out)
    for key, size in FRAME_ARRAYS.items():
        if key in doc:
            out[key] = _array(doc[key], key, size).ravel()
    for key in FRAME_SCALARS:
        if key in doc:
            out[key] = _number(doc[key], key)
    for key in ("elbow_px", "wrist_px"):
        if key not in out:
            raise InvalidInputError(key, "missing")
    if "rotation_camera_body" in out:
        out["rotation_camera_body"] = out["rotation_camera_body"].reshape(3, 3)
    return out


def batch_kwargs(doc: dict) -> dict:
    """Keyword arguments of ``solve_batch`` (arrays over the frames)."""
    _known(doc, {"camera", "side", "options", "best_only", "packed", *BATCH_ARRAYS})
    out: dict = {}
    _common(doc, out)
    for key in BATCH_ARRAYS:
        if key in doc:
            out[key] = _array(doc[key], key, scalar=True)
    for key in ("elbow_px", "wrist_px"):
        if key not in out:
            raise InvalidInputError(key, "missing")
    return out


def motion_kwargs(doc: dict) -> dict:
    """Keyword arguments of ``check_motion``."""
    _known(doc, {*MOTION_ARRAYS, *MOTION_SCALARS, "smoothing_window"})
    out: dict = {key: _array(doc[key], key) for key in MOTION_ARRAYS if key in doc}
    out |= {key: _number(doc[key], key) for key in MOTION_SCALARS if key in doc}
    if "timestamps_s" not in out:
        raise InvalidInputError("timestamps_s", "missing")
    if "smoothing_window" in doc:
        w = doc["smoothing_window"]
        if isinstance(w, bool) or not isinstance(w, int) or not 0 <= w < 2**31:
            raise InvalidInputError("smoothing_window", f"must be an integer in 0..2^31-1, got {w!r}")
        out["smoothing_window"] = w
    return out
