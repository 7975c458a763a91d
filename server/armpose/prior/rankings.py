"""The rankings a caller can choose, by name, for a whole sequence of one arm.

- ``comfort``: the solver's own cost (distance to one comfort posture, SPEC §5), as in
  the paper; per frame, bit for bit the solver's answer;
- ``prior``: :func:`armpose.prior.rerank` with the shipped posture prior
  (:func:`armpose.prior.default_prior`), the trunk as an obstacle, noise-aware limits;
- ``adapted``: ``prior`` adapted to the sequence's confident frames
  (:func:`armpose.prior.rerank_adapted`); needs the whole sequence, so it is for batch
  work (``armpose track``, TrackBody), not for a frame-by-frame stream.

On the real-motion benchmark (docs/REAL_MOTION.md) ``adapted`` < ``prior`` < ``comfort``
in mean error of the chosen candidate.
"""

from __future__ import annotations

from armpose.errors import InvalidInputError
from armpose.model.spec import ArmModelSpec
from armpose.prior.adapt import rerank_adapted
from armpose.prior.density import PosturePrior, default_prior
from armpose.prior.rerank import decoder_weights, rerank
from armpose.sequence.costs import DecoderWeights
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.solution import BatchSolution

RANKINGS = ("comfort", "prior", "adapted")


def check_ranking(name: str, field: str = "ranking") -> str:
    """``name`` if it is one of :data:`RANKINGS`, else :class:`InvalidInputError` on ``field``."""
    if name not in RANKINGS:
        raise InvalidInputError(field, f"must be one of {', '.join(RANKINGS)}, got {name!r}")
    return name


def apply_ranking(spec: ArmModelSpec, solution: BatchSolution, inp: BatchInput, options: SolveOptions,
                  ranking: str, prior: PosturePrior | None = None) -> tuple[BatchSolution, DecoderWeights | None]:
    """The solution ranked by ``ranking`` and the decoder weights that go with it (None:
    the decoders' defaults). ``solution`` must be solved from ``inp`` with ``options``
    (covariance on for ``prior`` and ``adapted``); ``prior`` defaults to the shipped one."""
    check_ranking(ranking)
    if ranking == "comfort":
        return solution, None
    prior = prior or default_prior()
    ranked = (rerank if ranking == "prior" else rerank_adapted)(spec, solution, inp, options, prior)
    return ranked, decoder_weights()
