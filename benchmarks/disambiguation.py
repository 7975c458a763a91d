"""Disambiguation over sequences (SPEC §8, §11): single-frame ranking vs the paper's
greedy trajectories vs the second-order Viterbi decoder.

For each pixel noise σ, ``--sequences`` seeded gesture recordings
(``armpose.synthetic.gesture_sequence``, ``--frames`` frames at ``--fps``) in random scenes
are projected, perturbed by Gaussian noise of std σ, solved (the solver is told
``pixel_sigma_px = σ`` and propagates it to covariances, which the Viterbi decoder uses)
and decoded. Metrics per method, over all frames:

- top-1: the chosen slot is the true slot, i.e. the valid candidate nearest the
  noise-free truth (mean of elbow and wrist distance);
- recall: some candidate lies within 5 cm of the truth (the same for every method);
- error: mean elbow/wrist 3D error of the chosen candidate [mm].

Sequence i uses seed ``--seed + i`` (the same scene and motion at every σ; the noise
differs). The decoder weights were tuned on ``--seed 1000`` (30 sequences), not on the
default seeds 0–99.

Usage::

    python benchmarks/disambiguation.py [--sequences 100] [--frames 100] [--seed 0]
    python benchmarks/disambiguation.py --speed [--sequences 100] [--frames 100] [--repeats 5]

``--lags 0,5,15`` measures the online decoder instead: top-1 of its final decisions for
each fixed lag (frames pushed in chunks of ``--chunk``), next to the whole-sequence decoder.

``--speed`` measures throughput instead, side by side in one run (medians over
``--repeats``, frames/s over all sequences, one call per sequence): ``solve_batch`` without
and with covariances, ``decode(..., "viterbi")`` of whole sequences and
``OnlineDecoder(lag=5)`` pushed chunks of 30 frames.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from tqdm import tqdm

from armpose.model.spec import load_model
from armpose.sequence import decode
from armpose.sequence.evaluation import gesture_recording, score, wrong_runs

METHODS = ("single", "greedy", "viterbi")
SIGMAS = (0.0, 1.0, 2.0, 5.0, 10.0)


def run(sequences: int, frames: int, seed: int, fps: float, sigmas=SIGMAS) -> dict:
    """Metrics {σ: {method: {top1, recall, error_mm, runs_*}}}, frame-weighted (runs_*: see
    armpose.sequence.evaluation.wrong_runs)."""
    spec = load_model()
    out = {}
    bar = tqdm(total=len(sigmas) * sequences, desc="sequences", unit="seq", file=sys.stderr)
    for sigma in sigmas:
        acc = {m: [] for m in METHODS}
        for i in range(sequences):
            rec = gesture_recording(spec, seed + i, n_frames=frames, fps=fps, sigma_px=sigma)
            for m in METHODS:
                slots = decode(spec, rec.solution, rec.timestamps_s, m)
                acc[m].append(score(rec, slots) | wrong_runs(rec, slots))
            bar.update()
        out[sigma] = {m: {k: float(np.average([r[k] for r in v], weights=[r["frames"] for r in v]))
                          for k in v[0] if k != "frames"} for m, v in acc.items()}
    bar.close()
    return out


def speed(sequences: int, frames: int, seed: int, fps: float, repeats: int = 5, sigma: float = 2.0) -> dict:
    """Median frames/s of the solver (without / with covariances) and of the decoders."""
    from armpose.solver.batch import solve_batch
    from armpose.solver.inputs import SolveOptions
    from armpose.sequence import OnlineDecoder
    from armpose.synthetic import add_noise, gesture_sequence, random_scene

    spec = load_model()
    work = []
    for i in range(sequences):
        rng = np.random.default_rng(seed + i)
        scene = random_scene(rng)
        t, q = gesture_sequence(rng, spec, frames, fps)
        elbow, wrist = scene.points_in_camera(spec, q)
        inp = scene.batch_input(add_noise(rng, scene.camera.project(elbow), sigma),
                                add_noise(rng, scene.camera.project(wrist), sigma))
        work.append((inp, t))
    plain, cov = SolveOptions(pixel_sigma_px=sigma), SolveOptions(pixel_sigma_px=sigma, covariance=True)
    sols = [solve_batch(spec, inp, cov) for inp, _ in work]

    def online(sol, t):
        dec = OnlineDecoder(spec, "viterbi", lag=5)
        for a in range(0, sol.n, 30):
            dec.push(_take(sol, a, a + 30), t[a:a + 30])
        dec.finish()

    cases = {
        "solve_batch(covariance=False)": lambda: [solve_batch(spec, inp, plain) for inp, _ in work],
        "solve_batch(covariance=True)": lambda: [solve_batch(spec, inp, cov) for inp, _ in work],
        "decode(viterbi), whole sequences": lambda: [decode(spec, s, t, "viterbi") for s, (_, t) in zip(sols, work)],
        "OnlineDecoder(lag=5), chunks of 30": lambda: [online(s, t) for s, (_, t) in zip(sols, work)],
    }
    times = {k: [] for k in cases}
    for _ in range(repeats):  # interleaved, so that machine noise hits every case alike
        for k, f in cases.items():
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    total = sequences * frames
    return {k: total / float(np.median(v)) for k, v in times.items()}


def online(sequences: int, frames: int, seed: int, fps: float, sigmas, lags, chunk: int) -> dict:
    """Top-1 {σ: {lag or "whole": fraction}} of the online decoder's final decisions."""
    from armpose.sequence import OnlineDecoder

    spec = load_model()
    out = {}
    bar = tqdm(total=len(sigmas) * sequences, desc="sequences", unit="seq", file=sys.stderr)
    for sigma in sigmas:
        hits = {lag: 0 for lag in lags} | {"whole": 0}
        for i in range(sequences):
            rec = gesture_recording(spec, seed + i, n_frames=frames, fps=fps, sigma_px=sigma)
            n = rec.solution.n
            for lag in lags:
                dec, final = OnlineDecoder(spec, "viterbi", lag=lag), np.full(n, -1)
                for a in range(0, n, chunk):
                    decisions = dec.push(_take(rec.solution, a, a + chunk), rec.timestamps_s[a:a + chunk])
                    for d in decisions + (dec.finish() if a + chunk >= n else []):
                        if d.final:
                            final[d.frame] = d.slot
                hits[lag] += int(np.sum(final == rec.true_slot))
            hits["whole"] += int(np.sum(decode(spec, rec.solution, rec.timestamps_s, "viterbi") == rec.true_slot))
            bar.update()
        out[sigma] = {k: v / (sequences * frames) for k, v in hits.items()}
    bar.close()
    return out


def _take(sol, lo: int, hi: int):
    """Frames [lo, hi) of a BatchSolution."""
    import dataclasses

    out = {}
    for f in dataclasses.fields(sol):
        v = getattr(sol, f.name)
        out[f.name] = v[lo:hi] if isinstance(v, np.ndarray) else ([] if f.name == "errors" else v)
    return type(sol)(**out)


def table(results: dict) -> str:
    head = f"{'σ [px]':>7} | " + " | ".join(f"{m + ' top-1':>14} {'err mm':>7}" for m in METHODS) + f" | {'recall':>6}"
    lines = [head, "-" * len(head)]
    for sigma, res in results.items():
        cells = " | ".join(f"{100 * res[m]['top1']:13.1f}% {res[m]['error_mm']:7.1f}" for m in METHODS)
        lines.append(f"{sigma:7.1f} | {cells} | {100 * res['viterbi']['recall']:5.1f}%")
    return "\n".join(lines)


def runs_table(results: dict) -> str:
    """Where the misses are: % of frames wrong in runs of 1–2, 3–9, ≥ 10 consecutive frames."""
    keys = ("runs_1_2", "runs_3_9", "runs_10_")
    head = f"{'σ [px]':>7} | " + " | ".join(f"{m + ' 1-2/3-9/10+':>24}" for m in METHODS)
    lines = ["misses by run length (% of frames wrong in runs of 1-2, 3-9, >= 10 frames):", head, "-" * len(head)]
    for sigma, res in results.items():
        cells = " | ".join(f"{'/'.join(f'{100 * res[m][k]:.1f}' for k in keys):>24}" for m in METHODS)
        lines.append(f"{sigma:7.1f} | {cells}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sequences", type=int, default=100, help="sequences per σ (default 100)")
    p.add_argument("--frames", type=int, default=100, help="frames per sequence (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first sequence (default 0)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate [Hz] (default 30)")
    p.add_argument("--sigmas", type=str, default=",".join(str(s) for s in SIGMAS), help="comma-separated σ [px]")
    p.add_argument("--speed", action="store_true", help="measure throughput instead of accuracy")
    p.add_argument("--lags", type=str, default="", help="comma-separated fixed lags: measure the online decoder")
    p.add_argument("--chunk", type=int, default=10, help="frames per push with --lags (default 10)")
    p.add_argument("--repeats", type=int, default=5, help="repeats of each --speed measurement (default 5)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    if args.speed:
        fps = speed(args.sequences, args.frames, args.seed, args.fps, args.repeats)
        print(f"{args.sequences} sequences × {args.frames} frames, σ = 2 px, median of {args.repeats}, "
              f"one call per sequence")
        for k, v in fps.items():
            print(f"  {k:<38} {v:>11,.0f} frames/s")
        extra = fps["solve_batch(covariance=False)"] / fps["solve_batch(covariance=True)"] - 1
        print(f"  covariance cost / plain solve: {extra:.2f}")
        return 0
    sigmas = [float(s) for s in args.sigmas.split(",")]
    if args.lags:
        lags = [int(x) for x in args.lags.split(",")]
        res = online(args.sequences, args.frames, args.seed, args.fps, sigmas, lags, args.chunk)
        print(f"online Viterbi, final decisions, chunks of {args.chunk} frames; top-1 "
              f"({args.sequences} sequences × {args.frames} frames, seeds {args.seed}..{args.seed + args.sequences - 1})")
        print(f"{'σ [px]':>7} | " + " | ".join(f"{'lag ' + str(g):>8}" for g in lags) + f" | {'whole':>8}")
        for sigma, r in res.items():
            print(f"{sigma:7.1f} | " + " | ".join(f"{100 * r[g]:7.1f}%" for g in lags) + f" | {100 * r['whole']:7.1f}%")
        return 0
    results = run(args.sequences, args.frames, args.seed, args.fps, sigmas)
    last = args.seed + args.sequences - 1
    print(f"{args.sequences} sequences × {args.frames} frames at {args.fps:g} fps, seeds {args.seed}..{last}")
    print(table(results))
    print(runs_table(results))
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
