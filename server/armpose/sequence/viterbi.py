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

Implementation: :meth:`Lattice.extend` takes a block of frames as arrays
(:class:`armpose.sequence.costs.CandidateArrays`). What does not depend on the recursion
is computed for the whole block: V (P, 4, 4) and A (P, 4, 4, 4) in one compiled pass
(:meth:`armpose.sequence.costs.MotionCost.block_costs`), the observability weights and
measurement variances in numpy. The recursion then runs frame by frame in compiled
kernels (:mod:`armpose.sequence.kernels`), one call per frame: the costs and the min over
c, the update of the 16 filters the states keep (not of all 64 pairs), then the next
frame's Kalman prediction and (16 survivors × 4 candidates) innovations. Between two
calls numpy takes the log of the innovation ratios: its SIMD log differs from libm's by
an ULP now and then, and the reference is numpy. The arithmetic is the same, operation
for operation, as the per-frame formulation in :mod:`armpose.sequence.kalman` and
:meth:`armpose.sequence.costs.MotionCost.step` (tests/test_sequence_equivalence.py holds
the decisions equal to that reference; tests/test_sequence_kernels.py the block costs,
bit for bit). Decoding runs at ≈ 100 k frames/s (≈ 15 k with the former numpy recursion).
"""

from __future__ import annotations

import numpy as np

from armpose.sequence import kalman, kernels
from armpose.sequence.costs import CandidateArrays, FrameCandidates, MotionCost
from armpose.sequence.joint_space import observability

INF = np.inf
_STATE_B = np.tile(np.arange(4), 4)        # slot b of state s = 4 a + b
_NO_ACC = np.zeros((4, 4, 4))              # the acceleration argument at the second frame (unused)


class Lattice:
    """Forward pass run block by block, with back-pointers for any lag.

    Used whole by :func:`armpose.sequence.decode` and with a fixed lag by
    :class:`armpose.sequence.OnlineDecoder`.
    """

    def __init__(self, motion: MotionCost):
        self.motion = motion
        # Rows [_lo, _hi) of _back: per frame kept (16,), the state (row 4 c + a) at the
        # previous frame that each state (4 a + b) comes from, i.e. 4 · argmin_c + a
        # (-1 at the first frame). One growing array, so back-traces are one kernel call.
        self._back = np.empty((64, 16), np.int64)
        self._lo = self._hi = 0
        self.cost: np.ndarray | None = None   # D_t (4, 4)
        self._n = 0                           # frames added (also those forgotten)
        # The last ≤ 2 frames (context of the next block): t_s, q, sigma_q, finite unary.
        self._tail: tuple[np.ndarray, ...] | None = None
        # Survivor filters of the 16 states (a, b): (5, 4 joints, 16) = q, q̇, P00, P01, P11.
        self._x: np.ndarray | None = None
        w = motion.w
        self._use_kalman = w.kalman > 0
        self._psd = np.ascontiguousarray((w.process_accel_fraction * motion.a_max) ** 2 / 30.0, dtype=float)
        self._speed = motion.v_max / 3.0
        # Per-frame scratch of the recursion: ν, S, S / R, log(S / R) (candidate, joint, survivor).
        self._scratch = np.zeros((4, 4, 4, 16))

    def __len__(self) -> int:
        return self._hi - self._lo

    @property
    def back(self) -> np.ndarray:
        """(frames kept, 16) back-pointers, oldest first (a view)."""
        return self._back[self._lo:self._hi]

    def add(self, frame: FrameCandidates) -> None:
        """Extend the forward pass by one frame that has candidates."""
        self.extend(CandidateArrays(
            index=np.array([frame.index]), t_s=np.array([frame.t_s], dtype=float), valid=frame.valid[None],
            q=frame.q[None], unary=frame.unary[None], sigma_q=np.asarray(frame.sigma_q, dtype=float)[None]))

    def extend(self, new: CandidateArrays) -> None:
        """Extend the forward pass by a block of frames that all have candidates."""
        k_new = len(new)
        if k_new == 0:
            return
        ctx = 0 if self._tail is None else self._tail[0].shape[0]
        if ctx:    # the block with the last ≤ 2 frames before it (the motion terms span them)
            t_s, q, sigma, finite = (np.concatenate([old, cur]) for old, cur in zip(self._tail, (
                new.t_s, new.q, new.sigma_q, np.isfinite(new.unary))))
        else:
            t_s, q, sigma, finite = new.t_s, new.q, new.sigma_q, np.isfinite(new.unary)
        motion, w = self.motion, self.motion.w
        # Everything that does not depend on the recursion, for the whole block.
        obs = observability(q, motion.offset)                                  # (T, 4 cand, 4 joints)
        v_cost, acc = motion.block_costs(q, obs, sigma, t_s, finite)           # pair p = (p, p + 1), triple at p + 1
        r = kalman.measurement_variance(new.q, new.sigma_q, motion.offset, w.min_sigma_rad, obs[ctx:])  # (K, 4, 4)
        unary = np.ascontiguousarray(new.unary, dtype=float)
        back = self._reserve(k_new)
        start = 0
        if self._n == 0:
            self._start(unary[0], new.q[0], r[0], back[0])
            start = 1
        if start < k_new:
            # Step [s] of each new frame from the one before it (the first frame has none).
            dt = np.diff(t_s)[ctx - 1:] if ctx else np.concatenate([[0.0], np.diff(t_s)])
            self._recurse(start, ctx, dt, np.ascontiguousarray(q[ctx:], dtype=float), np.ascontiguousarray(r),
                          v_cost, acc, unary, back)
        self._n += k_new
        self._hi += k_new
        self._tail = tuple(a[-2:] for a in (t_s, q, sigma, finite))

    def _start(self, u: np.ndarray, q: np.ndarray, r: np.ndarray, back: np.ndarray) -> None:
        """The first frame: ``D_0[b, b] = U_0[b]``, the filters start at the candidates."""
        d = np.full((4, 4), INF)
        d[np.arange(4), np.arange(4)] = u
        self.cost = d
        back[:] = -1
        x = np.zeros((5, 4, 16))
        if self._use_kalman:
            x[0] = q[_STATE_B].T
            x[2] = r[_STATE_B].T
            x[4] = self._speed[:, None] ** 2
        self._x = x

    def _recurse(self, start: int, ctx: int, dt: np.ndarray, q: np.ndarray, r: np.ndarray, v_cost: np.ndarray,
                 acc: np.ndarray, unary: np.ndarray, back: np.ndarray) -> None:
        """The forward recursion over the block's new frames [start, K): per frame, numpy's
        log of the innovation ratios, then one kernel call (kernels.step), which updates
        ``cost``, the filters and ``back`` (K, 16) in place.

        ``dt`` (K,) [s], ``q`` (K, 4, 4) [rad], ``r`` (K, 4, 4) [rad²]: the new frames';
        ``v_cost``, ``acc``: the block's motion costs with its ``ctx`` context frames.
        """
        work = self._scratch                  # ν, S, S / R, log(S / R)
        offset = np.ascontiguousarray(self.motion.offset, dtype=float)
        use_kalman, kal, psd, x = self._use_kalman, float(self.motion.w.kalman), self._psd, self._x
        if acc.shape[0] == 0:                 # (never read: only at the lattice's second frame)
            acc = _NO_ACC[None]
        dt3 = dt ** 3                          # numpy's pow (kalman.predict's dt**3), not the kernel's
        if use_kalman:
            kernels.score_frame(start, dt, dt3, psd, x, q, offset, r, work)
        ratio, log_ratio = work[2], work[3]
        cost, n_before, step, log = self.cost, self._n, kernels.step, np.log
        for k in range(start, len(unary)):
            if use_kalman:
                log(ratio, out=log_ratio)
            step(k, n_before, ctx, use_kalman, kal, cost, x, work, acc, v_cost, unary, back, dt, dt3, psd, q, offset, r)

    def _reserve(self, k: int) -> np.ndarray:
        """Room for k more back-pointer rows; returns them (k, 16), to be filled."""
        buf, lo, hi = self._back, self._lo, self._hi
        if hi + k > buf.shape[0]:
            kept = hi - lo
            if 2 * (kept + k) > buf.shape[0]:
                grown = np.empty((2 * (kept + k), 16), np.int64)
            else:
                grown = buf
            grown[:kept] = buf[lo:hi]
            self._back, self._lo, self._hi = grown, 0, kept
        return self._back[self._hi:self._hi + k]

    def trace(self, n: int) -> np.ndarray:
        """Slots (16, n) of the best path ending in each state (a, b) (row 4 a + b), over the
        last ``n`` frames (at most the frames kept), oldest first."""
        n = min(int(n), len(self))
        if n <= 0:
            return np.empty((16, 0), np.int64)
        return (kernels.trace_states(self.back, n) % 4).T

    def best_state(self) -> int:
        """Row (4 a + b) of the best state at the last frame."""
        return int(np.argmin(self.cost))

    def best_path(self, upto: int | None = None) -> list[int]:
        """Slots of the best path ending at the last frame, for the last ``upto`` frames
        (all by default), oldest first."""
        m = len(self)
        n = m if upto is None else min(upto, m)
        if n <= 0:
            return []
        return self.trace(n)[self.best_state()].tolist()

    def forget(self, keep_last: int) -> None:
        """Drop all but the last ``keep_last`` (>= 2) frames: paths are then never traced
        further back (streams stay bounded in memory)."""
        keep_last = max(int(keep_last), 2)
        self._lo = max(self._lo, self._hi - keep_last)

    def restrict(self, keep: np.ndarray) -> None:
        """Keep only the states (16,) marked (rows 4 a + b), if any of them is finite: the
        combined effect of :meth:`fix` for several frames of the best path."""
        keep = np.isfinite(self.cost).reshape(-1) & keep
        if keep.any():
            self.cost = np.where(keep.reshape(4, 4), self.cost, INF)

    def fix(self, frame_from_end: int, slot: int, paths: np.ndarray | None = None) -> None:
        """Keep only states whose best path has ``slot`` at the frame ``frame_from_end``
        steps before the last (0 = last), so later answers agree with a final one.

        ``paths``: a :meth:`trace` of at least ``frame_from_end + 1`` frames, to reuse.
        """
        if paths is None or paths.shape[1] <= frame_from_end:
            paths = self.trace(frame_from_end + 1)
        keep = np.isfinite(self.cost).reshape(-1) & (paths[:, paths.shape[1] - 1 - frame_from_end] == slot)
        if keep.any():
            self.cost = np.where(keep.reshape(4, 4), self.cost, INF)
