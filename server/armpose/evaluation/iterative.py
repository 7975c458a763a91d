"""Iterative baseline: fit the 4 joint angles to the 2D elbow and wrist (not the product).

This is the approach that optimisation-based tools (SMPLify and its descendants) take,
reduced to ArmPose's setting so the two can be compared on the same data: the shoulder
is known in 3D, the segment lengths are known, and the unknowns are the four joint
angles q (4,) [rad]. The objective, in px², is

    E(q) = ‖π(P1 + R · p(q)) − p_obs‖²                       (elbow and wrist reprojection)
         + w_prior    · ‖(q − q_comfort) / span‖²            (a weak pose prior, SMPLify-style)
         + w_temporal · ‖(q − q_previous) / span‖²           (sequences only: smoothness)

with ``p(q)`` the elbow and wrist in the torso frame from Pinocchio, ``R`` the torso →
camera rotation of the scene (the left arm's sagittal mirror folded in) and ``π`` the
pinhole projection. It is minimised by Levenberg–Marquardt (Marquardt's diagonal
scaling, multiplicative damping schedule) with the analytic Jacobian
``∂π/∂X · R · J(q)``, ``J`` from :meth:`PinocchioArm.point_jacobian`. Joint limits are
box constraints handled by projection: variables at a bound whose gradient pushes
outwards are frozen for the step (active set), and the step is clamped into the box.

Several starts: the previous frame's answer (sequences, warm start), the comfort posture
and ``random_starts`` uniform draws within the limits (seeded); the lowest E wins.

The comparison baseline of :mod:`armpose.evaluation.compare` (``armpose eval``), not a
solver of the product. Lens distortion is not modelled (the synthetic scenes have none).

Run ``python benchmarks/iterative_baseline.py`` for a small tuning sweep.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armpose.camera import Camera
from armpose.model.kinematics import ArmModel, PinocchioArm
from armpose.model.spec import ArmModelSpec
from armpose.solver.frames import R_camera_model_torso


@dataclass(frozen=True)
class LMSettings:
    """Levenberg–Marquardt and multi-start settings (defaults: the tuned ones, docs/RESULTS.md).

    Attributes:
        max_iterations: LM iterations per start.
        initial_damping: λ₀, relative to diag(JᵀJ) (Marquardt scaling).
        damping_down, damping_up: λ multipliers after an accepted / rejected step.
        step_tolerance_rad: stop when the accepted step is below this [rad].
        cost_tolerance_px2: stop when E is below this [px²].
        relative_cost_tolerance: stop when an accepted step lowers E by less than this
            fraction of E.
        random_starts: uniform random starts within the limits, besides comfort and warm.
        prior_weight: w_prior [px² per unit of (q − q_comfort)/span squared].
        temporal_weight: w_temporal [px² per unit of (q − q_prev)/span squared] (sequences).
        warm_start: in sequences, also start from the previous frame's answer.
    """

    max_iterations: int = 20
    initial_damping: float = 1e-3
    damping_down: float = 0.3
    damping_up: float = 10.0
    step_tolerance_rad: float = 1e-7
    cost_tolerance_px2: float = 1e-14
    relative_cost_tolerance: float = 1e-9
    random_starts: int = 8
    prior_weight: float = 1.0
    temporal_weight: float = 100.0
    warm_start: bool = True


@dataclass
class FrameFit:
    """Result of one frame's fit.

    Attributes:
        q_rad: (4,) joint angles [rad].
        cost_px2: E at the answer [px²].
        reprojection_rms_px: RMS of the 4 pixel residuals [px].
        iterations: LM iterations summed over the starts.
    """

    q_rad: np.ndarray
    cost_px2: float
    reprojection_rms_px: float
    iterations: int


@dataclass
class SequenceFit:
    """Per-frame results of a sequence fit. Shapes (T, ...)."""

    q_rad: np.ndarray                 # (T, 4)
    elbow_in_camera_m: np.ndarray     # (T, 3)
    wrist_in_camera_m: np.ndarray     # (T, 3)
    reprojection_rms_px: np.ndarray   # (T,)
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # (T,)


class IterativeBaseline:
    """LM fit of q to the elbow and wrist pixels of one arm seen by one camera.

    Args:
        spec: the arm model (limits, comfort posture).
        camera: intrinsics (distortion ignored).
        shoulder_in_camera_m: (3,) known shoulder centre [m].
        R_camera_body: (3, 3) body frame in the camera (as in :class:`BatchInput`).
        upper_arm_m, forearm_m: segment lengths [m].
        side: ``"right"`` or ``"left"`` (the left arm is the mirrored right-arm model).
        settings: LM settings.
        seed: seed of the random starts.
    """

    def __init__(self, spec: ArmModelSpec, camera: Camera, shoulder_in_camera_m: np.ndarray,
                 R_camera_body: np.ndarray, upper_arm_m: float, forearm_m: float,
                 side: str = "right", settings: LMSettings = LMSettings(), seed: int = 0):
        self.spec = spec
        self.camera = camera
        self.shoulder = np.asarray(shoulder_in_camera_m, dtype=float)
        self.R_camera_model_torso = R_camera_model_torso(np.asarray(R_camera_body, dtype=float), side)
        self.arm: PinocchioArm = ArmModel(spec).arm(upper_arm_m, forearm_m)
        self.lower, self.upper = self.arm.lower.copy(), self.arm.upper.copy()
        self.span = self.upper - self.lower
        self.comfort = np.clip(spec.comfort_q_rad, self.lower, self.upper)
        self.settings = settings
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_scene(cls, spec: ArmModelSpec, scene, settings: LMSettings = LMSettings(),
                   seed: int = 0) -> "IterativeBaseline":
        """Build from an :class:`armpose.synthetic.Scene`."""
        return cls(spec, scene.camera, scene.shoulder_in_camera_m, scene.R_camera_body,
                   scene.upper_arm_m, scene.forearm_m, scene.side, settings, seed)

    # -- model -----------------------------------------------------------------------

    def points_in_camera(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and wrist (3,) in the camera frame for q (4,) [m]."""
        elbow, wrist = self.arm.elbow_wrist_in_torso(q)
        return self.shoulder + self.R_camera_model_torso @ elbow, self.shoulder + self.R_camera_model_torso @ wrist

    def _projection_jacobian(self, p: np.ndarray) -> np.ndarray:
        """(2, 3) ∂(u, v)/∂X of the pinhole projection at camera point p [px/m]."""
        c = self.camera
        x, y, z = p
        return np.array([[c.fx_px / z, c.skew_px / z, -(c.fx_px * x + c.skew_px * y) / z**2],
                         [0.0, c.fy_px / z, -c.fy_px * y / z**2]])

    def _project(self, p: np.ndarray) -> np.ndarray:
        c = self.camera
        return np.array([(c.fx_px * p[0] + c.skew_px * p[1]) / p[2] + c.cx_px, c.fy_px * p[1] / p[2] + c.cy_px])

    def residuals(self, q: np.ndarray, observed_px: np.ndarray, q_prev: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Stacked residual vector r [px] and its Jacobian ∂r/∂q [px/rad].

        Rows: elbow u, v, wrist u, v, then 4 prior rows, then 4 temporal rows if ``q_prev``.
        """
        s = self.settings
        elbow, wrist = self.points_in_camera(q)
        j_torso = self.arm.point_jacobian(q)                       # (6, 4), torso axes
        j_e = self._projection_jacobian(elbow) @ self.R_camera_model_torso @ j_torso[:3]
        j_w = self._projection_jacobian(wrist) @ self.R_camera_model_torso @ j_torso[3:]
        r = [self._project(elbow) - observed_px[0], self._project(wrist) - observed_px[1]]
        jac = [j_e, j_w]
        if s.prior_weight > 0:
            w = np.sqrt(s.prior_weight) / self.span
            r.append(w * (q - self.comfort))
            jac.append(np.diag(w))
        if q_prev is not None and s.temporal_weight > 0:
            w = np.sqrt(s.temporal_weight) / self.span
            r.append(w * (q - q_prev))
            jac.append(np.diag(w))
        return np.concatenate(r), np.vstack(jac)

    # -- optimisation ----------------------------------------------------------------

    def levenberg_marquardt(self, q0: np.ndarray, observed_px: np.ndarray,
                            q_prev: np.ndarray | None = None) -> tuple[np.ndarray, float, int]:
        """Projected LM from q0 (4,); returns (q, E [px²], iterations)."""
        s = self.settings
        q = np.clip(np.asarray(q0, dtype=float), self.lower, self.upper)
        r, jac = self.residuals(q, observed_px, q_prev)
        cost = float(r @ r)
        damping = s.initial_damping
        it = 0
        for it in range(1, s.max_iterations + 1):
            if cost < s.cost_tolerance_px2:
                break
            grad = jac.T @ r
            jtj = jac.T @ jac
            # Active set: a variable at a bound whose descent direction leaves the box is frozen.
            frozen = ((q <= self.lower) & (grad > 0)) | ((q >= self.upper) & (grad < 0))
            free = ~frozen
            if not free.any():
                break
            a = jtj[np.ix_(free, free)]
            a = a + damping * np.diag(np.maximum(np.diag(a), 1e-9))
            step = np.zeros(4)
            try:
                step[free] = -np.linalg.solve(a, grad[free])
            except np.linalg.LinAlgError:
                damping *= s.damping_up
                continue
            q_new = np.clip(q + step, self.lower, self.upper)
            r_new, jac_new = self.residuals(q_new, observed_px, q_prev)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                moved = float(np.max(np.abs(q_new - q)))
                decrease = cost - cost_new
                q, r, jac, cost = q_new, r_new, jac_new, cost_new
                damping = max(damping * s.damping_down, 1e-12)
                if moved < s.step_tolerance_rad or decrease < s.relative_cost_tolerance * cost:
                    break
            else:
                damping *= s.damping_up
                if damping > 1e12:
                    break
        return q, cost, it

    def fit_frame(self, elbow_px: np.ndarray, wrist_px: np.ndarray, q_prev: np.ndarray | None = None,
                  extra_starts: list[np.ndarray] | None = None) -> FrameFit:
        """Fit one frame from the warm start (if given), comfort and random starts."""
        s = self.settings
        observed = np.stack([np.asarray(elbow_px, float), np.asarray(wrist_px, float)])
        starts: list[np.ndarray] = []
        if q_prev is not None and s.warm_start:
            starts.append(q_prev)
        starts.append(self.comfort)
        starts.extend(extra_starts or [])
        starts.extend(self.lower + self.rng.uniform(size=(s.random_starts, 4)) * self.span)
        best: tuple[np.ndarray, float] | None = None
        total_it = 0
        for q0 in starts:
            q, cost, it = self.levenberg_marquardt(q0, observed, q_prev)
            total_it += it
            if best is None or cost < best[1]:
                best = (q, cost)
        assert best is not None
        q = best[0]
        elbow, wrist = self.points_in_camera(q)
        reproj = np.concatenate([self._project(elbow) - observed[0], self._project(wrist) - observed[1]])
        return FrameFit(q_rad=q, cost_px2=best[1], reprojection_rms_px=float(np.sqrt(np.mean(reproj**2))),
                        iterations=total_it)

    def fit_sequence(self, elbow_px: np.ndarray, wrist_px: np.ndarray) -> SequenceFit:
        """Fit T frames (T, 2) in order, warm-starting each from the previous answer."""
        n = len(elbow_px)
        q_out, e_out, w_out = np.zeros((n, 4)), np.zeros((n, 3)), np.zeros((n, 3))
        rms, its = np.zeros(n), np.zeros(n, int)
        q_prev = None
        for t in range(n):
            fit = self.fit_frame(elbow_px[t], wrist_px[t], q_prev)
            q_out[t], rms[t], its[t] = fit.q_rad, fit.reprojection_rms_px, fit.iterations
            e_out[t], w_out[t] = self.points_in_camera(fit.q_rad)
            q_prev = fit.q_rad
        return SequenceFit(q_rad=q_out, elbow_in_camera_m=e_out, wrist_in_camera_m=w_out,
                           reprojection_rms_px=rms, iterations=its)
