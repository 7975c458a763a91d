"""``run_track``: whole-body 2D keypoints → scene → candidates per arm → Viterbi.

The library call behind ``armpose track`` (docs/TRACK.md), reused by ``armpose corpus``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from armpose.api import ArmPose
from armpose.body2d import BodyTrack
from armpose.errors import InvalidInputError
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.scene import SceneEstimate, SceneHints, camera_geometry, estimate_scene
from armpose.scene.types import SIDES
from armpose.prior.rankings import apply_ranking, check_ranking
from armpose.sequence import METHODS, decode
from armpose.solver.solution import BatchSolution
from armpose.track.reasons import frame_reasons


@dataclass(frozen=True)
class TrackOptions:
    """What ``run_track`` does.

    Attributes:
        hints: what is known of the scene (:class:`armpose.scene.SceneHints`).
        sides: the arms to solve, of ``("right", "left")``.
        method: the sequence decoder (``"viterbi"``, ``"greedy"`` or ``"single"``).
        ranking: how candidates are scored before decoding (armpose.prior.rankings:
            ``"adapted"``, ``"prior"`` or the paper's ``"comfort"``).
        pixel_sigma_px: keypoint noise for the solver [px]; None: the scene's estimate
            (at least 1 px).
        min_confidence: keypoints below it are not solved (LOW_CONFIDENCE) [0, 1].
        model: arm model file, or None for the embedded one.
        progress: show a tqdm progress bar on stderr.
    """

    hints: SceneHints = field(default_factory=SceneHints)
    sides: tuple[str, ...] = SIDES
    method: str = "viterbi"
    ranking: str = "adapted"
    pixel_sigma_px: float | None = None
    min_confidence: float = 0.05
    model: str | None = None
    progress: bool = False

    def validate(self) -> None:
        """Raise :class:`InvalidInputError` naming the bad option."""
        if not self.sides or any(s not in SIDES for s in self.sides):
            raise InvalidInputError("options.sides", f"must be a non-empty subset of {SIDES}, got {self.sides!r}")
        if self.method not in METHODS:
            raise InvalidInputError("options.method", f"must be one of {METHODS}, got {self.method!r}")
        check_ranking(self.ranking, "options.ranking")
        if self.pixel_sigma_px is not None and not (np.isfinite(self.pixel_sigma_px) and self.pixel_sigma_px > 0):
            raise InvalidInputError("options.pixel_sigma_px", f"must be > 0, got {self.pixel_sigma_px!r}")
        if not 0 <= self.min_confidence <= 1:
            raise InvalidInputError("options.min_confidence", f"must be in [0, 1], got {self.min_confidence!r}")


@dataclass
class ArmTrack:
    """One arm's answer over the sequence.

    Attributes:
        input: the solver input built from the scene.
        solution: every candidate of every frame.
        chosen: (N,) the decoder's slot per frame, -1 where none.
        reasons: (N,) why a frame has no chosen posture ("" where it has one).
    """

    input: BatchInput
    solution: BatchSolution
    chosen: np.ndarray
    reasons: list[str]

    def chosen_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, 3) elbow and wrist of the chosen candidates [m] (NaN where none), and
        (N, 4) their joint angles [rad]."""
        n = self.solution.n
        rows, ok = np.arange(n), self.chosen >= 0
        slot = np.where(ok, self.chosen, 0)
        pick = lambda a: np.where(ok[:, None], a[rows, slot], np.nan)  # noqa: E731
        return (pick(self.solution.elbow_in_camera_m), pick(self.solution.wrist_in_camera_m),
                pick(self.solution.joint_angles_rad))


@dataclass
class TrackResult:
    """What ``run_track`` returns.

    Attributes:
        scene: the scene estimate.
        arms: side -> :class:`ArmTrack`.
        timestamps_s: (N,) [s]; frame_index: (N,) source frame numbers.
        options: the options used (with the solver's σ filled in).
        camera: the camera geometry (intrinsics and optional extrinsics).
    """

    scene: SceneEstimate
    arms: dict[str, ArmTrack]
    timestamps_s: np.ndarray
    frame_index: np.ndarray
    options: TrackOptions
    camera: object


def arm_input(scene: SceneEstimate, side: str, camera) -> BatchInput:
    """The solver input of one arm from a scene estimate: its corrected keypoints, the
    estimated shoulder per frame, lengths and torso rotation. Absent keypoints become
    confidence 0 (the solver marks the frame LOW_CONFIDENCE; the decoders bridge it)."""
    track = scene.track
    elbow, wrist = track.point(f"{side}_elbow"), track.point(f"{side}_wrist")
    ce, cw = track.score(f"{side}_elbow"), track.score(f"{side}_wrist")
    ok_e, ok_w = np.isfinite(elbow).all(1), np.isfinite(wrist).all(1)
    lengths = scene.lengths[side]
    if not (np.isfinite(lengths.upper_arm_m) and np.isfinite(lengths.forearm_m)):
        raise InvalidInputError(f"lengths.{side}", f"{track.source}: no length estimate ({lengths.method}); "
                                "give a profile or lengths")
    return BatchInput.build(camera, np.where(ok_e[:, None], elbow, 0.0), np.where(ok_w[:, None], wrist, 0.0),
                            scene.shoulder_in_camera_m[side], lengths.upper_arm_m, lengths.forearm_m,
                            R_camera_body=scene.R_camera_body, elbow_confidence=np.where(ok_e, np.clip(ce, 0, 1), 0.0),
                            wrist_confidence=np.where(ok_w, np.clip(cw, 0, 1), 0.0), side=side)


def _timestamps(track: BodyTrack, fps: float) -> np.ndarray:
    if track.timestamps_s is not None:
        return track.timestamps_s
    return (track.frame_index - track.frame_index[0]) / fps


def run_track(track: BodyTrack, calibrated_camera, options: TrackOptions | None = None,
              solver: ArmPose | None = None) -> TrackResult:
    """Scene estimation, then each arm solved and decoded over the sequence.

    ``solver``: an :class:`armpose.api.ArmPose` to reuse (a server holds one); default one
    built from ``options.model``.

    Raises:
        InvalidInputError: naming the field (track, options, hints, …).
    """
    options = options or TrackOptions()
    options.validate()
    geometry = camera_geometry(calibrated_camera)
    scene = estimate_scene(track, geometry, options.hints)
    sigma = options.pixel_sigma_px or max(1.0, scene.pixel_sigma_px)
    solver = solver or ArmPose(options.model)
    solve_options = SolveOptions(pixel_sigma_px=sigma, keep_wrist_misses=True, covariance=True,
                                 min_confidence=options.min_confidence)
    times = _timestamps(scene.track, options.hints.fps)
    arms = {}
    bar = None
    if options.progress:
        from tqdm import tqdm

        bar = tqdm(total=len(options.sides), desc="armpose track", unit="arm")
    for side in options.sides:
        inp = arm_input(scene, side, geometry.camera)
        solution = solver.solve_arrays(inp, solve_options)
        solution, weights = apply_ranking(solver.spec, solution, inp, solve_options, options.ranking)
        chosen = decode(solver.spec, solution, times, options.method, weights)
        arms[side] = ArmTrack(inp, solution, chosen, frame_reasons(inp, solution, chosen, solve_options))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return TrackResult(scene, arms, times, scene.track.frame_index, replace(options, pixel_sigma_px=sigma), geometry)
