"""Score the solver and the decoders on an observation against the true joint centres.

Per arm and frame: the ORACLE slot is the valid candidate closest to the truth (mean of
elbow and wrist distance, camera frame); a method's error is its chosen candidate's
elbow and wrist distance [m]; top-1 = the chosen slot is the ORACLE slot; "closest
implausible" = the ORACLE candidate is not plausible. Frames where the truth is unknown
are left out; frames the method answers with no candidate are counted apart (``missed``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.sequence import OnlineDecoder, decode
from armpose.solver.solution import BatchSolution

CHI2_3_95 = 7.814727903251178  # 95 % quantile of χ² with 3 degrees of freedom


def take_frames(solution: BatchSolution, lo: int, hi: int) -> BatchSolution:
    """Frames [lo, hi) of a solution (views)."""
    out = {}
    for f in dataclasses.fields(solution):
        v = getattr(solution, f.name)
        out[f.name] = v[lo:hi] if isinstance(v, np.ndarray) else ([] if f.name == "errors" else v)
    return type(solution)(**out)


def online_slots(spec: ArmModelSpec, solution: BatchSolution, timestamps_s: np.ndarray, lag: int,
                 chunk: int = 10, weights=None) -> np.ndarray:
    """Final decisions (N,) of :class:`armpose.sequence.OnlineDecoder` with ``lag``, frames
    pushed ``chunk`` at a time."""
    dec = OnlineDecoder(spec, "viterbi", lag=lag, weights=weights)
    out = np.full(solution.n, -1, np.int64)
    for a in range(0, solution.n, chunk):
        for d in dec.push(take_frames(solution, a, a + chunk), timestamps_s[a:a + chunk]):
            if d.final:
                out[d.frame] = d.slot
    for d in dec.finish():
        out[d.frame] = d.slot
    return out


def choose(spec: ArmModelSpec, solution: BatchSolution, timestamps_s: np.ndarray, method: str,
           weights=None) -> np.ndarray:
    """Slots (N,) of ``method``: ``single``, ``greedy``, ``viterbi`` or ``online<lag>``."""
    if method.startswith("online"):
        return online_slots(spec, solution, timestamps_s, int(method[len("online"):]), weights=weights)
    return decode(spec, solution, timestamps_s, method, weights)


@dataclass
class ArmTruth:
    """Truth of one arm over N frames: ``known`` (N,), elbow and wrist (N, 3) [m], camera
    frame; optionally ``event`` (N,) the observation itself is wrong there (an outlier or
    swapped labels, armpose.realmotion.observation.arm_events) and ``within_limits`` (N,)
    the true posture is inside the model's joint limits."""

    known: np.ndarray
    elbow_m: np.ndarray
    wrist_m: np.ndarray
    event: np.ndarray | None = None
    within_limits: np.ndarray | None = None


@dataclass
class Scored:
    """Per-frame results of one method on one arm (frames where the truth is known).

    Attributes:
        elbow_error_m, wrist_error_m: (M,) of the chosen candidate (NaN where none chosen).
        top1: (M,) chosen == ORACLE; closest_implausible: (M,) the ORACLE candidate is
        implausible; oracle_elbow_m, oracle_wrist_m: (M,) the ORACLE candidate's errors;
        elbow_covered, wrist_covered: (M,) the truth is inside the ORACLE candidate's 95 %
        ellipsoid (NaN without covariances); event, truth_out: (M,) the frame's
        observation is wrong / the true posture is outside the limits (False when unknown).
    """

    elbow_error_m: np.ndarray
    wrist_error_m: np.ndarray
    top1: np.ndarray
    closest_implausible: np.ndarray
    oracle_elbow_m: np.ndarray
    oracle_wrist_m: np.ndarray
    elbow_covered: np.ndarray
    wrist_covered: np.ndarray
    event: np.ndarray
    truth_out: np.ndarray


def oracle(solution: BatchSolution, truth: ArmTruth) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ORACLE slot (N,) (-1 without a valid candidate), and per-slot elbow and wrist
    errors (N, 4) [m]."""
    e = np.linalg.norm(solution.elbow_in_camera_m - truth.elbow_m[:, None], axis=-1)
    w = np.linalg.norm(solution.wrist_in_camera_m - truth.wrist_m[:, None], axis=-1)
    mean = np.where(solution.valid & truth.known[:, None], 0.5 * (e + w), np.inf)
    slot = np.where(np.isfinite(mean).any(axis=1), np.argmin(mean, axis=1), -1)
    return slot, e, w


COVARIANCE_FLOOR_M2 = 1e-12  # (1 µm)²: a rank-deficient covariance claims (almost) no error off its range


def covered(cov: np.ndarray | None, err: np.ndarray) -> np.ndarray:
    """Whether each error vector (M, 3) lies in the 95 % ellipsoid of its covariance
    (M, 3, 3); NaN where there is none or it is not finite. A rank-2 covariance (the
    elbow's, on its sphere) is taken at its word: an error off its plane is not covered
    (:data:`COVARIANCE_FLOOR_M2` regularises the inverse)."""
    if cov is None:
        return np.full(err.shape[0], np.nan)
    out = np.full(err.shape[0], np.nan)
    ok = np.isfinite(cov).all(axis=(1, 2))
    if ok.any():
        inv = np.linalg.inv(cov[ok] + COVARIANCE_FLOOR_M2 * np.eye(3))
        d2 = np.einsum("mi,mij,mj->m", err[ok], inv, err[ok])
        out[ok] = d2 <= CHI2_3_95
    return out


def score(solution: BatchSolution, truth: ArmTruth, slots: np.ndarray) -> Scored:
    """Score a slot choice (N,) against the truth."""
    best, e, w = oracle(solution, truth)
    rows = np.flatnonzero(truth.known & (best >= 0))
    chosen = slots[rows]
    has = chosen >= 0
    pick = np.where(has, chosen, 0)
    ob = best[rows]
    cov_e = None if solution.elbow_covariance_m2 is None else solution.elbow_covariance_m2[rows, ob]
    cov_w = None if solution.wrist_covariance_m2 is None else solution.wrist_covariance_m2[rows, ob]
    return Scored(
        elbow_error_m=np.where(has, e[rows, pick], np.nan), wrist_error_m=np.where(has, w[rows, pick], np.nan),
        top1=has & (chosen == ob), closest_implausible=~solution.plausible[rows, ob],
        oracle_elbow_m=e[rows, ob], oracle_wrist_m=w[rows, ob],
        elbow_covered=covered(cov_e, solution.elbow_in_camera_m[rows, ob] - truth.elbow_m[rows]),
        wrist_covered=covered(cov_w, solution.wrist_in_camera_m[rows, ob] - truth.wrist_m[rows]),
        event=np.zeros(rows.size, bool) if truth.event is None else truth.event[rows].astype(bool),
        truth_out=np.zeros(rows.size, bool) if truth.within_limits is None else ~truth.within_limits[rows].astype(bool))


def summary(parts: list[Scored]) -> dict[str, float]:
    """Pooled statistics over many :class:`Scored` (errors in mm, rates as fractions)."""
    cat = {f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(Scored)}
    out: dict[str, float] = {"frames": float(cat["top1"].size)}
    for joint in ("elbow", "wrist"):
        err = cat[f"{joint}_error_m"]
        err = err[np.isfinite(err)] * 1e3
        out[f"{joint}_mean_mm"] = float(err.mean()) if err.size else np.nan
        out[f"{joint}_median_mm"] = float(np.median(err)) if err.size else np.nan
        out[f"{joint}_p95_mm"] = float(np.percentile(err, 95)) if err.size else np.nan
        out[f"oracle_{joint}_mean_mm"] = float(cat[f"oracle_{joint}_m"].mean() * 1e3) if err.size else np.nan
        cov = cat[f"{joint}_covered"]
        out[f"{joint}_coverage"] = float(np.nanmean(cov)) if np.isfinite(cov).any() else np.nan
    out["top1"] = float(cat["top1"].mean()) if cat["top1"].size else np.nan
    out["closest_implausible"] = float(cat["closest_implausible"].mean()) if cat["top1"].size else np.nan
    # Split by what the frame is: clean, the observation wrong (event), the truth beyond the limits.
    clean = ~cat["event"] & ~cat["truth_out"]
    for name, mask in (("clean", clean), ("event", cat["event"]), ("truth_out", cat["truth_out"] & ~cat["event"])):
        out[f"{name}_share"] = float(mask.mean()) if mask.size else np.nan
        out[f"closest_implausible_{name}"] = float(cat["closest_implausible"][mask].mean()) if mask.any() else np.nan
    out["answered"] = float(np.isfinite(cat["elbow_error_m"]).mean()) if cat["top1"].size else np.nan
    return out
