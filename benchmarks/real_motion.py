"""Real-motion benchmark: the solver, the rankings and the decoders on real arm movement.

Trials of public marker motion capture (``armpose.realmotion.load_trial``; the committed
ones, plus any built by ``tools/build_real_motion.py`` into ``$ARMPOSE_REAL_MOTION_DIR``)
are observed by seeded virtual cameras through the detector-like observation model
(``armpose.realmotion.observe``, docs/REAL_MOTION.md), solved for each arm and decoded.
Per source, viewpoint class (front / oblique / side) and keypoint noise σ, pooled over
trials, camera setups and arms:

- ORACLE: the candidate closest to the truth (the best any ranking could do);
- single (top-1 of each frame), greedy (the paper's), viterbi, online5 / online15
  (fixed-lag Viterbi, final decisions), joint (the joint-space Viterbi): with the prior
  ranking, viterbi and online are the point-space Viterbi (armpose.sequence.points, its
  acceleration PSD fitted to the other sources' real motion; armpose.prior.decoder_weights),
  with the comfort ranking the joint-space one (joint = viterbi there):

mean / median / p95 elbow and wrist error [mm], top-1 rate (chosen = ORACLE slot), how
often the ORACLE candidate is judged implausible, and the coverage of its 95 %
ellipsoids. Each ranking is reported: ``comfort`` (the solver's own cost), ``prior``
(the posture prior fitted leave-one-source-out, armpose.realmotion.prior) and ``adapted``
(that prior adapted to each sequence's confident frames, armpose.prior.adapt).

Usage::

    python benchmarks/real_motion.py [--quick] [--scene given|estimated] [--markdown out.md]
        [--sigmas 3,5,10] [--setups 2] [--viewpoints front,oblique,side] [--sources kst,pyomeca]

``--quick``: σ = 5 only, one setup per viewpoint, the first 400 frames of one trial per
source (CI-size). ``--scene estimated`` takes the shoulder, lengths and torso rotation
from ``armpose.scene.estimate_scene`` on the 2D keypoints instead of the given scene.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from dataclasses import replace

import numpy as np

from armpose.errors import InvalidInputError
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.batch import solve_batch
from armpose.model.spec import load_model
from armpose.realmotion import list_trials, load_trial
from armpose.realmotion.cameras import VIEWPOINTS, camera_setups
from armpose.realmotion.evaluate import ArmTruth, choose, score, summary
from armpose.realmotion.observation import ObservationModel, Observation, arm_events, observation_seed, observe
from armpose.realmotion.priors import fit_motion

METHODS = ("single", "greedy", "viterbi", "online5", "online15", "joint")
SIGMAS = (3.0, 5.0, 10.0)


class SceneNotAvailable(RuntimeError):
    """A scene provider that this branch cannot run yet."""


class SceneSkipped(RuntimeError):
    """The scene of this observation cannot be estimated (e.g. one shoulder only)."""


SKIPPED: dict[str, str] = {}


def given_scene(obs: Observation, side: str) -> BatchInput:
    """The solver's input with the scene the observation model gives (with its errors)."""
    return obs.batch_input(side)


def estimated_scene(obs: Observation, side: str) -> BatchInput:
    """The solver's input with the scene estimated from the 2D keypoints alone
    (``armpose.scene.estimate_scene``, the scene2d work)."""
    try:
        from armpose.scene import estimate_scene  # noqa: F401
    except ImportError:
        raise SceneNotAvailable("--scene estimated is not available: armpose.scene.estimate_scene "
                                "is not on this branch yet") from None
    return _from_estimate(obs, side, _scene_of(obs))


# What the estimated scene knows besides the keypoints: the calibration (intrinsics and
# extrinsics, so gravity: the lab's vertical axis) and the subject's shoulder width as a
# tape measure gives it (the true width + N(0, SHOULDER_WIDTH_ERROR_M), seeded). The lengths,
# the shoulders per frame and the torso rotation are estimated from the 2D track.
SHOULDER_WIDTH_ERROR_M = 0.01
_ESTIMATES: dict[int, object] = {}
#: (trial, viewpoint, σ) -> list of per-arm scene errors, filled by --scene estimated.
SCENE_ERRORS: dict[tuple, list[dict]] = defaultdict(list)


def estimated_scene_measured_lengths(obs: Observation, side: str) -> BatchInput:
    """As :func:`estimated_scene`, with the segment lengths measured (the given scene's,
    with its errors) instead of estimated: the shoulders and the torso from 2D."""
    return _from_estimate(obs, side, _scene_of(obs, measured_lengths=True))


def _scene_of(obs: Observation, measured_lengths: bool = False):
    """The estimate of ``obs`` (computed once for both arms)."""
    from armpose.scene import SceneHints, estimate_scene

    key = id(obs)
    if key not in _ESTIMATES:
        _ESTIMATES.clear()  # one observation at a time
        rng = np.random.default_rng(obs.seed)
        both = [a.shoulder_in_camera_m for a in obs.arms.values()]
        hints = SceneHints(up_in_world=_lab_up(obs), fps=1.0 / float(np.median(np.diff(obs.timestamps_s))))
        if len(both) == 2:
            width = float(np.nanmedian(np.linalg.norm(both[0] - both[1], axis=1)))
            hints.shoulder_width_m = width + SHOULDER_WIDTH_ERROR_M * rng.standard_normal()
        if measured_lengths or len(both) != 2:  # a tape measure's lengths (the given scene's)
            hints.upper_arm_m = {s: a.given_upper_arm_m for s, a in obs.arms.items()}
            hints.forearm_m = {s: a.given_forearm_m for s, a in obs.arms.items()}
        try:
            _ESTIMATES[key] = estimate_scene(obs.track, obs.calibrated_camera, hints)
        except InvalidInputError as exc:
            raise SceneSkipped(str(exc)) from exc
    return _ESTIMATES[key]


def _lab_up(obs: Observation) -> np.ndarray:
    """The lab's vertical axis: the world axis nearest to the subject's mean up axis (a
    property of the lab, as a calibration board's orientation gives it)."""
    up_in_world = np.nanmean(obs.R_camera_world.T @ obs.R_camera_body[:, :, 1].T, axis=1)
    axis = int(np.argmax(np.abs(up_in_world)))
    out = np.zeros(3)
    out[axis] = np.sign(up_in_world[axis])
    return out


def _from_estimate(obs: Observation, side: str, estimate) -> BatchInput:
    """Turn a ``SceneEstimate`` into the solver's input (``armpose.track.arm_input``: the
    swap-corrected keypoints, the estimated shoulders, lengths and torso rotation) and
    record the scene's errors against the truth."""
    from armpose.track import arm_input

    arm = obs.arms[side]
    ok = arm.available & np.isfinite(obs.R_camera_body).all(axis=(1, 2))
    cos = (np.einsum("nij,nij->n", estimate.R_camera_body[ok], obs.R_camera_body[ok]) - 1) / 2
    lengths = estimate.lengths[side]
    SCENE_ERRORS[(obs.trial, obs.setup.viewpoint, obs.model.pixel_sigma_px)].append({
        "torso_deg": np.degrees(np.arccos(np.clip(cos, -1, 1))),
        "shoulder_mm": 1000 * np.linalg.norm(estimate.shoulder_in_camera_m[side][ok] - arm.shoulder_in_camera_m[ok], axis=1),
        "upper_arm_mm": 1000 * (lengths.upper_arm_m - arm.upper_arm_m),
        "forearm_mm": 1000 * (lengths.forearm_m - arm.forearm_m),
        "given_upper_arm_mm": 1000 * (arm.given_upper_arm_m - arm.upper_arm_m),
        "given_forearm_mm": 1000 * (arm.given_forearm_m - arm.forearm_m),
        "swap_frames": int(estimate.swapped.any(axis=1).sum()), "true_swaps": int(obs.swapped.sum()),
        "swap_agree": float(np.mean(estimate.swapped[:, :3].any(axis=1) == obs.swapped))})
    return arm_input(estimate, side, obs.camera)


def scene_rows() -> list[list[str]]:
    """Per source, viewpoint and σ: the estimated scene's errors (--scene estimated)."""
    pooled: dict[tuple, list[dict]] = defaultdict(list)
    for (trial, vp, sigma), parts in SCENE_ERRORS.items():
        pooled[(load_trial(trial).source, vp, sigma)] += parts
    rows = []
    for (source, vp, sigma), parts in sorted(pooled.items()):
        torso = np.concatenate([p["torso_deg"] for p in parts])
        shoulder = np.concatenate([p["shoulder_mm"] for p in parts])
        l1 = np.array([p["upper_arm_mm"] for p in parts])
        l2 = np.array([p["forearm_mm"] for p in parts])
        rows.append([source, vp, f"{sigma:g}", f"{np.mean(torso):.1f}/{np.median(torso):.1f}/{np.percentile(torso, 95):.1f}",
                     f"{np.mean(shoulder):.0f}/{np.median(shoulder):.0f}", f"{np.mean(np.abs(l1)):.1f} ({np.max(np.abs(l1)):.1f})",
                     f"{np.mean(np.abs(l2)):.1f} ({np.max(np.abs(l2)):.1f})",
                     f"{100 * np.mean([p['swap_agree'] for p in parts]):.1f}%", f"{len(parts)}"])
    return rows


SCENE_HEAD = ["source", "view", "σ px", "torso err ° mean/med/p95", "shoulder err mm mean/med",
              "upper arm abs err mm mean (max)", "forearm abs err mm mean (max)", "swap frames agree", "arms"]


TRUTH_WITHIN: dict[str, list] = defaultdict(list)
SCENES = {"given": given_scene, "estimated": estimated_scene,
          "estimated-measured-lengths": estimated_scene_measured_lengths}


def rankings(spec) -> dict:
    """{name: (function(solution, inp, options, source) -> solution, function(source) ->
    decoder weights)}: ``comfort`` is the solver's own ranking (default weights), ``prior``
    the re-ranking with the posture prior fitted to every other source (armpose.prior.rerank,
    armpose.realmotion.priors), ``adapted`` the same prior adapted to the sequence
    (armpose.prior.rerank_adapted); both decoded by the point-space Viterbi whose motion
    model is fitted to every other source too (armpose.prior.decoder_weights)."""
    from armpose.prior import decoder_weights, rerank, rerank_adapted
    from armpose.realmotion.priors import fit_prior

    def prior(sol, inp, options, source):
        return rerank(spec, sol, inp, options, fit_prior(exclude_source=source))

    def adapted(sol, inp, options, source):
        return rerank_adapted(spec, sol, inp, options, fit_prior(exclude_source=source))

    def weights(source):
        return decoder_weights(motion=fit_motion(exclude_source=source))

    return {"comfort": (lambda sol, inp, options, source: sol, lambda source: None), "prior": (prior, weights),
            "adapted": (adapted, weights)}


def trials_by_source(names: list[str] | None, data_dir=None) -> dict[str, list[str]]:
    """{source: [trial, ...]} of the trials found (optionally only sources ``names``)."""
    out = defaultdict(list)
    for trial in list_trials(data_dir):
        source = load_trial(trial, data_dir).source
        if names is None or source in names:
            out[source].append(trial)
    return dict(out)


def run(args) -> dict:
    """Pooled summaries {(source, viewpoint, σ, ranking, method): summary}."""
    spec = load_model()
    TRUTH_WITHIN.clear()
    groups = trials_by_source(args.sources)
    if not groups:
        raise InvalidInputError("sources", f"no trial of {args.sources}; found {list_trials()}")
    ranks = {k: v for k, v in rankings(spec).items() if k in args.rankings}
    scene = SCENES[args.scene]
    parts: dict[tuple, list] = defaultdict(list)
    for source, trials in groups.items():
        for trial_name in trials[:1] if args.quick else trials:
            trial = load_trial(trial_name)
            if args.quick:
                trial = _head(trial, 400)
            within = {}
            for side in trial.arms:  # how often the truth itself is within the model's limits
                ok = trial.available(side)
                within[side] = trial.joint_angles(spec, side).within_limits
                TRUTH_WITHIN[source].append(within[side][ok])
            for vp in args.viewpoints:
                for k, setup in enumerate(camera_setups(vp, args.setups, args.seed)):
                    for sigma in args.sigmas:
                        seed = observation_seed(args.seed, vp, k, sigma)
                        obs = observe(trial, setup, seed, ObservationModel(pixel_sigma_px=sigma))
                        options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True)
                        for side, arm in obs.arms.items():
                            try:
                                inp = scene(obs, side)
                            except SceneSkipped as exc:
                                SKIPPED[trial_name] = str(exc)
                                continue
                            base = solve_batch(spec, inp, options)
                            truth = ArmTruth(arm.available, arm.elbow_in_camera_m, arm.wrist_in_camera_m,
                                             arm_events(obs, side), within[side])
                            for rname, (rank, weights_of) in ranks.items():
                                sol = rank(base, inp, options, source)
                                weights = weights_of(source)
                                for m in METHODS:
                                    if m == "joint":  # the joint-space Viterbi, for comparison
                                        joint = None if weights is None else replace(weights, points=None)
                                        slots = choose(spec, sol, obs.timestamps_s, "viterbi", joint)
                                    else:
                                        slots = choose(spec, sol, obs.timestamps_s, m, weights)
                                    parts[(source, vp, sigma, rname, m)].append(score(sol, truth, slots))
            print(f"  {trial_name} done", file=sys.stderr)
    if not parts and SKIPPED:
        raise SceneNotAvailable("nothing to score: " + "; ".join(f"{k} skipped ({v})" for k, v in SKIPPED.items()))
    return {key: summary(v) for key, v in parts.items()}


def _head(trial, n: int):
    """The first ``n`` frames of a trial."""
    return replace(trial, time_s=trial.time_s[:n], R_world_body=trial.R_world_body[:n],
                   points_m={k: v[:n] for k, v in trial.points_m.items()})


COLUMNS = ("elbow mean/med/p95", "wrist mean/med/p95", "top-1", "closest impl. clean/all", "cov. e/w", "frames")


def _cells(r: dict) -> list[str]:
    return [f"{r['elbow_mean_mm']:.0f}/{r['elbow_median_mm']:.0f}/{r['elbow_p95_mm']:.0f}",
            f"{r['wrist_mean_mm']:.0f}/{r['wrist_median_mm']:.0f}/{r['wrist_p95_mm']:.0f}",
            f"{100 * r['top1']:.1f}%", f"{100 * r['closest_implausible_clean']:.1f}/{100 * r['closest_implausible']:.1f}%",
            f"{100 * r['elbow_coverage']:.0f}/{100 * r['wrist_coverage']:.0f}%", f"{r['frames']:.0f}"]


def table_rows(results: dict) -> list[list[str]]:
    """Rows: source, viewpoint, σ, ranking, method, then :data:`COLUMNS` (ORACLE first)."""
    rows = []
    seen = set()
    for (source, vp, sigma, rname, m), r in results.items():
        if (source, vp, sigma) not in seen:
            seen.add((source, vp, sigma))
            oracle = {k: r[f"oracle_{k}"] for k in ("elbow_mean_mm", "wrist_mean_mm")}
            rows.append([source, vp, f"{sigma:g}", "-", "ORACLE", f"{oracle['elbow_mean_mm']:.0f}",
                         f"{oracle['wrist_mean_mm']:.0f}", "100%", "", "", f"{r['frames']:.0f}"])
        rows.append([source, vp, f"{sigma:g}", rname, m] + _cells(r))
    return rows


def targets(results: dict, sigma: float = 5.0) -> list[list[str]]:
    """Per source and ranking at σ: pooled over viewpoints, the issue's targets."""
    pooled = defaultdict(dict)
    for (source, vp, s, rname, m), r in results.items():
        if s == sigma:
            pooled[(source, rname)].setdefault(m, []).append(r)
    rows = []
    for (source, rname), by_method in pooled.items():
        def mean(m, k):  # frame-weighted; a rate over a class of frames is weighted by that class's frames
            rs = by_method[m]
            share = k.split("closest_implausible_", 1)[1] + "_share" if k.startswith("closest_implausible_") else None
            w = np.array([r["frames"] * (r[share] if share else 1.0) for r in rs])
            v = np.array([r[k] for r in rs])
            ok = np.isfinite(v) & (w > 0)
            return float(np.average(v[ok], weights=w[ok])) if ok.any() else np.nan
        oracle = 0.5 * (mean("viterbi", "oracle_elbow_mean_mm") + mean("viterbi", "oracle_wrist_mean_mm"))
        vit = 0.5 * (mean("viterbi", "elbow_mean_mm") + mean("viterbi", "wrist_mean_mm"))
        single = 0.5 * (mean("single", "elbow_mean_mm") + mean("single", "wrist_mean_mm"))
        within = np.concatenate(TRUTH_WITHIN[source]).mean() if TRUTH_WITHIN.get(source) else np.nan
        rows.append([source, rname, f"{100 * within:.1f}%", f"{oracle:.0f}", f"{vit / oracle:.2f} ({'ok' if vit <= 1.10 * oracle else 'no'})",
                     f"{single / oracle:.2f} ({'ok' if single <= 1.25 * oracle else 'no'})",
                     f"{100 * mean('viterbi', 'closest_implausible_clean'):.1f}%",
                     f"{100 * mean('viterbi', 'closest_implausible'):.1f}%",
                     " / ".join(f"{100 * mean('viterbi', k + '_share'):.1f}% "
                                f"({100 * _nan0(mean('viterbi', 'closest_implausible_' + k)):.0f}%)"
                                for k in ("event", "truth_out")),
                     f"{100 * mean('viterbi', 'elbow_coverage'):.0f}% / {100 * mean('viterbi', 'wrist_coverage'):.0f}%"])
    return rows


TARGET_HEAD = ["source", "ranking", "truth within limits", "ORACLE mm", "viterbi/ORACLE (≤ 1.10)", "single/ORACLE (≤ 1.25)",
               "closest impl. clean (< 1 %)", "closest impl. all", "frames: events / truth out (impl. there)",
               "95 % cov. e / w (90–98 %)"]


def _nan0(x: float) -> float:
    return 0.0 if not np.isfinite(x) else x


HEAD = ["source", "view", "σ px", "ranking", "method", *COLUMNS]


def text_table(head: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    line = lambda cells: " | ".join(c.rjust(w) for c, w in zip(cells, widths))  # noqa: E731
    return "\n".join([line(head), "-+-".join("-" * w for w in widths)] + [line(r) for r in rows])


def markdown_table(head: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                     + ["| " + " | ".join(r) + " |" for r in rows])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="CI size: σ 5, one setup, 400 frames of one trial per source")
    p.add_argument("--scene", choices=tuple(SCENES), default="given", help="scene provider (default given)")
    p.add_argument("--sigmas", type=str, default=None, help="comma-separated σ [px] (default 3,5,10)")
    p.add_argument("--setups", type=int, default=None, help="camera setups per viewpoint (default 2; quick 1)")
    p.add_argument("--viewpoints", type=str, default=",".join(VIEWPOINTS), help="comma-separated classes")
    p.add_argument("--sources", type=str, default=None, help="comma-separated source ids (default all found)")
    p.add_argument("--rankings", type=str, default="comfort,prior,adapted",
                   help="comma-separated: comfort, prior, adapted")
    p.add_argument("--seed", type=int, default=0, help="seed of the camera setups and observations")
    p.add_argument("--markdown", type=str, default=None, help="also write the tables as markdown here")
    p.add_argument("--page", type=str, default=None,
                   help="also put them in this page's real-motion section (e.g. docs/RESULTS.md)")
    args = p.parse_args(argv)
    try:
        args.sigmas = [float(s) for s in (args.sigmas or ("5" if args.quick else "3,5,10")).split(",")]
        args.viewpoints = [v for v in args.viewpoints.split(",") if v]
        for v in args.viewpoints:
            if v not in VIEWPOINTS:
                raise InvalidInputError("viewpoints", f"unknown {v!r}; known: {list(VIEWPOINTS)}")
        args.sources = args.sources.split(",") if args.sources else None
        args.rankings = args.rankings.split(",")
        args.setups = args.setups or (1 if args.quick else 2)
        t0 = time.perf_counter()
        results = run(args)
    except (InvalidInputError, SceneNotAvailable, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows = table_rows(results)
    trows = targets(results) if 5.0 in args.sigmas else []
    other = {s: targets(results, s) for s in args.sigmas if s != 5.0}
    print(text_table(HEAD, rows))
    if trows:
        print("\ntargets at σ = 5 px (pooled over viewpoints):")
        print(text_table(TARGET_HEAD, trows))
    for s, srows_s in other.items():
        print(f"\nthe same at σ = {s:g} px:")
        print(text_table(TARGET_HEAD, srows_s))
    srows = scene_rows()
    if srows:
        print("\nthe estimated scene against the truth:")
        print(text_table(SCENE_HEAD, srows))
    for name, why in SKIPPED.items():
        print(f"skipped {name}: {why}")
    print(f"({time.perf_counter() - t0:.0f} s, seed {args.seed}, scene {args.scene})")
    command = "python benchmarks/real_motion.py " + " ".join(argv if argv is not None else sys.argv[1:])
    text = (f"`{command.strip()}` — scene {args.scene}; σ {args.sigmas}; {args.setups} camera setup(s) per "
            f"viewpoint; seed {args.seed}; trials: {', '.join(list_trials())}.\n\n"
            + ("Targets at σ = 5 px, pooled over viewpoints:\n\n" + markdown_table(TARGET_HEAD, trows) + "\n\n" if trows else "")
            + "".join(f"The same at σ = {s:g} px:\n\n" + markdown_table(TARGET_HEAD, r) + "\n\n" for s, r in other.items())
            + "All rows (errors in mm as mean/median/p95; ORACLE = the candidate closest to the truth; "
            "cov. = the ORACLE candidate's 95 % ellipsoids holding the truth):\n\n"
            + markdown_table(HEAD, rows) + "\n"
            + ("\nThe estimated scene against the truth (torso: rotation angle; lengths: |estimate − truth|):\n\n"
               + markdown_table(SCENE_HEAD, srows) + "\n" if srows else "")
            + "".join(f"\nSkipped {name}: {why}\n" for name, why in SKIPPED.items()))
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write(text)
    if args.page:
        write_section(args.page, text)
    return 0


SECTION_START, SECTION_END = "<!-- real-motion: benchmarks/real_motion.py -->", "<!-- /real-motion -->"


def write_section(page: str, text: str) -> None:
    """Put ``text`` in ``page``'s real-motion section (replaced if there, else appended)."""
    from pathlib import Path

    path = Path(page)
    old = path.read_text(encoding="utf-8") if path.is_file() else ""
    block = (f"{SECTION_START}\n## Real motion (docs/REAL_MOTION.md)\n\n{text}\n{SECTION_END}\n")
    if SECTION_START in old and SECTION_END in old:
        head, rest = old.split(SECTION_START, 1)
        new = head + block + rest.split(SECTION_END, 1)[1].lstrip("\n")
    else:
        new = old.rstrip("\n") + "\n\n" + block
    path.write_text(new, encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())
