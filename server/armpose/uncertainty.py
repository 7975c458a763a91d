"""First-order propagation of keypoint noise to each candidate's 3D covariance (SPEC §10).

With isotropic pixel noise σ, ``Σ_elbow = σ² J_e J_eᵀ`` and ``Σ_wrist = σ² J_w J_wᵀ`` [m²],
``J`` (3, 4) the Jacobian of the candidate's point (camera frame) with respect to the four
pixel coordinates (elbow u, v, wrist u, v; the shoulder held fixed). ``J_e`` has zero
wrist columns, so ``Σ_elbow`` has rank 2 (the elbow stays on its sphere); ``Σ_wrist`` has
rank 3 in general. Depth variance grows without bound as a ray nears tangency
(incidence → 0), as the paper observes (§2.5, §4.3).

Two ways to get ``J``:

- :func:`analytic_point_jacobians` (the default of :func:`propagate`): the chain rule
  through the closed form, vectorised over (N, 4 slots). A ray ``d = K⁻¹ (u, v, 1)`` meets
  the sphere (C, r) at ``λ± = λ_mid ± h / |d|`` with ``λ_mid = d·C / d·d``,
  ``o = C − λ_mid d``, ``h = √(r² − o·o)``; so, for a change δd of the ray and δC of the
  centre (using ``o ⊥ d``):

      ``δλ_mid = (δd·C + d·δC − 2 λ_mid d·δd) / d·d``,
      ``δh = −o·(δC − λ_mid δd) / h``,
      ``δλ± = δλ_mid ± (δh / |d| − h (d·δd) / |d|³)``,  ``δE = δλ d + λ δd``.

  The elbow uses C = shoulder (δC = 0) and its ray's derivative; the wrist uses C = the
  slot's elbow E, so the elbow pixel reaches it through ``δC = δE``, and the wrist pixel
  through its ray. ``∂d/∂(u, v) = (1/f_x, 0, 0), (−s/(f_x f_y), 1/f_y, 0)`` for a pinhole
  camera (skew s); with distortion the ray derivative is taken numerically (central
  differences of ``Camera.pixels_to_rays``, i.e. of ``cv2.undistortPoints``), the rest stays
  analytic. Cost: a fraction of one solve.
- :func:`point_jacobians`: vectorised central finite differences of
  :func:`armpose.batch.solve_batch` (8 perturbed copies of all N frames, ≈ 8 solves), which
  follows the closed form exactly, special cases included. Kept as the reference the
  analytic form is tested against (tests/test_uncertainty.py), and as ``method="fd"``.

Special cases (both methods agree, by construction):

- a ray that **misses** its sphere (within the miss tolerance): the solver returns the
  ray's point closest to the centre (``h`` clamped to 0), so ``δλ = δλ_mid`` — the
  derivative of what the solver returns.
- a **double root** (half-chord below ``double_root_tol_m``, flag ``ELBOW_DOUBLE_ROOT`` /
  ``WRIST_DOUBLE_ROOT``): the true derivative is infinite (``δh ∝ 1/h``). There the
  analytic method uses the finite-difference secant of the reference on those frames
  only (central, or one-sided from the side of the step that keeps the slot; step
  ``step_px``): a large but **finite** covariance whose size depends on the step — read it
  as "depth undetermined", together with the flag. Where neither side of the step keeps
  the slot, the clamped derivative ``δλ = δλ_mid`` is used (finite, a lower bound), so the
  analytic method never returns NaN; the finite-difference method returns NaN there.
- invalid slots get zeros.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from armpose.batch import solve_batch
from armpose.flags import CandidateFlag as F
from armpose.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec
from armpose.solution import BatchSolution

DEFAULT_STEP_PX = 1e-3
METHODS = ("analytic", "fd")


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
            central = (plus - minus) / (2 * step_px)
            d = np.where(vp & vm, central,
                         np.where(vp, (plus - centre) / step_px, np.where(vm, (centre - minus) / step_px, np.nan)))
            cols.append(d)
        jac.append(np.stack(cols, axis=-1))                                   # (N, 4, 3, 4)
    invalid = ~base.valid[..., None, None]
    return np.where(invalid, 0.0, jac[0]), np.where(invalid, 0.0, jac[1])


def _ray_derivatives(camera, px: np.ndarray, step_px: float) -> np.ndarray:
    """∂ray/∂(u, v) (N, 3, 2) of ``camera.pixels_to_rays`` at pixels (N, 2)."""
    n = px.shape[0]
    out = np.zeros((n, 3, 2))
    if not camera.has_distortion:
        out[:, 0, 0] = 1.0 / camera.fx_px
        out[:, 0, 1] = -camera.skew_px / (camera.fx_px * camera.fy_px)
        out[:, 1, 1] = 1.0 / camera.fy_px
        return out
    steps = np.array([[step_px, 0.0], [-step_px, 0.0], [0.0, step_px], [0.0, -step_px]])
    rays = camera.pixels_to_rays(px[None] + steps[:, None]).reshape(4, n, 3)
    out[:, :, 0] = (rays[0] - rays[1]) / (2 * step_px)
    out[:, :, 1] = (rays[2] - rays[3]) / (2 * step_px)
    return out


def _dot(a: tuple, b: tuple):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def analytic_point_jacobians(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
                             solution: BatchSolution | None = None, default_q3: np.ndarray | None = None,
                             step_px: float = DEFAULT_STEP_PX) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (N, 4, 3, 4) of elbow and wrist [m/px] w.r.t. (elbow u, v, wrist u, v), by
    the chain rule through the closed form (module docstring); same signature as
    :func:`point_jacobians` (``step_px``: the finite-difference step at double roots and
    of a distorted camera's ray derivative)."""
    return _analytic(spec, inp, options, solution, default_q3, step_px, None)


def _analytic(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions, solution: BatchSolution | None,
              default_q3: np.ndarray | None, step_px: float, sigma: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (N, 4, 3, 4) of elbow and wrist (``sigma`` None), or the covariances
    (N, 4, 3, 3) ``σ² J Jᵀ`` straight from the derivative components (``sigma`` given).
    Component-wise arrays, (N, 2) per elbow root and (N, 2, 2) per (elbow root, wrist
    root), like the solver."""
    shape = (3, 4) if sigma is None else (3, 3)
    base = solution if solution is not None else solve_batch(spec, inp, options, default_q3)
    n = inp.n
    valid = base.valid
    if n == 0 or not valid.any():
        return np.zeros((n, 4) + shape), np.zeros((n, 4) + shape)
    has = valid.any(axis=1)
    # Placeholders where no slot is valid (as the solver does), so nothing meets NaN.
    if has.all():
        shoulder, l1, l2, epx, wpx = (inp.shoulder_in_camera_m, inp.upper_arm_m, inp.forearm_m,
                                      inp.elbow_px, inp.wrist_px)
    else:
        shoulder = np.where(has[:, None], inp.shoulder_in_camera_m, np.array([0.0, 0.0, 1.0]))
        l1, l2 = np.where(has, inp.upper_arm_m, 0.5), np.where(has, inp.forearm_m, 0.5)
        epx, wpx = np.where(has[:, None], inp.elbow_px, 0.0), np.where(has[:, None], inp.wrist_px, 0.0)
    cam = inp.camera
    tol2 = options.double_root_tol_m ** 2
    sign = np.array([-1.0, 1.0])                       # near, far
    with np.errstate(invalid="ignore", divide="ignore"):
        # Elbow: ray d (N, 1) per component, centre = shoulder, roots along axis 1.
        d = tuple(c[:, None] for c in cam.pixels_to_rays(epx).T)
        dd = _ray_derivatives(cam, epx, step_px)                                  # (N, 3, 2)
        ddu = [tuple(dd[:, i, p][:, None] for i in range(3)) for p in (0, 1)]
        c = tuple(x[:, None] for x in shoulder.T)
        a = _dot(d, d)
        m = _dot(d, c) / a
        o = tuple(ci - m * di for ci, di in zip(c, d))
        h2 = l1[:, None] ** 2 - _dot(o, o)
        single = h2 < tol2
        h = np.where(single, 1.0, np.sqrt(np.maximum(h2, 0.0)))
        sa = np.sqrt(a)
        sgn = np.where(single, 0.0, sign)                                           # (N, 2)
        lam = m + sgn * h / sa
        elbow = tuple(lam * di for di in d)                                         # (N, 2)
        d_elbow = []                                                                # per pixel p: δE (3 comps)
        for p in (0, 1):
            v = ddu[p]
            d_v = _dot(d, v)
            dm = (_dot(c, v) - 2.0 * m * d_v) / a
            dstep = m * _dot(o, v) / h / sa - h / (a * sa) * d_v
            dlam = dm + sgn * dstep
            d_elbow.append(tuple(dlam * di + lam * vi for di, vi in zip(d, v)))
        single_e = single
        # Wrist: ray (N, 1, 1), centre = the elbow root (N, 2, 1), wrist roots along axis 2.
        w = tuple(x[:, None, None] for x in cam.pixels_to_rays(wpx).T)
        dd = _ray_derivatives(cam, wpx, step_px)
        ddw = [tuple(dd[:, i, p][:, None, None] for i in range(3)) for p in (0, 1)]
        c = tuple(x[:, :, None] for x in elbow)
        a = _dot(w, w)
        m = _dot(w, c) / a
        o = tuple(ci - m * wi for ci, wi in zip(c, w))
        h2 = l2[:, None, None] ** 2 - _dot(o, o)
        single = h2 < tol2
        h = np.where(single, 1.0, np.sqrt(np.maximum(h2, 0.0)))
        sa = np.sqrt(a)
        sgn = np.where(single, 0.0, sign)                                           # (N, 2, 2)
        lam = m + sgn * h / sa
        d_wrist = []
        for p in (0, 1):        # elbow pixel: through the centre, δC = δE
            dc = tuple(x[:, :, None] for x in d_elbow[p])
            dlam = _dot(w, dc) / a - sgn * _dot(o, dc) / h / sa
            d_wrist.append(tuple(dlam * wi for wi in w))
        for p in (0, 1):        # wrist pixel: through the ray
            v = ddw[p]
            d_v = _dot(w, v)
            dm = (_dot(c, v) - 2.0 * m * d_v) / a
            dstep = m * _dot(o, v) / h / sa - h / (a * sa) * d_v
            dlam = dm + sgn * dstep
            d_wrist.append(tuple(dlam * wi + lam * vi for wi, vi in zip(w, v)))
    if sigma is None:
        out_e = np.zeros((n, 4, 3, 4))
        out_e[..., :2] = np.repeat(np.stack([np.stack(d_elbow[p], axis=-1) for p in (0, 1)], axis=-1), 2, axis=1)
        out_w = np.stack([np.stack(d_wrist[p], axis=-1) for p in range(4)], axis=-1).reshape(n, 4, 3, 4)
    else:
        s2 = sigma * sigma
        out_e = np.repeat(_outer(d_elbow, s2), 2, axis=1)                      # (N, 2, 3, 3) per root
        out_w = _outer(d_wrist, s2).reshape(n, 4, 3, 3)
    # Double roots: the derivative is infinite; use the reference's finite secant there.
    rows = np.empty(0, np.int64)
    if single_e.any() or single.any():
        double = (np.broadcast_to(single_e, (n, 4)) & ~(base.flags & F.ELBOW_RAY_MISSED).astype(bool)) | (
            np.broadcast_to(single, (n, 2, 2)).reshape(n, 4) & ~(base.flags & F.WRIST_RAY_MISSED).astype(bool))
        double &= valid
        rows = np.flatnonzero(double.any(axis=1))
    if rows.size:
        sub = _take_input(inp, rows)
        q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)[rows]
        fe, fw = point_jacobians(spec, sub, options, solve_batch(spec, sub, options, q3), q3, step_px)
        for full, fd in ((out_e, fe), (out_w, fw)):
            use = double[rows] & np.isfinite(fd).all(axis=(-2, -1))         # per slot
            if sigma is not None:
                fd = _covariance(fd, sigma)
            full[rows] = np.where(use[..., None, None], fd, full[rows])
    keep = valid[..., None, None]
    out_e *= keep
    out_w *= keep
    return out_e, out_w


def _outer(cols: list, scale: float) -> np.ndarray:
    """``scale · Σ_p c_p c_pᵀ`` (..., 3, 3) from columns c_p given as component triples."""
    ent = {}
    for i in range(3):
        for j in range(i, 3):
            acc = cols[0][i] * cols[0][j]
            for c in cols[1:]:
                acc = acc + c[i] * c[j]
            ent[i, j] = ent[j, i] = acc * scale
    return np.stack([np.stack([ent[i, j] for j in range(3)], axis=-1) for i in range(3)], axis=-2)


def _take_input(inp: BatchInput, rows: np.ndarray) -> BatchInput:
    """The frames ``rows`` of a batch input."""
    return replace(inp, elbow_px=inp.elbow_px[rows], wrist_px=inp.wrist_px[rows],
                   shoulder_in_camera_m=inp.shoulder_in_camera_m[rows], upper_arm_m=inp.upper_arm_m[rows],
                   forearm_m=inp.forearm_m[rows], R_camera_body=inp.R_camera_body[rows],
                   elbow_confidence=inp.elbow_confidence[rows], wrist_confidence=inp.wrist_confidence[rows])


def propagate(spec: ArmModelSpec, inp: BatchInput, options: SolveOptions = SolveOptions(),
              solution: BatchSolution | None = None, default_q3: np.ndarray | None = None,
              sigma_px: float | None = None, step_px: float = DEFAULT_STEP_PX,
              method: str = "analytic") -> tuple[np.ndarray, np.ndarray]:
    """Covariances (N, 4, 3, 3) of every candidate's elbow and wrist, camera frame [m²].

    Args:
        sigma_px: isotropic keypoint noise std [px] (default ``options.pixel_sigma_px``).
        method: ``"analytic"`` (:func:`analytic_point_jacobians`, default) or ``"fd"``
            (:func:`point_jacobians`, ≈ 8 solves).
        Others: see :func:`point_jacobians`.

    Invalid slots get zeros. At a double root see the module docstring: finite with
    ``"analytic"``; NaN with ``"fd"`` where neither side of the step keeps the slot.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    sigma = options.pixel_sigma_px if sigma_px is None else float(sigma_px)
    if method == "fd":
        j_e, j_w = point_jacobians(spec, inp, options, solution, default_q3, step_px)
        return _covariance(j_e, sigma), _covariance(j_w, sigma)
    base = solution if solution is not None else solve_batch(spec, inp, options, default_q3)
    n = inp.n
    bounds = [(a, min(a + CHUNK_FRAMES, n)) for a in range(0, n, CHUNK_FRAMES)] or [(0, 0)]
    cov_e, cov_w = np.zeros((n, 4, 3, 3)), np.zeros((n, 4, 3, 3))

    def run(bound: tuple[int, int]) -> None:
        a, b = bound
        whole = (a, b) == (0, n)
        q3 = None if default_q3 is None else np.asarray(default_q3, dtype=float)[a:b]
        cov_e[a:b], cov_w[a:b] = _analytic(spec, inp if whole else inp.slice(a, b), options,
                                           base if whole else _slice_solution(base, a, b), q3, step_px, sigma)

    workers = min(os.cpu_count() or 1, 4, len(bounds))
    if workers > 1:  # numpy releases the GIL on these arrays, as in solve_batch
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(run, bounds))
    else:
        for bound in bounds:
            run(bound)
    return cov_e, cov_w


CHUNK_FRAMES = 4096


def _covariance(j: np.ndarray, sigma: float) -> np.ndarray:
    """``σ² J Jᵀ`` for stacked Jacobians (..., 3, P)."""
    out = j @ np.swapaxes(j, -1, -2)
    out *= sigma**2
    return out


def _slice_solution(sol: BatchSolution, a: int, b: int) -> BatchSolution:
    """The fields the Jacobians read, for frames [a, b) (views)."""
    return replace(sol, valid=sol.valid[a:b], flags=sol.flags[a:b])
