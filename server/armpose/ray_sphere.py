"""Ray–sphere intersection, vectorised over frames (SPEC §4, paper eq. 5–9).

A ray ``λ · d`` from the optical centre meets the sphere of centre ``C`` and radius ``r``
where ``a λ² + b λ + c = 0`` with ``a = d·d``, ``b = −2 d·C``, ``c = C·C − r²``. It is
solved here in the numerically stable form: ``λ_mid = d·C / a`` is the ray's point
closest to C, ``p = |C − λ_mid d|`` the distance of C from the ray, and the roots are
``λ_mid ± sqrt(r² − p²) / |d|`` (the half-chord ``sqrt(r² − p²)`` is in metres).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SphereHits:
    """Both roots of each ray, with their special cases. Arrays of shape (N,) or (N, 2).

    Attributes:
        lam: (N, 2) ray parameters of the near and far root (``λ_near ≤ λ_far``).
        valid: (N, 2) root exists, is in front of the camera and is not a duplicate.
        double: (N,) the two roots coincide (within ``double_tol_m``): only root 0 is valid.
        missed: (N,) the ray misses the sphere: root 0 is the closest point, root 1 invalid.
        miss_m: (N,) how far the ray passes outside the sphere [m] (0 when it meets it).
        incidence: (N,) |cos| of the angle between the ray and the sphere normal at the
            root (1 = head-on, 0 = tangent); equal for both roots.
        behind: (N, 2) root rejected because it is at or behind the camera (λ ≤ 0).
    """

    lam: np.ndarray
    valid: np.ndarray
    double: np.ndarray
    missed: np.ndarray
    miss_m: np.ndarray
    incidence: np.ndarray
    behind: np.ndarray


def intersect(rays: np.ndarray, centres: np.ndarray, radii: np.ndarray, double_tol_m: float = 1e-7) -> SphereHits:
    """Intersect rays (N, 3) through the origin with spheres (N, 3), radii (N,) [m].

    ``double_tol_m`` is the half-chord below which the two roots are one (tangent ray);
    a ray that misses by less than it is also treated as tangent, not as a miss.
    """
    a = np.einsum("ij,ij->i", rays, rays)
    lam_mid = np.einsum("ij,ij->i", rays, centres) / a
    offset = centres - lam_mid[:, None] * rays
    p2 = np.einsum("ij,ij->i", offset, offset)
    r2 = radii * radii
    half_chord2 = r2 - p2
    tol2 = double_tol_m * double_tol_m
    p = np.sqrt(p2)
    missed = (half_chord2 < 0.0) & (p - radii > double_tol_m)
    double = (half_chord2 < tol2) & ~missed
    half_chord = np.sqrt(np.maximum(half_chord2, 0.0))
    step = np.where(double | missed, 0.0, half_chord / np.sqrt(a))
    lam = np.stack([lam_mid - step, lam_mid + step], axis=1)
    behind = lam <= 0.0
    valid = ~behind
    valid[:, 1] &= ~(double | missed)
    return SphereHits(
        lam=lam,
        valid=valid,
        double=double,
        missed=missed,
        miss_m=np.where(missed, p - radii, 0.0),
        incidence=np.where(double | missed, 0.0, half_chord / radii),
        behind=behind,
    )
