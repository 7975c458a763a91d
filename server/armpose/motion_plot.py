"""A picture of a motion check: per joint, velocity and acceleration over time against the
model's limits, violating frames in red and singular frames shaded (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.motion import MotionReport


def plot_motion(spec: ArmModelSpec, timestamps_s: np.ndarray, report: MotionReport, path: str | Path) -> None:
    """Write a PNG with one row per joint: velocity [rad/s] (left) and acceleration [rad/s²] (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(timestamps_s, dtype=float)
    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    series = ((report.velocity_rad_s, report.velocity_violation, spec.velocity_limit_rad_s, "velocity [rad/s]"),
              (report.acceleration_rad_s2, report.acceleration_violation, spec.acceleration_limit_rad_s2,
               "acceleration [rad/s²]"))
    for j, joint in enumerate(spec.joints):
        for col, (values, violation, limit, label) in enumerate(series):
            ax = axes[j, col]
            ax.plot(t, values[:, j], lw=1.2, color="tab:blue")
            ax.axhline(limit[j], color="0.4", ls="--", lw=0.8)
            ax.axhline(-limit[j], color="0.4", ls="--", lw=0.8)
            bad = violation[:, j]
            ax.plot(t[bad], values[bad, j], "o", ms=3, color="tab:red", label="over the limit" if bad.any() else None)
            for k in np.flatnonzero(report.singular):
                ax.axvspan(t[k] - 0.5 * np.median(np.diff(t)), t[k] + 0.5 * np.median(np.diff(t)), color="0.9", lw=0)
            ax.set_ylabel(f"{joint.name}\n{label}" if col == 0 else label, fontsize=8)
            ax.tick_params(labelsize=7)
            if bad.any():
                ax.legend(fontsize=7, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Motion check: {len(report.violations)} violation(s); limits (dashed) from the model file; "
                 "singular frames shaded", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
