"""The vectorised Viterbi decoder and the incremental online decoder give the same
decisions as the straightforward per-frame implementation they replaced (kept here as the
reference, verbatim but for names): whole sequences, every chunking and lag, gaps and
non-uniform timestamps. Seeds 3000+ (neither the tuning seeds 1000+ nor the reported 0–99)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from armpose.model.spec import ArmModelSpec
from armpose.sequence import Decision, OnlineDecoder, decode, kalman
from armpose.sequence.costs import DecoderWeights, FrameCandidates, MotionCost, frames_with_candidates
from armpose.sequence.evaluation import gesture_recording
from armpose.solver.solution import BatchSolution

INF = np.inf


class ReferenceLattice:
    """The per-frame forward pass before vectorisation (reference)."""

    def __init__(self, motion: MotionCost):
        self.motion = motion
        self.frames: list[FrameCandidates] = []
        self.back: list[np.ndarray] = []      # per frame (4, 4) argmin c, -1 at frames 0/1
        self.cost: np.ndarray | None = None   # D_t (4, 4)
        self._prev_step: tuple | None = None
        self.tracks: kalman.Tracks | None = None  # survivor filters, leading shape (16,) = (a, b)
        w = motion.w
        self._use_kalman = w.kalman > 0
        self._psd = (w.process_accel_fraction * motion.a_max) ** 2 / 30.0
        self._speed = motion.v_max / 3.0

    def __len__(self) -> int:
        return len(self.frames)

    def add(self, frame: FrameCandidates) -> None:
        """Extend the forward pass by one frame that has candidates."""
        u = frame.unary
        w = self.motion.w
        r = kalman.measurement_variance(frame.q, frame.sigma_q, self.motion.offset, w.min_sigma_rad)  # (4, 4)
        if not self.frames:
            d = np.full((4, 4), INF)
            d[np.arange(4), np.arange(4)] = u
            self.back.append(np.full((4, 4), -1, np.int8))
            if self._use_kalman:
                q16 = np.broadcast_to(frame.q[None], (4, 4, 4)).reshape(16, 4)
                r16 = np.broadcast_to(r[None], (4, 4, 4)).reshape(16, 4)
                self.tracks = kalman.start(q16, r16, self._speed)
        else:
            prev = self.frames[-1]
            step = self.motion.step(prev, frame)
            v_cost = np.where(np.isfinite(prev.unary)[:, None] & np.isfinite(u)[None, :], step[0], INF)
            if self._use_kalman:
                pred = kalman.predict(self.tracks, frame.t_s - prev.t_s, self._psd)
                k_cost, updated = kalman.update(pred, frame.q, r, self.motion.offset)   # (16, 4)
                k_cost = w.kalman * k_cost.reshape(4, 4, 4)                             # (c, a, b)
            else:
                k_cost = np.zeros((4, 4, 4))
            if len(self.frames) == 1:
                through = np.full((4, 4, 4), INF)
                through[np.arange(4), np.arange(4)] = np.diagonal(self.cost)[:, None]  # state (a, a)
            else:
                before = self.frames[-2]
                through = self.cost[:, :, None] + self.motion.acceleration((before, prev, frame), self._prev_step, step)
            with np.errstate(invalid="ignore"):
                through = through + k_cost
            through = np.where(np.isnan(through), INF, through)
            back = np.argmin(through, axis=0)                          # (a, b)
            d = np.take_along_axis(through, back[None], 0)[0] + v_cost + u[None, :]
            if self._use_kalman:
                idx = (back * 16 + np.arange(4)[:, None] * 4 + np.arange(4)[None, :]).reshape(-1)
                mean = updated.mean.reshape(64, 4, 2)[idx]
                cov = updated.cov.reshape(64, 4, 2, 2)[idx]
                self.tracks = kalman.Tracks(mean, cov)
            self.back.append(back.astype(np.int8))
            self._prev_step = step
        self.frames.append(frame)
        self.cost = d

    def best_path(self, upto: int | None = None) -> list[int]:
        """Slots of the best path ending at the last frame, for the last ``upto`` frames
        (all by default), oldest first."""
        m = len(self.frames)
        if m == 0:
            return []
        n = m if upto is None else min(upto, m)
        if n <= 0:
            return []
        a, b = np.unravel_index(int(np.argmin(self.cost)), (4, 4))
        path = [int(b)]
        t = m - 1
        while len(path) < n:
            c = int(self.back[t][a, b])
            path.append(int(a))
            a, b = (c, a) if c >= 0 else (a, a)
            t -= 1
        return path[::-1]

    def forget(self, keep_last: int) -> None:
        """Drop all but the last ``keep_last`` (>= 2) frames: paths are then never traced
        further back (streams stay bounded in memory)."""
        keep_last = max(int(keep_last), 2)
        if len(self.frames) > keep_last:
            del self.frames[:-keep_last]
            del self.back[:-keep_last]

    def fix(self, frame_from_end: int, slot: int) -> None:
        """Keep only states whose best path has ``slot`` at the frame ``frame_from_end``
        steps before the last (0 = last), so later answers agree with a final one."""
        m = len(self.frames)
        keep = np.zeros((4, 4), bool)
        for a in range(4):
            for b in range(4):
                if not np.isfinite(self.cost[a, b]):
                    continue
                aa, bb, t = a, b, m - 1
                for _ in range(frame_from_end):
                    c = int(self.back[t][aa, bb])
                    aa, bb = (c, aa) if c >= 0 else (aa, aa)
                    t -= 1
                keep[a, b] = bb == slot
        if keep.any():
            self.cost = np.where(keep, self.cost, INF)


class ReferenceOnlineDecoder:
    """The per-frame fixed-lag decoder before vectorisation (reference)."""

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
        self._lattice = ReferenceLattice(MotionCost(spec, self.weights))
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


def reference_decode(spec, solution, t, weights=None):
    w = weights or DecoderWeights()
    frames = frames_with_candidates(solution, np.asarray(t, dtype=float), w)
    lattice = ReferenceLattice(MotionCost(spec, w))
    for f in frames:
        lattice.add(f)
    out = np.full(solution.n, -1, np.int64)
    out[[f.index for f in frames]] = lattice.best_path()
    return out


def take(sol, lo, hi):
    out = {}
    for f in dataclasses.fields(sol):
        v = getattr(sol, f.name)
        out[f.name] = v[lo:hi] if isinstance(v, np.ndarray) else ([] if f.name == "errors" else v)
    return type(sol)(**out)


def events(dec, sol, t, chunks):
    got, start = [], 0
    for size in chunks:
        pushed = dec.push(take(sol, start, start + size), t[start:start + size])
        got.append([(d.frame, d.slot, d.final) for d in pushed])
        start += size
    got.append([(d.frame, d.slot, d.final) for d in dec.finish()])
    return got


def recordings(spec):
    for seed in (3000, 3001, 3002, 3003):
        for sigma in (0.0, 2.0, 5.0):
            rec = gesture_recording(spec, seed, n_frames=60, sigma_px=sigma, jitter_timestamps=seed % 2 == 1)
            sol = rec.solution
            if seed == 3002:  # a gap: frames without candidates are bridged
                sol.valid[20:24] = False
            yield (seed, sigma), sol, rec.timestamps_s


def test_decode_equals_reference(spec):
    for key, sol, t in recordings(spec):
        np.testing.assert_array_equal(decode(spec, sol, t, "viterbi"), reference_decode(spec, sol, t), err_msg=str(key))


@pytest.mark.parametrize("lag, chunks", [(0, [1] * 60), (5, [30, 30]), (5, [7, 1, 13, 29, 10]), (3, [1] * 60),
                                         (15, [10] * 6), (60, [25, 35])])
def test_online_equals_reference(spec, lag, chunks):
    for key, sol, t in recordings(spec):
        new = events(OnlineDecoder(spec, lag=lag), sol, t, chunks)
        ref = events(ReferenceOnlineDecoder(spec, lag=lag), sol, t, chunks)
        assert new == ref, (key, lag, chunks)
