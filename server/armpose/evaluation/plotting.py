"""Plots of the studies (matplotlib with the non-interactive Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armpose.evaluation.compare import CompareResult
from armpose.evaluation.robustness import AXES, INCIDENCE_BINS, RobustnessResult


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_robustness(result: RobustnessResult, path: Path) -> None:
    """Fig. 7a layout: X, Y, Z panels stacked; elbow 'o', wrist '+'; x = noise amplitude [px]."""
    plt = _pyplot()
    means = result.mean_abs_mm()
    fig, axes = plt.subplots(3, 1, figsize=(6, 8), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes, AXES)):
        ax.plot(result.amplitudes_px, means[:, 0, k], "o", color="tab:blue", label="elbow", mfc="none")
        ax.plot(result.amplitudes_px, means[:, 1, k], "+", color="tab:red", label="wrist", ms=9)
        for j, color in ((0, "tab:blue"), (1, "tab:red")):
            fit = result.fits[(("elbow", "wrist")[j], axis)]
            xs = np.array([0.0, result.amplitudes_px.max()])
            ax.plot(xs, fit.slope * xs + fit.intercept, "-", color=color, lw=0.7, alpha=0.6,
                    label=f"{('elbow', 'wrist')[j]} line fit, R²={fit.r2:.3f}")
        ax.set_ylabel(f"mean |error| on {axis} [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("noise amplitude on the image points [px]")
    axes[0].set_title(f"Robustness (paper fig. 7a): {result.n_postures} postures × {result.n_trials} draws\n"
                      f"segments ≤ {result.segment_px[0]:.0f} / {result.segment_px[1]:.0f} px, Z = depth",
                      fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_incidence(result: RobustnessResult, path: Path) -> None:
    """Median error per pixel of noise [mm/px] against the noise-free ray incidence."""
    plt = _pyplot()
    counts, _, median = result.incidence_table()
    edges = np.asarray(INCIDENCE_BINS)
    centres = 0.5 * (edges[:-1] + edges[1:])
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), sharey=True)
    for j, (ax, joint) in enumerate(zip(axes, ("elbow", "wrist"))):
        for k, (axis, style) in enumerate(zip(AXES, ("s--", "^--", "o-"))):
            ax.plot(centres, median[:, j, k], style, label=axis)
        ax.set_xlabel(f"{joint} ray incidence |cos(ray, normal)| (0 = tangent)")
        ax.set_title(joint)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("median |error| / amplitude [mm/px]")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_compare(result: CompareResult, path: Path) -> None:
    """Mean wrist error and top-1 accuracy against σ, one line per method."""
    plt = _pyplot()
    rows = result.rows()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for m in result.methods:
        if m == "ArmPose 1 frame/call":
            continue  # same answers as single-frame
        sel = [r for r in rows if r["method"] == m]
        sig = [r["sigma_px"] for r in sel]
        axes[0].plot(sig, [r["wrist_mean_mm"] for r in sel], "o-", label=m)
        axes[1].plot(sig, [100 * r["top1"] for r in sel], "o-", label=m)
    axes[0].set_ylabel("mean wrist error [mm]")
    axes[1].set_ylabel("top-1 branch accuracy [%]")
    for ax in axes:
        ax.set_xlabel("Gaussian pixel noise σ [px]")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
