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
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from tqdm import tqdm

from armpose.model.spec import load_model
from armpose.sequence import decode
from armpose.sequence.evaluation import gesture_recording, score

METHODS = ("single", "greedy", "viterbi")
SIGMAS = (0.0, 1.0, 2.0, 5.0, 10.0)


def run(sequences: int, frames: int, seed: int, fps: float, sigmas=SIGMAS) -> dict:
    """Metrics {σ: {method: {top1, recall, error_mm}}}, frame-weighted."""
    spec = load_model()
    out = {}
    bar = tqdm(total=len(sigmas) * sequences, desc="sequences", unit="seq", file=sys.stderr)
    for sigma in sigmas:
        acc = {m: [] for m in METHODS}
        for i in range(sequences):
            rec = gesture_recording(spec, seed + i, n_frames=frames, fps=fps, sigma_px=sigma)
            for m in METHODS:
                acc[m].append(score(rec, decode(spec, rec.solution, rec.timestamps_s, m)))
            bar.update()
        out[sigma] = {m: {k: float(np.average([r[k] for r in v], weights=[r["frames"] for r in v]))
                          for k in ("top1", "recall", "error_mm")} for m, v in acc.items()}
    bar.close()
    return out


def table(results: dict) -> str:
    head = f"{'σ [px]':>7} | " + " | ".join(f"{m + ' top-1':>14} {'err mm':>7}" for m in METHODS) + f" | {'recall':>6}"
    lines = [head, "-" * len(head)]
    for sigma, res in results.items():
        cells = " | ".join(f"{100 * res[m]['top1']:13.1f}% {res[m]['error_mm']:7.1f}" for m in METHODS)
        lines.append(f"{sigma:7.1f} | {cells} | {100 * res['viterbi']['recall']:5.1f}%")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sequences", type=int, default=100, help="sequences per σ (default 100)")
    p.add_argument("--frames", type=int, default=100, help="frames per sequence (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first sequence (default 0)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate [Hz] (default 30)")
    p.add_argument("--sigmas", type=str, default=",".join(str(s) for s in SIGMAS), help="comma-separated σ [px]")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    results = run(args.sequences, args.frames, args.seed, args.fps, [float(s) for s in args.sigmas.split(",")])
    last = args.seed + args.sequences - 1
    print(f"{args.sequences} sequences × {args.frames} frames at {args.fps:g} fps, seeds {args.seed}..{last}")
    print(table(results))
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
