"""A real-motion trial: joint centres of both arms, the torso frame, timestamps.

Stored as one ``<name>.npz`` per trial (float32 points, float64 times, a JSON ``meta``
string), loadable with numpy alone. Redistributable trials live in
``benchmarks/data/real_motion/``; others are built by ``tools/build_real_motion.py`` into
a directory named by ``$ARMPOSE_REAL_MOTION_DIR`` (or passed as ``data_dir``).

Convention:
    World = the laboratory frame of the source [m]. ``R_world_body`` (N, 3, 3) has the
    body axes as columns (the person's right, up, backwards). An arm's own torso frame
    (SPEC §2: x lateral, y up) is the body frame for the right arm and the body frame
    turned by π about y for the left (``armpose.solver.frames.R_TORSO_BODY_LEFT``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armpose.solver.frames import R_TORSO_BODY_LEFT as LEFT_ARM_FROM_BODY
from armpose.errors import InvalidInputError
from armpose.model.spec import ArmModelSpec
from armpose.solver.posture import PostureAngles, joint_angles
from armpose.realmotion.sources import JOINTS, SIDES

ENV_DIR = "ARMPOSE_REAL_MOTION_DIR"
COMMITTED_DIR = Path(__file__).resolve().parents[3] / "benchmarks" / "data" / "real_motion"


@dataclass
class MotionTrial:
    """One trial.

    Attributes:
        name: trial id (e.g. ``"kst_tennis_serve"``).
        time_s: (N,) timestamps [s].
        R_world_body: (N, 3, 3) body axes in the world.
        points_m: ``{(side, joint): (N, 3)}`` world positions [m] of the shoulder (centre),
            elbow, wrist and hip keypoint of each side, NaN where unknown.
        meta: source, repository, commit, licence, rate, notes.
    """

    name: str
    time_s: np.ndarray
    R_world_body: np.ndarray
    points_m: dict[tuple[str, str], np.ndarray]
    meta: dict

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.time_s.shape[0])

    @property
    def source(self) -> str:
        """Source id (``meta['source']``)."""
        return str(self.meta.get("source", self.name))

    @property
    def arms(self) -> tuple[str, ...]:
        """Sides with any frame where shoulder, elbow and wrist are known."""
        return tuple(s for s in SIDES if self.available(s).any())

    def point(self, side: str, joint: str) -> np.ndarray:
        """(N, 3) world positions of ``joint`` of ``side`` [m]."""
        try:
            return self.points_m[(side, joint)]
        except KeyError:
            raise InvalidInputError("joint", f"{self.name}: no {side} {joint}") from None

    def available(self, side: str) -> np.ndarray:
        """(N,) frames where the arm's three joint centres and the torso frame are known."""
        ok = np.isfinite(self.R_world_body).all(axis=(1, 2))
        for joint in ("shoulder", "elbow", "wrist"):
            ok &= np.isfinite(self.point(side, joint)).all(axis=1)
        return ok

    def lengths_m(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """(N,) upper-arm and forearm lengths [m] per frame (NaN where unavailable)."""
        sh, el, wr = (self.point(side, j) for j in ("shoulder", "elbow", "wrist"))
        return np.linalg.norm(el - sh, axis=1), np.linalg.norm(wr - el, axis=1)

    def arm_in_torso_m(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and wrist (N, 3) in the arm's own torso frame, origin at the shoulder [m]."""
        sh = self.point(side, "shoulder")
        body_from_world = np.swapaxes(self.R_world_body, 1, 2)
        elbow = np.einsum("nij,nj->ni", body_from_world, self.point(side, "elbow") - sh)
        wrist = np.einsum("nij,nj->ni", body_from_world, self.point(side, "wrist") - sh)
        if side == "left":
            elbow, wrist = elbow @ LEFT_ARM_FROM_BODY.T, wrist @ LEFT_ARM_FROM_BODY.T
        return elbow, wrist

    def joint_angles(self, spec: ArmModelSpec, side: str) -> PostureAngles:
        """True joint angles per frame through the product's posture IK
        (:func:`armpose.posture.joint_angles`); rows of unavailable frames are NaN."""
        elbow, wrist = self.arm_in_torso_m(side)
        ok = self.available(side)
        safe_e = np.where(ok[:, None], elbow, [0.0, -0.3, 0.0])
        safe_w = np.where(ok[:, None], wrist, [0.0, -0.3, -0.25])
        angles = joint_angles(spec, safe_e, safe_w, side=side)
        angles.q = np.where(ok[:, None], angles.q, np.nan)
        return angles


def save_trial(path: str | Path, name: str, time_s: np.ndarray, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write a trial as ``.npz`` (points float32; ``arrays`` in the layout of
    :mod:`armpose.realmotion.sources`)."""
    payload = {"time_s": np.asarray(time_s, dtype=np.float64), "meta": np.array(json.dumps(meta | {"name": name}))}
    payload |= {k: np.asarray(v, dtype=np.float32) for k, v in arrays.items()}
    np.savez_compressed(path, **payload)


def trial_dirs(data_dir: str | Path | None = None) -> list[Path]:
    """Directories searched for trials, in order: ``data_dir``, ``$ARMPOSE_REAL_MOTION_DIR``,
    the committed ``benchmarks/data/real_motion``."""
    dirs = [Path(d) for d in (data_dir, os.environ.get(ENV_DIR)) if d]
    return dirs + [COMMITTED_DIR]


def list_trials(data_dir: str | Path | None = None) -> list[str]:
    """Names of every trial found in :func:`trial_dirs`."""
    names = {p.stem for d in trial_dirs(data_dir) if d.is_dir() for p in d.glob("*.npz")}
    return sorted(names)


def load_trial(name: str, data_dir: str | Path | None = None) -> MotionTrial:
    """Load trial ``name`` (see :func:`list_trials`); raises naming where it looked."""
    for d in trial_dirs(data_dir):
        path = d / f"{name}.npz"
        if path.is_file():
            break
    else:
        where = ", ".join(str(d) for d in trial_dirs(data_dir))
        raise InvalidInputError("trial", f"no trial {name!r} in {where} (build it: tools/build_real_motion.py)")
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        points = {(s, j): z[f"{s}_{j}_m"].astype(np.float64) for s in SIDES for j in JOINTS}
        return MotionTrial(name, z["time_s"].astype(np.float64), z["R_world_body"].astype(np.float64), points, meta)
