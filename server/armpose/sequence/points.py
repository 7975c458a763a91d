"""A Viterbi decoder in point space with a motion model fitted to real motion.

The joint-space decoder (:mod:`armpose.sequence.viterbi`) was tuned on synthetic
gestures; on real arm motion (benchmarks/real_motion.py) it often stays on the mirror
branch for long stretches. This one tracks what the camera sees: the elbow and wrist
points (camera frame), each with a constant-velocity Kalman filter per Viterbi survivor
(state: position and velocity, white-noise acceleration of power spectral density
``accel_psd_m2_s3`` per axis, fitted to real motion by :func:`fit_accel_psd`).

For a path through the slots ``s_0, s_1, …`` (one per frame with candidates) the cost is

    Σ_k unary(s_k) + Σ_k motion(s_{k−1} → s_k),

- unary: the solution's ``total_cost`` (e.g. armpose.prior.rerank's: limit excess, prior
  nats, geometry NLL) times ``weight_unary``;
- motion: the negative log-likelihood of the candidate's points under the survivor's
  prediction, ``½ νᵀ S⁻¹ ν + ½ log(det S / det R)`` summed over elbow and wrist (ν the
  innovation, S = P_pred + R, R the candidate's covariance; the log R term is the change
  of variables that makes candidates with different covariances comparable), made
  robust: beyond ``outlier_nats`` a candidate counts as an outlier (cost
  ``outlier_nats``, the filter keeps its prediction);
- missing frames (no candidate): skipped, the filters predict across the gap (Δt is
  whatever the timestamps say).

Survivors (one per slot) carry their filters: the decoding is exact for the Markov chain
the filters define along the survivor paths (the usual Viterbi-with-survivor-Kalman
approximation, as in :mod:`armpose.sequence.kalman`).

:class:`PointDecoder` streams: after each pushed chunk, the frames ``lag`` behind the
newest are final (the back-trace from the best survivor at the newest frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.errors import InvalidInputError
from armpose.solver.solution import BatchSolution

SLOTS = 4
MEASUREMENT_FLOOR_M = 0.002   # added to every candidate's std (a covariance of 0 is not believed)
START_SPEED_M_S = 1.5         # std of the unknown velocity when a track starts [m/s]
# The filters' PSD is this many times the one fitted to true trajectories (fit_accel_psd):
# real acceleration comes in bursts, and the candidates carry keypoint offsets and scene
# errors that the per-frame covariances do not model; with the fitted PSD alone the
# filters reject the true branch's turns (tuned with the defaults of PointMotionModel on
# the real-motion tuning split, seed 1000, σ 3, 5, 10: ×5 … ×80 tried, docs/REAL_MOTION.md).
PSD_MARGIN = 40.0


@dataclass(frozen=True)
class PointMotionModel:
    """Parameters of :class:`PointDecoder`.

    Attributes:
        accel_psd_m2_s3: white-noise acceleration PSD per axis [m²/s³]: :data:`PSD_MARGIN` ×
            :func:`fit_accel_psd` of real motion (default: × the wheelchair racing's 29.9,
            the fastest committed source).
        weight_unary: weight of the solution's total cost per frame (2, tuned with
            ``PSD_MARGIN``; 1, 3, 4 tried: the motion evidence counts half, plausibly
            because keypoint offsets and scene errors are correlated over frames, which
            the filters take as independent).
        outlier_nats: motion cost cap per frame (a worse fit is an outlier frame); it also
            bounds what a jump to the other branch costs, so it must not be so low that
            jumping is cheaper than following the branch through a turn.
        change_of_variables: subtract ½ log det R (the likelihood of the pixels rather
            than of the points); off, a candidate whose points are poorly determined
            pays for it through log det S.
        unary_rate_hz: the unary cost counts per 1 / ``unary_rate_hz`` seconds of
            sequence, not per frame (0: per frame), so that a prior's evidence does not
            grow with the frame rate while the motion evidence does not.
    """

    accel_psd_m2_s3: float = 1200.0
    weight_unary: float = 2.0
    outlier_nats: float = 50.0
    change_of_variables: bool = True
    unary_rate_hz: float = 0.0


def fit_accel_psd(positions_m: list[np.ndarray], timestamps_s: list[np.ndarray]) -> float:
    """White-noise acceleration PSD [m²/s³] of real joint trajectories: per axis,
    ``q = var(a) · Δt`` with ``a`` the second differences of each (K, 3) trajectory
    (NaN rows skipped), pooled as a median over trajectories (robust to one fast trial)."""
    out = []
    for x, t in zip(positions_m, timestamps_s):
        ok = np.isfinite(x).all(axis=1)
        ok3 = ok[:-2] & ok[1:-1] & ok[2:]
        dt = np.diff(t)
        h1, h2 = dt[:-1], dt[1:]
        a = 2.0 * ((x[2:] - x[1:-1]) / h2[:, None] - (x[1:-1] - x[:-2]) / h1[:, None]) / (h1 + h2)[:, None]
        if ok3.sum() > 10:
            out.append(float(np.mean(a[ok3] ** 2) * np.median(dt)))
    if not out:
        raise ValueError("no trajectory with enough frames to fit the acceleration PSD")
    return float(np.median(out))


class PointDecoder:
    """Point-space Viterbi over a stream (see the module doc).

    Args:
        model: motion-model parameters.
        lag: frames after which a decision is final (``decode`` uses the whole sequence).
    """

    def __init__(self, model: PointMotionModel = PointMotionModel(), lag: int = 0):
        self.model = model
        self.lag = int(lag)
        self.cost = np.full(SLOTS, np.inf)          # survivors' path costs
        self.mean = np.zeros((SLOTS, 2, 6))         # (slot, joint, [p, v])
        self.cov = np.zeros((SLOTS, 2, 6, 6))
        self.back: list[np.ndarray] = []            # per lattice frame: predecessor slot per slot
        self.frames: list[int] = []                 # frame number of each lattice entry
        self.t_last: float | None = None
        self.n = 0
        self._next_final = 0

    def _start(self, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean = np.concatenate([z, np.zeros_like(z)], axis=-1)
        cov = np.zeros(z.shape[:-1] + (6, 6))
        cov[..., :3, :3] = r
        cov[..., 3:, 3:] = START_SPEED_M_S**2 * np.eye(3)
        return mean, cov

    def _step(self, z: np.ndarray, r: np.ndarray, valid: np.ndarray, unary: np.ndarray, dt: float) -> np.ndarray:
        """One frame: z (4, 2, 3) points, r (4, 2, 3, 3), valid (4,), unary (4,); returns back-pointers."""
        q = self.model.accel_psd_m2_s3
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        Q = np.zeros((6, 6))
        Q[:3, :3], Q[:3, 3:], Q[3:, :3], Q[3:, 3:] = (q * dt**3 / 3 * np.eye(3), q * dt**2 / 2 * np.eye(3),
                                                      q * dt**2 / 2 * np.eye(3), q * dt * np.eye(3))
        m_pred = self.mean @ F.T                                          # (S, 2, 6)
        P_pred = F @ self.cov @ F.T + Q                                   # (S, 2, 6, 6)
        nu = z[None] - m_pred[:, None, :, :3]                             # (S, C, 2, 3)
        S = P_pred[:, None, :, :3, :3] + r[None]                          # (S, C, 2, 3, 3)
        S_inv = np.linalg.inv(S)
        maha = np.einsum("scji,scjik,scjk->scj", nu, S_inv, nu)
        logdet = np.linalg.slogdet(S)[1]
        if self.model.change_of_variables:
            logdet = logdet - np.linalg.slogdet(r)[1][None]
        motion = 0.5 * (maha + logdet).sum(-1)                            # (S, C)
        outlier = motion > self.model.outlier_nats
        motion = np.minimum(motion, self.model.outlier_nats)
        total = self.cost[:, None] + motion + self._unary_weight(dt) * unary[None]
        total = np.where(valid[None], total, np.inf)
        best = np.argmin(total, axis=0)                                   # (C,)
        new_cost = total[best, np.arange(SLOTS)]
        # Update each slot's filter from its best predecessor (outliers keep the prediction).
        K = np.einsum("sjab,scjbd->scjad", P_pred[:, :, :, :3], S_inv)    # (S, C, 2, 6, 3)
        m_upd = m_pred[:, None] + np.einsum("scjab,scjb->scja", K, nu)
        P_upd = P_pred[:, None] - np.einsum("scjab,sjbd->scjad", K, P_pred[:, :, :3, :])
        pick = (best, np.arange(SLOTS))
        keep = outlier[pick]
        self.mean = np.where(keep[:, None, None], m_pred[best], m_upd[pick])
        self.cov = np.where(keep[:, None, None, None], P_pred[best], P_upd[pick])
        self.cost = new_cost
        return best

    def _unary_weight(self, dt: float) -> float:
        rate = self.model.unary_rate_hz
        return self.model.weight_unary * (rate * dt if rate > 0 else 1.0)

    def push(self, solution: BatchSolution, timestamps_s: np.ndarray) -> dict[int, int]:
        """Add frames; return ``{frame: slot}`` of the decisions that became final."""
        t = np.asarray(timestamps_s, dtype=float)
        cov_e = solution.elbow_covariance_m2
        cov_w = solution.wrist_covariance_m2
        if cov_e is None or cov_w is None:
            raise InvalidInputError("solution", "the point-space decoder needs covariances "
                                    "(SolveOptions(covariance=True))")
        floor = MEASUREMENT_FLOOR_M**2 * np.eye(3)
        for i in range(solution.n):
            frame = self.n + i
            valid = solution.valid[i]
            if not valid.any():
                continue
            z = np.stack([solution.elbow_in_camera_m[i], solution.wrist_in_camera_m[i]], axis=1)   # (4, 2, 3)
            r = np.stack([np.nan_to_num(cov_e[i], nan=1.0), np.nan_to_num(cov_w[i], nan=1.0)], axis=1) + floor
            r = np.where(valid[:, None, None, None], r, np.eye(3))
            unary = np.where(valid, solution.total_cost[i], np.inf)
            if self.t_last is None or not np.isfinite(self.cost).any():
                self.mean, self.cov = self._start(z, r)
                self.cost = np.where(valid, self.model.weight_unary * unary, np.inf)
                self.back.append(np.arange(SLOTS))
            else:
                self.back.append(self._step(z, r, valid, unary, max(float(t[i]) - self.t_last, 1e-6)))
            self.t_last = float(t[i])
            self.frames.append(frame)
        self.n += solution.n
        return self._finalise(self.n - self.lag)

    def _paths(self, depth: int) -> np.ndarray:
        """Slots (4, depth) of each survivor's path over the last ``depth`` lattice frames,
        oldest first."""
        depth = min(depth, len(self.frames))
        out = np.empty((SLOTS, depth), np.int64)
        s = np.arange(SLOTS)
        for col, k in zip(range(depth - 1, -1, -1), range(len(self.frames) - 1, -1, -1)):
            out[:, col] = s
            s = self.back[k][s]
        return out

    def _open(self) -> tuple[int, np.ndarray]:
        """Lattice position of the first frame not final, and every survivor's path (4, W)
        over the W open lattice frames."""
        first = int(np.searchsorted(self.frames, self._next_final))
        return first, self._paths(len(self.frames) - first)

    def _finalise(self, upto: int) -> dict[int, int]:
        """Make frames [first not final, upto) final: the best survivor's path. The
        survivors are then pruned to those through its last final slot, so later
        decisions continue that path (one survivor per slot and frame: a path through a
        (frame, slot) has one history), and the lattice forgets what precedes it."""
        first = self._next_final
        if upto <= first:
            return {}
        lo, paths = self._open()
        best = int(np.argmin(self.cost))
        path = dict(zip(self.frames[lo:], paths[best].tolist())) if paths.size else {}
        new = {frame: path.get(frame, -1) for frame in range(first, upto)}
        self._next_final = upto
        last = int(np.searchsorted(self.frames, upto)) - 1 - lo    # last newly final lattice frame
        if last >= 0:
            self.cost = np.where(paths[:, last] == paths[best, last], self.cost, np.inf)
            drop = lo + last                                       # keep it: the trace ends there
            del self.back[:drop], self.frames[:drop]
        return new

    @property
    def next_final(self) -> int:
        """The first frame not final yet."""
        return self._next_final

    def provisional(self) -> dict[int, int]:
        """``{frame: slot}`` of the best path over the frames not final yet (may change)."""
        lo, paths = self._open()
        if not paths.size:
            return {}
        return dict(zip(self.frames[lo:], paths[int(np.argmin(self.cost))].tolist()))

    def finish(self) -> dict[int, int]:
        """Final decisions for every remaining frame."""
        return self._finalise(self.n)


def decode_points(solution: BatchSolution, timestamps_s: np.ndarray,
                  model: PointMotionModel = PointMotionModel()) -> np.ndarray:
    """Slots (N,) of the whole-sequence point-space Viterbi, -1 where no candidate."""
    decisions = PointDecoder(model, lag=0).push(solution, timestamps_s)
    out = np.full(solution.n, -1, np.int64)
    for frame, slot in decisions.items():
        out[frame] = slot
    return out
