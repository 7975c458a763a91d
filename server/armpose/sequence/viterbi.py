"""Second-order Viterbi over the ≤ 4 candidate slots per frame (SPEC §8).

The state at frame t is the pair (slot at the previous frame with candidates, slot
at t), 16 states, so the acceleration cost of a triple is exact. Frames without a
candidate are skipped (bridged): the motion terms use the real time between the frames
that have one, so non-uniform timestamps and gaps need nothing special.

``D_t[a, b] = U_t[b] + V_t[a, b] + min_c (D_{t−1}[c, a] + A_t[c, a, b] + K_t[c, a, b])``
with U the unary, V the velocity and A the acceleration costs (:mod:`armpose.sequence.costs`)
and K the survivor Kalman cost of candidate b under the filter carried by state (c, a)
(:mod:`armpose.sequence.kalman`; per-survivor processing, so the minimisation is exact for
U, V, A and greedy only in which filter a state keeps). At the first frame
``D_0[b, b] = U_0[b]`` (the previous slot is the slot itself, no motion), at the second the
acceleration term is 0.
"""

from __future__ import annotations

import numpy as np

from armpose.sequence import kalman
from armpose.sequence.costs import FrameCandidates, MotionCost

INF = np.inf


class Lattice:
    """Forward pass run frame by frame, with back-pointers for any lag.

    Used whole by :func:`armpose.sequence.decode` and with a fixed lag by
    :class:`armpose.sequence.OnlineDecoder`.
    """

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
