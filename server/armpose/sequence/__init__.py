"""Choose one candidate per frame over a sequence (SPEC §8).

Methods of :func:`decode`:

- ``"single"``: each frame's best-ranked candidate (no temporal information);
- ``"greedy"``: the paper's trajectory building (:mod:`armpose.sequence.greedy`);
- ``"viterbi"``: global second-order decoding (:mod:`armpose.sequence.viterbi`), costs
  in :mod:`armpose.sequence.costs` and :mod:`armpose.sequence.kalman`. Give it a solution
  solved with ``SolveOptions(covariance=True, keep_wrist_misses=True)``: the candidates'
  covariances tell it how much of the apparent motion is keypoint noise, and the kept
  wrist misses keep the right branch available on frames where noise takes its wrist
  roots away (the greedy baseline ignores them, as the paper does). With
  ``DecoderWeights(points=…)`` it is the point-space Viterbi (:mod:`armpose.sequence.points`)
  instead, the one for re-ranked real motion (``armpose.prior.decoder_weights``).

:class:`OnlineDecoder` runs the Viterbi decoder on a stream with a fixed lag.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from armpose.errors import InvalidInputError
from armpose.model.spec import ArmModelSpec
from armpose.sequence.costs import DecoderWeights, MotionCost, candidate_arrays, frames_with_candidates
from armpose.sequence.greedy import greedy
from armpose.sequence.online import Decision, OnlineDecoder
from armpose.sequence.points import decode_points
from armpose.sequence.viterbi import Lattice
from armpose.solver.solution import BatchSolution

METHODS = ("single", "greedy", "viterbi")


def check_timestamps(timestamps_s, n: int, after: float | None = None) -> np.ndarray:
    """Timestamps (n,) [s] as floats: finite, strictly increasing (and > ``after``)."""
    try:
        t = np.asarray(timestamps_s, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError("timestamps_s", f"must be numbers: {exc}") from exc
    if t.shape != (n,):
        raise InvalidInputError("timestamps_s", f"must have shape ({n},) like the solution, got {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise InvalidInputError("timestamps_s", "must be finite", frame=int(bad[0]))
    step = np.diff(t) if after is None else np.diff(np.concatenate([[after], t]))
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + (1 if after is None else 0)
        raise InvalidInputError("timestamps_s", "must be strictly increasing", frame=i)
    return t


def decode(spec: ArmModelSpec, solution: BatchSolution, timestamps_s: np.ndarray, method: str = "viterbi",
           weights: DecoderWeights | None = None) -> np.ndarray:
    """Chosen slot per frame (N,), -1 where a frame has no candidate.

    Args:
        spec: the arm model (limits, velocity/acceleration limits).
        solution: the solver's output for the N frames, in time order.
        timestamps_s: (N,) strictly increasing timestamps [s], any spacing.
        method: ``"single"``, ``"greedy"`` or ``"viterbi"``.
        weights: decoder cost weights (default :class:`DecoderWeights`).

    Raises:
        InvalidInputError: unknown method (field ``method``) or bad timestamps.
    """
    if method not in METHODS:
        raise InvalidInputError("method", f"must be one of {METHODS}, got {method!r}")
    t = check_timestamps(timestamps_s, solution.n)
    if method == "single":
        return np.where(solution.count > 0, solution.order[:, 0], -1).astype(np.int64)
    w = weights or DecoderWeights()
    if method == "greedy":  # the paper's candidate set: wrist misses beyond tolerance dropped (SPEC §4.3)
        kept = solution.wrist_miss_kept
        paper = replace(solution, valid=solution.valid & ~kept) if kept.any() else solution
        return greedy(frames_with_candidates(paper, t, w), solution.n)
    if w.points is not None:
        return decode_points(solution, t, w.points)
    frames = candidate_arrays(solution, t, w)
    lattice = Lattice(MotionCost(spec, w))
    lattice.extend(frames)
    out = np.full(solution.n, -1, np.int64)
    out[frames.index] = lattice.best_path()
    return out


__all__ = ["METHODS", "Decision", "DecoderWeights", "OnlineDecoder", "check_timestamps", "decode"]
