"""The raw-bytes batch codec: ``Float64Array`` / ``Int32Array`` <-> numpy, the
``FrameArrays`` of SolveBatch and TrackSequence chunks -> solver arrays, and the gathered
``CandidateArrays`` of an answer (their wire bytes: :mod:`armpose.service.wire`).

Convention:
    Arrays travel as ``Float64Array`` / ``Int32Array`` (shape + little-endian bytes or
    packed values, C order). Wire ``FrameStatus`` = core :class:`armpose.FrameStatus` + 1.
    Candidate arrays are ranked along axis 1 (best first), padded with slot -1.
Every reader raises :class:`armpose.InvalidInputError` whose ``field`` is the path in
the request (``frames.wrist_px.shape``, ``config.camera.fx_px`` ...).
"""

from __future__ import annotations

import math

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.flags import FrameStatus
from armpose.solver.frames import FACING_CAMERA
from armpose.solver.inputs import MAX_DISTANCE_M, MAX_PIXEL_PX
from armpose.solver.solution import SLOTS, BatchSolution

# --- arrays -------------------------------------------------------------------------

def is_given(msg) -> bool:
    """True when a Float64Array / Int32Array holds any value."""
    return bool(msg.data) or len(msg.values) > 0 or len(msg.shape) > 0


def read_array(msg, field: str, dtype: str = "<f8") -> np.ndarray:
    """numpy view of a Float64Array (``<f8``) or Int32Array (``<i4``), shaped."""
    shape = tuple(int(s) for s in msg.shape)
    if msg.data:
        if len(msg.values):
            raise InvalidInputError(f"{field}.values", "give data or values, not both")
        itemsize = np.dtype(dtype).itemsize
        if len(msg.data) % itemsize:
            raise InvalidInputError(f"{field}.data", f"length {len(msg.data)} is not a multiple of {itemsize} bytes")
        arr = np.frombuffer(msg.data, dtype=dtype)
    else:
        arr = np.asarray(msg.values, dtype=dtype)
    expected = math.prod(shape) if shape else 1
    if arr.size != expected:
        raise InvalidInputError(f"{field}.shape", f"shape {list(shape)} needs {expected} values, got {arr.size}")
    return arr.reshape(shape)


WIRE_DTYPES = {"Float64Array": "<f8", "Int32Array": "<i4"}


def write_array(msg, arr: np.ndarray, packed: bool = False) -> None:
    """Fill a Float64Array / Int32Array from ``arr`` (bytes unless ``packed``)."""
    a = np.ascontiguousarray(arr, dtype=WIRE_DTYPES[msg.DESCRIPTOR.name])
    msg.shape[:] = a.shape
    if packed:
        msg.values[:] = a.ravel().tolist()
        return
    msg.data = a.tobytes()


def per_frame(msg, field: str, n: int, item_shape: tuple, default) -> np.ndarray:
    """An array given per frame (N, *item) or shared (*item, or a scalar/(1,) when item is
    ``()``), broadcast to (N, *item); ``default`` (or raise when None) when absent."""
    if not is_given(msg):
        if default is None:
            raise InvalidInputError(field, "required")
        return repeat(np.asarray(default, dtype=float), n)
    arr = read_array(msg, field)
    if arr.shape == (n, *item_shape):
        return arr
    if arr.shape == item_shape or (item_shape == () and arr.shape == (1,)):
        return repeat(arr.reshape(item_shape), n)
    want = f"({n}, {', '.join(map(str, item_shape))})".replace(", )", ")")
    raise InvalidInputError(f"{field}.shape", f"must be {want} or {list(item_shape)}, got {list(arr.shape)}")


def repeat(value: np.ndarray, n: int) -> np.ndarray:
    """Read-only (n, *value.shape) view that repeats ``value`` with a zero stride, as
    ``np.broadcast_to`` does but at a tenth of its cost (called per field per chunk)."""
    v = value if value.flags.c_contiguous else value.copy()  # (ascontiguousarray makes 0-d 1-d)
    out = np.ndarray((n, *v.shape), v.dtype, v, 0, (0, *v.strides))
    out.flags.writeable = False
    return out

def ranked_slots(solution: BatchSolution, frames: np.ndarray, k: int,
                 chosen: np.ndarray | None = None) -> np.ndarray:
    """(M, k) slots of ``frames`` best first, -1 padded. With ``chosen`` (M,) and k = 1
    the chosen slot is used instead of the best-ranked one."""
    if chosen is not None and k == 1:
        return np.asarray(chosen, dtype=np.int64).reshape(-1, 1)
    return solution.order[frames, :k].astype(np.int64)


def candidate_arrays(solution: BatchSolution, frames: np.ndarray, slots: np.ndarray) -> dict[str, np.ndarray]:
    """Gather the candidate arrays of rows ``frames`` (M,) at ``slots`` (M, K), padding zeroed.

    One ``np.take`` per field over the flat (N·4, ...) view: only the M·K answered
    candidates are touched (BEST_ONLY reads a quarter of the solution), and each result
    already has its wire dtype (``<f8`` or ``<i4``), so encoding it is a single buffer.
    Padding (slot -1) is gathered from slot 0 and then zeroed through the integer index
    of the padded rows, computed once (a boolean mask per field cost 3x more).
    """
    slots = np.asarray(slots, dtype=np.int64)
    shape = slots.shape
    pad = slots < 0
    pad_rows = np.flatnonzero(pad) if pad.any() else None  # into the flat (M·K) outputs
    flat = (np.asarray(frames, dtype=np.int64)[:, None] * SLOTS + (np.where(pad, 0, slots) if pad_rows is not None
                                                                   else slots)).ravel()

    def take(a: np.ndarray, dtype=None) -> np.ndarray:
        out = np.take(a.reshape(-1, *a.shape[2:]), flat, axis=0)
        if dtype is not None and out.dtype != dtype:
            out = out.view(dtype) if out.dtype.itemsize == np.dtype(dtype).itemsize and out.dtype.kind in "iu" \
                else out.astype(dtype)
        if pad_rows is not None:
            out[pad_rows] = 0
        return out.reshape(*shape, *a.shape[2:])

    i4 = np.dtype("<i4")
    out = {
        "count": (~pad).sum(axis=1, dtype=i4),
        "slot": slots.astype(i4),
        "elbow_in_camera_m": take(solution.elbow_in_camera_m),
        "wrist_in_camera_m": take(solution.wrist_in_camera_m),
        "elbow_in_torso_m": take(solution.elbow_in_torso_m),
        "wrist_in_torso_m": take(solution.wrist_in_torso_m),
        "joint_angles_rad": take(solution.joint_angles_rad),
        "ik_branch": take(solution.ik_branch, i4),
        "limit_distance_rad": take(solution.limit_distance_rad),
        "flags": take(solution.flags, i4),  # uint32 bits as int32 (as the wire type)
        "elbow_miss_m": take(solution.elbow_miss_m),
        "wrist_miss_m": take(solution.wrist_miss_m),
        "elbow_incidence": take(solution.elbow_incidence),
        "wrist_incidence": take(solution.wrist_incidence),
        # (M, K, 5): limit, comfort, geometry, motion, total
        "cost": np.concatenate([take(solution.cost), take(solution.total_cost)[..., None]], axis=-1),
        "plausible": take(solution.plausible, i4),
    }
    if solution.elbow_covariance_m2 is not None:
        out["elbow_covariance_m2"] = take(solution.elbow_covariance_m2)
    if solution.wrist_covariance_m2 is not None:
        out["wrist_covariance_m2"] = take(solution.wrist_covariance_m2)
    return out


def concat_candidate_arrays(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Concatenate gathered candidate arrays along the row axis."""
    if len(parts) == 1:
        return parts[0]
    keys = set.intersection(*(set(p) for p in parts))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k in keys}


def fill_candidate_arrays(msg, arrays: dict[str, np.ndarray], k: int, packed: bool) -> None:
    """Fill a ``CandidateArrays`` message."""
    msg.candidates_per_frame = k
    for name, arr in arrays.items():
        write_array(getattr(msg, name), arr, packed)


def status_to_proto(status: np.ndarray) -> np.ndarray:
    """Core FrameStatus values -> wire FrameStatus values."""
    return status.astype(np.int32) + 1


def error_to_proto(err: InvalidInputError, msg, field_names: dict[str, str] | None = None, offset: int = 0) -> None:
    """Fill a ``FrameError`` from a per-frame core error."""
    msg.frame_index = int(err.frame or 0) + offset
    msg.field = (field_names or {}).get(err.field, err.field)
    msg.reason = err.reason

# --- frame arrays (SolveBatch, TrackSequence chunks) ----------------------------------

# Core per-frame field names -> FrameArrays field names (the "shoulder" entry is set per
# request from the shoulder mode used).
ARRAY_FIELDS = {"R_camera_body": "rotation_camera_body", "shoulder": "shoulder_in_camera_m"}


def frame_count(msg, field: str = "frames") -> int:
    """N of a ``FrameArrays`` (first dimension of elbow_px), checked > 0."""
    if not is_given(msg.elbow_px):
        raise InvalidInputError(f"{field}.elbow_px", "required")
    shape = tuple(msg.elbow_px.shape)
    if len(shape) != 2 or shape[1] != 2 or shape[0] == 0:
        raise InvalidInputError(f"{field}.elbow_px.shape", f"must be [N, 2] with N >= 1, got {list(shape)}")
    return int(shape[0])


def arrays_from_proto(msg, camera: Camera, n: int, upper_arm_m: float, forearm_m: float,
                      rotation: np.ndarray | None, field: str = "frames"
                      ) -> tuple[dict[str, np.ndarray], dict[int, InvalidInputError], dict[str, str]]:
    """Per-frame solver arrays of a ``FrameArrays`` with N = ``n`` frames.

    Returns:
        The arrays for :meth:`armpose.BatchInput.build`, the errors of frames whose
        shoulder cannot be resolved (their shoulder is NaN so the solver rejects them),
        and the core-to-wire field-name map for the solver's own per-frame errors.
    """
    f = f"{field}."
    elbow = read_array(msg.elbow_px, f + "elbow_px")
    if not is_given(msg.wrist_px):
        raise InvalidInputError(f + "wrist_px", "required")
    wrist = read_array(msg.wrist_px, f + "wrist_px")
    if wrist.shape != (n, 2):
        raise InvalidInputError(f + "wrist_px.shape", f"must be [{n}, 2] like elbow_px, got {list(wrist.shape)}")
    names = dict(ARRAY_FIELDS)
    pre: dict[int, InvalidInputError] = {}
    has_pos, has_px = is_given(msg.shoulder_in_camera_m), is_given(msg.shoulder_px)
    if has_pos == has_px:
        raise InvalidInputError(f + "shoulder_in_camera_m", "give exactly one of shoulder_in_camera_m and shoulder_px")
    if has_pos:
        if is_given(msg.shoulder_depth_m):
            raise InvalidInputError(f + "shoulder_depth_m", "only with shoulder_px")
        shoulder = per_frame(msg.shoulder_in_camera_m, f + "shoulder_in_camera_m", n, (3,), None)
    else:
        px = per_frame(msg.shoulder_px, f + "shoulder_px", n, (2,), None)
        depth = per_frame(msg.shoulder_depth_m, f + "shoulder_depth_m", n, (), 1.0)
        names["shoulder"] = "shoulder_px"
        with np.errstate(invalid="ignore"):
            good_px = (np.abs(px) <= MAX_PIXEL_PX).all(axis=1)
            bad_depth = ~((depth > 0) & (depth <= MAX_DISTANCE_M))
        shoulder = np.array(camera.pixels_to_rays(np.where(good_px[:, None], px, 0.0)) * depth[:, None])
        for i in np.flatnonzero(~good_px):
            pre[int(i)] = InvalidInputError("shoulder_px", f"must be finite and within ±{MAX_PIXEL_PX:g} px",
                                            frame=int(i))
        for i in np.flatnonzero(bad_depth):
            pre.setdefault(int(i), InvalidInputError("shoulder_depth_m", f"must be a depth in (0, {MAX_DISTANCE_M:g}] m",
                                                     frame=int(i)))
        if pre:
            shoulder[list(pre)] = np.nan
    rot = per_frame(msg.rotation_camera_body, f + "rotation_camera_body", n, (3, 3),
                    FACING_CAMERA if rotation is None else rotation)
    arrays = {
        "elbow_px": elbow, "wrist_px": wrist, "shoulder_in_camera_m": shoulder,
        "upper_arm_m": per_frame(msg.upper_arm_m, f + "upper_arm_m", n, (), upper_arm_m),
        "forearm_m": per_frame(msg.forearm_m, f + "forearm_m", n, (), forearm_m),
        "R_camera_body": rot,
        "elbow_confidence": per_frame(msg.elbow_confidence, f + "elbow_confidence", n, (), 1.0),
        "wrist_confidence": per_frame(msg.wrist_confidence, f + "wrist_confidence", n, (), 1.0),
    }
    return arrays, pre, names


def merge_errors(solution: BatchSolution, pre: dict[int, InvalidInputError]) -> list[InvalidInputError]:
    """The solver's per-frame errors with the conversion errors ``pre`` (frame -> error)
    taking precedence (:meth:`BatchSolution.merge_errors`)."""
    solution.merge_errors(list(pre.values()))
    return solution.errors


def shifted(err: InvalidInputError, offset: int) -> InvalidInputError:
    """``err`` with its frame index moved by ``offset`` (chunk -> whole request)."""
    if not offset or err.frame is None:
        return err
    return InvalidInputError(err.field, err.reason, frame=err.frame + offset)


NOT_FINITE = "the solution of this frame is not finite (values too extreme for the solver)"


def scrub(arrays: dict[str, np.ndarray], status: np.ndarray) -> list[InvalidInputError]:
    """No NaN or inf in any answer: a row of the gathered ``arrays`` (M, K, ...) with a
    non-finite value loses its candidates (count 0, slots -1, zeros) and gets
    FRAME_STATUS_INVALID_INPUT in ``status`` (M,) (core values, changed in place).
    Returns one error per such row (frame = row). Validation of the inputs' magnitudes
    should make this unreachable; this is the adapter's guarantee. One sum per field
    (NaN and inf propagate), not an elementwise test."""
    floats = [a for a in arrays.values() if a.dtype.kind == "f" and a.size]
    if math.isfinite(sum(float(a.sum()) for a in floats)):  # the usual case: one sum per field
        return []
    bad = np.zeros(len(arrays["count"]), bool)
    for a in floats:
        bad |= ~np.isfinite(a.reshape(a.shape[0], -1).sum(axis=1))
    if not bad.any():
        return []
    rows = np.flatnonzero(bad)
    for name, a in arrays.items():
        a[rows] = -1 if name == "slot" else 0
    status[rows] = FrameStatus.INVALID_INPUT
    return [InvalidInputError("", NOT_FINITE, frame=int(i)) for i in rows]


def with_errors(errors: list[InvalidInputError], more: list[InvalidInputError]) -> list[InvalidInputError]:
    """Two per-frame error lists (distinct frames) merged in frame order."""
    return sorted(errors + more, key=lambda e: e.frame) if more else errors
