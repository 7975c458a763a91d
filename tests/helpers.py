"""Assertions that print both sides (Pinocchio's assertApprox habit)."""

from __future__ import annotations

import numpy as np


def assert_close(actual, expected, tol: float, what: str = "") -> None:
    """Fail with both arrays and the worst difference when |actual − expected| > tol."""
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    diff = np.abs(a - e)
    worst = float(diff.max()) if diff.size else 0.0
    assert a.shape == e.shape and worst <= tol, (
        f"{what}: |difference| {worst:.3e} > {tol:.1e}\n actual:   {a.tolist()}\n expected: {e.tolist()}")
