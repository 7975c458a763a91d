"""One sequence's solution and decoded path as an Arrow table (one row per frame).

Columns (units in the names; frames: ``_in_camera`` = camera frame, ``_in_torso`` =
torso frame of SPEC §3):

- ``sequence_id``, ``person_id`` (keypoint sources; null for solve requests), ``side``,
  ``frame`` (index in the sequence, or the source's frame number for keypoint sources),
  ``timestamp_s``, ``status`` (FrameStatus name), ``error`` (``field: reason`` or null);
- the chosen posture (the decoder's pick; nulls where the frame has no candidate):
  ``chosen_slot`` (-1: none), ``chosen_rank`` (its place in the frame's ranking, 0 = the
  single-frame best), ``joint_angles_rad`` (4), ``elbow_in_camera_m``, ``wrist_in_camera_m``,
  ``elbow_in_torso_m``, ``wrist_in_torso_m`` (3 each), cost parts ``cost_limit``,
  ``cost_comfort``, ``cost_geometry``, ``cost_motion``, ``cost_total``, ``flags`` (bits of
  CandidateFlag), ``flag_names``, ``plausible``;
- ``candidates``: every candidate of the frame, best first, as structs of ``slot``,
  ``joint_angles_rad``, the four points, ``cost_total``, ``flags`` and ``plausible``.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from armpose.solver.flags import CandidateFlag, FrameStatus
from armpose.solver.solution import BatchSolution

COST_PARTS = ("limit", "comfort", "geometry", "motion")
_POINTS = ("elbow_in_camera_m", "wrist_in_camera_m", "elbow_in_torso_m", "wrist_in_torso_m")
_F64 = pa.float64()


def _vec(n: int) -> pa.DataType:
    return pa.list_(_F64, n)


_CANDIDATE = pa.struct([("slot", pa.int8()), ("joint_angles_rad", _vec(4)),
                        *[(name, _vec(3)) for name in _POINTS],
                        ("cost_total", _F64), ("flags", pa.uint32()), ("plausible", pa.bool_())])
SCHEMA = pa.schema([
    ("sequence_id", pa.string()), ("person_id", pa.string()), ("side", pa.string()), ("frame", pa.int32()), ("timestamp_s", _F64), ("status", pa.string()),
    ("error", pa.string()), ("chosen_slot", pa.int8()), ("chosen_rank", pa.int8()),
    ("joint_angles_rad", _vec(4)), *[(name, _vec(3)) for name in _POINTS],
    *[(f"cost_{part}", _F64) for part in COST_PARTS], ("cost_total", _F64),
    ("flags", pa.uint32()), ("flag_names", pa.list_(pa.string())), ("plausible", pa.bool_()),
    ("candidates", pa.list_(_CANDIDATE)),
])
_FLAGS = [(f.name, int(f.value)) for f in CandidateFlag if f.value]


def _fixed(values: np.ndarray, width: int, mask: np.ndarray | None = None) -> pa.Array:
    """(M, width) floats as fixed-size lists; rows where ``mask`` is False are null."""
    flat = pa.array(np.ascontiguousarray(values, dtype=np.float64).reshape(-1))
    arr = pa.FixedSizeListArray.from_arrays(flat, width)
    if mask is None:
        return arr
    return pa.FixedSizeListArray.from_arrays(flat, width, mask=pa.array(~mask))


def _masked(values: np.ndarray, mask: np.ndarray, dtype: pa.DataType) -> pa.Array:
    return pa.array(values, type=dtype, mask=~mask)


def sequence_table(sequence_id: str, solution: BatchSolution, timestamps_s: np.ndarray,
                   chosen_slot: np.ndarray, *, side: str, person_id: str | None = None,
                   frame_index: np.ndarray | None = None) -> pa.Table:
    """The rows of one sequence (schema :data:`SCHEMA`).

    Args:
        sequence_id: the sequence's id (same on every row).
        solution: the solver's output for its N frames.
        timestamps_s: (N,) frame times [s].
        chosen_slot: (N,) the decoder's slot per frame, -1 where none.
        side: the arm (``"right"`` / ``"left"``).
        person_id: the person of a keypoint source (None for solve requests).
        frame_index: (N,) frame numbers (default 0..N-1).
    """
    n = solution.n
    rows = np.arange(n)
    has = chosen_slot >= 0
    k = np.where(has, chosen_slot, 0)
    ranks = np.argmax(solution.order == k[:, None], axis=1)
    errors = {e.frame: f"{e.field}: {e.reason}" for e in solution.errors}
    flags = np.where(has, solution.flags[rows, k], 0).astype(np.uint32)
    columns: dict[str, pa.Array] = {
        "sequence_id": pa.array([sequence_id] * n, pa.string()),
        "person_id": pa.array([person_id] * n, pa.string()),
        "side": pa.array([side] * n, pa.string()),
        "frame": pa.array(rows if frame_index is None else np.asarray(frame_index), pa.int32()),
        "timestamp_s": pa.array(np.asarray(timestamps_s, np.float64)),
        "status": pa.array([FrameStatus(int(s)).name for s in solution.status], pa.string()),
        "error": pa.array([errors.get(i) for i in range(n)], pa.string()),
        "chosen_slot": pa.array(np.where(has, chosen_slot, -1), pa.int8()),
        "chosen_rank": _masked(ranks, has, pa.int8()),
        "joint_angles_rad": _fixed(solution.joint_angles_rad[rows, k], 4, has),
    }
    for name in _POINTS:
        columns[name] = _fixed(getattr(solution, name)[rows, k], 3, has)
    for j, part in enumerate(COST_PARTS):
        columns[f"cost_{part}"] = _masked(solution.cost[rows, k, j], has, _F64)
    columns["cost_total"] = _masked(solution.total_cost[rows, k], has, _F64)
    columns["flags"] = _masked(flags, has, pa.uint32())
    columns["flag_names"] = pa.array([[name for name, bit in _FLAGS if f & bit] if h else None
                                      for f, h in zip(flags.tolist(), has.tolist())], pa.list_(pa.string()))
    columns["plausible"] = _masked(solution.plausible[rows, k], has, pa.bool_())
    columns["candidates"] = _candidates(solution)
    return pa.Table.from_pydict(columns, schema=SCHEMA)


def _candidates(solution: BatchSolution) -> pa.Array:
    """Per frame, the list of its valid candidates best first (structs of :data:`_CANDIDATE`)."""
    count = solution.count.astype(np.int64)
    keep = np.arange(solution.order.shape[1])[None, :] < count[:, None]
    frame = np.repeat(np.arange(solution.n), count)
    slot = solution.order[keep].astype(np.int64)
    fields = [pa.array(slot, pa.int8()), _fixed(solution.joint_angles_rad[frame, slot], 4)]
    fields += [_fixed(getattr(solution, name)[frame, slot], 3) for name in _POINTS]
    fields += [pa.array(solution.total_cost[frame, slot], _F64), pa.array(solution.flags[frame, slot], pa.uint32()),
               pa.array(solution.plausible[frame, slot], pa.bool_())]
    structs = pa.StructArray.from_arrays(fields, fields=list(_CANDIDATE))
    offsets = pa.array(np.concatenate([[0], np.cumsum(count)]).astype(np.int32))
    return pa.ListArray.from_arrays(offsets, structs)
