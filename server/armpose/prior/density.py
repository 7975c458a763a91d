"""A posture prior fitted to real motion: a density over the arm's two segment directions.

Convention:
    Directions are unit vectors in the *model's* torso frame (SPEC §2): x lateral (away
    from the midline), y up, z = x × y (backwards for the right arm). A left arm's points
    in its own torso frame (x lateral, y up, z forwards) are mirrored into it by negating
    z (``armpose.solver.posture.LEFT_TO_MODEL``), so one density serves both arms.

The density on S² × S² (upper-arm direction u, forearm direction f) is a weighted kernel
density estimate with von Mises–Fisher kernels, mixed with a uniform floor:

    p(u, f) = (1 − ε) Σ_i w_i vMF(u; u_i, κ_u) vMF(f; f_i, κ_f) + ε / (4π)²,
    vMF(x; μ, κ) = κ / (4π sinh κ) · exp(κ μ·x),   Σ_i w_i = 1,

normalised exactly (∫ p du df = 1 over the two spheres, in 1/sr²). The floor keeps a
posture no training trial showed possible (a source left out is scored on motion the
others never made). Each training source gets the same total weight, whatever its length.
The bandwidths (κ_u, κ_f) are chosen by leave-one-source-out likelihood among the
training sources (:meth:`PosturePrior.fit`).

The ranking cost of a posture is ``log p_max − log p(u, f)`` [nats] with ``p_max`` the
largest density at a training point: 0 at the most typical posture, growing for rarer ones.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from armpose.errors import InvalidInputError
from armpose.solver.frames import to_model_torso

LOG_SPHERE = np.log(4.0 * np.pi)
KAPPA_GRID = (4.0, 8.0, 16.0)  # the fits on the six sources chose 4–16 (32 never)
DEFAULT_FLOOR = 0.02


def log_vmf_norm(kappa: float) -> float:
    """log of the vMF normaliser on S², ``κ / (4π sinh κ)``, stable for large κ."""
    return float(np.log(kappa) - np.log(2.0 * np.pi) - kappa - np.log1p(-np.exp(-2.0 * kappa)))


def directions(elbow_in_torso_m: np.ndarray, wrist_in_torso_m: np.ndarray, side: str = "right"):
    """Unit upper-arm and forearm directions (..., 3) in the model's torso frame from
    points in the arm's own torso frame (origin at the shoulder) [m]."""
    e = to_model_torso(np.asarray(elbow_in_torso_m, float), side)
    w = to_model_torso(np.asarray(wrist_in_torso_m, float), side)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = e / np.linalg.norm(e, axis=-1, keepdims=True)
        f = (w - e) / np.linalg.norm(w - e, axis=-1, keepdims=True)
    return u, f


# A reference direction no upper arm takes (medial and slightly down: the model's DH base
# z axis, through the torso), so the upper-arm frame below is never singular.
REFERENCE = np.array([-0.966, -0.259, 0.0]) / np.linalg.norm([-0.966, -0.259, 0.0])


def forearm_in_upper_arm(u: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The forearm direction (..., 3) in a frame carried by the upper arm: z = u, x = the
    :data:`REFERENCE` direction made orthogonal to u, y = z × x. Its polar angle is the
    elbow flexion and its azimuth the humeral rotation (up to a constant), so a kernel on
    it says "how bent, and which way" whatever the shoulder does."""
    x = REFERENCE - np.sum(REFERENCE * u, axis=-1, keepdims=True) * u
    with np.errstate(invalid="ignore", divide="ignore"):
        x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(u, x)
    return np.stack([np.sum(f * x, -1), np.sum(f * y, -1), np.sum(f * u, -1)], axis=-1)


def _logsumexp(a: np.ndarray, axis: int) -> np.ndarray:
    m = np.max(a, axis=axis, keepdims=True)
    return np.squeeze(m, axis) + np.log(np.sum(np.exp(a - m), axis=axis))


@dataclass
class PosturePrior:
    """The fitted density (see the module doc).

    Attributes:
        upper: (M, 3) training upper-arm directions; fore: (M, 3) forearm directions.
        log_weight: (M,) log kernel weights (they sum to 1).
        kappa_upper, kappa_fore: vMF concentrations (≈ 1 / angular bandwidth² [rad⁻²]).
        floor: weight ε of the uniform component.
        sources: names of the training sources.
        relative: ``fore`` (and the queries' f) are forearm directions in the upper arm's
            frame (:func:`forearm_in_upper_arm`) instead of the torso's.
    """

    upper: np.ndarray
    fore: np.ndarray
    log_weight: np.ndarray
    kappa_upper: float
    kappa_fore: float
    floor: float = DEFAULT_FLOOR
    sources: tuple[str, ...] = ()
    relative: bool = True

    @functools.cached_property
    def log_p_max(self) -> float:
        """log density at the most typical training posture [log 1/sr²]."""
        fore = self._world_fore() if self.relative else self.fore
        return float(np.max(self.log_density(self.upper, fore)))

    def _world_fore(self) -> np.ndarray:
        """The training forearm directions back in the torso frame (inverse of
        :func:`forearm_in_upper_arm`)."""
        u = self.upper
        x = REFERENCE - (u @ REFERENCE)[:, None] * u
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        y = np.cross(u, x)
        return self.fore[:, :1] * x + self.fore[:, 1:2] * y + self.fore[:, 2:] * u

    def log_density(self, u: np.ndarray, f: np.ndarray, chunk: int = 4096) -> np.ndarray:
        """log p(u, f) (...) for unit directions u, f (..., 3) [log 1/sr²]; NaN rows give NaN."""
        u, f = np.asarray(u, float), np.asarray(f, float)
        if self.relative:
            f = forearm_in_upper_arm(u, f)
        shape = np.broadcast_shapes(u.shape, f.shape)[:-1]
        uf = np.broadcast_to(u, shape + (3,)).reshape(-1, 3)
        ff = np.broadcast_to(f, shape + (3,)).reshape(-1, 3)
        out = np.full(uf.shape[0], np.nan)
        ok = np.isfinite(uf).all(axis=1) & np.isfinite(ff).all(axis=1)
        idx = np.flatnonzero(ok)
        const = log_vmf_norm(self.kappa_upper) + log_vmf_norm(self.kappa_fore)
        for a in range(0, idx.size, chunk):
            rows = idx[a:a + chunk]
            logits = (self.kappa_upper * (uf[rows] @ self.upper.T) + self.kappa_fore * (ff[rows] @ self.fore.T)
                      + self.log_weight)
            kde = _logsumexp(logits, axis=1) + const
            out[rows] = np.logaddexp(np.log1p(-self.floor) + kde, np.log(self.floor) - 2.0 * LOG_SPHERE)
        return out.reshape(shape)

    def cost(self, u: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Ranking cost ``log p_max − log p(u, f)`` [nats] (≈ 0 for the most typical postures)."""
        return self.log_p_max - self.log_density(u, f)

    @classmethod
    def fit(cls, samples: dict[str, tuple[np.ndarray, np.ndarray]], max_points: int = 3000,
            kappas: tuple[float, ...] = KAPPA_GRID, floor: float = DEFAULT_FLOOR,
            max_held_out: int = 600, relative: bool = True) -> "PosturePrior":
        """Fit to ``{source: (u (K, 3), f (K, 3))}`` directions of real postures.

        At most ``max_points`` kernels in all (an equal share per source, evenly spaced in
        time). (κ_u, κ_f) from ``kappas`` maximise the mean log-likelihood of each source
        under the prior fitted to the others (with one source: of every second frame under
        the rest), on at most ``max_held_out`` evenly spaced postures per source.
        """
        clean = {}
        for name, (u, f) in samples.items():
            ok = np.isfinite(u).all(axis=1) & np.isfinite(f).all(axis=1)
            if ok.sum() < 10:
                raise InvalidInputError("samples", f"source {name!r} has {int(ok.sum())} usable postures (< 10)")
            clean[name] = (u[ok], f[ok])
        if not clean:
            raise InvalidInputError("samples", "no training source")
        share = max(max_points // len(clean), 1)

        def pack(names):
            us, fs, ws = [], [], []
            for name in names:
                u, f = clean[name]
                pick = np.unique(np.linspace(0, len(u) - 1, min(share, len(u))).round().astype(int))
                us.append(u[pick]), fs.append(f[pick]), ws.append(np.full(len(pick), 1.0 / len(pick)))
            w = np.concatenate(ws)
            u, f = np.concatenate(us), np.concatenate(fs)
            return u, (forearm_in_upper_arm(u, f) if relative else f), np.log(w / w.sum())

        names = sorted(clean)
        best, best_ll = (kappas[0], kappas[0]), -np.inf
        for ku in kappas:
            for kf in kappas:
                lls = []
                if len(names) > 1:
                    for held in names:
                        trained = cls(*pack([n for n in names if n != held]), ku, kf, floor, relative=relative)
                        u, f = clean[held]
                        every = max(len(u) // max_held_out, 1)
                        lls.append(np.mean(trained.log_density(u[::every], f[::every])))
                else:
                    u, f = clean[names[0]]
                    fr = forearm_in_upper_arm(u[::2], f[::2]) if relative else f[::2]
                    trained = cls(u[::2], fr, np.full(len(u[::2]), -np.log(len(u[::2]))), ku, kf, floor,
                                  relative=relative)
                    lls.append(np.mean(trained.log_density(u[1::2], f[1::2])))
                if np.mean(lls) > best_ll:
                    best, best_ll = (ku, kf), float(np.mean(lls))
        return cls(*pack(names), best[0], best[1], floor, tuple(names), relative)

    def with_postures(self, u: np.ndarray, f: np.ndarray, weight: float) -> "PosturePrior":
        """This prior mixed with kernels (same bandwidths) at the postures ``u``, ``f``
        (K, 3) (torso-frame directions, as :meth:`log_density` takes them):
        ``(1 − weight) · self + weight · KDE(u, f)``, the floor unchanged. Rows with NaN are
        dropped; with none left the prior is returned as it is."""
        u, f = np.asarray(u, float), np.asarray(f, float)
        ok = np.isfinite(u).all(axis=1) & np.isfinite(f).all(axis=1)
        if not ok.any() or weight <= 0.0:
            return self
        if not 0.0 < weight < 1.0:
            raise InvalidInputError("weight", f"must be in [0, 1), got {weight}")
        u, f = u[ok], f[ok]
        fore = forearm_in_upper_arm(u, f) if self.relative else f
        log_w = np.concatenate([self.log_weight + np.log1p(-weight), np.full(len(u), np.log(weight / len(u)))])
        return PosturePrior(np.concatenate([self.upper, u]), np.concatenate([self.fore, fore]), log_w,
                            self.kappa_upper, self.kappa_fore, self.floor, self.sources + ("sequence",),
                            self.relative)

    def save(self, path: str | Path) -> None:
        """Write as ``.npz`` (float32 directions)."""
        np.savez_compressed(path, upper=self.upper.astype(np.float32), fore=self.fore.astype(np.float32),
                            log_weight=self.log_weight, kappas=np.array([self.kappa_upper, self.kappa_fore]),
                            floor=np.array(self.floor), sources=np.array(list(self.sources)),
                            relative=np.array(self.relative))

    @classmethod
    def load(cls, path: str | Path) -> "PosturePrior":
        """Read a prior written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            return cls(z["upper"].astype(float), z["fore"].astype(float), z["log_weight"].astype(float),
                       float(z["kappas"][0]), float(z["kappas"][1]), float(z["floor"]),
                       tuple(str(s) for s in z["sources"]), bool(z["relative"]))


@functools.lru_cache(maxsize=1)
def default_prior() -> PosturePrior:
    """The prior shipped with ArmPose: fitted to every committed real-motion trial
    (package data written by ``tools/fit_prior.py``)."""
    with resources.as_file(resources.files("armpose.prior") / "data" / "posture_prior.npz") as path:
        return PosturePrior.load(path)
