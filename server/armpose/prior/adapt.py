"""Adapt the posture prior to the sequence being solved (transductive, no truth used).

The prior is fitted to *other* people's motion (leave-one-source-out in the benchmark; the
committed trials in the product): a tennis serve is scored by a density that saw a box
lift and wheelchair racing. Yet many frames of a sequence are not ambiguous — one elbow
branch is beyond the joint limits or inside the trunk, or the ray grazes its sphere so
both branches agree — and those frames show what *this* motion looks like. So:

1. re-rank the candidates with the prior (:func:`armpose.prior.rerank`);
2. take the frames whose best candidate on one elbow branch beats the best on the other
   by more than ``confident_nats`` (or has no rival), and their chosen postures;
3. mix the prior with kernels at those postures (same bandwidths,
   :meth:`PosturePrior.with_postures`, weight ``sequence_weight``) and re-rank again.

One round; on the real-motion tuning split (seed 1000) a second round made it worse (a
wrong confident frame reinforces itself), as did margins of 4–8 nats (too few frames).
Needs at least ``min_frames`` confident frames, else the prior is used as it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.prior.density import PosturePrior, directions
from armpose.prior.rerank import PriorRankingOptions, plausibility, rerank
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.solution import BatchSolution


@dataclass(frozen=True)
class AdaptOptions:
    """Options of :func:`adapt_prior`.

    Attributes:
        confident_nats: margin between the elbow branches' best total costs that makes a
            frame confident [nats].
        sequence_weight: the mixture weight of the sequence's own postures (0 … 1).
        min_frames: fewer confident frames than this: no adaptation.
        max_postures: at most this many (evenly spaced) confident postures become kernels.
    """

    confident_nats: float = 2.0
    sequence_weight: float = 0.8
    min_frames: int = 20
    max_postures: int = 2000


def confident_choices(solution: BatchSolution, margin_nats: float) -> tuple[np.ndarray, np.ndarray]:
    """Frames (K,) whose elbow branch is clear by ``margin_nats`` and their best slots (K,).

    Slot k holds elbow root k // 2 (armpose.solver.solution); a branch with no valid slot
    loses by an infinite margin."""
    total = np.where(solution.valid, solution.total_cost, np.inf)
    near, far = total[:, :2].min(axis=1), total[:, 2:].min(axis=1)
    some = np.isfinite(np.minimum(near, far))
    both = np.isfinite(near) & np.isfinite(far)
    gap = np.full(near.shape, np.inf)
    gap[both] = np.abs(near[both] - far[both])
    frames = np.flatnonzero(some & (gap > margin_nats))
    return frames, np.argmin(total[frames], axis=1)


def adapt_prior(prior: PosturePrior, solution: BatchSolution, side: str,
                options: AdaptOptions = AdaptOptions()) -> PosturePrior:
    """``prior`` mixed with the confident postures of a re-ranked ``solution`` of one arm."""
    frames, slots = confident_choices(solution, options.confident_nats)
    if frames.size < options.min_frames:
        return prior
    if frames.size > options.max_postures:
        keep = np.unique(np.linspace(0, frames.size - 1, options.max_postures).round().astype(int))
        frames, slots = frames[keep], slots[keep]
    u, f = directions(solution.elbow_in_torso_m[frames, slots], solution.wrist_in_torso_m[frames, slots], side)
    return prior.with_postures(u, f, options.sequence_weight)


def rerank_adapted(spec: ArmModelSpec, solution: BatchSolution, inp: BatchInput, options: SolveOptions,
                   prior: PosturePrior, ropts: PriorRankingOptions = PriorRankingOptions(),
                   aopts: AdaptOptions = AdaptOptions()) -> BatchSolution:
    """:func:`armpose.prior.rerank` with the prior adapted to this sequence (module doc).
    ``solution`` is the solver's (covariance on), ``inp`` its input: a whole sequence of one arm."""
    parts = plausibility(spec, solution, inp, options, ropts)   # the same for both priors: once
    first = rerank(spec, solution, inp, options, prior, ropts, parts)
    return rerank(spec, solution, inp, options, adapt_prior(prior, first, inp.side, aopts), ropts, parts)
