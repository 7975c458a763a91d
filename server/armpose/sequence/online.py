"""Fixed-lag Viterbi for streams: provisional answers at once, final ones ``lag`` frames later."""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.sequence.costs import DecoderWeights, MotionCost, candidate_arrays
from armpose.sequence.points import PointDecoder
from armpose.sequence.viterbi import Lattice
from armpose.solver.solution import BatchSolution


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
        # DecoderWeights(points=…): the point-space Viterbi streams instead (same contract).
        self._points = None if self.weights.points is None else PointDecoder(self.weights.points, self.lag)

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
        if self._points is not None:
            final = self._points.push(solution, t)
            self._n += solution.n
            self._last_t = float(t[-1]) if solution.n else self._last_t
            return self._point_decisions(final, first)
        block = candidate_arrays(solution, t, self.weights, first_index=first)
        self._lattice.extend(block)            # one vectorised block, then the recursion
        self._lattice_frame.extend(block.index.tolist())
        self._n += solution.n
        if solution.n:
            self._last_t = float(t[-1])
        return self._decide(self._n - self.lag, first, provisional=self.lag > 0)

    def finish(self) -> list[Decision]:
        """Final decisions for every frame not final yet."""
        if self._points is not None:
            return self._point_decisions(self._points.finish(), None)
        return self._decide(self._n, self._n, provisional=False)

    def _point_decisions(self, final: dict[int, int], first_new: int | None) -> list[Decision]:
        """The point-space decoder's final decisions, then (after a push, with a lag) the
        provisional ones of the new frames not final yet."""
        out = [Decision(i, s, True) for i, s in sorted(final.items())]
        if first_new is not None and self.lag > 0:
            dec = self._points
            path = dec.provisional()
            out += [Decision(i, path.get(i, -1), False) for i in range(max(first_new, dec.next_final), dec.n)]
        return out

    def _open_paths(self) -> tuple[int, np.ndarray]:
        """Lattice position of the first not-yet-final frame, and the best paths (16, W)
        of every end state over the W open lattice frames (one vectorised back-trace)."""
        first_open = bisect_left(self._lattice_frame, self._final_upto)
        return first_open, self._lattice.trace(len(self._lattice_frame) - first_open)

    def _decide(self, upto: int, first_new: int, provisional: bool) -> list[Decision]:
        """Finalise frames [_final_upto, upto), then (if asked) provisional decisions for
        frames [max(first_new, _final_upto), _n)."""
        out: list[Decision] = []
        if upto <= self._final_upto and not provisional:
            return out
        first_open, paths = self._open_paths()
        frames = self._lattice_frame
        if upto > self._final_upto:
            best = paths[self._lattice.best_state()].tolist() if paths.shape[1] else []
            slots = dict(zip(frames[first_open:], best))
            out = [Decision(i, slots.get(i, -1), True) for i in range(self._final_upto, upto)]
            # Prune to the paths through every newly final slot (Lattice.fix for each of
            # them in turn; the best path goes through all, so one mask does it).
            cols = bisect_left(frames, upto) - first_open
            if cols > 0:
                self._lattice.restrict((paths[:, :cols] == np.asarray(best[:cols])).all(axis=1))
            self._final_upto = upto
            open_entries = len(frames) - bisect_left(frames, upto)
            keep = open_entries + 2
            if len(frames) > keep:
                self._lattice.forget(keep)
                drop = len(frames) - keep
                del frames[:drop]
                first_open -= drop
                paths = paths[:, max(0, -first_open):] if first_open < 0 else paths
                first_open = max(first_open, 0)
        if provisional:
            # The best state after the fixes (its path is unchanged by them, see Lattice.fix).
            now = bisect_left(frames, self._final_upto)
            best = paths[self._lattice.best_state(), now - first_open:].tolist() if paths.shape[1] else []
            slots = dict(zip(frames[now:], best))
            out += [Decision(i, slots.get(i, -1), False) for i in range(max(first_new, self._final_upto), self._n)]
        return out
