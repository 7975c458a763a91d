"""A posture prior fitted to real motion and the ranking that uses it (issue 11):
:class:`PosturePrior` (armpose.prior.density), :func:`rerank` (armpose.prior.rerank),
input uncertainties (armpose.prior.scene_noise). See docs/REAL_MOTION.md."""

from armpose.prior.adapt import AdaptOptions, adapt_prior, rerank_adapted
from armpose.prior.collision import BodyObstacles
from armpose.prior.density import PosturePrior, default_prior, directions
from armpose.prior.rerank import PriorRankingOptions, decoder_weights, rerank
from armpose.prior.scene_noise import SceneUncertainty

__all__ = ["AdaptOptions", "BodyObstacles", "PosturePrior", "default_prior", "PriorRankingOptions", "SceneUncertainty", "decoder_weights", "directions", "rerank", "rerank_adapted", "adapt_prior"]
