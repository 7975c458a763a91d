"""The product's ray–sphere intersection (:func:`armpose.solver.ray_sphere.intersect`)
over arrays, for the length bounds and the "why no candidate" reasons."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.jit import jit
from armpose.solver.ray_sphere import intersect


@jit()
def _intersect_rows(rays: np.ndarray, centres: np.ndarray, radii: np.ndarray, double_tol_m: float,
                    lam: np.ndarray, flags: np.ndarray, miss_m: np.ndarray) -> None:
    for i in range(rays.shape[0]):
        near, far, near_ok, far_ok, double, missed, miss, _ = intersect(
            rays[i, 0], rays[i, 1], rays[i, 2], centres[i, 0], centres[i, 1], centres[i, 2], radii[i], double_tol_m)
        lam[i, 0], lam[i, 1] = near, far
        flags[i, 0], flags[i, 1], flags[i, 2], flags[i, 3] = near_ok, far_ok, double, missed
        miss_m[i] = miss


@dataclass
class Hits:
    """Both roots of N rays on N spheres (see ``intersect``): ray parameters ``near``,
    ``far`` (N,); ``near_valid``, ``far_valid``, ``double``, ``missed`` (N,) bool;
    ``miss_m`` (N,) how far outside the sphere the ray passes [m]."""

    near: np.ndarray
    far: np.ndarray
    near_valid: np.ndarray
    far_valid: np.ndarray
    double: np.ndarray
    missed: np.ndarray
    miss_m: np.ndarray


def intersect_rays(rays: np.ndarray, centres: np.ndarray, radii, double_tol_m: float = 1e-7) -> Hits:
    """Rays (N, 3) through the optical centre against spheres of centres (N, 3) [m] and
    radii (N,) or a scalar [m]."""
    rays = np.ascontiguousarray(np.atleast_2d(rays), dtype=np.float64)
    centres = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(centres), rays.shape), dtype=np.float64)
    radii = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), rays.shape[:1]))
    n = rays.shape[0]
    lam, flags, miss = np.empty((n, 2)), np.empty((n, 4), np.bool_), np.empty(n)
    _intersect_rows(rays, centres, radii, float(double_tol_m), lam, flags, miss)
    return Hits(lam[:, 0], lam[:, 1], flags[:, 0], flags[:, 1], flags[:, 2], flags[:, 3], miss)
