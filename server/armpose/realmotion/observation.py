"""A seeded, detector-like observation of a real-motion trial by one virtual camera.

What a 2D pose estimator gives and a monocular pipeline knows, made from the true joint
centres (docs/REAL_MOTION.md lists the defaults and why):

1. keypoint = the joint centre plus a slowly varying 3D offset (each axis an
   Ornstein–Uhlenbeck process, std ``offset_sd_m`` per joint, correlation time
   ``offset_tau_s``): a keypoint sits on the visible surface, not on the joint centre;
2. projected with the camera, plus i.i.d. Gaussian noise ``pixel_sigma_px`` per coordinate;
3. outliers: with probability ``outlier_rate`` per keypoint and frame, a jump of
   ``outlier_px`` in a random direction (the detector is still confident);
4. dropouts: runs (start probability ``dropout_rate`` per keypoint and frame, lengths
   ``dropout_frames``) with confidence below ``min_confidence``, and any keypoint outside
   the image;
5. left/right swaps: runs (``swap_rate``, ``swap_frames``) where the two arms' labels
   (shoulder, elbow, wrist) are exchanged;
6. the scene a pipeline is given: segment lengths = the true ones + N(0,
   ``length_error_sd_m``) (per trial and side), shoulder = the true centre + a constant
   N(0, ``shoulder_bias_sd_m``) bias + an OU drift (std ``shoulder_drift_sd_m``, time
   ``offset_tau_s``); the torso rotation exactly (true R_camera_body).

The random streams are drawn in a fixed order from ``numpy.random.default_rng(seed)``:
the same (trial, setup, model, seed) always gives the same observation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from armpose.body2d import BodyTrack
from armpose.camera import Camera
from armpose.solver.inputs import BatchInput
from armpose.realmotion.cameras import CameraSetup, place_camera
from armpose.realmotion.sources import SIDES
from armpose.realmotion.trial import MotionTrial

KEYPOINT_JOINTS = ("shoulder", "elbow", "wrist", "hip")
TRACK_JOINTS = tuple(f"{s}_{j}" for j in KEYPOINT_JOINTS for s in ("left", "right"))
ARM_JOINTS = ("shoulder", "elbow", "wrist")


@dataclass(frozen=True)
class ObservationModel:
    """Parameters of :func:`observe` (lengths [m], pixels [px], times [s])."""

    pixel_sigma_px: float = 5.0
    offset_sd_m: dict = field(default_factory=lambda: {"shoulder": 0.012, "elbow": 0.012, "wrist": 0.009,
                                                       "hip": 0.02})
    offset_tau_s: float = 1.0
    outlier_rate: float = 0.01
    outlier_px: tuple[float, float] = (30.0, 120.0)
    dropout_rate: float = 0.004
    dropout_frames: tuple[int, int] = (1, 10)
    min_confidence: float = 0.05
    swap_rate: float = 0.002
    swap_frames: tuple[int, int] = (1, 4)
    length_error_sd_m: float = 0.007
    shoulder_bias_sd_m: float = 0.01
    shoulder_drift_sd_m: float = 0.005


@dataclass
class ArmScene:
    """One arm in the camera frame: the truth, and what a pipeline is given.

    Attributes:
        available: (N,) the trial knows this arm in this frame.
        shoulder_in_camera_m, elbow_in_camera_m, wrist_in_camera_m: (N, 3) true centres [m].
        upper_arm_m, forearm_m: true lengths [m] (rigid over the trial).
        given_shoulder_in_camera_m: (N, 3) the shoulder as given (with its errors) [m].
        given_upper_arm_m, given_forearm_m: the lengths as given [m].
    """

    available: np.ndarray
    shoulder_in_camera_m: np.ndarray
    elbow_in_camera_m: np.ndarray
    wrist_in_camera_m: np.ndarray
    upper_arm_m: float
    forearm_m: float
    given_shoulder_in_camera_m: np.ndarray
    given_upper_arm_m: float
    given_forearm_m: float


@dataclass
class Observation:
    """A trial seen by one virtual camera.

    Attributes:
        trial: the trial's name; setup: the camera setup; seed; model.
        camera: intrinsics; R_camera_world (3, 3), t_camera_world_m (3,).
        timestamps_s: (N,) [s].
        track: whole-body 2D keypoints (shoulders, elbows, wrists, hips) with confidences.
        R_camera_body: (N, 3, 3) true body axes in the camera (per frame).
        arms: ``{side: ArmScene}`` for the sides the trial has.
        swapped: (N,) frames whose arm labels are exchanged; outlier, dropout: (N, 8) per
            track joint (:data:`TRACK_JOINTS` order, before the swaps).
        keypoint_offset_m: (N, 8, 3) keypoint − joint centre, world frame [m].
    """

    trial: str
    setup: CameraSetup
    seed: int
    model: ObservationModel
    camera: Camera
    R_camera_world: np.ndarray
    t_camera_world_m: np.ndarray
    timestamps_s: np.ndarray
    track: BodyTrack
    R_camera_body: np.ndarray
    arms: dict[str, ArmScene]
    swapped: np.ndarray
    outlier: np.ndarray
    dropout: np.ndarray
    keypoint_offset_m: np.ndarray

    @property
    def calibrated_camera(self) -> SimpleNamespace:
        """The camera in the shape of ``armpose.calibration``'s ``CalibratedCamera``
        (``.camera``, ``.R_camera_world``, ``.t_camera_world_m``)."""
        return SimpleNamespace(camera=self.camera, R_camera_world=self.R_camera_world,
                               t_camera_world_m=self.t_camera_world_m)

    def batch_input(self, side: str, shoulder_in_camera_m: np.ndarray | None = None,
                    lengths_m: tuple[float, float] | None = None,
                    R_camera_body: np.ndarray | None = None) -> BatchInput:
        """The solver's input for one arm from the track's keypoints (as labelled, swaps
        included) and the given scene, or the scene passed in (e.g. an estimate).
        Frames without the keypoints get confidence 0 (the solver skips them)."""
        arm = self.arms[side]
        elbow, wrist = self.track.point(f"{side}_elbow"), self.track.point(f"{side}_wrist")
        conf_e, conf_w = self.track.score(f"{side}_elbow"), self.track.score(f"{side}_wrist")
        shoulder = arm.given_shoulder_in_camera_m if shoulder_in_camera_m is None else shoulder_in_camera_m
        l1, l2 = (arm.given_upper_arm_m, arm.given_forearm_m) if lengths_m is None else lengths_m
        rot = self.R_camera_body if R_camera_body is None else R_camera_body
        ok = np.isfinite(elbow).all(1) & np.isfinite(wrist).all(1) & np.isfinite(shoulder).all(1)
        ok &= np.isfinite(rot).all(axis=(1, 2))
        zero = np.zeros(2)
        return BatchInput.build(
            self.camera, np.where(ok[:, None], elbow, zero), np.where(ok[:, None], wrist, zero),
            np.where(ok[:, None], shoulder, [0.0, 0.0, 1.0]), l1, l2,
            np.where(ok[:, None, None], rot, np.eye(3)), np.where(ok, conf_e, 0.0), np.where(ok, conf_w, 0.0), side)


def arm_events(obs: "Observation", side: str) -> np.ndarray:
    """(N,) frames whose observation of the ``side`` arm is itself wrong: its elbow or wrist
    keypoint (as labelled) is an outlier, or the arm labels are swapped."""
    own = obs.outlier[:, [TRACK_JOINTS.index(f"{side}_{j}") for j in ("elbow", "wrist")]].any(axis=1)
    return obs.swapped | own


def _ou(rng: np.random.Generator, dt_s: np.ndarray, sd: float, tau_s: float, shape: tuple) -> np.ndarray:
    """Ornstein–Uhlenbeck samples (N, *shape): stationary std ``sd``, correlation time ``tau_s``."""
    n = dt_s.shape[0] + 1
    eps = rng.standard_normal((n, *shape))
    out = np.empty((n, *shape))
    out[0] = sd * eps[0]
    a = np.exp(-dt_s / tau_s)
    for i in range(1, n):
        out[i] = a[i - 1] * out[i - 1] + np.sqrt(1.0 - a[i - 1] ** 2) * sd * eps[i]
    return out


def _runs(rng: np.random.Generator, n: int, rate: float, lengths: tuple[int, int], shape: tuple = ()) -> np.ndarray:
    """(N, *shape) bool: runs starting with probability ``rate`` per frame, of uniform length."""
    starts = rng.random((n, *shape)) < rate
    span = rng.integers(lengths[0], lengths[1] + 1, size=(n, *shape))
    out = np.zeros((n, *shape), bool)
    for idx in zip(*np.nonzero(starts)):
        out[(slice(idx[0], idx[0] + span[idx]),) + tuple(idx[1:])] = True
    return out


def _to_camera(R: np.ndarray, t: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ R.T + t


def observation_seed(seed: int, viewpoint: str, setup: int, pixel_sigma_px: float) -> int:
    """The noise seed of one benchmark case: independent draws for every (seed, viewpoint,
    setup, σ). (The benchmark once used ``seed + 1000 · setup + 10 σ``: the viewpoints
    repeated the same given-length and shoulder errors, and the tuning seed 1000's setup 0
    drew the reported seed 0's setup 1 noise.)"""
    words = [seed, sum(ord(c) << (8 * i) for i, c in enumerate(viewpoint)), setup, int(round(10 * pixel_sigma_px))]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def observe(trial: MotionTrial, camera_setup: CameraSetup, seed: int,
            model: ObservationModel = ObservationModel()) -> Observation:
    """Observe ``trial`` with the virtual camera of ``camera_setup`` (see the module doc)."""
    rng = np.random.default_rng(seed)
    camera, R, t = place_camera(trial, camera_setup)
    n = trial.n
    dt = np.maximum(np.diff(trial.time_s), 1e-6)
    J = len(TRACK_JOINTS)
    offsets = np.stack([_ou(rng, dt, model.offset_sd_m[name.split("_", 1)[1]], model.offset_tau_s, (3,))
                        for name in TRACK_JOINTS], axis=1)                                   # (N, J, 3)
    world = np.stack([trial.point(*name.split("_", 1)) for name in TRACK_JOINTS], axis=1)  # (N, J, 3)
    cam = _to_camera(R, t, world + offsets)
    with np.errstate(invalid="ignore", divide="ignore"):
        px = camera.project(cam)
    px = px + model.pixel_sigma_px * rng.standard_normal((n, J, 2))
    outlier = rng.random((n, J)) < model.outlier_rate
    angle = rng.uniform(0, 2 * np.pi, (n, J))
    jump = rng.uniform(*model.outlier_px, (n, J))
    px += outlier[..., None] * jump[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    confidence = np.clip(rng.beta(8.0, 2.0, (n, J)), model.min_confidence * 2, 1.0)
    confidence = np.where(outlier, rng.uniform(0.3, 0.9, (n, J)), confidence)
    dropout = _runs(rng, n, model.dropout_rate, model.dropout_frames, (J,))
    confidence = np.where(dropout, rng.uniform(0.0, model.min_confidence, (n, J)), confidence)
    width, height = camera_setup.image_px
    with np.errstate(invalid="ignore"):
        inside = (cam[..., 2] > 0) & (px[..., 0] >= 0) & (px[..., 0] < width) & (px[..., 1] >= 0) & (px[..., 1] < height)
    absent = ~inside | ~np.isfinite(px).all(axis=-1)
    px[absent] = np.nan
    confidence[absent] = 0.0
    swapped = _runs(rng, n, model.swap_rate, model.swap_frames)
    for j_arm in ARM_JOINTS:  # exchange the labels of the two arms
        a, b = TRACK_JOINTS.index(f"left_{j_arm}"), TRACK_JOINTS.index(f"right_{j_arm}")
        for arr in (px, confidence):
            arr[swapped, a], arr[swapped, b] = arr[swapped, b].copy(), arr[swapped, a].copy()
    track = BodyTrack(joints=TRACK_JOINTS, points_px=px, confidence=confidence, frame_index=np.arange(n),
                      timestamps_s=trial.time_s.copy(), image_size_px=(width, height), skeleton="realmotion",
                      source=f"{trial.name}@{camera_setup.viewpoint}{camera_setup.yaw_deg:+.0f}deg/seed{seed}")
    R_camera_body = np.einsum("ij,njk->nik", R, trial.R_world_body)
    arms = {}
    for side in SIDES:
        if side not in trial.arms:
            continue
        ok = trial.available(side)
        sh, el, wr = (_to_camera(R, t, trial.point(side, j)) for j in ARM_JOINTS)
        l1, l2 = (float(np.nanmedian(v)) for v in trial.lengths_m(side))
        bias = model.shoulder_bias_sd_m * rng.standard_normal(3)
        drift = _ou(rng, dt, model.shoulder_drift_sd_m, model.offset_tau_s, (3,))
        given_l1 = l1 + model.length_error_sd_m * rng.standard_normal()
        given_l2 = l2 + model.length_error_sd_m * rng.standard_normal()
        arms[side] = ArmScene(ok, sh, el, wr, l1, l2, sh + bias + drift, given_l1, given_l2)
    return Observation(trial.name, camera_setup, seed, model, camera, R, t, trial.time_s.copy(), track,
                       R_camera_body, arms, swapped, outlier, dropout, offsets)
