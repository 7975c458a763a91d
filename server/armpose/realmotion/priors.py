"""Posture priors fitted to the real-motion trials, leave-one-source-out."""

from __future__ import annotations

import functools

import numpy as np

from armpose.prior.density import PosturePrior, directions
from armpose.sequence.points import PSD_MARGIN, PointMotionModel, fit_accel_psd
from armpose.realmotion.trial import MotionTrial, list_trials, load_trial


def posture_samples(trials: list[MotionTrial]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{source: (u, f)}``: the true segment directions (K, 3) of every available frame
    and arm of ``trials``, in the model's torso frame (left arms mirrored)."""
    by: dict[str, list] = {}
    for trial in trials:
        for side in trial.arms:
            ok = trial.available(side)
            elbow, wrist = trial.arm_in_torso_m(side)
            by.setdefault(trial.source, []).append(directions(elbow[ok], wrist[ok], side))
    return {k: (np.concatenate([u for u, _ in v]), np.concatenate([f for _, f in v])) for k, v in by.items()}


@functools.lru_cache(maxsize=16)
def fit_prior(exclude_source: str | None = None, data_dir: str | None = None) -> PosturePrior:
    """The prior fitted to every trial found (armpose.realmotion.list_trials) except those
    of ``exclude_source`` (leave-one-source-out). Cached per arguments."""
    trials = [load_trial(name, data_dir) for name in list_trials(data_dir)]
    samples = posture_samples([t for t in trials if t.source != exclude_source])
    return PosturePrior.fit(samples)


@functools.lru_cache(maxsize=16)
def fit_motion(exclude_source: str | None = None, data_dir: str | None = None) -> PointMotionModel:
    """The point-space motion model fitted to the elbow and wrist trajectories of every
    trial found except those of ``exclude_source``: the acceleration PSD of each source
    (median over its trajectories), then the largest over the sources — the filters must
    follow the fastest motion they may meet (a tennis serve, not only a slow abduction),
    and a PSD too large costs far less than one too small; times ``PSD_MARGIN``."""
    by: dict[str, tuple[list, list]] = {}
    for name in list_trials(data_dir):
        trial = load_trial(name, data_dir)
        if trial.source == exclude_source:
            continue
        positions, times = by.setdefault(trial.source, ([], []))
        for side in trial.arms:
            for joint in ("elbow", "wrist"):
                positions.append(np.where(trial.available(side)[:, None], trial.point(side, joint), np.nan))
                times.append(trial.time_s)
    return PointMotionModel(accel_psd_m2_s3=PSD_MARGIN * max(fit_accel_psd(p, t) for p, t in by.values()))
