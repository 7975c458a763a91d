"""One TrackSequence session: solve each chunk, decode it online, emit rows in order.

Fixed-lag semantics (armpose_service.proto, TrackSequenceResponse): a provisional row per
new frame at once, a final row ``lag`` frames later (or at half-close); a provisional row
is dropped when its frame is final in the same answer. Without ``armpose.sequence`` (or
with decoder ``"single"``) every frame is final at once with its best-ranked slot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from armpose.api import ArmPose
from armpose.errors import InvalidInputError
from armpose.sequence import OnlineDecoder
from armpose.service import arrays as ar
from armpose.service import limits as lm
from armpose.service import wire
from armpose.service.requests import PartCache
from armpose.service.solving import read_setup, solve_message
from armpose.service.work import Stop
from armpose.solver.solution import BatchSolution
from armpose_proto.v1 import armpose_service_pb2 as api_pb

DEFAULT_LAG_FRAMES = 5
DECODERS = ("viterbi", "single")
# Stream timestamps: |t| <= 1e10 s and strictly increasing by at least 1 µs (the range of
# armpose.motion: the decoder's motion costs divide by the time steps).
MAX_TIMESTAMP_S = 1e10
MIN_STEP_S = 1e-6
MAX_STREAM_FRAMES = 2 ** 31 - 1


class TrackSession:
    """State of one TrackSequence stream (never shared between streams).

    Args:
        arm: the solver.
        cache: the servicer's request-part cache.
        limits: the service limits (lag, chunk frames, answer bytes, errors).
        config: the stream's ``TrackConfig`` (validated here; paths ``config.…``).
    """

    def __init__(self, arm: ArmPose, cache: PartCache, limits: lm.ServiceLimits, config) -> None:
        self.arm, self.limits = arm, limits
        setup = read_setup(config, arm, cache, "config.")
        method = config.decoder or "viterbi"
        if method == "greedy":
            raise InvalidInputError("config.decoder", "'greedy' needs the whole sequence and cannot stream: "
                                    "use 'viterbi' or 'single', or decode offline (armpose.sequence.decode)")
        if method not in DECODERS:
            raise InvalidInputError("config.decoder", f"must be one of {DECODERS}, got {method!r}")
        lag = int(config.lag_frames) if config.HasField("lag_frames") else DEFAULT_LAG_FRAMES
        if lag > limits.max_lag_frames:
            raise InvalidInputError("config.lag_frames", f"must be <= {limits.max_lag_frames} (the server's "
                                    f"max_lag_frames), got {lag}")
        self.decoder = None
        if method != "single":
            try:
                self.decoder = OnlineDecoder(arm.spec, method=method, lag=lag)
            except InvalidInputError as exc:
                field = {"method": "config.decoder", "lag": "config.lag_frames"}.get(exc.field, exc.field)
                raise InvalidInputError(field, exc.reason) from exc
            # The Viterbi costs weigh motion by each candidate's covariance, and it needs the
            # wrist misses the paper drops (docs/SEQUENCES.md).
            setup = replace(setup, options=replace(setup.options, covariance=True, keep_wrist_misses=True))
        self.setup = setup
        self.decoder_name = method
        self.lag = lag if self.decoder is not None else 0
        self.n = 0
        self.final_upto = 0
        self.last_t: float | None = None
        self.last_solution: BatchSolution | None = None  # (for the array shapes of an answer without rows)
        self.chunks: list[tuple[int, BatchSolution, np.ndarray]] = []  # (first frame, solution, timestamps)

    def check(self, frames) -> int:
        """N of a chunk, checked against the limits (frames, answer bytes) before any work."""
        n = ar.frame_count(frames)
        lm.check_count("max_batch_frames", n, self.limits.max_batch_frames, "send smaller chunks")
        # frame_index is an int32 on the wire: a longer session would wrap it
        lm.check_count("stream_frames", self.n + n, MAX_STREAM_FRAMES, "open a new stream")
        rows = n if self.lag == 0 else 2 * n   # provisional rows + at most n final ones
        lm.check_answer(lm.track_answer_bytes(rows, self.setup.k, self.setup.options.covariance,
                                              self.limits.max_frame_errors), self.limits,
                        "send smaller chunks or ask for CANDIDATE_SELECTION_BEST_ONLY")
        return n

    def push(self, frames, n: int, stop: Stop, info: bool = False):
        """Solve a chunk of ``n`` frames (checked by :meth:`check`) and decode it. Returns
        the answer with the rows that are due (a ``TrackSequenceResponse``, or its
        :class:`~armpose.service.wire.Wire` bytes with raw-bytes arrays; ``info``: with
        the session info)."""
        if not ar.is_given(frames.timestamps_s):
            raise InvalidInputError("frames.timestamps_s", "required in TrackSequence")
        t = ar.read_array(frames.timestamps_s, "frames.timestamps_s")
        if t.shape != (n,):
            raise InvalidInputError("frames.timestamps_s.shape", f"must be [{n}] like elbow_px, got {list(t.shape)}")
        self._check_times(t)
        stop.check(self.n)
        solution, errors, names = solve_message(self.arm, frames, self.setup, n)
        first = self.n
        self.chunks.append((first, solution, t))
        self.last_solution = solution
        self.n += n
        self.last_t = float(t[-1])
        if self.decoder is None:
            best = solution.order[:, 0].astype(np.int64)
            rows = (np.arange(first, first + n), best, np.ones(n, bool))
        else:
            rows = _rows(self.decoder.push(solution, t))
        return self._answer(rows, info, [(err, names, first) for err in errors])

    def empty(self, info: bool = False):
        """The answer to a message without frames (no rows)."""
        return self._answer(_rows([]), info)

    def finish(self):
        """The answer at half-close: final rows of every frame not final yet."""
        decisions = self.decoder.finish() if self.decoder is not None else []
        return self._answer(_rows(decisions), False)

    def _check_times(self, t: np.ndarray) -> None:
        bad = np.flatnonzero(~(np.abs(t) <= MAX_TIMESTAMP_S))
        if bad.size:
            raise InvalidInputError(f"frames.timestamps_s[{int(bad[0])}]",
                                    f"must be finite and within ±{MAX_TIMESTAMP_S:g} s")
        prev = np.concatenate([[-np.inf if self.last_t is None else self.last_t], t[:-1]])
        bad = np.flatnonzero(~(t - prev >= MIN_STEP_S))
        if bad.size:
            i = int(bad[0])
            raise InvalidInputError(f"frames.timestamps_s[{i}]", f"must increase by at least {MIN_STEP_S:g} s "
                                    f"from frame to frame over the stream (frame {self.n + i})")

    def _answer(self, rows: tuple[np.ndarray, np.ndarray, np.ndarray], info: bool,
                errors: Sequence[tuple[InvalidInputError, dict[str, str], int]] = ()):
        """The answer holding ``rows`` (frames, slots, final) and ``errors`` (error, field
        names, frame offset); drops the chunks whose frames are all final."""
        k = self.setup.k
        frames, slots, final = rows
        order = np.lexsort((final, frames))
        frames, slots, final = frames[order], slots[order], final[order]
        arrays, status, times = self._gather(frames, slots, k)
        status = status.copy()  # (scrub marks rows in the answer, not in the kept solutions)
        not_finite = ar.scrub(arrays, status)
        if not_finite:  # (rows are answered in frame order: the row index gives the frame)
            errors = [*errors, *((InvalidInputError("", e.reason, frame=int(frames[e.frame])), {}, 0)
                                 for e in not_finite)]
        fields = {"frame_index": frames, "timestamps_s": times, "is_final": final.astype(np.int32),
                  "status": ar.status_to_proto(status), "chosen_slot": slots}
        errors = list(errors)[:self.limits.max_frame_errors]
        answer = (self._message if self.setup.packed else self._wire)(fields, arrays, k, info, errors)
        if final.any():  # frames are finalised in order: drop chunks that are all final
            self.final_upto = max(self.final_upto, int(frames[final].max()) + 1)
        while self.chunks and self.chunks[0][0] + self.chunks[0][1].n <= self.final_upto:
            self.chunks.pop(0)
        return answer

    def _message(self, fields: dict[str, np.ndarray], arrays: dict[str, np.ndarray], k: int, info: bool,
                 errors) -> api_pb.TrackSequenceResponse:
        """The answer with packed arrays, built through protobuf."""
        answer = api_pb.TrackSequenceResponse()
        if info:
            answer.session.decoder, answer.session.lag_frames = self.decoder_name, self.lag
        for name, arr in fields.items():
            ar.write_array(getattr(answer, name), arr, True)
        ar.fill_candidate_arrays(answer.candidates, arrays, k, True)
        for err, names, offset in errors:
            ar.error_to_proto(err, answer.errors.add(), names, offset)
        return answer

    def _wire(self, fields: dict[str, np.ndarray], arrays: dict[str, np.ndarray], k: int, info: bool,
              errors) -> wire.Wire:
        """The answer with raw-bytes arrays, written as wire bytes around them (as
        SolveBatch: one copy when sent)."""
        answer = wire.Wire()
        if info:
            answer.serialized(_FIELDS["session"], api_pb.TrackSessionInfo(decoder=self.decoder_name,
                                                                          lag_frames=self.lag))
        for name, arr in fields.items():
            answer.message(_FIELDS[name], wire.array_wire(arr, _DTYPES[name]))
        answer.message(_FIELDS["candidates"], wire.candidate_arrays_wire(arrays, k))
        for err, names, offset in errors:
            wire.errors_wire(answer, _FIELDS["errors"], [err], names, offset)
        return answer

    def _gather(self, frames: np.ndarray, slots: np.ndarray, k: int
                ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """Candidate arrays, core status and timestamps of the sorted rows ``frames``."""
        if frames.size and self.chunks and frames[0] >= self.chunks[-1][0]:
            parts = [(self.chunks[-1], frames, slots)]   # the usual case: all rows in the last chunk
        else:
            starts = np.array([c[0] for c in self.chunks], dtype=np.int64)
            which = np.searchsorted(starts, frames, side="right") - 1
            parts = [(self.chunks[int(c)], frames[which == c], slots[which == c]) for c in np.unique(which)]
        if not parts:
            none = np.zeros(0, np.int64)
            arrays = (ar.candidate_arrays(self.last_solution, none, np.zeros((0, k), np.int64))
                      if self.last_solution is not None else {"count": none, "slot": np.zeros((0, k))})
            return arrays, np.zeros(0, np.int8), np.zeros(0)
        gathered, status, times = [], [], []
        for (first, solution, t), rows, chosen in parts:
            local = rows - first
            gathered.append(ar.candidate_arrays(solution, local, ar.ranked_slots(solution, local, k, chosen)))
            status.append(solution.status[local])
            times.append(t[local])
        if len(parts) == 1:
            return gathered[0], status[0], times[0]
        return ar.concat_candidate_arrays(gathered), np.concatenate(status), np.concatenate(times)


_FIELDS = {f.name: f.number for f in api_pb.TrackSequenceResponse.DESCRIPTOR.fields}
_DTYPES = {"frame_index": "<i4", "timestamps_s": "<f8", "is_final": "<i4", "status": "<i4", "chosen_slot": "<i4"}


def _rows(decisions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frames, slots, final) of decoder decisions, dropping a provisional row whose frame
    is final in the same list."""
    final_frames = {d.frame for d in decisions if d.final}
    kept = [d for d in decisions if d.final or d.frame not in final_frames]
    return (np.array([d.frame for d in kept], dtype=np.int64), np.array([d.slot for d in kept], dtype=np.int64),
            np.array([d.final for d in kept], dtype=bool))
