"""Where the sequence decoders and the single-frame ranking disagree on real motion.

For every case of the real-motion benchmark (source, viewpoint, camera setup, σ, arm;
prior ranking, ``benchmarks/real_motion.py``'s observations and seeds), compares a
decoder with the single-frame top-1 choice: the frames where they differ, split by
which root differs (elbow root: slots 0/1 vs 2/3; wrist root only), the longest runs of
such frames, the mean error (elbow and wrist averaged) of single, decoder and ORACLE,
and each path's cost under the decoder's own model: the decoder's path, the single-frame
path and the ORACLE path forced (all other candidates removed). ORACLE cost < decoder
cost is a search error; ORACLE cost > decoder cost a model error (the model prefers the
wrong path).

Usage::

    python benchmarks/decoder_diagnosis.py [--seed 1000] [--sigma 5] [--sources kst_racing]
        [--viewpoints oblique] [--decoder joint|points]

Use the tuning seed (1000), not the reported seed 0, to look for causes.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import real_motion  # noqa: E402  (the benchmark's trial grouping)

from armpose.model.spec import load_model  # noqa: E402
from armpose.prior import decoder_weights, rerank  # noqa: E402
from armpose.realmotion import load_trial  # noqa: E402
from armpose.realmotion.cameras import VIEWPOINTS, camera_setups  # noqa: E402
from armpose.realmotion.evaluate import ArmTruth, oracle  # noqa: E402
from armpose.realmotion.observation import ObservationModel, observation_seed, observe  # noqa: E402
from armpose.realmotion.priors import fit_motion, fit_prior  # noqa: E402
from armpose.sequence import decode  # noqa: E402
from armpose.sequence.costs import MotionCost, candidate_arrays  # noqa: E402
from armpose.sequence.points import PointDecoder  # noqa: E402
from armpose.sequence.viterbi import Lattice  # noqa: E402
from armpose.solver import SolveOptions, solve_batch  # noqa: E402


def path_cost(spec, solution, t, weights, slots: np.ndarray | None = None) -> float:
    """The decoder's best path cost, or that of ``slots`` (N,) forced (-1: frame left free)."""
    if slots is not None:
        keep = np.ones_like(solution.valid)
        rows = np.flatnonzero(slots >= 0)
        keep[rows] = False
        keep[rows, slots[rows]] = True
        solution = replace(solution, valid=solution.valid & keep)
    if weights.points is not None:
        dec = PointDecoder(weights.points)
        dec.push(solution, t)
        return float(np.min(dec.cost))
    lattice = Lattice(MotionCost(spec, weights))
    lattice.extend(candidate_arrays(solution, t, weights))
    return float(np.min(lattice.cost))


def runs(mask: np.ndarray) -> list[int]:
    """Lengths of the runs of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).tolist()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--sigma", type=float, default=5.0)
    p.add_argument("--sources", type=str, default=None)
    p.add_argument("--viewpoints", type=str, default=",".join(VIEWPOINTS))
    p.add_argument("--decoder", choices=("joint", "points"), default="joint")
    args = p.parse_args(argv)
    spec = load_model()
    sigma = args.sigma
    print("case | frames | differ (elbow root, wrist root) | longest runs | error mm single/decoder/ORACLE"
          " | path cost decoder/single/ORACLE")
    for source, trials in real_motion.trials_by_source(args.sources.split(",") if args.sources else None).items():
        prior = fit_prior(exclude_source=source)
        weights = decoder_weights(motion=fit_motion(exclude_source=source))
        if args.decoder == "joint":
            weights = replace(weights, points=None)
        for name in trials:
            trial = load_trial(name)
            for vp in args.viewpoints.split(","):
                for k, setup in enumerate(camera_setups(vp, 2, args.seed)):
                    obs = observe(trial, setup, observation_seed(args.seed, vp, k, sigma),
                                  ObservationModel(pixel_sigma_px=sigma))
                    options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
                    for side, arm in obs.arms.items():
                        inp = obs.batch_input(side)
                        sol = rerank(spec, solve_batch(spec, inp, options), inp, options, prior)
                        t = obs.timestamps_s
                        single, dec = decode(spec, sol, t, "single"), decode(spec, sol, t, "viterbi", weights)
                        best, e, w = oracle(sol, ArmTruth(arm.available, arm.elbow_in_camera_m, arm.wrist_in_camera_m))
                        ok = best >= 0
                        err = lambda s: 500 * np.mean((e + w)[ok, np.maximum(s[ok], 0)])  # noqa: E731
                        differ = ok & (single != dec)
                        elbow = differ & (single // 2 != dec // 2)
                        costs = [path_cost(spec, sol, t, weights, s) for s in (None, np.where(sol.count > 0, single, -1), best)]
                        print(f"{name} {vp} {k} {side} | {ok.sum()} | {differ.sum()} ({elbow.sum()}, {(differ & ~elbow).sum()})"
                              f" | {sorted(runs(differ))[-4:]} | {err(single):.0f}/{err(dec):.0f}/{err(best):.0f}"
                              f" | {costs[0]:.0f}/{costs[1]:.0f}/{costs[2]:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
