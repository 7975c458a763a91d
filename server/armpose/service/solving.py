"""SolveFrame and SolveBatch: request -> solver -> answer, without gRPC.

Bad-frame policy: SolveFrame fails the call with INVALID_ARGUMENT naming the field;
SolveBatch answers every frame, a bad one with FRAME_STATUS_INVALID_INPUT and a
FrameError (the first ``max_frame_errors`` are listed); request-wide problems
(camera, options, shapes) fail the call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.api import ArmPose
from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.request import SolveRequest
from armpose.service import arrays as ar
from armpose.service import limits as lm
from armpose.service import messages as mg
from armpose.service import wire
from armpose.service.requests import PartCache
from armpose.service.work import Stop
from armpose.solver.solution import BatchSolution
from armpose_proto.v1 import armpose_service_pb2 as api_pb
from armpose_proto.v1 import types_pb2 as pb

_BATCH_FIELDS = {f.name: f.number for f in api_pb.SolveBatchResponse.DESCRIPTOR.fields}


@dataclass(frozen=True)
class Setup:
    """The request-wide part of a SolveBatch request or a TrackConfig (validated).

    Attributes:
        camera, side, options: as the core takes them.
        upper_arm_m, forearm_m: segment lengths [m] (the model's when not given).
        rotation: (3, 3) body frame in the camera, or None (facing the camera).
        k: candidates per answered frame (1 with BEST_ONLY, else 4).
        packed: answers with packed values instead of raw bytes.
    """

    camera: Camera
    side: str
    options: SolveOptions
    upper_arm_m: float
    forearm_m: float
    rotation: np.ndarray | None
    k: int
    packed: bool


def read_setup(msg, arm: ArmPose, cache: PartCache, prefix: str = "") -> Setup:
    """:class:`Setup` of a SolveBatchRequest (``prefix`` "") or a TrackConfig ("config.")."""
    camera = cache.camera(msg, prefix + "camera")
    options = cache.options(msg.options, prefix + "options")
    side = mg.side_from_proto(msg.side, prefix + "side")
    spec = arm.spec
    l1 = mg.optional_length(msg, "upper_arm_m", prefix + "upper_arm_m")
    l2 = mg.optional_length(msg, "forearm_m", prefix + "forearm_m")
    rotation = cache.rotation(msg.rotation_camera_body, prefix + "rotation_camera_body")
    return Setup(camera, side, options, spec.upper_arm_m if l1 is None else l1, spec.forearm_m if l2 is None else l2,
                 rotation, 1 if msg.selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4,
                 msg.response_encoding == pb.ARRAY_ENCODING_PACKED)


def solve_frame(arm: ArmPose, cache: PartCache, req: api_pb.SolveFrameRequest) -> wire.Wire:
    """The SolveFrameResponse (wire bytes) of one frame; raises on a bad field."""
    camera = cache.camera(req)
    mode = req.shoulder.WhichOneof("mode")
    # Same checks, in the same order, as building a SolveRequest (frame, side, lengths,
    # rotation, options), but the one frame goes straight into solver arrays.
    if not (req.HasField("elbow") and req.HasField("wrist") and mode):
        mg.frame_from_proto(req)  # raises naming the missing field
    side = mg.side_from_proto(req.side)
    l1 = mg.optional_length(req, "upper_arm_m")
    l2 = mg.optional_length(req, "forearm_m")
    rot = cache.rotation(req.rotation_camera_body, "rotation_camera_body")
    options = cache.options(req.options, "options")
    spec = arm.spec
    inp = mg.frame_input(req, camera, side, spec.upper_arm_m if l1 is None else l1,
                         spec.forearm_m if l2 is None else l2, rot)
    if inp is None:  # a non-finite value or a bad depth: the reference path names it
        solution = arm.solve_batch(SolveRequest(camera=camera, frames=[mg.frame_from_proto(req)], side=side,
                                                upper_arm_m=l1, forearm_m=l2, R_camera_body=rot,
                                                options=options))
    else:
        solution = arm.solve_arrays(inp, options)
    if solution.errors:
        err = solution.errors[0]
        raise InvalidInputError(mg.frame_field(err.field, mode), err.reason)
    try:
        return wire.frame_answer(solution, 0, 1 if req.selection == pb.CANDIDATE_SELECTION_BEST_ONLY else 4)
    except wire.NotFinite:  # (validation of the magnitudes should make this unreachable)
        raise InvalidInputError("", ar.NOT_FINITE) from None


def check_batch(n: int, setup: Setup, limits: lm.ServiceLimits) -> None:
    """Refuse, before any work, a SolveBatch whose frames or answer exceed the limits."""
    lm.check_count("max_batch_frames", n, limits.max_batch_frames, "split the batch")
    lm.check_answer(lm.batch_answer_bytes(n, setup.k, setup.options.covariance, limits.max_frame_errors), limits,
                    "ask for CANDIDATE_SELECTION_BEST_ONLY, no covariance, or split the batch")


def solve_chunks(arm: ArmPose, frames: api_pb.FrameArrays, setup: Setup, n: int, limits: lm.ServiceLimits,
                 stop: Stop, field: str = "frames"):
    """Solve the N frames of ``frames`` in chunks of ``limits.chunk_frames``, checking
    ``stop`` before each; gather each chunk's answered candidates at once (the solution
    itself is dropped). Returns (per-chunk candidate arrays, status (N,) core values,
    errors with frame indices over the N frames, core-to-wire field names)."""
    values, pre, names = ar.arrays_from_proto(frames, setup.camera, n, setup.upper_arm_m, setup.forearm_m,
                                              setup.rotation, field)
    parts, status, errors = [], np.empty(n, np.int8), []
    for a in range(0, n, limits.chunk_frames):
        stop.check(a)
        b = min(a + limits.chunk_frames, n)
        solution = _solve(arm, setup, values, a, b, n)
        chunk_errors = ar.merge_errors(solution, {i - a: e for i, e in pre.items() if a <= i < b})
        rows = np.arange(b - a)
        gathered = ar.candidate_arrays(solution, rows, ar.ranked_slots(solution, rows, setup.k))
        chunk_errors = ar.with_errors(chunk_errors, ar.scrub(gathered, solution.status))
        parts.append(gathered)
        status[a:b] = solution.status
        errors.extend(ar.shifted(e, a) for e in chunk_errors)
    return parts, status, errors, names


def solve_message(arm: ArmPose, frames: api_pb.FrameArrays, setup: Setup, n: int, field: str = "frames"
                  ) -> tuple[BatchSolution, list[InvalidInputError], dict[str, str]]:
    """Solve the N frames of ``frames`` at once (a TrackSequence chunk): the solution, its
    per-frame errors (conversion errors first) and the core-to-wire field names."""
    values, pre, names = ar.arrays_from_proto(frames, setup.camera, n, setup.upper_arm_m, setup.forearm_m,
                                              setup.rotation, field)
    solution = _solve(arm, setup, values, 0, n, n)
    return solution, ar.merge_errors(solution, pre), names


def _solve(arm: ArmPose, setup: Setup, values: dict[str, np.ndarray], a: int, b: int, n: int) -> BatchSolution:
    # The arrays are (N, ...) float64 (shapes checked by arrays_from_proto); shared values
    # stay broadcast views instead of being copied N times by build().
    part = values if (a, b) == (0, n) else {key: v[a:b] for key, v in values.items()}
    return arm.solve_arrays(BatchInput(camera=setup.camera, side=setup.side, **part), setup.options)


def batch_answer(parts, status: np.ndarray, errors: list[InvalidInputError], names: dict[str, str],
                 setup: Setup, limits: lm.ServiceLimits):
    """The SolveBatchResponse: a protobuf message (packed) or :class:`wire.Wire` (bytes)."""
    n = status.shape[0]
    errors = errors[:limits.max_frame_errors]
    if setup.packed:
        resp = api_pb.SolveBatchResponse(frame_count=n)
        ar.write_array(resp.status, ar.status_to_proto(status), True)
        ar.fill_candidate_arrays(resp.candidates, ar.concat_candidate_arrays(parts), setup.k, True)
        for err in errors:
            ar.error_to_proto(err, resp.errors.add(), names)
        return resp
    # Raw bytes: wire bytes around the gathered arrays (wire.py says why).
    answer = wire.Wire()
    answer.varint(_BATCH_FIELDS["frame_count"], n)
    answer.message(_BATCH_FIELDS["status"], wire.array_wire(ar.status_to_proto(status), "<i4"))
    answer.message(_BATCH_FIELDS["candidates"], wire.candidate_arrays_wire(parts, setup.k))
    wire.errors_wire(answer, _BATCH_FIELDS["errors"], errors, names)
    return answer
