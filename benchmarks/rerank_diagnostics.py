"""Why the candidate closest to the truth is judged implausible, and where its 95 %
ellipsoids miss the truth (issue 11; armpose.prior.rerank, armpose.prior.scene_noise).

For every real-motion source, viewpoint and σ (the observations of benchmarks/real_motion.py,
same seeds), the ORACLE candidate of each frame (closest to the truth) is classified:

- frame class: ``event`` (an outlier on this arm's elbow or wrist keypoint, or the arm
  labels swapped: the observation itself is wrong), ``truth-out`` (the true posture is
  outside the model's joint limits), else ``clean``;
- implausible because of: a joint beyond its noise margin (which joint, by how much in
  degrees and in margins), or a ray's miss beyond ``miss_tolerance_sigmas`` σ_miss;
- coverage: the Mahalanobis distance² of the error, the error's radial fraction (along
  the joint's ray), the ray's incidence, and the normalised error along the ray and
  across it (should be ~N(0, 1) each if the covariance model is right).

Usage::

    python benchmarks/rerank_diagnostics.py [--seed 1000] [--sigmas 5] [--setups 2] [--sources kst]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from collections import defaultdict

import numpy as np

from armpose.model.spec import load_model
from armpose.prior.rerank import PriorRankingOptions, plausibility, rerank
from armpose.realmotion import load_trial
from armpose.realmotion.cameras import VIEWPOINTS, camera_setups
from armpose.realmotion.evaluate import CHI2_3_95, ArmTruth, oracle
from armpose.realmotion.observation import ObservationModel, arm_events, observation_seed, observe
from armpose.realmotion.priors import fit_prior
from armpose.solver.batch import solve_batch
from armpose.solver.inputs import SolveOptions

JOINTS = ("θ1", "θ2", "θ3", "θ4")


def frame_rows(spec, obs, trial, side: str, sigma: float, ropts: PriorRankingOptions) -> dict:
    """Per-frame diagnostics of the ORACLE candidate (frames where the truth is known)."""
    options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
    inp = obs.batch_input(side)
    base = solve_batch(spec, inp, options)
    sol = rerank(spec, base, inp, options, fit_prior(exclude_source=trial.source), ropts)
    arm = obs.arms[side]
    truth = ArmTruth(arm.available, arm.elbow_in_camera_m, arm.wrist_in_camera_m)
    best, _, _ = oracle(sol, truth)
    rows = np.flatnonzero(truth.known & (best >= 0))
    ob = best[rows]
    parts = plausibility(spec, base, inp, options, ropts)
    pick = lambda a: a[rows, ob]  # noqa: E731
    within_truth = trial.joint_angles(spec, side).within_limits
    out = {"event": arm_events(obs, side)[rows], "truth_out": ~within_truth[rows],
           "plausible": pick(sol.plausible), "over": pick(parts["over_rad"]), "margin": pick(parts["margin_rad"]),
           "miss_e": pick(parts["elbow_miss_sigmas"]), "miss_w": pick(parts["wrist_miss_sigmas"]),
           "inc_e": pick(sol.elbow_incidence), "inc_w": pick(sol.wrist_incidence), "q": pick(parts["q_rad"]),
           "sig_q": pick(parts["sigma_q_rad"]),
           "true_q": trial.joint_angles(spec, side).q[rows]}
    for joint, est, true in (("e", sol.elbow_in_camera_m, arm.elbow_in_camera_m),
                             ("w", sol.wrist_in_camera_m, arm.wrist_in_camera_m)):
        cov = pick(sol.elbow_covariance_m2 if joint == "e" else sol.wrist_covariance_m2)
        err = pick(est) - true[rows]
        ray = pick(est) / np.linalg.norm(pick(est), axis=-1, keepdims=True)
        radial = np.sum(err * ray, axis=-1)
        across = err - radial[:, None] * ray
        var_r = np.einsum("mi,mij,mj->m", ray, cov, ray)
        tr_across = np.trace(cov, axis1=1, axis2=2) - var_r
        out[f"d2_{joint}"] = np.einsum("mi,mij,mj->m", err, np.linalg.inv(cov + 1e-12 * np.eye(3)), err)
        out[f"z_radial_{joint}"] = radial / np.sqrt(np.maximum(var_r, 1e-18))
        out[f"z_across_{joint}"] = np.linalg.norm(across, axis=1) / np.sqrt(np.maximum(tr_across / 2, 1e-18))
        out[f"err_{joint}_mm"] = 1e3 * np.linalg.norm(err, axis=1)
    return out


def dump_bad(d: dict, cls: np.ndarray, limit: int = 25) -> None:
    """One line per clean frame whose closest candidate is implausible (first ``limit``)."""
    bad = np.flatnonzero((cls == "clean") & ~d["plausible"])
    for i in bad[:limit]:
        print(f"     q {np.round(np.degrees(d['q'][i])).astype(int)} true {np.round(np.degrees(d['true_q'][i])).astype(int)}"
              f" over {np.round(np.degrees(d['over'][i]), 1)} margin {np.round(np.degrees(d['margin'][i]), 1)}"
              f" σ_q {np.round(np.degrees(d['sig_q'][i]), 1)}° miss {d['miss_e'][i]:.1f}/{d['miss_w'][i]:.1f}σ"
              f" inc {d['inc_e'][i]:.2f}/{d['inc_w'][i]:.2f} err {d['err_e_mm'][i]:.0f}/{d['err_w_mm'][i]:.0f} mm")


def report(name: str, d: dict, dump: bool = False) -> None:
    """Print the breakdown of one pooled group."""
    n = d["event"].size
    cls = np.where(d["event"], "event", np.where(d["truth_out"], "truth-out", "clean"))
    print(f"\n== {name}: {n} frames")
    for c in ("clean", "truth-out", "event"):
        m = cls == c
        if not m.any():
            continue
        bad = m & ~d["plausible"]
        print(f"  {c:9s} {m.sum():6d} frames ({100 * m.mean():5.1f} %): closest implausible {100 * bad.sum() / m.sum():5.2f} %"
              f" (= {100 * bad.sum() / n:.2f} % of all)")
        if bad.any():
            over, margin = d["over"][bad], d["margin"][bad]
            joint_out = over > 0
            for j, jn in enumerate(JOINTS):
                if joint_out[:, j].any():
                    o = np.degrees(over[joint_out[:, j], j])
                    mg = np.degrees(margin[joint_out[:, j], j])
                    print(f"     {jn} beyond margin in {joint_out[:, j].sum():4d}: by {np.median(o):5.1f}° median "
                          f"(p90 {np.percentile(o, 90):5.1f}°), margin {np.median(mg):5.1f}° median")
            me = d["miss_e"][bad] > 3
            mw = d["miss_w"][bad] > 3
            print(f"     elbow miss > 3σ in {me.sum()} (median {np.median(d['miss_e'][bad][me]) if me.any() else 0:.1f} σ),"
                  f" wrist miss > 3σ in {mw.sum()} (median {np.median(d['miss_w'][bad][mw]) if mw.any() else 0:.1f} σ);"
                  f" incidence e/w median {np.median(d['inc_e'][bad]):.2f}/{np.median(d['inc_w'][bad]):.2f}")
    if dump:
        dump_bad(d, cls)
    for j, jn in (("e", "elbow"), ("w", "wrist")):
        cover = d[f"d2_{j}"] <= CHI2_3_95
        clean = cls == "clean"
        zr, za = d[f"z_radial_{j}"][clean], d[f"z_across_{j}"][clean]
        inc = d[f"inc_{j}"]
        low = clean & (inc < 0.3)
        print(f"  {jn}: covered {100 * cover.mean():.1f} % (clean {100 * cover[clean].mean():.1f} %, event "
              f"{100 * cover[cls == 'event'].mean() if (cls == 'event').any() else np.nan:.1f} %); clean: radial z sd "
              f"{np.std(zr):.2f} (robust {1.4826 * np.median(np.abs(zr - np.median(zr))):.2f}, mean {np.mean(zr):+.2f}),"
              f" across z rms {np.sqrt(np.mean(za ** 2) / 2):.2f}; incidence < 0.3: {100 * low.mean():.1f} % of frames,"
              f" covered there {100 * cover[low].mean() if low.any() else np.nan:.1f} %")


def observation_line(obs, side: str, r: dict, name: str) -> str:
    """One observed arm: its scene errors (given − true) and its coverage."""
    arm = obs.arms[side]
    bias = 1e3 * np.nanmedian(arm.given_shoulder_in_camera_m - arm.shoulder_in_camera_m, axis=0)
    clean = ~r["event"]
    return (f"  {name:40s} l1 {1e3 * (arm.given_upper_arm_m - arm.upper_arm_m):+5.1f} l2 "
            f"{1e3 * (arm.given_forearm_m - arm.forearm_m):+5.1f} mm, shoulder bias {np.round(bias).astype(int)} mm;"
            f" clean closest implausible {100 * np.mean(~r['plausible'][clean & ~r['truth_out']]):4.1f} %,"
            f" cov e/w {100 * np.mean(r['d2_e'][clean] <= CHI2_3_95):3.0f}/{100 * np.mean(r['d2_w'][clean] <= CHI2_3_95):3.0f} %,"
            f" radial z e mean {np.mean(r['z_radial_e'][clean]):+.2f} sd {np.std(r['z_radial_e'][clean]):.2f},"
            f" w mean {np.mean(r['z_radial_w'][clean]):+.2f} sd {np.std(r['z_radial_w'][clean]):.2f}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--sigmas", type=str, default="5")
    p.add_argument("--setups", type=int, default=2)
    p.add_argument("--sources", type=str, default="kst,kst_racing,pyomeca")
    p.add_argument("--viewpoints", action="store_true", help="also break down per viewpoint")
    p.add_argument("--dump", action="store_true", help="list the clean frames whose closest candidate is implausible")
    p.add_argument("--per-observation", action="store_true", help="one line per observed arm: scene errors, coverage")
    args = p.parse_args(argv)
    spec = load_model()
    ropts = PriorRankingOptions()
    sys.path.insert(0, str(Path(__file__).parent))
    from real_motion import trials_by_source
    pooled: dict[tuple, list[dict]] = defaultdict(list)
    for source, trials in trials_by_source(args.sources.split(",")).items():
        for name in trials:
            trial = load_trial(name)
            for vp in VIEWPOINTS:
                for k, setup in enumerate(camera_setups(vp, args.setups, args.seed)):
                    for sigma in (float(s) for s in args.sigmas.split(",")):
                        obs = observe(trial, setup, observation_seed(args.seed, vp, k, sigma),
                                      ObservationModel(pixel_sigma_px=sigma))
                        for side in obs.arms:
                            r = frame_rows(spec, obs, trial, side, sigma, ropts)
                            if args.per_observation:
                                print(observation_line(obs, side, r, f"{name} {vp}{k} {side} σ {sigma:g}"))
                            pooled[(source, sigma, "all")].append(r)
                            if args.viewpoints:
                                pooled[(source, sigma, vp)].append(r)
    for key, parts in pooled.items():
        report(f"{key[0]} σ {key[1]:g} {key[2]}", {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}, args.dump)
    return 0


if __name__ == "__main__":
    sys.exit(main())
