"""Finite-difference Jacobians of the whole solve: the reference for the analytic ones.

Central differences of :func:`armpose.solver.batch.solve_batch` (8 perturbed copies of all
frames, ≈ 8 solves), one-sided where only one side of a step keeps the slot, NaN where
neither does; it follows the closed form exactly, special cases included.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from armpose.solver.batch import solve_batch
from armpose.solver.inputs import BatchInput, SolveOptions


def point_jacobians(spec, inp: BatchInput, options: SolveOptions = SolveOptions(), solution=None,
                    default_q3=None, step_px: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (N, 4, 3, 4) of elbow and wrist [m/px] w.r.t. (elbow u, v, wrist u, v)."""
    options = replace(options, covariance=False)
    n = inp.n
    base = solution if solution is not None else solve_batch(spec, inp, options, default_q3)
    steps = np.zeros((8, 4))
    for k in range(4):
        steps[2 * k, k], steps[2 * k + 1, k] = step_px, -step_px
    rep = lambda a: np.tile(a, (8,) + (1,) * (a.ndim - 1))  # noqa: E731
    big = replace(inp, elbow_px=(inp.elbow_px[None] + steps[:, None, 0:2]).reshape(-1, 2),
                  wrist_px=(inp.wrist_px[None] + steps[:, None, 2:4]).reshape(-1, 2),
                  shoulder_in_camera_m=rep(inp.shoulder_in_camera_m), upper_arm_m=rep(inp.upper_arm_m),
                  forearm_m=rep(inp.forearm_m), R_camera_body=rep(inp.R_camera_body),
                  elbow_confidence=rep(inp.elbow_confidence), wrist_confidence=rep(inp.wrist_confidence))
    q3 = None if default_q3 is None else rep(np.asarray(default_q3, dtype=float))
    pert = solve_batch(spec, big, options, q3)
    valid = pert.valid.reshape(8, n, 4)
    jac = []
    for points, centre in ((pert.elbow_in_camera_m, base.elbow_in_camera_m),
                           (pert.wrist_in_camera_m, base.wrist_in_camera_m)):
        p = points.reshape(8, n, 4, 3)
        cols = []
        for k in range(4):
            plus, minus = p[2 * k], p[2 * k + 1]
            vp, vm = valid[2 * k][..., None], valid[2 * k + 1][..., None]
            cols.append(np.where(vp & vm, (plus - minus) / (2 * step_px),
                                 np.where(vp, (plus - centre) / step_px,
                                          np.where(vm, (centre - minus) / step_px, np.nan))))
        jac.append(np.stack(cols, axis=-1))
    invalid = ~base.valid[..., None, None]
    return np.where(invalid, 0.0, jac[0]), np.where(invalid, 0.0, jac[1])
