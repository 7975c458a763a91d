"""Angles [rad]: wrapping, signed differences and distance to the joint limits (SPEC §6).

Written once, as compiled scalar stages that the kernels inline, with numpy ufuncs over
them for array code (:mod:`armpose.sequence`, :mod:`armpose.solver.posture`). Wrapping
uses ``floor`` rather than ``np.mod``: several times faster, equal up to rounding, and
IEEE-exact operations only, so the ufuncs and the kernels agree bit for bit.
"""

from __future__ import annotations

import numpy as np

from armpose.jit import stage, vectorize
from armpose.solver.numeric import INV_TWO_PI, PI, TWO_PI, maximum, minimum


@stage
def wrap(x: float, lower: float) -> float:
    """``x`` modulo 2π in ``[lower, lower + 2π)`` [rad]."""
    return x - np.floor((x - lower) * INV_TWO_PI) * TWO_PI


@stage
def angle_difference(a: float, b: float) -> float:
    """``a − b`` wrapped into ``[−π, π)`` [rad]."""
    d = a - b
    return d - np.floor((d + PI) * INV_TWO_PI) * TWO_PI


@stage
def limit_distance(value: float, lower: float, upper: float) -> float:
    """How far a wrapped angle (in ``[lower, lower + 2π)``) is outside ``[lower, upper]``,
    going the shorter way round [rad]; 0 inside."""
    return maximum(minimum(value - upper, (lower + TWO_PI) - value), 0.0)


@vectorize
def wrap_angles(x, lower):
    """Array form of :func:`wrap` (a ufunc: shapes broadcast)."""
    return wrap(x, lower)


@vectorize
def angle_differences(a, b):
    """Array form of :func:`angle_difference` (a ufunc: shapes broadcast)."""
    return angle_difference(a, b)


@vectorize
def limit_distances(value, lower, upper):
    """Array form of :func:`limit_distance` (a ufunc: shapes broadcast)."""
    return limit_distance(value, lower, upper)
