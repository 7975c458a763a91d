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
(:class:`armpose.sequence.costs.CandidateArrays`), computes everything that does not depend
on the recursion — U, V (P, 4, 4), A (P, 4, 4, 4), the candidates' IK-branch equivalents
and measurement variances, the filters' process noise — vectorised over the block, and
then runs only the recursion frame by frame: the 16 survivors' Kalman prediction, the
(16 survivors × 4 candidates) innovations and costs, the min over c, and the update of
the 16 filters each state keeps (not of all 64 pairs). The arithmetic is the same,
operation for operation, as the per-frame formulation in :mod:`armpose.sequence.kalman`
and :meth:`armpose.sequence.costs.MotionCost.step` (tests/test_sequence_equivalence.py
holds the decisions equal to that reference).
"""

from __future__ import annotations

import numpy as np

from armpose.inverse import angle_difference
from armpose.sequence import kalman
from armpose.sequence.costs import CandidateArrays, FrameCandidates, MotionCost
from armpose.sequence.joint_space import equivalents, sum_last

INF = np.inf
_STATE_A = np.repeat(np.arange(4), 4)      # state s = 4 a + b
_STATE_B = np.tile(np.arange(4), 4)
_ROWS16 = np.arange(16)[:, None]
_COLS4 = np.arange(4)[None, :]
_A_COL = np.arange(4)[:, None]


class Lattice:
    """Forward pass run block by block, with back-pointers for any lag.

    Used whole by :func:`armpose.sequence.decode` and with a fixed lag by
    :class:`armpose.sequence.OnlineDecoder`.
    """

    def __init__(self, motion: MotionCost):
        self.motion = motion
        self.back: list[np.ndarray] = []      # per frame (4, 4) argmin c, -1 at frames 0/1
        self.cost: np.ndarray | None = None   # D_t (4, 4)
        self._n = 0                           # frames added (also those forgotten)
        self._tail: CandidateArrays | None = None  # the last ≤ 2 frames (context of the next block)
        # Survivor filters of the 16 states (a, b): (5, 16, 4) = q, q̇, P00, P01, P11 per joint.
        self._x: np.ndarray | None = None
        w = motion.w
        self._use_kalman = w.kalman > 0
        self._psd = (w.process_accel_fraction * motion.a_max) ** 2 / 30.0
        self._speed = motion.v_max / 3.0

    def __len__(self) -> int:
        return len(self.back)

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
        tail = self._tail
        ctx = 0 if tail is None else len(tail)
        if ctx:
            t_s = np.concatenate([tail.t_s, new.t_s])
            q = np.concatenate([tail.q, new.q])
            sigma = np.concatenate([tail.sigma_q, new.sigma_q])
            finite = np.isfinite(np.concatenate([tail.unary, new.unary]))
        else:
            t_s, q, sigma, finite = new.t_s, new.q, new.sigma_q, np.isfinite(new.unary)
        motion, w = self.motion, self.motion.w
        offset = motion.offset
        # Everything that does not depend on the recursion, for the whole block.
        if t_s.shape[0] > 1:
            v_cost, vel, branch = motion.steps(q, sigma, t_s)                   # pair p = (p, p + 1)
            v_cost = np.where(finite[:-1, :, None] & finite[1:, None, :], v_cost, INF)
            acc = motion.accelerations(sigma, t_s, vel, branch) if t_s.shape[0] > 2 else None
        r = kalman.measurement_variance(new.q, new.sigma_q, offset, w.min_sigma_rad)   # (K, 4, 4)
        use_kalman = self._use_kalman
        if use_kalman:
            eq = equivalents(new.q, offset)                                     # (K, 4 cand, 4 branch, 4)
            dt = np.diff(t_s)[ctx - 1:] if ctx else np.concatenate([[0.0], np.diff(t_s)])
            dt = dt.tolist()
            psd = self._psd
        unary = new.unary
        kal = w.kalman
        cost = self.cost
        back_list = self.back
        x = self._x           # survivors' filters (5, 16, 4): q, q̇, P00, P01, P11 per state and joint
        xp = np.empty((5, 16, 4))
        zero_k = np.zeros((4, 4, 4))
        with np.errstate(invalid="ignore"):
            for k in range(k_new):
                g = ctx + k                      # position in the concatenated block
                u = unary[k]
                if self._n == 0:
                    d = np.full((4, 4), INF)
                    d[np.arange(4), np.arange(4)] = u
                    back_list.append(np.full((4, 4), -1, np.int8))
                    if use_kalman:
                        x = np.zeros((5, 16, 4))
                        x[0] = new.q[k][_STATE_B]
                        x[2] = r[k][_STATE_B]
                        x[4] = self._speed**2
                else:
                    if use_kalman:
                        h = dt[k]
                        rk = r[k][None]
                        # Prediction (kalman.predict) of the 16 survivors, same operations.
                        m0, m1, p00, p01, p11 = x
                        np.add(m0, h * m1, out=xp[0])
                        xp[1] = m1
                        np.add(p00 + 2 * h * p01 + h * h * p11, psd * h**3 / 3, out=xp[2])
                        np.add(p01 + h * p11, psd * h**2 / 2, out=xp[3])
                        np.add(p11, psd * h, out=xp[4])
                        # Scores of the 4 candidates under each survivor (kalman.update).
                        diff = angle_difference(eq[k][None], xp[0][:, None, None, :])  # (16, 4 cand, 4 branch, 4)
                        e = sum_last(diff**2).argmin(axis=-1)                     # (16, 4)
                        nu = diff[_ROWS16, _COLS4, e]                                   # (16, 4, 4)
                        s = xp[2][:, None, :] + rk
                        k_cost = kal * sum_last(nu**2 / s + np.log(s / rk)).reshape(4, 4, 4)
                    else:
                        k_cost = zero_k
                    if self._n == 1:
                        through = np.full((4, 4, 4), INF)
                        through[np.arange(4), np.arange(4)] = np.diagonal(cost)[:, None]  # state (a, a)
                    else:
                        through = cost[:, :, None] + acc[g - 2]
                    through = through + k_cost
                    through[np.isnan(through)] = INF
                    back = through.argmin(axis=0)                              # (a, b)
                    d = through.min(axis=0) + v_cost[g - 1] + u[None, :]       # = through[back]: no NaN left
                    if use_kalman:
                        # Update only the filter each state keeps: survivor (back, a), candidate b.
                        surv = (back * 4 + _A_COL).reshape(-1)
                        nu_k, s_k = nu[surv, _STATE_B], s[surv, _STATE_B]
                        y = xp[:, surv]                                        # (5, 16, 4)
                        gain = y[2:4] / s_k                                    # k0, k1
                        x = np.empty((5, 16, 4))
                        np.add(y[0:2], gain * nu_k, out=x[0:2])
                        np.subtract(y[2:4], gain[0] * y[2:4], out=x[2:4])
                        np.subtract(y[4], gain[1] * y[3], out=x[4])
                    back_list.append(back.astype(np.int8))
                cost = d
                self._n += 1
        self._x = x
        self.cost = cost
        keep = max(0, t_s.shape[0] - 2)
        self._tail = CandidateArrays(index=np.zeros(t_s.shape[0] - keep, np.int64), t_s=t_s[keep:], valid=finite[keep:],
                                     q=q[keep:], unary=np.where(finite[keep:], 0.0, INF), sigma_q=sigma[keep:])

    def trace(self, n: int) -> np.ndarray:
        """Slots (16, n) of the best path ending in each state (a, b) (row 4 a + b), over the
        last ``n`` frames (at most the frames kept), oldest first."""
        n = min(int(n), len(self.back))
        out = np.empty((16, max(n, 0)), np.int64)
        if n <= 0:
            return out
        a, b = _STATE_A, _STATE_B
        out[:, n - 1] = b
        back = self.back
        m = len(back)
        for j in range(n - 2, -1, -1):
            c = back[m - 1 - (n - 2 - j)][a, b]
            out[:, j] = a
            a, b = np.where(c >= 0, c, a), a
        return out

    def best_state(self) -> int:
        """Row (4 a + b) of the best state at the last frame."""
        return int(np.argmin(self.cost))

    def best_path(self, upto: int | None = None) -> list[int]:
        """Slots of the best path ending at the last frame, for the last ``upto`` frames
        (all by default), oldest first."""
        m = len(self.back)
        if m == 0:
            return []
        n = m if upto is None else min(upto, m)
        if n <= 0:
            return []
        a, b = divmod(self.best_state(), 4)
        path = [b]
        back = self.back
        t = m - 1
        while len(path) < n:
            c = int(back[t][a, b])
            path.append(a)
            a, b = (c, a) if c >= 0 else (a, a)
            t -= 1
        return path[::-1]

    def forget(self, keep_last: int) -> None:
        """Drop all but the last ``keep_last`` (>= 2) frames: paths are then never traced
        further back (streams stay bounded in memory)."""
        keep_last = max(int(keep_last), 2)
        if len(self.back) > keep_last:
            del self.back[:-keep_last]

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
