"""Metrics shared by the studies: nearest candidates, errors, line fits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.solver.solution import BatchSolution


def nearest_slot(solution: BatchSolution, elbow_m: np.ndarray, wrist_m: np.ndarray) -> np.ndarray:
    """(N,) valid slot whose elbow and wrist are nearest (sum of squares) to the given (N, 3)
    points in the camera frame; -1 for a frame without candidates."""
    d = (np.sum((solution.elbow_in_camera_m - elbow_m[:, None]) ** 2, axis=-1)
         + np.sum((solution.wrist_in_camera_m - wrist_m[:, None]) ** 2, axis=-1))
    d = np.where(solution.valid, d, np.inf)
    slot = np.argmin(d, axis=1)
    return np.where(solution.valid.any(axis=1), slot, -1)


def take_slot(array: np.ndarray, slot: np.ndarray) -> np.ndarray:
    """``array[i, slot[i]]`` for (N, 4, ...) arrays; frames with slot -1 get NaN."""
    safe = np.maximum(slot, 0)
    out = array[np.arange(len(slot)), safe].astype(float)
    out[slot < 0] = np.nan
    return out


@dataclass(frozen=True)
class LineFit:
    """Least-squares line y = slope · x + intercept and its coefficient of determination."""

    slope: float
    intercept: float
    r2: float


def fit_line(x: np.ndarray, y: np.ndarray) -> LineFit:
    """Ordinary least squares on (x, y); R² = 1 − SS_res / SS_tot."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(residual**2)) / ss_tot if ss_tot > 0 else 1.0
    return LineFit(float(slope), float(intercept), r2)


def error_summary(errors_mm: np.ndarray) -> tuple[float, float]:
    """Mean and 95th percentile of the finite values [mm]."""
    e = errors_mm[np.isfinite(errors_mm)]
    if e.size == 0:
        return float("nan"), float("nan")
    return float(e.mean()), float(np.percentile(e, 95))
