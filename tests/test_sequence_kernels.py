"""The Viterbi decoder's compiled kernels (armpose.sequence.kernels) against the numpy
formulation they replace: the block motion costs bit for bit (also with NaN inputs and
steps below the 1 µs floor), and the decisions with non-default weights (no Kalman
cost, a weighted one, a zero noise floor without covariances), where
tests/test_sequence_equivalence.py only covers the defaults. Seeds 3100+."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from armpose.sequence import OnlineDecoder, decode
from armpose.sequence.costs import DecoderWeights, MotionCost, candidate_arrays
from armpose.sequence.evaluation import gesture_recording
from armpose.sequence.joint_space import observability
from test_sequence_equivalence import ReferenceOnlineDecoder, events, reference_decode


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.int64)


@pytest.mark.parametrize("seed, sigma", [(3100, 0.0), (3101, 2.0), (3102, 5.0)])
def test_block_costs_bitwise_equal_numpy(spec, seed, sigma):
    w = DecoderWeights()
    motion = MotionCost(spec, w)
    rec = gesture_recording(spec, seed, n_frames=40, sigma_px=sigma, jitter_timestamps=True)
    f = candidate_arrays(rec.solution, rec.timestamps_s, w)
    q, sig, t = f.q.copy(), f.sigma_q.copy(), f.t_s.copy()
    q[5, 1, 2] = np.nan        # a NaN joint, a NaN noise, a step below the 1e-6 s floor
    sig[7, 2] = np.nan
    t[9:] += t[8] + 1e-9 - t[9]
    finite = np.isfinite(f.unary)
    with np.errstate(invalid="ignore"):
        v_ref, vel, branch = motion.steps(q, sig, t)
        v_ref = np.where(finite[:-1, :, None] & finite[1:, None, :], v_ref, np.inf)
        a_ref = motion.accelerations(sig, t, vel, branch)
    v_new, a_new = motion.block_costs(q, observability(q, motion.offset), sig, t, finite)
    np.testing.assert_array_equal(bits(v_new), bits(v_ref))
    np.testing.assert_array_equal(bits(a_new), bits(a_ref))


@pytest.mark.parametrize("weights, covariance", [
    (DecoderWeights(kalman=0.0), True),
    (DecoderWeights(kalman=0.5), True),
    (DecoderWeights(min_sigma_rad=0.0), False),        # R = 0: inf and NaN costs, as numpy gives them
    (DecoderWeights(velocity=1.0, acceleration=1.0, over_limit=0.0), True),
])
def test_weights_equal_reference(spec, weights, covariance):
    for seed in (3110, 3111):
        rec = gesture_recording(spec, seed, n_frames=50, sigma_px=2.0, jitter_timestamps=seed % 2 == 1)
        sol = rec.solution
        if not covariance:
            sol = dataclasses.replace(sol, elbow_covariance_m2=None, wrist_covariance_m2=None)
        t = rec.timestamps_s
        with np.errstate(all="ignore"):
            np.testing.assert_array_equal(decode(spec, sol, t, "viterbi", weights=weights),
                                          reference_decode(spec, sol, t, weights), err_msg=str(seed))
            chunks = [7, 1, 13, 29]
            assert (events(OnlineDecoder(spec, lag=5, weights=weights), sol, t, chunks)
                    == events(ReferenceOnlineDecoder(spec, lag=5, weights=weights), sol, t, chunks)), seed
