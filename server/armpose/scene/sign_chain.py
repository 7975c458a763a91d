"""Which shoulder is nearer, over time: a two-state chain on the torso's lateral axis.

Per frame the torso fit has two candidate lateral axes, ``x₊ = cos ψ e1 + |sin ψ| e2``
and ``x₋ = cos ψ e1 − |sin ψ| e2`` (:mod:`armpose.scene.torso`). The states of the chain
are these two candidates; the cues (nose, perspective, the arms) give each frame's log
odds of ``x₊``. The transition between frames is the body's own continuity: going from
state ``a`` at ``t − 1`` to state ``b`` at ``t`` turns the torso by the angle between
``x_a(t − 1)`` and ``x_b(t)``, which costs ``½ (angle / step)²`` nats with ``step`` the
largest plausible turn in one frame (with the axes' own noise added in quadrature).

Built on the axes rather than on ψ itself, the chain handles both places where the
labels change meaning: near ψ = 0 the two candidates coincide (switching is free), and
where the torso passes edge-on (ψ → ±90°) the image order of the shoulders, hence
``e1`` and the sign convention, flips, while ``x₊`` before is close to ``x₋`` after —
the chain follows the body through, instead of forbidding the switch.

Arrays have any leading dimensions (..., N, ·): Monte-Carlo replicas run in one call.
"""

from __future__ import annotations

import numpy as np


def transition_logp(x_plus: np.ndarray, x_minus: np.ndarray, max_step_rad: float,
                    axis_sd_rad: float = 0.0) -> np.ndarray:
    """(..., N, 2, 2) log P(state b at t | state a at t − 1), indexed ``[t, a, b]`` with
    state 0 = ``x₊`` and 1 = ``x₋``; row ``t = 0`` is uniform. NaN axes give uniform rows
    (no continuity to use).

    Args:
        x_plus, x_minus: (..., N, 3) unit lateral axes of the two states.
        max_step_rad: the largest plausible torso turn between two frames [rad].
        axis_sd_rad: the axes' frame-to-frame noise [rad].
    """
    states = np.stack([x_plus, x_minus], axis=-2)                        # (..., N, 2, 3)
    prev, cur = states[..., :-1, :, None, :], states[..., 1:, None, :, :]
    cos = np.clip(np.sum(prev * cur, axis=-1), -1.0, 1.0)              # (..., N-1, 2, 2)
    angle = np.arccos(cos)
    scale2 = max_step_rad**2 + axis_sd_rad**2
    cost = np.where(np.isfinite(angle), 0.5 * angle**2 / scale2, 0.0)
    logp = -cost - np.logaddexp(-cost[..., :1], -cost[..., 1:])          # normalised over b
    first = np.full(logp.shape[:-3] + (1, 2, 2), np.log(0.5))
    return np.concatenate([first, logp], axis=-3)


def _unary(llr: np.ndarray) -> np.ndarray:
    u = np.nan_to_num(np.asarray(llr, dtype=float))
    return np.stack([u / 2, -u / 2], axis=-1)                           # (..., N, 2)


def posterior_plus(llr: np.ndarray, logp: np.ndarray) -> np.ndarray:
    """(..., N) P(state ``x₊``) per frame (forward–backward) from the log odds ``llr``
    (..., N) and the transitions of :func:`transition_logp`."""
    unary = _unary(llr)
    n = unary.shape[-2]
    fwd = np.empty_like(unary)
    fwd[..., 0, :] = unary[..., 0, :] - np.logaddexp(unary[..., 0, :1], unary[..., 0, 1:])
    for t in range(1, n):
        f = unary[..., t, :] + np.logaddexp(fwd[..., t - 1, 0, None] + logp[..., t, 0, :],
                                            fwd[..., t - 1, 1, None] + logp[..., t, 1, :])
        fwd[..., t, :] = f - np.logaddexp(f[..., :1], f[..., 1:])
    bwd = np.zeros_like(unary)
    for t in range(n - 2, -1, -1):
        nxt = bwd[..., t + 1, :] + unary[..., t + 1, :]                   # over b
        b = np.logaddexp(logp[..., t + 1, :, 0] + nxt[..., None, 0], logp[..., t + 1, :, 1] + nxt[..., None, 1])
        bwd[..., t, :] = b - np.logaddexp(b[..., :1], b[..., 1:])
    post = fwd + bwd
    return 1.0 / (1.0 + np.exp(np.clip(post[..., 1] - post[..., 0], -700, 700)))


def viterbi_plus(llr: np.ndarray, logp: np.ndarray) -> np.ndarray:
    """(..., N) bool: the most probable state path (True = ``x₊``), one consistent
    sequence rather than per-frame marginals."""
    unary = _unary(llr)
    n = unary.shape[-2]
    score = unary[..., 0, :].copy()
    back = np.zeros(unary.shape, dtype=np.int8)
    for t in range(1, n):
        cand = score[..., :, None] + logp[..., t, :, :]                  # [a, b]
        back[..., t, :] = np.argmax(cand, axis=-2)
        score = np.max(cand, axis=-2) + unary[..., t, :]
    state = np.empty(unary.shape[:-1], dtype=np.int8)
    state[..., n - 1] = np.argmax(score, axis=-1)
    for t in range(n - 1, 0, -1):
        state[..., t - 1] = np.take_along_axis(back[..., t, :], state[..., t, None].astype(np.intp), axis=-1)[..., 0]
    return state == 0
