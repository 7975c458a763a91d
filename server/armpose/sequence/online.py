"""Fixed-lag Viterbi for streams: provisional answers at once, final ones ``lag`` frames later."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.sequence.costs import DecoderWeights, MotionCost, frames_with_candidates
from armpose.sequence.viterbi import Lattice
from armpose.solution import BatchSolution


@dataclass(frozen=True)
class Decision:
    """The decoder's answer for one frame.

    Attributes:
        frame: frame number, from 0 in push order.
        slot: chosen candidate slot (0..3), or -1 when the frame has no candidate.
        final: False for a provisional answer (may change), True when it will not.
    """

    frame: int
    slot: int
    final: bool


class OnlineDecoder:
    """Decode a stream chunk by chunk (SPEC §8, fixed-lag second-order Viterbi).

    Every pushed frame gets a provisional :class:`Decision` at once (the best path so
    far, smoothed over every frame seen), and a final one as soon as ``lag`` later frames
    have arrived; :meth:`finish` finalises the rest. A final answer never changes, and
    later answers are kept consistent with it (the lattice is pruned to paths through
    it). With ``lag=0`` only final decisions are emitted, at once. Frames without a
    candidate get slot -1 (and are bridged: the motion terms span the gap).

    Args:
        spec: the arm model (joint limits, velocity and acceleration limits).
        method: only ``"viterbi"`` streams.
        lag: frames to wait before a decision is final (>= 0).
        weights: cost weights (default :class:`DecoderWeights`).
    """

    def __init__(self, spec: ArmModelSpec, method: str = "viterbi", lag: int = 5,
                 weights: DecoderWeights | None = None):
        from armpose.errors import InvalidInputError
        if method != "viterbi":
            raise InvalidInputError("method", f"only 'viterbi' can stream, got {method!r}")
        if not isinstance(lag, (int, np.integer)) or lag < 0:
            raise InvalidInputError("lag", f"must be an integer >= 0, got {lag!r}")
        self.spec = spec
        self.lag = int(lag)
        self.weights = weights or DecoderWeights()
        self._lattice = Lattice(MotionCost(spec, self.weights))
        self._n = 0                       # frames pushed
        self._final_upto = 0              # frames [0, _final_upto) are final
        self._last_t: float | None = None
        self._lattice_frame: list[int] = []  # frame number of each lattice entry

    def push(self, solution: BatchSolution, timestamps_s: np.ndarray) -> list[Decision]:
        """Add a chunk of frames; return provisional decisions for the new frames not
        yet final and final decisions for every frame that became final, in frame order."""
        from armpose.errors import InvalidInputError
        from armpose.sequence import check_timestamps
        first = self._n
        try:
            t = check_timestamps(timestamps_s, solution.n, self._last_t)
        except InvalidInputError as exc:  # number the frame in the stream, not the chunk
            frame = None if exc.frame is None else first + exc.frame
            raise InvalidInputError(exc.field, exc.reason, frame) from exc
        for fc in frames_with_candidates(solution, t, self.weights, first_index=first):
            self._lattice.add(fc)
            self._lattice_frame.append(fc.index)
        self._n += solution.n
        if solution.n:
            self._last_t = float(t[-1])
        final = self._finalise(self._n - self.lag)
        provisional = []
        if self.lag > 0:
            slots = self._current()
            provisional = [Decision(i, slots.get(i, -1), False) for i in range(max(first, self._final_upto), self._n)]
        return final + provisional

    def finish(self) -> list[Decision]:
        """Final decisions for every frame not final yet."""
        return self._finalise(self._n)

    def _current(self) -> dict[int, int]:
        """Best current slot of every not-yet-final frame with candidates."""
        m = len(self._lattice)
        first_open = np.searchsorted(self._lattice_frame, self._final_upto)
        path = self._lattice.best_path(m - int(first_open))
        return dict(zip(self._lattice_frame[int(first_open):], path))

    def _finalise(self, upto: int) -> list[Decision]:
        if upto <= self._final_upto:
            return []
        slots = self._current()
        out = []
        m = len(self._lattice)
        for i in range(self._final_upto, upto):
            slot = slots.get(i, -1)
            if slot >= 0:
                pos = int(np.searchsorted(self._lattice_frame, i))
                self._lattice.fix(m - 1 - pos, slot)
            out.append(Decision(i, slot, True))
        self._final_upto = upto
        open_entries = len(self._lattice_frame) - int(np.searchsorted(self._lattice_frame, upto))
        keep = open_entries + 2
        if len(self._lattice_frame) > keep:
            self._lattice.forget(keep)
            del self._lattice_frame[:-keep]
        return out
