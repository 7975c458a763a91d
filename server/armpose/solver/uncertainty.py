"""First-order propagation of keypoint noise to each candidate's 3D covariance (SPEC §10).

With isotropic pixel noise σ, ``Σ_elbow = σ² J_e J_eᵀ`` and ``Σ_wrist = σ² J_w J_wᵀ`` [m²],
``J`` (3, 4) the Jacobian of the candidate's point (camera frame) with respect to the four
pixel coordinates (elbow u, v, wrist u, v; the shoulder held fixed). ``J_e`` has zero
wrist columns, so ``Σ_elbow`` has rank 2 (the elbow stays on its sphere); ``Σ_wrist`` has
rank 3 in general. Depth variance grows without bound as a ray nears tangency
(incidence → 0), as the paper observes (§2.5, §4.3).

``J`` comes from the chain rule through the closed form
(:func:`armpose.solver.arrays.slot_jacobians`, with the roots' gradients of
:func:`armpose.solver.ray_sphere.root_gradients`): the elbow uses C = shoulder and its
ray's derivative; the wrist uses C = the slot's elbow E, so the elbow pixel reaches it
through ``δC = δE``, and the wrist pixel through its ray. ``∂d/∂(u, v) = (1/f_x, 0, 0),
(−s/(f_x f_y), 1/f_y, 0)`` for a pinhole camera (skew s); with distortion the ray
derivative is taken numerically (central differences of ``Camera.pixels_to_rays``, i.e. of
``cv2.undistortPoints``). Cost: a fraction of one solve.

Special cases:

- a ray that **misses** its sphere (within the miss tolerance): the solver returns the
  ray's point closest to the centre, so ``δλ = δλ_mid`` — the derivative of what the
  solver returns.
- a **double root** (flag ``ELBOW_DOUBLE_ROOT`` / ``WRIST_DOUBLE_ROOT``): the true
  derivative is infinite. There the finite secant of the solve (the kernel run on the
  pixels moved by ± ``step_px``, those frames only) is used: central, or one-sided from
  the side of the step that keeps the slot; a large but **finite** covariance whose size
  depends on the step — read it as "depth undetermined", together with the flag. Where
  neither side keeps the slot, the clamped derivative ``δλ = δλ_mid`` stays (finite, a
  lower bound), so the result is never NaN.
- invalid slots get zeros.

The tests check ``J`` against central finite differences of the whole solve
(tests/oracle/finite_differences.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from armpose.model.spec import ArmModelSpec
from armpose.solver import kernel
from armpose.solver.arrays import covariances, slot_jacobians
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.kernel import f64, kernel_rotations
from armpose.solver.solution import BatchSolution
from armpose.solver.threads import over_chunks

DEFAULT_STEP_PX = 1e-3
# The four pixel coordinates' steps (elbow u, v, wrist u, v), each + then −: (8, 4).
STEPS = np.repeat(np.eye(4), 2, axis=0) * np.tile([1.0, -1.0], 4)[:, None]


def ray_derivatives(camera, px: np.ndarray, step_px: float = DEFAULT_STEP_PX) -> np.ndarray:
    """∂ray/∂(u, v) (N, 3, 2) of ``camera.pixels_to_rays`` at pixels (N, 2)."""
    n = px.shape[0]
    out = np.zeros((n, 3, 2))
    if not camera.has_distortion:
        out[:, 0, 0] = 1.0 / camera.fx_px
        out[:, 0, 1] = -camera.skew_px / (camera.fx_px * camera.fy_px)
        out[:, 1, 1] = 1.0 / camera.fy_px
        return out
    rays = camera.pixels_to_rays(px[None] + step_px * STEPS[:4, None, :2]).reshape(4, n, 3)
    out[:, :, 0] = (rays[0] - rays[1]) / (2 * step_px)
    out[:, :, 1] = (rays[2] - rays[3]) / (2 * step_px)
    return out


def point_jacobians(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, solution: BatchSolution,
                    default_q3: np.ndarray | None = None,
                    step_px: float = DEFAULT_STEP_PX) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (N, 4, 3, 4) of every slot's elbow and wrist [m/px] w.r.t. (elbow u, v,
    wrist u, v) of the solved ``solution`` (module docstring; ``step_px``: the secant's step
    at double roots and a distorted camera's ray-derivative step)."""
    n = inp.n
    valid = solution.valid
    jac_e, jac_w = np.zeros((n, 4, 3, 4)), np.zeros((n, 4, 3, 4))
    if n == 0 or not valid.any():
        return jac_e, jac_w
    shoulder, l1, l2, epx, wpx = inp.placeholders(None if valid.any(axis=1).all() else ~valid.any(axis=1))
    cam = inp.camera
    double = np.zeros((n, 4), bool)
    slot_jacobians(f64(cam.pixels_to_rays(epx)), ray_derivatives(cam, epx, step_px), f64(cam.pixels_to_rays(wpx)),
                   ray_derivatives(cam, wpx, step_px), f64(shoulder), f64(l1), f64(l2),
                   float(options.double_root_tol_m), jac_e, jac_w, double)
    double &= valid
    rows = np.flatnonzero(double.any(axis=1))
    if rows.size:
        secant_e, secant_w = _secants(spec, inp, options, solution, default_q3, step_px, rows)
        for full, secant in ((jac_e, secant_e), (jac_w, secant_w)):
            use = double[rows] & np.isfinite(secant).all(axis=(-2, -1))
            full[rows] = np.where(use[..., None, None], secant, full[rows])
    keep = valid[..., None, None]
    return np.multiply(jac_e, keep, out=jac_e), np.multiply(jac_w, keep, out=jac_w)


def _secants(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, solution: BatchSolution,
             default_q3: np.ndarray | None, step_px: float, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Finite secants (R, 4, 3, 4) of the solve at frames ``rows``: the kernel on the 8
    pixel steps of each (NaN where neither side of a step keeps the slot)."""
    r = rows.size
    rep = lambda a: np.tile(a[rows], (8,) + (1,) * (a.ndim - 1))  # noqa: E731  step-major (8 R, ...)
    moved = np.repeat(step_px * STEPS, r, axis=0)
    epx, wpx = rep(inp.elbow_px) + moved[:, :2], rep(inp.wrist_px) + moved[:, 2:]
    pert = BatchSolution.allocate(8 * r)
    q3 = np.empty(0) if default_q3 is None else f64(rep(np.asarray(default_q3, dtype=float)))
    kernel.solve_frames(0, f64(inp.camera.pixels_to_rays(epx)), f64(inp.camera.pixels_to_rays(wpx)),
                        f64(rep(inp.shoulder_in_camera_m)), f64(rep(inp.upper_arm_m)), f64(rep(inp.forearm_m)),
                        *kernel_rotations(rep(inp.R_camera_body), inp.side, spec), q3, np.zeros(8 * r, np.int8),
                        kernel.model_array(spec), kernel.params_array(inp.camera, options), pert.arrays())
    return tuple(finite_secant(getattr(pert, name).reshape(8, r, 4, 3), getattr(solution, name)[rows],
                               pert.valid.reshape(8, r, 4), step_px)
                 for name in ("elbow_in_camera_m", "wrist_in_camera_m"))


def finite_secant(points: np.ndarray, centre: np.ndarray, valid: np.ndarray, step_px: float) -> np.ndarray:
    """Jacobian columns (..., 3, 4) from points (8, ..., 3) at the :data:`STEPS` (+, − per
    coordinate) around ``centre`` (..., 3): central where both sides keep the slot
    (``valid`` (8, ...)), one-sided where one does, NaN where neither."""
    cols = []
    for k in range(4):
        plus, minus = points[2 * k], points[2 * k + 1]
        vp, vm = valid[2 * k][..., None], valid[2 * k + 1][..., None]
        cols.append(np.where(vp & vm, (plus - minus) / (2 * step_px),
                             np.where(vp, (plus - centre) / step_px, np.where(vm, (centre - minus) / step_px, np.nan))))
    return np.stack(cols, axis=-1)


def propagate(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, solution: BatchSolution,
              default_q3: np.ndarray | None = None, sigma_px: float | None = None,
              step_px: float = DEFAULT_STEP_PX, threads: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Covariances (N, 4, 3, 3) of every candidate's elbow and wrist, camera frame [m²].

    Args:
        spec, inp, options, default_q3: as given to :func:`armpose.solver.batch.solve_batch`.
        solution: its result.
        sigma_px: isotropic keypoint noise std [px] (default ``options.pixel_sigma_px``).
        step_px: see :func:`point_jacobians`.
        threads: as for :func:`~armpose.solver.batch.solve_batch` (chunks in parallel).

    Invalid slots get zeros; at a double root see the module docstring (finite).
    """
    scale = (options.pixel_sigma_px if sigma_px is None else float(sigma_px)) ** 2
    n = inp.n
    cov_e, cov_w = np.empty((n, 4, 3, 3)), np.empty((n, 4, 3, 3))
    q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)

    def run(a: int, b: int) -> None:
        whole = (a, b) == (0, n)
        part = solution if whole else replace(solution, valid=solution.valid[a:b],
                                              elbow_in_camera_m=solution.elbow_in_camera_m[a:b],
                                              wrist_in_camera_m=solution.wrist_in_camera_m[a:b])
        jac_e, jac_w = point_jacobians(spec, inp if whole else inp.slice(a, b), options, part,
                                       None if q3 is None else q3[a:b], step_px)
        covariances(jac_e, scale, cov_e[a:b])
        covariances(jac_w, scale, cov_w[a:b])

    over_chunks(n, run, threads)
    return cov_e, cov_w


def covariance(jac: np.ndarray, sigma: float) -> np.ndarray:
    """``σ² J Jᵀ`` for stacked Jacobians (N, K, 3, P) → (N, K, 3, 3)."""
    out = np.empty(jac.shape[:-1] + (3,))
    covariances(f64(jac), float(sigma) ** 2, out)
    return out
