"""Scalar helpers of the compiled stages that keep numpy's semantics (NaN, ties, sort order)."""

from __future__ import annotations

import math

from armpose.jit import stage

PI = math.pi
TWO_PI = 2.0 * math.pi
INV_TWO_PI = 1.0 / TWO_PI
TINY = 1e-300  # floor of a norm before dividing by it


@stage
def minimum(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN propagates, the first on ties)."""
    return a if a <= b or a != a else b


@stage
def maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN propagates, the first on ties)."""
    return a if a >= b or a != a else b


@stage
def before(a: float, b: float) -> bool:
    """numpy's sort order of floats: ``a`` sorts before ``b`` (NaN last)."""
    return a < b or (b != b and a == a)
