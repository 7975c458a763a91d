"""Forward kinematics as the plain product of modified-DH matrices (SPEC §6, eq. 10).

This is the reference that the Pinocchio model is tested against, and the closed form
used by the vectorised batch path.

Convention:
    ``T_i = Rx(alpha_i) · Tx(a_i) · Rz(theta_i) · Tz(r_i)`` with ``theta_i = q_i + offset_i``.
    ``base_T_i`` is the placement of frame i in DH frame 0 (``oMi`` in Pinocchio's notation).
"""

from __future__ import annotations

import numpy as np

from armpose.model.spec import ArmModelSpec, DHRow


def dh_matrix(alpha: float, a: float, theta: float, r: float) -> np.ndarray:
    """(4, 4) homogeneous ``Rx(alpha) Tx(a) Rz(theta) Tz(r)`` [rad, m] (paper eq. 10)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([
        [ct, -st, 0.0, a],
        [ca * st, ca * ct, -sa, -r * sa],
        [sa * st, sa * ct, ca, r * ca],
        [0.0, 0.0, 0.0, 1.0],
    ])


def dh_chain(spec: ArmModelSpec, q: np.ndarray, upper_arm_m: float | None = None,
             forearm_m: float | None = None) -> list[np.ndarray]:
    """Placements ``base_T_i`` of frames 1..5 in DH frame 0 for joint vector ``q`` (4,) [rad].

    Frame 3 sits at the elbow, frame 5 at the wrist.
    """
    q = np.asarray(q, dtype=float)
    theta = list(q + spec.theta_offset_rad) + [0.0]
    placements = []
    current = np.eye(4)
    row: DHRow
    for row, th in zip(spec.rows, theta):
        current = current @ dh_matrix(row.alpha_rad, row.a_m, th, spec.length_of(row, upper_arm_m, forearm_m))
        placements.append(current)
    return placements


def elbow_wrist_in_base(spec: ArmModelSpec, q: np.ndarray, upper_arm_m: float | None = None,
                        forearm_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist positions in DH frame 0 [m] by the closed form of the chain.

    Vectorised: ``q`` may be (..., 4); returns two (..., 3) arrays. Valid for the
    default table (α = 0, +π/2, −π/2, +π/2, −π/2; a = 0), which the loader checks via
    :func:`closed_form_applies`.
    """
    l1 = spec.upper_arm_m if upper_arm_m is None else upper_arm_m
    l2 = spec.forearm_m if forearm_m is None else forearm_m
    theta = np.asarray(q, dtype=float) + spec.theta_offset_rad
    u = spherical_direction(theta[..., 0], theta[..., 1])
    f_local = spherical_direction(theta[..., 2], theta[..., 3])
    f = np.einsum("...ij,...j->...i", frame3_rotation(theta[..., 0], theta[..., 1]), f_local)
    elbow = np.asarray(l1)[..., None] * u
    return elbow, elbow + np.asarray(l2)[..., None] * f


def spherical_direction(azimuth: np.ndarray, polar: np.ndarray) -> np.ndarray:
    """Unit vector ``(−cos az · sin pol, −sin az · sin pol, cos pol)``, shape (..., 3).

    This is where a segment points in its parent frame (SPEC §6: the elbow at
    ``l1 · (−cos θ1 sin θ2, −sin θ1 sin θ2, cos θ2)``).
    """
    s = np.sin(polar)
    return np.stack([-np.cos(azimuth) * s, -np.sin(azimuth) * s, np.cos(polar)], axis=-1)


def frame3_rotation(theta1: np.ndarray, theta2: np.ndarray) -> np.ndarray:
    """Rotation (..., 3, 3) of DH frame 3 taken at θ3 = 0, in frame 0.

    ``Rz(θ1) · Rx(π/2) · Rz(θ2) · Rx(−π/2) = Rz(θ1) · Ry(−θ2)``; its third column is the
    upper arm's direction ``(−c1 s2, −s1 s2, c2)``.
    """
    c1, s1, c2, s2 = np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
    zero = np.zeros_like(c1)
    return np.stack([
        np.stack([c1 * c2, -s1, -c1 * s2], axis=-1),
        np.stack([s1 * c2, c1, -s1 * s2], axis=-1),
        np.stack([s2, zero, c2], axis=-1),
    ], axis=-2)


def closed_form_applies(spec: ArmModelSpec) -> bool:
    """True when the table has the shape of SPEC §6, for which the closed forms hold."""
    alphas = [r.alpha_rad for r in spec.rows]
    expected = [0.0, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2]
    segments = [r.r_segment for r in spec.rows]
    return (np.allclose(alphas, expected, atol=1e-12) and all(abs(r.a_m) < 1e-15 for r in spec.rows)
            and segments == ["none", "none", "upper_arm", "none", "forearm"]
            and abs(spec.wrist.theta_offset_rad) < 1e-15)
