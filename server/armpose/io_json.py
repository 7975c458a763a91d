"""JSON form of requests and results (the CLI's ``armpose solve``; schema in docs/JSON.md).

Parsing never raises anything but :class:`InvalidInputError`, whose ``field`` is the
JSON path of the bad value (``frames[2].shoulder.depth_m``).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from armpose.calibration import load_calibration
from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.inputs import SolveOptions
from armpose.request import Frame, Shoulder, SolveRequest
from armpose.solver.solution import Candidate, FrameSolution


def loads_request(text: str) -> SolveRequest:
    """Parse a JSON request (one frame under ``"frame"`` or many under ``"frames"``)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidInputError("<json>", f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from exc
    return parse_request(doc)


def parse_request(doc: Any) -> SolveRequest:
    """Build a :class:`SolveRequest` from decoded JSON."""
    obj = _object(doc, "<root>")
    unknown = set(obj) - {"camera", "camera_file", "side", "upper_arm_m", "forearm_m", "R_camera_body",
                          "torso_rotation", "options", "frame", "frames"}
    if unknown:
        raise InvalidInputError(sorted(unknown)[0], "unknown field")
    if "camera_file" in obj:
        camera = load_calibration(_string(obj["camera_file"], "camera_file")).camera
    else:
        camera = parse_camera(obj.get("camera"), "camera")
    if ("frame" in obj) == ("frames" in obj):
        raise InvalidInputError("frames", "give exactly one of 'frame' (one object) or 'frames' (a list)")
    raw_frames = [obj["frame"]] if "frame" in obj else obj["frames"]
    if not isinstance(raw_frames, list) or not raw_frames:
        raise InvalidInputError("frames", "must be a non-empty list")
    name = "frame" if "frame" in obj else "frames"
    frames = [_frame(f, f"{name}[{i}]" if name == "frames" else "frame") for i, f in enumerate(raw_frames)]
    options = SolveOptions(**{k: _option(k, v) for k, v in _object(obj.get("options", {}), "options").items()})
    options.validate()
    side = obj.get("side", "right")
    if side not in ("right", "left"):
        raise InvalidInputError("side", f"must be 'right' or 'left', got {side!r}")
    return SolveRequest(
        camera=camera, frames=frames, side=side,
        upper_arm_m=_optional_length(obj, "upper_arm_m", ""),
        forearm_m=_optional_length(obj, "forearm_m", ""),
        R_camera_body=_optional_rotation(obj, ""),
        options=options,
    )


# JSON keys of the camera, with the names they had before they carried units (still read).
CAMERA_KEYS = {"fx_px": "fx", "fy_px": "fy", "cx_px": "cx", "cy_px": "cy", "skew_px": "skew",
               "width_px": "width", "height_px": "height"}
# Older name of the body rotation key (still read).
ROTATION_KEYS = {"R_camera_body": "torso_rotation"}


def _key(obj: dict, key: str, legacy: dict[str, str], prefix: str) -> str | None:
    """The key under which ``obj`` holds ``key`` (its current or its older name), or None;
    both at once is an error."""
    old = legacy[key]
    if key in obj and old in obj:
        raise InvalidInputError(f"{prefix}{key}", f"given twice (as {key!r} and its older name {old!r})")
    return key if key in obj else old if old in obj else None


def parse_camera(value: Any, path: str) -> Camera:
    """Camera from ``{"fx_px", "fy_px", "cx_px", "cy_px", "skew_px"?, "distortion"?, "width_px"?,
    "height_px"?}`` (the older keys without ``_px`` are read too)."""
    obj = _object(value, path)
    keys = {name: _key(obj, name, CAMERA_KEYS, path + ".") for name in CAMERA_KEYS}
    for name in ("fx_px", "fy_px", "cx_px", "cy_px"):
        if keys[name] is None:
            raise InvalidInputError(f"{path}.{name}", "missing")
    dist = obj.get("distortion", [])
    if not isinstance(dist, list):
        raise InvalidInputError(f"{path}.distortion", "must be a list of numbers")
    number = {name: _number(obj[key], f"{path}.{key}") for name, key in keys.items() if key is not None}
    size = {name: _pixels(obj[keys[name]], f"{path}.{keys[name]}") for name in ("width_px", "height_px")
            if keys[name] is not None}
    try:
        return Camera(fx_px=number["fx_px"], fy_px=number["fy_px"], cx_px=number["cx_px"], cy_px=number["cy_px"],
                      skew_px=number.get("skew_px", 0.0),
                      distortion=tuple(_number(v, f"{path}.distortion[{i}]") for i, v in enumerate(dist)), **size)
    except InvalidInputError as exc:
        if exc.field.startswith(path):
            raise
        raise InvalidInputError(exc.field, exc.reason) from exc


def _frame(value: Any, path: str) -> Frame:
    obj = _object(value, path)
    for key in ("elbow_px", "wrist_px", "shoulder"):
        if key not in obj:
            raise InvalidInputError(f"{path}.{key}", "missing")
    return Frame(
        elbow_px=_numbers(obj["elbow_px"], 2, f"{path}.elbow_px"),
        wrist_px=_numbers(obj["wrist_px"], 2, f"{path}.wrist_px"),
        shoulder=_shoulder(obj["shoulder"], f"{path}.shoulder"),
        elbow_confidence=_number(obj.get("elbow_confidence", 1.0), f"{path}.elbow_confidence"),
        wrist_confidence=_number(obj.get("wrist_confidence", 1.0), f"{path}.wrist_confidence"),
        upper_arm_m=_optional_length(obj, "upper_arm_m", path + "."),
        forearm_m=_optional_length(obj, "forearm_m", path + "."),
        R_camera_body=_optional_rotation(obj, path + "."),
        timestamp_s=_number(obj["timestamp_s"], f"{path}.timestamp_s") if "timestamp_s" in obj else None,
    )


def _shoulder(value: Any, path: str) -> Shoulder:
    obj = _object(value, path)
    if "position_in_camera_m" in obj:
        return Shoulder("position", position_in_camera_m=_numbers(obj["position_in_camera_m"], 3,
                                                                  f"{path}.position_in_camera_m"))
    if "pixel_px" not in obj:
        raise InvalidInputError(path, "give 'position_in_camera_m', or 'pixel_px' with 'depth_m' or 'scale_free': true")
    pixel = _numbers(obj["pixel_px"], 2, f"{path}.pixel_px")
    if obj.get("scale_free", False) is True:
        return Shoulder("scale_free", pixel_px=pixel)
    if "depth_m" not in obj:
        raise InvalidInputError(f"{path}.depth_m", "missing (or set 'scale_free': true)")
    depth = _number(obj["depth_m"], f"{path}.depth_m")
    if depth <= 0:
        raise InvalidInputError(f"{path}.depth_m", f"must be > 0 m, got {depth!r}")
    return Shoulder("depth", pixel_px=pixel, depth_m=depth)


def _option(key: str, value: Any):
    """One solver option, typed as SolveOptions declares it (bool or number)."""
    fields = SolveOptions.__dataclass_fields__
    if key not in fields:
        raise InvalidInputError(f"options.{key}", f"unknown option (known: {', '.join(fields)})")
    if isinstance(fields[key].default, bool):
        if not isinstance(value, bool):
            raise InvalidInputError(f"options.{key}", f"must be true or false, got {json.dumps(value)}")
        return value
    return _number(value, f"options.{key}")


def _object(value: Any, path: str) -> dict:
    if not isinstance(value, dict):
        raise InvalidInputError(path, f"must be an object, got {type(value).__name__}")
    return value


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise InvalidInputError(path, "must be a string")
    return value


def _number(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(path, f"must be a number, got {json.dumps(value)}")
    if not math.isfinite(value):
        raise InvalidInputError(path, "must be finite")
    return float(value)


def _pixels(value: Any, path: str) -> int:
    """An image size [px]: a whole number in 0..10^6 (0 = unknown)."""
    number = _number(value, path)
    if number != int(number) or not 0 <= number <= 1_000_000:
        raise InvalidInputError(path, f"must be a whole number of pixels in 0..1000000, got {json.dumps(value)}")
    return int(number)


def _numbers(value: Any, size: int, path: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != size:
        raise InvalidInputError(path, f"must be a list of {size} numbers")
    return np.array([_number(v, f"{path}[{i}]") for i, v in enumerate(value)])


def _optional_length(obj: dict, key: str, prefix: str) -> float | None:
    if key not in obj:
        return None
    value = _number(obj[key], f"{prefix}{key}")
    if value <= 0:
        raise InvalidInputError(f"{prefix}{key}", f"segment length must be > 0 m, got {value!r}")
    return value


def _optional_rotation(obj: dict, prefix: str) -> np.ndarray | None:
    """``R_camera_body`` (or its older name ``torso_rotation``) of ``obj``, if given."""
    key = _key(obj, "R_camera_body", ROTATION_KEYS, prefix)
    return None if key is None else _rotation(obj[key], prefix + key)


def _rotation(value: Any, path: str) -> np.ndarray:
    if not (isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) and len(r) == 3 for r in value)):
        raise InvalidInputError(path, "must be a 3x3 list of lists (rows)")
    return np.array([[_number(v, f"{path}[{i}][{j}]") for j, v in enumerate(row)] for i, row in enumerate(value)])


def candidate_to_dict(c: Candidate) -> dict:
    """JSON-ready dict of one candidate (metres, radians)."""
    out = {
        "slot": c.slot, "elbow_root": c.elbow_root, "wrist_root": c.wrist_root,
        "plausible": c.plausible, "cost": c.cost,
        "elbow_in_camera_m": c.elbow_in_camera_m.tolist(), "wrist_in_camera_m": c.wrist_in_camera_m.tolist(),
        "elbow_in_torso_m": c.elbow_in_torso_m.tolist(), "wrist_in_torso_m": c.wrist_in_torso_m.tolist(),
        "joint_angles_rad": c.joint_angles_rad.tolist(),
        "joint_angles_deg": np.degrees(c.joint_angles_rad).round(3).tolist(),
        "ik_branch": c.ik_branch, "limit_distance_rad": c.limit_distance_rad.tolist(),
        "flags": c.flag_names, "elbow_miss_m": c.elbow_miss_m, "wrist_miss_m": c.wrist_miss_m,
        "elbow_incidence": c.elbow_incidence, "wrist_incidence": c.wrist_incidence,
    }
    if c.elbow_covariance_m2 is not None:
        out["elbow_covariance_m2"] = c.elbow_covariance_m2.tolist()
        out["wrist_covariance_m2"] = c.wrist_covariance_m2.tolist()
    return out


def frame_to_dict(f: FrameSolution) -> dict:
    """JSON-ready dict of one frame's result."""
    return {
        "index": f.index, "status": f.status.name,
        "error": None if f.error is None else {"field": f.error.path, "reason": f.error.reason},
        "candidates": [candidate_to_dict(c) for c in f.candidates],
    }
