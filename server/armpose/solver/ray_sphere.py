"""Ray–sphere intersection and its derivative (SPEC §4, paper eq. 5–9), compiled stages.

A ray ``λ · d`` from the optical centre meets the sphere of centre ``C`` and radius ``r``
where ``a λ² + b λ + c = 0`` with ``a = d·d``, ``b = −2 d·C``, ``c = C·C − r²``. It is
solved in the numerically stable form: ``λ_mid = d·C / a`` is the ray's point closest to
C, ``o = C − λ_mid d`` (``o ⊥ d``), ``p = |o|`` the distance of C from the ray, and the
roots are ``λ± = λ_mid ± h / |d|`` with the half-chord ``h = sqrt(r² − p²)`` [m].

Special cases: ``h² < tol²`` is one root (double root, or a miss when ``p − r > tol``:
``λ_mid``, the ray's point closest to C, is returned and flagged).

The derivative (:func:`root_gradients`): for a change δd of the ray and δC of the centre,
``δλ_mid = (δd·C + d·δC − 2 λ_mid d·δd) / a``, ``δh = −o·(δC − λ_mid δd) / h``,
``δλ± = δλ_mid ± (δh / |d| − h (d·δd) / |d|³)``; at a single root it is ``δλ_mid``
(the derivative of what :func:`intersect` returns; infinite at a true double root, where
:mod:`armpose.solver.uncertainty` takes a finite secant instead).
"""

from __future__ import annotations

import math

from armpose.jit import stage
from armpose.solver.numeric import maximum


@stage
def _chord(dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, radius: float,
           double_tol_m: float) -> tuple:
    """(a, λ_mid, o (3), h² [m²], single, missed, outside [m]) of the ray against the sphere."""
    a = dx * dx + dy * dy + dz * dz
    lam_mid = (dx * cx + dy * cy + dz * cz) / a
    ox, oy, oz = cx - lam_mid * dx, cy - lam_mid * dy, cz - lam_mid * dz
    p2 = ox * ox + oy * oy + oz * oz
    half_chord2 = radius * radius - p2
    outside = math.sqrt(p2) - radius
    missed = half_chord2 < 0.0 and outside > double_tol_m
    single = half_chord2 < double_tol_m * double_tol_m
    return a, lam_mid, ox, oy, oz, half_chord2, single, missed, outside


@stage
def intersect(dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, radius: float,
              double_tol_m: float) -> tuple:
    """Ray ``λ d`` (camera frame) against the sphere (centre [m], radius [m]).

    Returns (near λ, far λ, near_valid, far_valid, double, missed, miss_m [m], incidence):
    ``near ≤ far``; a root is valid in front of the camera (λ > 0), ``far`` only when it
    is not ``near`` again; ``miss_m``: how far the ray passes outside the sphere (0 when
    it meets it); ``incidence``: |cos| between the ray and the sphere normal at the roots
    (1 head-on, 0 tangent).
    """
    a, lam_mid, _, _, _, half_chord2, single, missed, outside = _chord(dx, dy, dz, cx, cy, cz, radius,
                                                                       double_tol_m)
    half_chord = math.sqrt(maximum(half_chord2, 0.0)) * (0.0 if single else 1.0)
    step = half_chord / math.sqrt(a)
    near, far = lam_mid - step, lam_mid + step
    return (near, far, near > 0.0, far > 0.0 and not single, single and not missed, missed,
            outside * (1.0 if missed else 0.0), half_chord / radius)


@stage
def root_gradients(dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, radius: float,
                   double_tol_m: float, root: int) -> tuple:
    """Gradients of the root λ (``root`` 0 near, 1 far) of :func:`intersect`:
    (∂λ/∂d (3), ∂λ/∂C (3)) [1/(unit of d)] and [1/m]."""
    a, lam_mid, ox, oy, oz, half_chord2, single, _, _ = _chord(dx, dy, dz, cx, cy, cz, radius, double_tol_m)
    # δλ_mid = (C − 2 λ_mid d)·δd / a + d·δC / a
    gdx, gdy, gdz = (cx - 2.0 * lam_mid * dx) / a, (cy - 2.0 * lam_mid * dy) / a, (cz - 2.0 * lam_mid * dz) / a
    gcx, gcy, gcz = dx / a, dy / a, dz / a
    if single:
        return gdx, gdy, gdz, gcx, gcy, gcz
    sign = 1.0 if root == 1 else -1.0
    h = math.sqrt(maximum(half_chord2, 0.0))
    norm = math.sqrt(a)
    # ± (δh / |d| − h (d·δd) / |d|³), δh = −o·(δC − λ_mid δd) / h
    k_o = lam_mid / (h * norm)
    k_d = h / (a * norm)
    gdx += sign * (k_o * ox - k_d * dx)
    gdy += sign * (k_o * oy - k_d * dy)
    gdz += sign * (k_o * oz - k_d * dz)
    inv = 1.0 / (h * norm)
    gcx -= sign * ox * inv
    gcy -= sign * oy * inv
    gcz -= sign * oz * inv
    return gdx, gdy, gdz, gcx, gcy, gcz
