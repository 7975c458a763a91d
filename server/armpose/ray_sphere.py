"""Ray–sphere intersection, vectorised and component-wise (SPEC §4, paper eq. 5–9).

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
    """Both roots of each ray with their special cases; arrays share the inputs' shape.

    Attributes:
        near, far: ray parameters λ of the two roots (``near ≤ far``).
        near_valid, far_valid: root exists, is in front of the camera (λ > 0) and, for
            ``far``, is not a duplicate of ``near``.
        double: the two roots coincide (half-chord < ``double_tol_m``): only ``near``.
        missed: the ray misses the sphere: ``near`` is the ray's closest point.
        miss_m: how far the ray passes outside the sphere [m] (0 when it meets it).
        incidence: |cos| of the angle between the ray and the sphere normal at the
            roots (1 = head-on, 0 = tangent).
    """

    near: np.ndarray
    far: np.ndarray
    near_valid: np.ndarray
    far_valid: np.ndarray
    double: np.ndarray
    missed: np.ndarray
    miss_m: np.ndarray
    incidence: np.ndarray


def intersect(ray: tuple, centre: tuple, radius, double_tol_m: float = 1e-7) -> SphereHits:
    """Intersect rays through the origin with spheres, component-wise.

    Args:
        ray: (dx, dy, dz) arrays (any broadcastable shapes), camera frame.
        centre: (cx, cy, cz) sphere centres [m].
        radius: sphere radii [m].
        double_tol_m: half-chord below which the two roots are one (tangent ray); a ray
            that misses by less than it is also taken as tangent, not as a miss [m].
    """
    dx, dy, dz = ray
    cx, cy, cz = centre
    a = dx * dx + dy * dy + dz * dz
    lam_mid = (dx * cx + dy * cy + dz * cz) / a
    ox, oy, oz = cx - lam_mid * dx, cy - lam_mid * dy, cz - lam_mid * dz
    p2 = ox * ox + oy * oy + oz * oz
    half_chord2 = radius * radius - p2
    p = np.sqrt(p2)
    outside = p - radius
    missed = (half_chord2 < 0.0) & (outside > double_tol_m)
    single = half_chord2 < double_tol_m * double_tol_m  # double root or miss
    double = single & ~missed
    half_chord = np.sqrt(np.maximum(half_chord2, 0.0)) * ~single
    step = half_chord / np.sqrt(a)
    near, far = lam_mid - step, lam_mid + step
    return SphereHits(
        near=near, far=far, near_valid=near > 0.0, far_valid=(far > 0.0) & ~single,
        double=double, missed=missed, miss_m=outside * missed, incidence=half_chord / radius,
    )
