"""The turn-sign chain (armpose.scene.sign_chain): continuity of the lateral axis."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from armpose.scene.sign_chain import posterior_plus, transition_logp, viterbi_plus


def _axes(psi: np.ndarray, flip_e1: np.ndarray | None = None):
    """Lateral axes of both states in a frontal basis e1 = x̂, e2 = ẑ for true yaws ψ;
    ``flip_e1`` frames have the basis flipped (as when the shoulders' image order flips)."""
    e1 = np.tile([1.0, 0.0, 0.0], (psi.size, 1))
    if flip_e1 is not None:
        e1[flip_e1] *= -1
    e2 = np.cross(e1, [0.0, 1.0, 0.0])
    c, s = np.abs(np.cos(psi))[:, None], np.abs(np.sin(psi))[:, None]
    return c * e1 + s * e2, c * e1 - s * e2


def _brute_force(llr: np.ndarray, logp: np.ndarray):
    """Exact marginals and MAP path by enumerating every state sequence."""
    n = llr.size
    best, best_path, total, plus = -np.inf, None, -np.inf, np.full(n, -np.inf)
    for path in itertools.product((0, 1), repeat=n):
        lp = sum((llr[t] / 2 if path[t] == 0 else -llr[t] / 2) for t in range(n))
        lp += sum(logp[t, path[t - 1], path[t]] for t in range(1, n))
        total = np.logaddexp(total, lp)
        for t in range(n):
            if path[t] == 0:
                plus[t] = np.logaddexp(plus[t], lp)
        if lp > best:
            best, best_path = lp, np.array(path) == 0
    return np.exp(plus - total), best_path


def test_transitions_rows_normalised_and_free_at_zero_yaw():
    psi = np.array([0.5, 0.5, 0.0, 0.0, -0.4])
    xp, xm = _axes(psi)
    logp = transition_logp(xp, xm, 0.06)
    np.testing.assert_allclose(np.exp(logp).sum(-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.exp(logp[3]), 0.5, atol=1e-12)      # ψ = 0: both states are one body
    assert np.exp(logp[1, 0, 1]) < 1e-6                                # 2ψ = 1 rad in one frame: no


@pytest.mark.parametrize("seed", range(3))
def test_forward_backward_and_viterbi_match_enumeration(seed):
    rng = np.random.default_rng(seed)
    n = 9
    psi = rng.uniform(-0.3, 0.3, n)
    xp, xm = _axes(psi)
    logp = transition_logp(xp, xm, 0.2, 0.02)
    llr = rng.normal(scale=2.0, size=n)
    p_exact, path_exact = _brute_force(llr, logp)
    np.testing.assert_allclose(posterior_plus(llr, logp), p_exact, atol=1e-10)
    np.testing.assert_array_equal(viterbi_plus(llr, logp), path_exact)


def test_recovers_sign_sequence_from_noisy_flipped_evidence():
    """A torso turning from +60° through 0 to −60° and back, at 50 Hz; the cues are right
    in only 65 % of frames (and weak): the chain recovers the sign in every frame away from
    0, where the labels mean the same body."""
    rng = np.random.default_rng(4)
    t = np.arange(500) / 50.0
    psi = np.radians(60) * np.sin(2 * np.pi * t / 5.0)
    xp, xm = _axes(psi)
    truth = psi > 0
    right = rng.random(t.size) < 0.65
    llr = np.where(truth == right, 1.0, -1.0) * rng.uniform(0.5, 1.5, t.size)
    logp = transition_logp(xp, xm, 3.0 / 50, 0.03)
    away = np.abs(psi) > np.radians(5)
    assert np.mean((llr > 0) == truth) < 0.7                           # the raw cues alone
    assert np.array_equal(viterbi_plus(llr, logp)[away], truth[away])
    p = posterior_plus(llr, logp)
    assert np.mean((p >= 0.5)[away] == truth[away]) > 0.98


def test_follows_the_body_through_edge_on():
    """Turning past 90°: the image order of the shoulders flips e1 (and the sign's
    meaning); the state that keeps the body continuous changes label there, and the
    chain takes that switch even against mild evidence."""
    psi_body = np.radians(np.linspace(40, 140, 101))       # continuous turn through 90°
    flip = psi_body > np.pi / 2
    psi = np.where(flip, np.pi - psi_body, psi_body)       # |ψ| ≤ 90° in the flipped basis
    xp, xm = _axes(psi, flip)
    # the body's axis is (cos, 0, sin) in the fixed frame: which state is it?
    body = np.stack([np.cos(psi_body), np.zeros_like(psi_body), np.sin(psi_body)], axis=1)
    truth = np.einsum("ni,ni->n", xp, body) > np.einsum("ni,ni->n", xm, body)
    assert truth[:40].all() and not truth[-40:].any()       # the label does change
    llr = np.where(truth, 0.3, -0.3)
    llr[60:70] *= -1                                        # a stretch of wrong evidence
    logp = transition_logp(xp, xm, np.radians(2.0), 0.01)
    np.testing.assert_array_equal(viterbi_plus(llr, logp), truth)


def test_leading_dimensions_are_independent_rows():
    rng = np.random.default_rng(1)
    psi = rng.uniform(-0.5, 0.5, (3, 12))
    llr = rng.normal(size=(3, 12))
    axes = [_axes(row) for row in psi]
    xp, xm = np.stack([a[0] for a in axes]), np.stack([a[1] for a in axes])
    logp = transition_logp(xp, xm, 0.1)
    p, v = posterior_plus(llr, logp), viterbi_plus(llr, logp)
    for k in range(3):
        lk = transition_logp(xp[k], xm[k], 0.1)
        np.testing.assert_allclose(p[k], posterior_plus(llr[k], lk))
        np.testing.assert_array_equal(v[k], viterbi_plus(llr[k], lk))
