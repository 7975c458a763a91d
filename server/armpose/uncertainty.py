"""First-order propagation of keypoint noise to each candidate's 3D covariance (SPEC §10).

Method: the Jacobian of every candidate's elbow and wrist (camera frame) with respect to
the four pixel coordinates (elbow u, v, wrist u, v; the shoulder held fixed) is taken by
**vectorised central finite differences of** :func:`armpose.batch.solve_batch` — one call
solves the 8 perturbed copies of all N frames — so it follows the closed form exactly,
special cases included. Slots keep their identity under the small step (near/far roots),
except at a double root, where the derivative is infinite in theory; there the
one-sided difference of the side that still has the slot is used, and NaN is returned
when neither side has it. With isotropic noise σ:

    ``Σ_elbow = σ² J_e J_eᵀ``, ``Σ_wrist = σ² J_w J_wᵀ`` [m²],

``J_e`` (3, 4) has zero wrist columns, so ``Σ_elbow`` has rank 2 (the elbow stays on its
sphere); ``Σ_wrist`` has rank 3 in general. Depth variance grows without bound as a ray
nears tangency (incidence → 0), as the paper observes (§2.5, §4.3).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from armpose.batch import solve_batch
from armpose.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.solution import BatchSolution

DEFAULT_STEP_PX = 1e-3


def point_jacobians(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
                    solution: BatchSolution | None = None, default_q3: np.ndarray | None = None,
                    step_px: float = DEFAULT_STEP_PX) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (N, 4, 3, 4) of elbow and wrist [m/px] w.r.t. (elbow u, v, wrist u, v).

    Args:
        spec, inp, options, default_q3: as for :func:`armpose.batch.solve_batch`.
        solution: the unperturbed solution (solved here when None).
        step_px: finite-difference step [px].
    """
    n = inp.n
    base = solution if solution is not None else solve_batch(spec, inp, options, default_q3)
    steps = np.zeros((8, 4))
    for k in range(4):
        steps[2 * k, k], steps[2 * k + 1, k] = step_px, -step_px
    elbow_px = (inp.elbow_px[None] + steps[:, None, 0:2]).reshape(-1, 2)
    wrist_px = (inp.wrist_px[None] + steps[:, None, 2:4]).reshape(-1, 2)
    rep = lambda a: np.tile(a, (8,) + (1,) * (a.ndim - 1))  # noqa: E731
    big = replace(inp, elbow_px=elbow_px, wrist_px=wrist_px,
                  shoulder_in_camera_m=rep(inp.shoulder_in_camera_m), upper_arm_m=rep(inp.upper_arm_m),
                  forearm_m=rep(inp.forearm_m), rotation_camera_body=rep(inp.rotation_camera_body),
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
            central = (plus - minus) / (2 * step_px)
            d = np.where(vp & vm, central,
                         np.where(vp, (plus - centre) / step_px, np.where(vm, (centre - minus) / step_px, np.nan)))
            cols.append(d)
        jac.append(np.stack(cols, axis=-1))                                   # (N, 4, 3, 4)
    invalid = ~base.valid[..., None, None]
    return np.where(invalid, 0.0, jac[0]), np.where(invalid, 0.0, jac[1])


def propagate(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
              solution: BatchSolution | None = None, default_q3: np.ndarray | None = None,
              sigma_px: float | None = None, step_px: float = DEFAULT_STEP_PX) -> tuple[np.ndarray, np.ndarray]:
    """Covariances (N, 4, 3, 3) of every candidate's elbow and wrist, camera frame [m²].

    Args:
        sigma_px: isotropic keypoint noise std [px] (default ``options.pixel_sigma_px``).
        Others: see :func:`point_jacobians`.

    Invalid slots get zeros; a slot whose derivative is undefined (double root reached
    from both sides) gets NaN.
    """
    sigma = options.pixel_sigma_px if sigma_px is None else float(sigma_px)
    j_e, j_w = point_jacobians(spec, inp, options, solution, default_q3, step_px)
    cov = lambda j: sigma**2 * np.einsum("...ik,...jk->...ij", j, j)  # noqa: E731
    return cov(j_e), cov(j_w)
