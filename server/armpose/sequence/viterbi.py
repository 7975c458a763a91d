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
from armpose.sequence.joint_space import equivalents

INF = np.inf
_STATE_B = np.tile(np.arange(4), 4)        # slot b of state s = 4 a + b
_ROWS16 = np.arange(16)[:, None]
_COLS4 = np.arange(4)[None, :]
_A_COL = np.arange(4)[:, None]
_SURVIVOR = np.arange(16).reshape(4, 4)   # [c, a] -> survivor row 4 c + a


class Lattice:
    """Forward pass run block by block, with back-pointers for any lag.

    Used whole by :func:`armpose.sequence.decode` and with a fixed lag by
    :class:`armpose.sequence.OnlineDecoder`.
    """

    def __init__(self, motion: MotionCost):
        self.motion = motion
        # Per frame (16,): the state (row 4 c + a) at the previous frame that each state
        # (4 a + b) comes from, i.e. 4 · argmin_c + a (-1 at the first frame).
        self.back: list[np.ndarray] = []
        self.cost: np.ndarray | None = None   # D_t (4, 4)
        self._n = 0                           # frames added (also those forgotten)
        self._tail: CandidateArrays | None = None  # the last ≤ 2 frames (context of the next block)
        # Survivor filters of the 16 states (a, b): (5, 4 joints, 16) = q, q̇, P00, P01, P11.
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
        r = kalman.measurement_variance(new.q, new.sigma_q, offset, w.min_sigma_rad)   # (K, 4 cand, 4 joints)
        use_kalman = self._use_kalman
        if use_kalman:
            # Joint-major layouts, so that sums over joints are one reduction over axis 0
            # (bit for bit the same order as numpy's sum over a last axis of 4).
            eq = np.ascontiguousarray(equivalents(new.q, offset).transpose(0, 3, 1, 2))   # (K, 4 j, 4 cand, 4 branch)
            rt = np.ascontiguousarray(r.transpose(0, 2, 1))[:, :, None, :]                # (K, 4 j, 1, 4 cand)
            dt = np.diff(t_s)[ctx - 1:] if ctx else np.concatenate([[0.0], np.diff(t_s)])
            psd = self._psd[:, None]
            # Process noise of each step (kalman.predict's terms, same operations).
            noise_ab = np.stack([psd * dt[:, None, None] ** 3 / 3, psd * dt[:, None, None] ** 2 / 2], axis=1)
            noise_c = psd * dt[:, None, None]
            coef = np.stack([2 * dt, dt], axis=1)[:, :, None, None]                # (K, 2, 1, 1)
            dt = dt.tolist()
        unary = new.unary
        kal = w.kalman
        finite_inputs = bool(np.isfinite(q).all() and np.isfinite(sigma).all() and np.isfinite(t_s).all()
                             and not np.isnan(new.unary).any())
        if t_s.shape[0] > 1:
            v_cost = list(v_cost)
            acc = None if acc is None else list(acc)
        if use_kalman:
            eq, rt, coef, noise_ab, noise_c = list(eq), list(rt), list(coef), list(noise_ab), list(noise_c)
        unary = list(unary)
        cost = self.cost
        back_list = self.back
        x = self._x           # survivors' filters (5, 4 joints, 16 states): q, q̇, P00, P01, P11
        zero_k = np.zeros((4, 4, 4))
        with np.errstate(invalid="ignore"):
            for k in range(k_new):
                g = ctx + k                      # position in the concatenated block
                u = unary[k]
                if self._n == 0:
                    d = np.full((4, 4), INF)
                    d[np.arange(4), np.arange(4)] = u
                    back_list.append(np.full(16, -1, np.int64))
                    if use_kalman:
                        x = np.zeros((5, 4, 16))
                        x[0] = new.q[k][_STATE_B].T
                        x[2] = r[k][_STATE_B].T
                        x[4] = self._speed[:, None] ** 2
                else:
                    if use_kalman:
                        h = dt[k]
                        rk = rt[k]
                        # Prediction (kalman.predict) of the 16 survivors, same operations:
                        # xp = (q + h q̇, q̇, P00 + 2h P01 + h² P11 + Qa, P01 + h P11 + Qb, P11 + Qc)
                        # (in place: x is this frame's own array, rebuilt by the update below)
                        xp = x
                        xp[0] += h * xp[1]
                        xp[2:4] += coef[k] * xp[3:5]          # the product is taken before the sum
                        xp[2] += h * h * xp[4]
                        xp[2:4] += noise_ab[k]
                        xp[4] += noise_c[k]
                        # Scores of the 4 candidates under each survivor (kalman.update).
                        diff = angle_difference(eq[k][:, None], xp[0][:, :, None, None])  # (4 j, 16, 4 cand, 4 branch)
                        e = np.add.reduce(diff * diff, 0).argmin(axis=-1)              # (16, 4 cand)
                        nu = diff[:, _ROWS16, _COLS4, e]                                # (4 j, 16, 4 cand)
                        s = xp[2][:, :, None] + rk
                        k_cost = np.add.reduce(nu * nu / s + np.log(s / rk), 0).reshape(4, 4, 4)
                        if kal != 1.0:
                            k_cost = kal * k_cost
                    else:
                        k_cost = zero_k
                    if self._n == 1:
                        through = np.full((4, 4, 4), INF)
                        through[np.arange(4), np.arange(4)] = np.diagonal(cost)[:, None]  # state (a, a)
                    else:
                        through = cost[:, :, None] + acc[g - 2]
                    through += k_cost
                    if not finite_inputs:  # NaN only from non-finite inputs
                        through[np.isnan(through)] = INF
                    back = through.argmin(axis=0)                              # (a, b)
                    d = np.minimum.reduce(through, 0) + v_cost[g - 1] + u                # = through[back]: no NaN left
                    surv = _SURVIVOR[back, _A_COL].reshape(-1)                # predecessor states (16,)
                    if use_kalman:
                        # Update only the filter each state keeps: survivor (back, a), candidate b.
                        nu_k, s_k = nu[:, surv, _STATE_B], s[:, surv, _STATE_B]   # (4 j, 16)
                        y = xp[:, :, surv]                                     # (5, 4 j, 16)
                        gain = y[2:4] / s_k                                    # k0, k1
                        x = np.empty((5, 4, 16))
                        np.add(y[0:2], gain * nu_k, out=x[0:2])
                        np.subtract(y[2:4], gain[0] * y[2:4], out=x[2:4])
                        np.subtract(y[4], gain[1] * y[3], out=x[4])
                    back_list.append(surv)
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
        if n <= 0:
            return np.empty((16, 0), np.int64)
        states = np.empty((n, 16), np.int64)
        states[n - 1] = np.arange(16)
        back = self.back
        m = len(back)
        for j in range(n - 2, -1, -1):
            back[m - n + j + 1].take(states[j + 1], out=states[j])
        return (states % 4).T

    def best_state(self) -> int:
        """Row (4 a + b) of the best state at the last frame."""
        return int(np.argmin(self.cost))

    def best_path(self, upto: int | None = None) -> list[int]:
        """Slots of the best path ending at the last frame, for the last ``upto`` frames
        (all by default), oldest first."""
        m = len(self.back)
        n = m if upto is None else min(upto, m)
        if n <= 0:
            return []
        state = self.best_state()
        path = [state % 4]
        back = self.back
        for t in range(m - 1, m - n, -1):
            state = int(back[t][state])
            path.append(state % 4)
        return path[::-1]

    def forget(self, keep_last: int) -> None:
        """Drop all but the last ``keep_last`` (>= 2) frames: paths are then never traced
        further back (streams stay bounded in memory)."""
        keep_last = max(int(keep_last), 2)
        if len(self.back) > keep_last:
            del self.back[:-keep_last]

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
