"""Sequence decoding (SPEC §8): constructed cases with a known answer — elbow branches
crossing at a double root, a motion through a straight arm, missing frames, non-uniform
timestamps — and the streaming decoder's provisional/final protocol."""

from __future__ import annotations

import numpy as np
import pytest

from armpose.solver.batch import solve_batch
from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.flags import CandidateFlag, FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.sequence import OnlineDecoder, decode
from armpose.sequence.evaluation import gesture_recording, score, solve_sequence, wrong_runs
from armpose.synthetic import Scene, minimum_jerk, yaw_rotation

FPS = 30.0
N = 40

# Reaches (start, end) [rad] found by a seeded search (rng 7 / 11 over gesture targets) in
# the scene below; each keeps its answer fixed: see the tests for what each shows.
CROSSING = {  # the elbow goes from one root to the other through a double root
    "a": ([2.702, 2.037, 1.842, 1.734], [4.692, 2.474, 0.941, 0.231]),
    "b": ([2.667, 0.985, 2.27, 1.004], [3.768, 2.659, 2.447, 1.161]),
    "c": ([3.087, 0.718, 1.983, 0.852], [3.916, 2.744, 2.216, 0.547]),
}
STRAIGHT = {  # elbow flexion q4 = s², s from 0.7 to −0.7: straight arm mid-way
    "a": ([3.453, 1.875, 2.263, 2.272], [2.472, 2.052, 1.826, 1.167]),
    "b": ([3.193, 1.366, 1.709, 1.023], [2.227, 1.38, 1.695, 1.858]),
    "c": ([3.379, 1.671, 1.306, 1.385], [3.11, 1.625, 0.703, 2.002]),
}


def scene() -> Scene:
    cam = Camera(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540, width_px=1920, height_px=1080)
    return Scene(cam, np.array([-0.18, -0.3, 2.5]), yaw_rotation(0.0), 0.30, 0.27)


def reach(q_ab, straight=False, n=N):
    q = minimum_jerk(np.array(q_ab[0]), np.array(q_ab[1]), np.arange(n) / (n - 1))
    if straight:
        q[:, 3] = np.linspace(0.7, -0.7, n) ** 2
    return np.arange(n) / FPS, q


def slots(a) -> str:
    return "".join("." if s < 0 else str(s) for s in a)


def assert_matches_truth(chosen, truth, skip=(), what=""):
    keep = np.ones(len(truth), bool)
    keep[list(skip)] = False
    bad = np.flatnonzero(keep & (chosen != truth))
    assert bad.size == 0, f"{what}: wrong at frames {bad.tolist()}\n truth:  {slots(truth)}\n chosen: {slots(chosen)}"


def near(frames, radius=2):
    return {j for i in frames for j in range(i - radius, i + radius + 1)}


@pytest.mark.parametrize("case", sorted(CROSSING))
def test_viterbi_follows_elbow_branches_through_a_crossing(spec, case):
    t, q = reach(CROSSING[case])
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    truth = seq.true_slot
    switch = np.flatnonzero(np.diff(truth // 2) != 0) + 1
    assert switch.size == 1, f"the constructed reach crosses the elbow roots once: {slots(truth)}"
    assert seq.solution.elbow_incidence[switch[0] - 1: switch[0] + 1, 0].min() < 0.1, "near a double root"
    single = decode(spec, seq.solution, t, "single")
    assert np.sum(single[switch[0] + 3:] != truth[switch[0] + 3:]) >= 8, "one frame alone gets it wrong"
    viterbi = decode(spec, seq.solution, t, "viterbi")
    assert_matches_truth(viterbi, truth, near(switch), f"viterbi, crossing {case}")


@pytest.mark.parametrize("case", sorted(STRAIGHT))
@pytest.mark.parametrize("sigma_px", [0.0, 1.0])
def test_viterbi_through_a_straight_arm(spec, case, sigma_px):
    t, q = reach(STRAIGHT[case], straight=True)
    seq = solve_sequence(spec, scene(), t, q, sigma_px, np.random.default_rng(0))
    if sigma_px == 0:
        assert (seq.solution.flags & CandidateFlag.STRAIGHT_ARM).any(), "passes through a straight arm"
    viterbi = decode(spec, seq.solution, t, "viterbi")
    switch = np.flatnonzero(np.diff(seq.true_slot) != 0) + 1
    skip = near(switch) if sigma_px else set()
    skip |= near(np.flatnonzero(np.abs(q[:, 3]) < 0.01), 1) if sigma_px else set()
    assert_matches_truth(viterbi, seq.true_slot, skip, f"viterbi, straight {case}, σ = {sigma_px}")


@pytest.mark.parametrize("case", sorted(STRAIGHT))
def test_sequence_starting_straight(spec, case):
    t, q = reach(STRAIGHT[case], straight=True)
    start = int(np.argmin(q[:, 3]))  # the straight frame: θ3 unobservable at frame 0
    t, q = t[start:] - t[start], q[start:]
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    viterbi = decode(spec, seq.solution, t, "viterbi")
    assert_matches_truth(viterbi, seq.true_slot, (), f"viterbi from a straight arm, {case}")


def test_greedy_baseline_on_a_crossing(spec):
    t, q = reach(CROSSING["b"])
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    greedy = decode(spec, seq.solution, t, "greedy")
    switch = np.flatnonzero(np.diff(seq.true_slot // 2) != 0) + 1
    assert_matches_truth(greedy, seq.true_slot, near(switch), "greedy, crossing b")


def low_confidence_solution(spec, seq, frames):
    sc = seq.scene
    elbow_px = sc.camera.project(seq.elbow_true)
    wrist_px = sc.camera.project(seq.wrist_true)
    conf = np.ones(len(elbow_px))
    conf[list(frames)] = 0.0
    inp = BatchInput.build(sc.camera, elbow_px, wrist_px, sc.shoulder_in_camera_m, sc.upper_arm_m, sc.forearm_m,
                           R_camera_body=sc.R_camera_body, wrist_confidence=conf)
    return solve_batch(spec, inp, SolveOptions(pixel_sigma_px=0.5))


@pytest.mark.parametrize("method", ["viterbi", "greedy", "single"])
def test_missing_frames_are_bridged(spec, method):
    t, q = reach(CROSSING["b"])
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    missing = range(8, 13)
    sol = low_confidence_solution(spec, seq, missing)
    assert np.all(sol.status[list(missing)] == FrameStatus.LOW_CONFIDENCE)
    chosen = decode(spec, sol, t, method)
    assert np.all(chosen[list(missing)] == -1)
    if method != "single":
        switch = np.flatnonzero(np.diff(seq.true_slot // 2) != 0) + 1
        assert_matches_truth(chosen, seq.true_slot, set(missing) | near(switch), f"{method} with a gap")


def test_non_uniform_timestamps(spec):
    rng = np.random.default_rng(3)
    t = np.sort(np.arange(N) / FPS + rng.uniform(-0.4, 0.4, N) / FPS)
    s = (t - t[0]) / (t[-1] - t[0])
    q = minimum_jerk(np.array(CROSSING["b"][0]), np.array(CROSSING["b"][1]), s)
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    viterbi = decode(spec, seq.solution, t, "viterbi")
    switch = np.flatnonzero(np.diff(seq.true_slot // 2) != 0) + 1
    assert_matches_truth(viterbi, seq.true_slot, near(switch), "viterbi, jittered timestamps")


def test_decoders_on_noisy_gestures_beat_single_frames(spec):
    """Seeded statistics (not a timing test): over 8 gesture recordings at σ = 2 px the
    Viterbi decoder has a higher top-1 than the others (its mean 3D error is not always
    lower: when it is wrong, it is wrong for a whole stretch between crossings)."""
    res = {m: [] for m in ("single", "greedy", "viterbi")}
    for seed in range(2000, 2008):
        seq = gesture_recording(spec, seed, n_frames=60, sigma_px=2.0)
        for m in res:
            res[m].append(score(seq, decode(spec, seq.solution, seq.timestamps_s, m)))
    top1 = {m: np.mean([r["top1"] for r in v]) for m, v in res.items()}
    assert top1["viterbi"] > top1["single"] and top1["viterbi"] > top1["greedy"], top1


def test_kept_wrist_misses_keep_the_viterbi_on_the_right_branch(spec):
    """Seeded case (σ = 2 px, seed 21): at frame 44 noise takes the wrist roots of the true
    (far) elbow branch away. Dropping them (the paper) leaves only the near branch there,
    and the decoder puts frames 0–66 on it; with ``keep_wrist_misses`` it stays on the
    far branch. The greedy baseline sees the paper's candidates either way."""
    from armpose.synthetic import gesture_sequence, random_scene

    recs = {}
    for keep in (False, True):
        rng = np.random.default_rng(21)
        scene = random_scene(rng)
        t, q = gesture_sequence(rng, spec, 100, 30.0)
        recs[keep] = solve_sequence(spec, scene, t, q, 2.0, rng,
                                    options=SolveOptions(pixel_sigma_px=2.0, keep_wrist_misses=keep))
    dropped, kept = recs[False], recs[True]
    assert not dropped.solution.valid[44, 2:].any() and kept.solution.valid[44, 2:].any()
    truth_far = dropped.true_slot[10:66] // 2 == 1
    assert truth_far.mean() > 0.95
    far = {k: decode(spec, r.solution, r.timestamps_s, "viterbi")[10:66] // 2 == 1 for k, r in recs.items()}
    assert far[True].mean() > 0.95 and far[False].mean() < 0.05, far
    np.testing.assert_array_equal(decode(spec, kept.solution, kept.timestamps_s, "greedy"),
                                  decode(spec, dropped.solution, dropped.timestamps_s, "greedy"))


def test_wrong_runs_classify_misses_by_run_length(spec):
    """Misses of 1, 4 and 12 consecutive frames land in their classes; the classes add
    up to 1 − top-1."""
    seq = gesture_recording(spec, 0, n_frames=40, covariance=False)
    slots = seq.true_slot.copy()
    for lo, hi in ((2, 3), (10, 14), (20, 32)):
        slots[lo:hi] = (seq.true_slot[lo:hi] + 1) % 4
    runs = wrong_runs(seq, slots)
    assert runs == pytest.approx({"runs_1_2": 1 / 40, "runs_3_9": 4 / 40, "runs_10_": 12 / 40})
    assert sum(runs.values()) == pytest.approx(1 - score(seq, slots)["top1"])
    assert wrong_runs(seq, seq.true_slot) == {"runs_1_2": 0.0, "runs_3_9": 0.0, "runs_10_": 0.0}


def test_bad_method_and_timestamps(spec):
    seq = gesture_recording(spec, 0, n_frames=10, covariance=False)
    with pytest.raises(InvalidInputError) as err:
        decode(spec, seq.solution, seq.timestamps_s, "beam")
    assert err.value.field == "method"
    with pytest.raises(InvalidInputError) as err:
        decode(spec, seq.solution, seq.timestamps_s[::-1])
    assert err.value.field == "timestamps_s" and err.value.frame == 1
    with pytest.raises(InvalidInputError):
        decode(spec, seq.solution, seq.timestamps_s[:5])
    with pytest.raises(InvalidInputError) as err:
        OnlineDecoder(spec, method="greedy")
    assert err.value.field == "method"
    with pytest.raises(InvalidInputError) as err:
        OnlineDecoder(spec, lag=-1)
    assert err.value.field == "lag"


def test_shapes_and_valid_choices(spec):
    seq = gesture_recording(spec, 1, n_frames=50, sigma_px=1.0)
    for m in ("single", "greedy", "viterbi"):
        chosen = decode(spec, seq.solution, seq.timestamps_s, m)
        assert chosen.shape == (50,)
        has = seq.solution.valid.any(axis=1)
        assert np.all((chosen >= 0) == has)
        assert np.all(seq.solution.valid[np.flatnonzero(has), chosen[has]])


def take(sol, lo, hi):
    """Frames [lo, hi) of a BatchSolution."""
    import dataclasses
    out = {}
    for f in dataclasses.fields(sol):
        v = getattr(sol, f.name)
        out[f.name] = v[lo:hi] if isinstance(v, np.ndarray) else ([] if f.name == "errors" else v)
    return type(sol)(**out)


def stream(spec, sol, t, chunks, lag):
    dec = OnlineDecoder(spec, lag=lag)
    events, start = [], 0
    for size in chunks:
        got = dec.push(take(sol, start, start + size), t[start:start + size])
        events.append((start + size, got))
        start += size
    events.append((start, dec.finish()))
    return events


def finals(events):
    return {d.frame: d.slot for _, ds in events for d in ds if d.final}


def test_online_protocol(spec):
    seq = gesture_recording(spec, 5, n_frames=40, sigma_px=1.0)
    sol, t = seq.solution, seq.timestamps_s
    lag = 5
    events = stream(spec, sol, t, [1] * 40, lag)
    seen_final = set()
    for n_pushed, decisions in events[:-1]:
        newest = n_pushed - 1
        prov = [d for d in decisions if not d.final]
        assert [d.frame for d in prov] == [newest], "one provisional answer for the new frame"
        fin = [d.frame for d in decisions if d.final]
        assert fin == ([newest - lag] if newest >= lag else []), "final exactly lag frames later"
        seen_final.update(fin)
    assert [d.frame for d in events[-1][1]] == list(range(40 - lag, 40)) and all(d.final for d in events[-1][1])
    f = finals(events)
    assert sorted(f) == list(range(40)), "every frame gets exactly one final answer"
    # Chunking does not change the answers.
    assert finals(stream(spec, sol, t, [3, 7, 1, 12, 17], lag)) == f
    # With a lag as long as the sequence, the stream equals the batch decoder.
    long = finals(stream(spec, sol, t, [10, 10, 20], 40))
    assert np.array_equal([long[i] for i in range(40)], decode(spec, sol, t, "viterbi"))


def test_online_lag_zero_and_gaps(spec):
    t, q = reach(CROSSING["b"])
    seq = solve_sequence(spec, scene(), t, q, 0.0, np.random.default_rng(0))
    sol = low_confidence_solution(spec, seq, range(8, 13))
    events = stream(spec, sol, t, [1] * N, 0)
    assert all(d.final for _, ds in events for d in ds)
    f = finals(events)
    assert sorted(f) == list(range(N)) and all(f[i] == -1 for i in range(8, 13))
    events = stream(spec, sol, t, [4] * 10, 3)
    f = finals(events)
    assert all(f[i] == -1 for i in range(8, 13)) and all(f[i] >= 0 for i in range(N) if i not in range(8, 13))
    with pytest.raises(InvalidInputError):
        dec = OnlineDecoder(spec)
        dec.push(take(sol, 0, 5), t[:5])
        dec.push(take(sol, 5, 10), t[:5])  # time went backwards
