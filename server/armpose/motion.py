"""Motion plausibility of a trajectory: joint velocities and accelerations against the
model's per-joint limits, and singular frames (SPEC §9).

From joint angles ``q`` (T, 4): finite differences of the unwrapped angles. From 3D
points (elbow and wrist in the torso frame, origin at the shoulder): the inverse model
gives ``q`` (:func:`armpose.solver.posture.joint_angles`, the branch kept continuous from
the best-ranked one at frame 0), and with ``J`` the stacked (6, 4) linear Jacobians of the
elbow and wrist frames from Pinocchio (torso axes)

    ``q̇ = J⁺ ẋ``,   ``q̈ = J⁺ (ẍ − J̇ q̇)``  (``J̇ q̇`` from Pinocchio's classical acceleration),

with ``ẋ``, ``ẍ`` by three-point finite differences on the given, possibly non-uniform,
timestamps, optionally after a centred moving average of ``smoothing_window`` frames.
A frame is singular when the smallest singular value of ``J`` is below
``singular_threshold`` [m/rad] (straight arm: θ3 does not move the points; upper arm
along base z: θ1 does not); there ``q̇`` is unreliable (minimum-norm).

Finite differences (``f`` (T, ...), ``h1 = t_i − t_{i−1}``, ``h2 = t_{i+1} − t_i``):
first derivative by :func:`numpy.gradient` (second order, non-uniform, one-sided
second-order at the ends); second derivative
``2 (f_{i−1}/(h1(h1+h2)) − f_i/(h1 h2) + f_{i+1}/(h2(h1+h2)))`` inside, the end frames
taking their neighbour's value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armpose.errors import InvalidInputError
from armpose.model.kinematics import ArmModel
from armpose.model.spec import ArmModelSpec
from armpose.solver.inputs import shaped_array
from armpose.solver.posture import joint_angles
from armpose.sequence.joint_space import unwrap_branches

KINDS = ("velocity", "acceleration")
# Physical range of the timestamps: |t| <= 1e10 s (three centuries) and successive frames
# at least 1 µs apart (a 1 MHz camera); beyond, the finite differences lose every digit.
MAX_TIMESTAMP_S = 1e10
MIN_STEP_S = 1e-6
PROGRESS_FRAMES = 1024
# Points in the torso frame within 10 m of the shoulder, joint angles within ±1e6 rad
# (beyond, cos/sin and the differences lose their digits).
MAX_POINT_M = 10.0
MAX_ANGLE_RAD = 1e6


@dataclass(frozen=True)
class Violation:
    """One joint beyond its limit at one frame.

    Attributes:
        frame: frame index.
        joint: joint index 0..3 (θ1..θ4).
        kind: ``"velocity"`` [rad/s] or ``"acceleration"`` [rad/s²].
        value: the signed value.
        limit: the model's limit for that joint (same unit).
    """

    frame: int
    joint: int
    kind: str
    value: float
    limit: float


@dataclass
class MotionReport:
    """Per-frame joint velocities and accelerations with their limit checks.

    Attributes:
        timestamps_s: (T,) [s].
        q_rad: (T, 4) the (unwrapped) joint trajectory used [rad].
        velocity_rad_s: (T, 4) [rad/s].
        acceleration_rad_s2: (T, 4) [rad/s²].
        velocity_violation, acceleration_violation: (T, 4) bool, |value| > limit.
        singular: (T,) bool, smallest singular value of J below the threshold.
        min_singular_value: (T,) smallest singular value of J [m/rad].
        velocity_limit_rad_s, acceleration_limit_rad_s2: (4,) the limits used.
        violations: every violating (frame, joint, kind), in frame order.
    """

    timestamps_s: np.ndarray
    q_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    velocity_violation: np.ndarray
    acceleration_violation: np.ndarray
    singular: np.ndarray
    min_singular_value: np.ndarray
    velocity_limit_rad_s: np.ndarray
    acceleration_limit_rad_s2: np.ndarray
    violations: list[Violation] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready form (lists and floats)."""
        return {
            "frames": [
                {"frame": i, "t_s": float(self.timestamps_s[i]),
                 "q_rad": self.q_rad[i].tolist(),
                 "velocity_rad_s": self.velocity_rad_s[i].tolist(),
                 "acceleration_rad_s2": self.acceleration_rad_s2[i].tolist(),
                 "velocity_violation": self.velocity_violation[i].tolist(),
                 "acceleration_violation": self.acceleration_violation[i].tolist(),
                 "singular": bool(self.singular[i]),
                 "min_singular_value": float(self.min_singular_value[i])}
                for i in range(len(self.timestamps_s))],
            "velocity_limit_rad_s": self.velocity_limit_rad_s.tolist(),
            "acceleration_limit_rad_s2": self.acceleration_limit_rad_s2.tolist(),
            "violations": [v.__dict__ for v in self.violations],
        }


def first_derivative(f: np.ndarray, t: np.ndarray) -> np.ndarray:
    """d f / d t (T, ...) on non-uniform times (T,) (second order)."""
    return np.gradient(f, t, axis=0, edge_order=2)


def second_derivative(f: np.ndarray, t: np.ndarray) -> np.ndarray:
    """d² f / d t² (T, ...) by the non-uniform three-point stencil; ends copy neighbours."""
    h1 = (t[1:-1] - t[:-2]).reshape((-1,) + (1,) * (f.ndim - 1))
    h2 = (t[2:] - t[1:-1]).reshape(h1.shape)
    inner = 2.0 * (f[:-2] / (h1 * (h1 + h2)) - f[1:-1] / (h1 * h2) + f[2:] / (h2 * (h1 + h2)))
    return np.concatenate([inner[:1], inner, inner[-1:]], axis=0)


def smooth(f: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` frames (odd; shrinks at the ends)."""
    if window <= 1:
        return f
    half = window // 2
    c = np.cumsum(np.concatenate([np.zeros((1,) + f.shape[1:]), f]), axis=0)
    idx = np.arange(f.shape[0])
    lo, hi = np.maximum(idx - half, 0), np.minimum(idx + half + 1, f.shape[0])
    return (c[hi] - c[lo]) / (hi - lo).reshape((-1,) + (1,) * (f.ndim - 1))


def _checked(value, name: str, shape: tuple, limit: float | None = None, unit: str = "") -> np.ndarray:
    """``value`` as a finite array of ``shape`` (T free) with every |value| <= ``limit``."""
    arr = shaped_array(value, name, shape, free_dim="T")
    bad = np.flatnonzero(~np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1)) if arr.size else []
    if len(bad):
        raise InvalidInputError(name, "must be finite (got NaN or inf)", frame=int(bad[0]))
    if limit is not None and arr.size:
        bad = np.flatnonzero(np.abs(arr.reshape(arr.shape[0], -1)).max(axis=1) > limit)
        if bad.size:
            raise InvalidInputError(name, f"must be within ±{limit:g} {unit}".rstrip(), frame=int(bad[0]))
    return arr


def _joint_from_points(spec: ArmModelSpec, elbow: np.ndarray, wrist: np.ndarray) -> np.ndarray:
    """Continuous joint trajectory (T, 4) [rad] from torso-frame points (T, 3)."""
    for name, norm in (("elbow_in_torso_m", np.linalg.norm(elbow, axis=1)),
                       ("wrist_in_torso_m", np.linalg.norm(wrist - elbow, axis=1))):
        bad = np.flatnonzero(norm < 1e-9)
        if bad.size:
            raise InvalidInputError(name, "segment has zero length", frame=int(bad[0]))
    # Frame 0 takes the branch the ranking would (within or nearest the limits, then the
    # most comfortable); later frames follow it continuously.
    angles = joint_angles(spec, elbow, wrist)
    q = angles.branches[:, int(angles.ik_branch[0])]
    return unwrap_branches(q, spec.theta_offset_rad)


def check_motion(spec: ArmModelSpec, timestamps_s, q=None, elbow_in_torso_m=None, wrist_in_torso_m=None,
                 smoothing_window: int = 0, singular_threshold: float = 1e-3,
                 upper_arm_m: float | None = None, forearm_m: float | None = None,
                 progress: Callable[[int], None] | None = None) -> MotionReport:
    """Joint velocities and accelerations of a trajectory, checked against the limits.

    Args:
        spec: the arm model (limits from the model file).
        timestamps_s: (T,) strictly increasing [s], T >= 3, any spacing.
        q: (T, 4) joint angles [rad]; or else
        elbow_in_torso_m, wrist_in_torso_m: (T, 3) points in the torso frame, origin at
            the shoulder [m].
        smoothing_window: centred moving average over this many frames before
            differencing (0 or 1: none).
        singular_threshold: smallest singular value of J below which a frame is
            singular [m/rad].
        upper_arm_m, forearm_m: segment lengths [m] for the Jacobians; default: the
            median distances in the points, else the model's.
        progress: called with the number of frames done every :data:`PROGRESS_FRAMES`
            frames of the per-frame loop; it may raise to stop the work (the service
            checks its deadline and cancellation there).

    Raises:
        InvalidInputError: naming the field (and frame) that is wrong.
    """
    t = _checked(timestamps_s, "timestamps_s", (None,))
    n = t.shape[0]
    if n < 3:
        raise InvalidInputError("timestamps_s", f"need at least 3 frames, got {n}")
    bad = np.flatnonzero(np.abs(t) > MAX_TIMESTAMP_S)
    if bad.size:
        raise InvalidInputError("timestamps_s", f"must be within ±{MAX_TIMESTAMP_S:g} s", frame=int(bad[0]))
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise InvalidInputError("timestamps_s", "must be strictly increasing", frame=int(bad[0]) + 1)
    bad = np.flatnonzero(np.diff(t) < MIN_STEP_S)
    if bad.size:
        raise InvalidInputError("timestamps_s", f"successive timestamps must be at least {MIN_STEP_S:g} s apart",
                                frame=int(bad[0]) + 1)
    integer = isinstance(smoothing_window, (int, np.integer)) and not isinstance(smoothing_window, bool)
    if not integer or smoothing_window < 0:
        raise InvalidInputError("smoothing_window", f"must be an integer >= 0, got {smoothing_window!r}")
    if not np.isfinite(singular_threshold) or singular_threshold < 0:
        raise InvalidInputError("singular_threshold", f"must be finite and >= 0, got {singular_threshold!r}")
    points = elbow_in_torso_m is not None or wrist_in_torso_m is not None
    if (q is None) == (not points) or (points and (elbow_in_torso_m is None or wrist_in_torso_m is None)):
        raise InvalidInputError("q", "give either q or both elbow_in_torso_m and wrist_in_torso_m")
    for name, value in (("upper_arm_m", upper_arm_m), ("forearm_m", forearm_m)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise InvalidInputError(name, f"must be finite and > 0, got {value!r}")

    if points:
        elbow = _checked(elbow_in_torso_m, "elbow_in_torso_m", (n, 3), MAX_POINT_M, "m")
        wrist = _checked(wrist_in_torso_m, "wrist_in_torso_m", (n, 3), MAX_POINT_M, "m")
        l1 = float(upper_arm_m) if upper_arm_m is not None else float(np.median(np.linalg.norm(elbow, axis=1)))
        l2 = float(forearm_m) if forearm_m is not None else float(np.median(np.linalg.norm(wrist - elbow, axis=1)))
        q_traj = _joint_from_points(spec, elbow, wrist)
        x = smooth(np.hstack([elbow, wrist]), smoothing_window)
        x_dot, x_ddot = first_derivative(x, t), second_derivative(x, t)
    else:
        qa = _checked(q, "q", (n, 4), MAX_ANGLE_RAD, "rad")
        l1 = spec.upper_arm_m if upper_arm_m is None else float(upper_arm_m)
        l2 = spec.forearm_m if forearm_m is None else float(forearm_m)
        q_traj = np.unwrap(qa, axis=0)
        qs = smooth(q_traj, smoothing_window)
        vel, acc = first_derivative(qs, t), second_derivative(qs, t)

    arm = ArmModel(spec).arm(l1, l2)
    sv_min = np.empty(n)
    if points:
        vel, acc = np.empty((n, 4)), np.empty((n, 4))
    for i in range(n):
        if progress is not None and i % PROGRESS_FRAMES == 0:
            progress(i)
        jac = arm.point_jacobian(q_traj[i])
        sv_min[i] = np.linalg.svd(jac, compute_uv=False)[-1]
        if points:
            pinv = np.linalg.pinv(jac, rcond=1e-10)
            vel[i] = pinv @ x_dot[i]
            acc[i] = pinv @ (x_ddot[i] - arm.point_jacobian_dot_times_v(q_traj[i], vel[i]))

    v_lim, a_lim = spec.velocity_limit_rad_s, spec.acceleration_limit_rad_s2
    v_bad, a_bad = np.abs(vel) > v_lim, np.abs(acc) > a_lim
    violations = []
    for i in range(n):
        for j in range(4):
            if v_bad[i, j]:
                violations.append(Violation(i, j, "velocity", float(vel[i, j]), float(v_lim[j])))
            if a_bad[i, j]:
                violations.append(Violation(i, j, "acceleration", float(acc[i, j]), float(a_lim[j])))
    return MotionReport(t, q_traj, vel, acc, v_bad, a_bad, sv_min < singular_threshold, sv_min,
                        v_lim, a_lim, violations)
