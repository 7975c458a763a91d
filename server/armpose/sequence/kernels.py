"""numba kernels of the Viterbi decoder: block motion costs and the per-frame recursion.

Why: the numpy formulation they replace (:meth:`armpose.sequence.costs.MotionCost.steps`
and ``accelerations`` over a block, then ≈ 30 small numpy calls per frame for the
recursion) was bound by numpy's per-call overhead, ≈ 15 k frames/s.

They do, operation for operation and in the same order, what the numpy code does
(:meth:`~armpose.sequence.costs.MotionCost.steps` / ``accelerations`` / ``_cost``,
:mod:`armpose.sequence.kalman`, :func:`armpose.sequence.joint_space.aligned_difference`,
:func:`armpose.solver.angles.angle_difference`), so every value is the same bit for bit and the
decoder's decisions cannot change. What makes that hold:

- only IEEE-exact operations run here (+ − × ÷, sqrt, floor, abs, comparisons); numba
  does not contract a·b + c into an FMA without ``fastmath``, which is never set, and
  ``error_model="numpy"`` gives x / 0 = ±inf or NaN as numpy does (instead of raising);
- transcendental functions stay in numpy: numpy's SIMD ``sin``/``log``/``pow`` differ from
  libm's (which numba calls) by an ULP now and then. The caller computes the observability
  weights (``sin``) and ``dt³`` per block, and the recursion returns to Python at every
  frame for numpy's ``log`` of the innovation ratios (:func:`score_frame`, ``np.log``,
  :func:`step`);
- sums over the four joints are ``((x0 + x1) + x2) + x3``, as numpy reduces a length-4
  axis; ``argmin`` is numpy's: the first minimum, or the first NaN;
- constants come from the modules that define them (numba freezes them into the cached
  machine code; :mod:`armpose.jit` recompiles when any of those files changes).

Layouts (all float64, C-contiguous): joint vectors ``q[frame, slot, joint]``; survivor
filters ``x[5, joint, state]`` = (q, q̇, P00, P01, P11) with state ``4 a + b``.
"""

from __future__ import annotations

import math

import numpy as np

from armpose.jit import jit
from armpose.sequence.joint_space import BRANCH_SHIFT, BRANCH_SIGNS
from armpose.solver.angles import angle_difference
from armpose.solver.numeric import minimum as _minimum

INF = math.inf


_jit = jit(error_model="numpy")  # x / 0 gives ±inf or NaN, as in numpy


@_jit
def _limit_cost(value, noise_var, prior_var, limit, over_weight):
    """:meth:`MotionCost._cost` of one joint vector ``value`` (4,) with one noise variance.

    ``Σ_j v_j² / (prior_j + n) + w_over · Σ_j max(0, (|v_j| − 3√n) / limit_j − 1)²``.
    """
    three_sd = 3.0 * math.sqrt(noise_var)
    quad = 0.0
    hinge = 0.0
    for j in range(4):
        v = value[j]
        term = v * v / (prior_var[j] + noise_var)
        over = (abs(v) - three_sd) / limit[j] - 1.0
        if over < 0.0:       # np.maximum(over, 0.0): a NaN stays NaN
            over = 0.0
        if j == 0:
            quad = term
            hinge = over * over
        else:
            quad = quad + term
            hinge = hinge + over * over
    return quad + over_weight * hinge


@_jit
def _aligned_step(q_to, q_from, weight, offset, diffs, out):
    """:func:`armpose.sequence.joint_space.aligned_difference` of two joint vectors (4,):
    writes the difference [rad] into ``out`` (4,) and returns the branch index used
    (``diffs`` (4, 4): scratch)."""
    best, best_n = 0, 0.0
    for e in range(4):
        n = 0.0
        for j in range(4):
            theta = q_to[j] + offset[j]
            d = angle_difference(BRANCH_SIGNS[e, j] * theta + BRANCH_SHIFT[e, j] - offset[j] - q_from[j], 0.0)
            diffs[e, j] = d
            wd = weight[j] * d
            n = wd * wd if j == 0 else n + wd * wd
        # numpy's argmin: the first minimum, or the first NaN
        if e == 0 or ((n < best_n or math.isnan(n)) and not math.isnan(best_n)):
            best, best_n = e, n
    for j in range(4):
        out[j] = diffs[best, j]
    return best


@_jit
def _velocities(q, obs, sigma, t_s, finite, offset, v_prior, v_max, over_weight, v_cost, vel, branch):
    """MotionCost.steps (masked): fills ``v_cost`` (P, 4, 4), ``vel`` (P, 4, 4, 4) [rad/s]
    and ``branch`` (P, 4, 4) for the P = T − 1 pairs."""
    weight = np.empty(4)
    diffs = np.empty((4, 4))
    for i in range(q.shape[0] - 1):
        dt = t_s[i + 1] - t_s[i]
        if dt < 1e-6:
            dt = 1e-6
        dt2 = dt * dt
        for a in range(4):
            for b in range(4):
                for j in range(4):
                    weight[j] = _minimum(obs[i, a, j], obs[i + 1, b, j])
                out = vel[i, a, b]
                branch[i, a, b] = _aligned_step(q[i + 1, b], q[i, a], weight, offset, diffs, out)
                for j in range(4):
                    out[j] = weight[j] * out[j] / dt
                if finite[i, a] and finite[i + 1, b]:
                    sa, sb = sigma[i, a], sigma[i + 1, b]
                    v_cost[i, a, b] = _limit_cost(out, (sa * sa + sb * sb) / dt2, v_prior, v_max, over_weight)
                else:
                    v_cost[i, a, b] = INF


@_jit
def _accelerations(sigma, t_s, vel, branch, a_prior, a_max, over_weight, acc):
    """MotionCost.accelerations: fills ``acc`` (T − 2, 4 i, 4 j, 4 k) from the pairs' velocities."""
    value = np.empty(4)
    for m in range(acc.shape[0]):
        h1 = t_s[m + 1] - t_s[m]
        h2 = t_s[m + 2] - t_s[m + 1]
        h1 = h1 if h1 >= 1e-6 else 1e-6
        h2 = h2 if h2 >= 1e-6 else 1e-6
        h12 = h1 + h2
        ci, ck = 2.0 / (h12 * h1), 2.0 / (h12 * h2)
        cj = ci + ck
        for i in range(4):
            si = ci * sigma[m, i]
            for j in range(4):
                sj = cj * sigma[m + 1, j]
                signs = BRANCH_SIGNS[branch[m, i, j]]
                v_ij = vel[m, i, j]
                for k in range(4):
                    v_jk = vel[m + 1, j, k]
                    for n in range(4):
                        value[n] = 2.0 * (signs[n] * v_jk[n] - v_ij[n]) / h12
                    sk = ck * sigma[m + 2, k]
                    acc[m, i, j, k] = _limit_cost(value, si * si + sj * sj + sk * sk, a_prior, a_max, over_weight)


@_jit
def motion_costs(q, obs, sigma, t_s, finite, offset, v_prior, v_max, a_prior, a_max, over_weight):
    """Velocity and acceleration costs of T consecutive frames (MotionCost.steps, then
    ``accelerations``, masked as the lattice masks them).

    Args:
        q: (T, 4, 4) joint vectors [rad]; obs: (T, 4, 4) their observability weights;
        sigma: (T, 4) joint noise [rad]; t_s: (T,) [s]; finite: (T, 4) slots with a finite unary;
        offset: (4,) DH offsets [rad]; v_prior, a_prior: (4,) prior variances
        ``limit² / weight``; v_max [rad/s], a_max [rad/s²]: (4,) limits; over_weight: hinge weight.

    Returns:
        v_cost (T − 1, 4, 4) per pair (inf where a slot is not finite) and
        acc (max(T − 2, 0), 4, 4, 4) per triple [slot i, slot j, slot k] at its middle frame.
    """
    t = q.shape[0]
    p = max(t - 1, 0)
    v_cost = np.empty((p, 4, 4))
    vel = np.empty((p, 4, 4, 4))
    branch = np.empty((p, 4, 4), np.int64)
    _velocities(q, obs, sigma, t_s, finite, offset, v_prior, v_max, over_weight, v_cost, vel, branch)
    acc = np.empty((max(t - 2, 0), 4, 4, 4))
    _accelerations(sigma, t_s, vel, branch, a_prior, a_max, over_weight, acc)
    return v_cost, acc


@_jit
def _survivors(x):
    """The number of survivor filters in ``x`` (5, 4, 16), i.e. 16. Loops over survivors run
    to this runtime bound rather than to a literal 16: LLVM then vectorises them instead
    of unrolling them into scalar code (≈ 30% faster)."""
    return x.shape[2]


@_jit
def _predict(x, h, h3, psd):
    """kalman.predict of the 16 survivors ``x`` (5, 4 joints, 16) over ``h`` [s], in place.

    ``h3``: numpy's ``h ** 3`` [s³]; ``psd`` (4,): the acceleration noise density per joint
    [rad²/s³]. The numpy code's order: ``P00 + 2h P01 + h² P11 + psd h³ / 3``,
    ``P01 + h P11 + psd h² / 2``, ``P11 + psd h``.
    """
    hh = h * h
    h2 = 2 * h
    for j in range(4):
        q00, q01, q11 = psd[j] * h3 / 3, psd[j] * hh / 2, psd[j] * h
        for p in range(_survivors(x)):
            x[0, j, p] += h * x[1, j, p]
            p00 = x[2, j, p] + h2 * x[3, j, p]
            p01 = x[3, j, p] + h * x[4, j, p]
            p00 = p00 + hh * x[4, j, p]
            x[2, j, p] = p00 + q00
            x[3, j, p] = p01 + q01
            x[4, j, p] += q11


@_jit
def score_frame(k, dt, dt3, psd, x, q, offset, r, work):
    """Kalman prediction of the 16 survivors and their innovations for frame k's candidates.

    Predicts ``x`` (5, 4 joints, 16 survivors) in place over ``dt[k]`` [s] (:func:`_predict`;
    ``dt3[k]`` = numpy's ``dt[k] ** 3``). Then, for each candidate c (joint vector
    ``q[k, c]`` [rad]) and survivor p, takes the candidate's IK-branch representation
    nearest the prediction (the sum of squared wrapped differences, as kalman.update) and
    writes per joint j: the innovation ``work[0, c, j, p]`` [rad], its variance
    ``work[1, c, j, p] = P00 + R`` [rad²] (R = ``r[k, c, j]``) and the ratio
    ``work[2, c, j, p] = S / R`` whose numpy log the cost needs. Survivors are the last
    axis so that the loops over them vectorise.
    """
    _predict(x, dt[k], dt3[k], psd)
    ns = _survivors(x)
    nu, s, ratio = work[0], work[1], work[2]
    d = np.empty((4, 4, 16))          # (branch, joint, survivor)
    norm = np.empty(16)
    best_norm = np.empty(16)
    best = np.empty(16, np.int64)
    for c in range(4):
        for e in range(4):
            for j in range(4):
                theta = q[k, c, j] + offset[j]
                eq = BRANCH_SIGNS[e, j] * theta + BRANCH_SHIFT[e, j] - offset[j]   # joint_space.equivalents
                for p in range(ns):
                    d[e, j, p] = angle_difference(eq - x[0, j, p], 0.0)
        for e in range(4):
            for p in range(ns):
                norm[p] = ((d[e, 0, p] * d[e, 0, p] + d[e, 1, p] * d[e, 1, p]) + d[e, 2, p] * d[e, 2, p]) \
                    + d[e, 3, p] * d[e, 3, p]
            if e == 0:
                for p in range(ns):
                    best_norm[p] = norm[p]
                    best[p] = 0
            else:
                for p in range(ns):   # numpy's argmin: the first minimum, or the first NaN
                    n, b = norm[p], best_norm[p]
                    if (n < b or math.isnan(n)) and not math.isnan(b):
                        best_norm[p] = n
                        best[p] = e
        rk = r[k, c]
        for j in range(4):
            for p in range(ns):
                var = x[2, j, p] + rk[j]
                nu[c, j, p] = d[best[p], j, p]
                s[c, j, p] = var
                ratio[c, j, p] = var / rk[j]


@_jit
def advance_frame(first_pair, use_kalman, kal, cost, x, work, acc, v_cost, u, back):
    """One Viterbi step: ``D[a, b] = min_c (D[c, a] + A[c, a, b] + K[c, a, b]) + V[a, b] + U[b]``.

    Args:
        first_pair: the lattice's second frame (only the states (a, a) of the first are
            reached; no acceleration).
        use_kalman, kal: whether the Kalman cost K is used, and its weight.
        cost: (4, 4) D of the previous frame, replaced by this frame's.
        x: (5, 4, 16) survivors' predicted filters (:func:`score_frame`), replaced by the
            filters each state keeps, updated with its own candidate b.
        work: (4, 4 candidates, 4 joints, 16 survivors) ν, S, S / R (:func:`score_frame`)
            and ``np.log(S / R)``.
        acc: (4, 4, 4) A (ignored at the first pair); v_cost: (4, 4) V; u: (4,) U.
        back: (16,) written with each state's predecessor state ``4 c + a``.
    """
    nu, s, log_ratio = work[0], work[1], work[3]
    k_cost = np.zeros((4, 16))         # K[b, survivor 4 c + a]: Σ_j ν² / S + log(S / R)
    if use_kalman:
        ns = _survivors(x)
        for b in range(4):
            for j in range(4):
                for p in range(ns):
                    term = nu[b, j, p] * nu[b, j, p] / s[b, j, p] + log_ratio[b, j, p]
                    k_cost[b, p] = term if j == 0 else k_cost[b, p] + term
            if kal != 1.0:
                for p in range(ns):
                    k_cost[b, p] = kal * k_cost[b, p]
    d = np.empty((4, 4))
    for a in range(4):
        for b in range(4):
            # argmin_c and min_c of "through" (NaN read as inf, so numpy's argmin is the
            # first strict minimum).
            best, best_t = 0, INF
            for c in range(4):
                if first_pair:
                    t = cost[a, a] if c == a else INF
                else:
                    t = cost[c, a] + acc[c, a, b]
                t = t + k_cost[b, 4 * c + a]
                if math.isnan(t):
                    t = INF
                if c == 0 or t < best_t:
                    best, best_t = c, t
            d[a, b] = best_t + v_cost[a, b] + u[b]
            back[4 * a + b] = 4 * best + a
    for a in range(4):     # (not cost[:, :] = d: numba's slice assignment costs 3 s of compile time)
        for b in range(4):
            cost[a, b] = d[a, b]
    if use_kalman:
        _keep_survivors(x, nu, s, back)


@_jit
def _keep_survivors(x, nu, s, back):
    """Replace the 16 predicted filters by the one each state keeps (survivor ``back[4a+b]``)
    updated with candidate b (kalman.update, same operations)."""
    y = x.copy()
    for st in range(16):
        p = back[st]
        b = st % 4
        for j in range(4):
            n, var = nu[b, j, p], s[b, j, p]
            p00, p01 = y[2, j, p], y[3, j, p]
            k0, k1 = p00 / var, p01 / var
            x[0, j, st] = y[0, j, p] + k0 * n
            x[1, j, st] = y[1, j, p] + k1 * n
            x[2, j, st] = p00 - k0 * p00
            x[3, j, st] = p01 - k0 * p01
            x[4, j, st] = y[4, j, p] - k1 * p01


@_jit
def step(k, n_before, ctx, use_kalman, kal, cost, x, work, acc, v_cost, unary, back, dt, dt3, psd, q, offset, r):
    """Frame k of a block: :func:`advance_frame` (with ``work[3]`` = numpy's log of
    ``work[2]``, filled by the caller), then :func:`score_frame` of frame k + 1, so that the
    caller's loop is one numpy log and one call per frame.

    Block arrays (K = new frames, T = ctx + K with the ctx context frames before them):
    ``acc`` (T − 2, 4, 4, 4), ``v_cost`` (T − 1, 4, 4), ``unary`` (K, 4), ``back`` (K, 16),
    ``dt``, ``dt3`` (K,) [s, s³], ``q`` (K, 4, 4) [rad], ``r`` (K, 4, 4) [rad²]; ``psd`` (4,)
    [rad²/s³]; see ``Lattice.extend``. ``n_before``: frames in the lattice before the block.
    """
    g = ctx + k                            # position in the block with its context
    first_pair = n_before + k == 1         # the lattice's second frame: no acceleration yet
    advance_frame(first_pair, use_kalman, kal, cost, x, work, acc[0 if first_pair else g - 2], v_cost[g - 1],
                  unary[k], back[k])
    if use_kalman and k + 1 < unary.shape[0]:
        score_frame(k + 1, dt, dt3, psd, x, q, offset, r, work)


@_jit
def trace_states(back, n):
    """States (n, 16) of the best paths ending in each state, over the last n frames of
    the back-pointer rows ``back`` (m, 16), oldest first (``Lattice.trace`` before ``% 4``)."""
    m = back.shape[0]
    states = np.empty((n, 16), np.int64)
    for st in range(16):
        states[n - 1, st] = st
    for j in range(n - 2, -1, -1):
        row = back[m - n + j + 1]
        for st in range(16):
            states[j, st] = row[states[j + 1, st]]
    return states
