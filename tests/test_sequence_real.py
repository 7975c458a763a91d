"""The product decoder on real motion: re-ranked candidates of a short real clip
(armpose.realmotion.load_trial), decoded by armpose.prior.decoder_weights (the point-space
Viterbi): not worse than the single-frame ranking, and the stream keeps its contract."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.errors import InvalidInputError
from armpose.model.spec import load_model
from armpose.prior import decoder_weights, rerank
from armpose.realmotion import load_trial
from armpose.realmotion.cameras import camera_setups
from armpose.realmotion.evaluate import ArmTruth, online_slots, score, take_frames
from armpose.realmotion.observation import ObservationModel, observe
from armpose.realmotion.priors import fit_motion, fit_prior
from armpose.sequence import OnlineDecoder, decode
from armpose.solver import SolveOptions, solve_batch

FRAMES = 400


@pytest.fixture(scope="module")
def spec():
    return load_model()


@pytest.fixture(scope="module", params=[("pyomeca_box_lift", "oblique"), ("kst_wheelchair_racing", "side")])
def clip(request, spec):
    """The first FRAMES frames of a committed trial seen at σ 5 px (seeded), re-ranked with
    the prior fitted to the other sources; decoder weights with the motion model fitted
    to the other sources too (nothing of the clip's source is seen)."""
    name, view = request.param
    trial = load_trial(name)
    obs = observe(trial, camera_setups(view, 1, seed=7)[0], 7, ObservationModel(pixel_sigma_px=5.0))
    options = SolveOptions(pixel_sigma_px=5.0, keep_wrist_misses=True, covariance=True)
    inp = obs.batch_input("right").slice(0, FRAMES)
    sol = rerank(spec, solve_batch(spec, inp, options), inp, options, fit_prior(exclude_source=trial.source))
    arm = obs.arms["right"]
    truth = ArmTruth(arm.available[:FRAMES], arm.elbow_in_camera_m[:FRAMES], arm.wrist_in_camera_m[:FRAMES])
    weights = decoder_weights(motion=fit_motion(exclude_source=trial.source))
    return sol, obs.timestamps_s[:FRAMES], truth, weights


def _error_mm(sol, truth, slots) -> float:
    s = score(sol, truth, slots)
    return 500.0 * (np.nanmean(s.elbow_error_m) + np.nanmean(s.wrist_error_m))


def test_decoder_not_worse_than_single_frame(spec, clip):
    """The chosen candidates' mean error (elbow and wrist averaged) is at most the
    single-frame ranking's. Not a given: on the box-lift clip the former product decoder
    (the joint-space Viterbi, ``replace(weights, points=None)``) is 18 % worse than single
    (65 vs 55 mm when this test was written), the point-space one 3 % better."""
    sol, t, truth, weights = clip
    single = _error_mm(sol, truth, decode(spec, sol, t, "single"))
    viterbi = _error_mm(sol, truth, decode(spec, sol, t, "viterbi", weights))
    online = _error_mm(sol, truth, online_slots(spec, sol, t, lag=15, weights=weights))
    assert viterbi <= single, (viterbi, single)
    assert online <= 1.02 * single, (online, single)


def test_point_stream_contract(spec, clip):
    """Each frame: one final decision, provisional ones only before it; with a lag as long
    as the clip the finals are the whole-sequence decoding, with 15 frames mostly."""
    sol, t, _, weights = clip
    whole = decode(spec, sol, t, "viterbi", weights)
    dec = OnlineDecoder(spec, lag=FRAMES, weights=weights)
    got = dec.push(sol, t) + dec.finish()
    final = {d.frame: d.slot for d in got if d.final}
    np.testing.assert_array_equal([final[i] for i in range(FRAMES)], whole)
    dec = OnlineDecoder(spec, lag=15, weights=weights)
    finals: dict[int, int] = {}
    for a in range(0, FRAMES, 10):
        for d in dec.push(take_frames(sol, a, a + 10), t[a:a + 10]):
            assert d.frame not in finals          # nothing after a final decision
            if d.final:
                finals[d.frame] = d.slot
            else:
                assert d.frame >= a + 10 - 15     # provisional: within the lag
    for d in dec.finish():
        assert d.final and d.frame not in finals
        finals[d.frame] = d.slot
    online = np.array([finals[i] for i in range(FRAMES)])
    assert np.all((online >= 0) == (sol.count > 0))
    assert np.mean(online == whole) > 0.9
    # a later chunk's timestamps must keep increasing
    with pytest.raises(InvalidInputError, match="timestamps_s"):
        dec.push(take_frames(sol, 0, 1), t[:1])
