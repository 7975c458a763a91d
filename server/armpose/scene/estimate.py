"""``estimate_scene``: the scene of a whole-body 2D track (docs/TRACK.md).

Steps: left/right swaps corrected (:mod:`armpose.scene.swaps`) → keypoint noise from the
track's jitter (or the hint) → torso axes per frame (:mod:`armpose.scene.torso`) →
shoulder centres from the chosen depth estimator (:mod:`armpose.scene.scale`) → segment
lengths over the sequence (:mod:`armpose.scene.lengths`), unless given → uncertainty by
Monte Carlo: :data:`REPLICAS` copies of the track with Gaussian noise of the keypoint σ
go through the same torso and depth steps (the yaw sign held at the nominal choice; the
chance that it is wrong is added as ``P(wrong) · (2ψ)²``).
"""

from __future__ import annotations

import numpy as np

from armpose.body2d import BodyTrack
from armpose.errors import InvalidInputError
from armpose.scene.arm_evidence import best_costs, sign_llr
from armpose.scene.lengths import estimate_arm_lengths
from armpose.scene.profile import SubjectProfile
from armpose.scene.scale import choose_scale, metric_dimensions, place_shoulders
from armpose.scene.smooth import jitter_sigma_px
from armpose.scene.swaps import correct_swaps
from armpose.scene.torso import FACING_RATIO_PRIOR, TorsoFit, fit_torso, observe
from armpose.scene.types import SIDES, ArmLengths, CameraGeometry, SceneEstimate, SceneHints, camera_geometry

REPLICAS = 16
#: The shoulders' depth is smoothed over this many times ``hints.smoothing_s`` (a person's
#: distance changes slowly; the depth from body proportions jitters with the torso's
#: bending, ±10 % frame to frame in a tennis serve).
DEPTH_SMOOTHING_FACTOR = 5.0
TORSO_JOINTS = ("right_shoulder", "left_shoulder", "right_hip", "left_hip", "mid_hip", "nose")


def _check_track(track: BodyTrack) -> None:
    if not isinstance(track, BodyTrack):
        raise InvalidInputError("track", f"must be an armpose.body2d.BodyTrack, got {type(track).__name__}")
    if track.n < 2:
        raise InvalidInputError("track", f"{track.source}: needs at least 2 frames, got {track.n}")
    for joint in ("right_shoulder", "left_shoulder"):
        if not track.has(joint):
            raise InvalidInputError("track.joints", f"{track.source}: the torso needs both shoulders; no {joint}")
    if not (track.has("mid_hip") or (track.has("right_hip") and track.has("left_hip"))):
        raise InvalidInputError("track.joints", f"{track.source}: the torso needs both hips or mid_hip")
    both = np.minimum(track.score("right_shoulder"), track.score("left_shoulder"))
    if not (both > 0).any():
        raise InvalidInputError("track.confidence", f"{track.source}: no frame has both shoulders")


def _fps(track: BodyTrack, hints: SceneHints) -> float:
    if track.timestamps_s is not None and track.n > 1:
        step = np.diff(track.timestamps_s)
        if np.all(step > 0):
            return float(1.0 / np.median(step))
    return hints.fps


def _load_profile(hints: SceneHints) -> SubjectProfile | None:
    if hints.profile is None or isinstance(hints.profile, SubjectProfile):
        return hints.profile
    return SubjectProfile.load(hints.profile)


def _has_arm(track: BodyTrack, side: str) -> bool:
    return all(track.has(f"{side}_{j}") for j in ("shoulder", "elbow", "wrist"))


def _torso_pass(geometry: CameraGeometry, pixels: np.ndarray, track: BodyTrack, hints: SceneHints,
                sigma_frames: float, up: np.ndarray | None, ratio_ref, sigma_px: float, fps: float,
                fixed_sign=None, extra_llr=None) -> TorsoFit:
    """The torso fit of ``pixels`` (..., N, J, 2) (the track's own, or noisy replicas)."""
    cam = geometry.camera
    rays = {j: cam.pixels_to_rays(pixels[..., track.joints.index(j), :]) for j in TORSO_JOINTS if track.has(j)}
    weights = {j: track.score(j) for j in rays}
    obs = observe(rays, weights)
    return fit_torso(obs, sigma_frames, up, ratio_ref, sigma_px / cam.fx_px, 1.0 / fps, fixed_sign, extra_llr)


def _rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (np.einsum("...ij,...ij->...", a, b) - 1.0) / 2.0
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def estimate_scene(track: BodyTrack, calibrated_camera, hints: SceneHints | None = None,
                   rng: np.random.Generator | None = None) -> SceneEstimate:
    """Shoulders, lengths, torso orientation and swaps of ``track`` (docs/TRACK.md).

    Args:
        track: one person's whole-body keypoints (both shoulders and the hips needed).
        calibrated_camera: an :class:`armpose.camera.Camera`, or a calibration with
            ``.camera`` and optional ``.R_camera_world`` / ``.t_camera_world_m``.
        hints: what is known (:class:`SceneHints`); default none (an assumed height).
        rng: for the Monte-Carlo replicas and the bootstrap (default seeded: the same
            input gives the same estimate).

    Raises:
        InvalidInputError: naming the field (``track.joints``, ``hints.height_m``, …).
    """
    hints = hints or SceneHints()
    hints.validate()
    _check_track(track)
    geometry = camera_geometry(calibrated_camera)
    rng = rng or np.random.default_rng(0)
    profile = _load_profile(hints)
    fixed, swapped = correct_swaps(track)
    torso_cols = [fixed.joints.index(j) for j in TORSO_JOINTS if fixed.has(j)]
    sigma_px = hints.pixel_sigma_px or jitter_sigma_px(fixed.points_px[:, torso_cols], fixed.confidence[:, torso_cols])
    fps = _fps(fixed, hints)
    sigma_frames = hints.smoothing_s * fps
    up, up_text = None, "none: no lean towards the camera"
    if hints.up_in_camera is not None:
        up, up_text = np.asarray(hints.up_in_camera, float), "gravity hint (up_in_camera)"
    elif geometry.has_extrinsics:
        up, up_text = geometry.R_camera_world @ np.asarray(hints.up_in_world, float), "extrinsics (up_in_world)"
    ratio_ref, ratio_text = None, "sequence 95th percentile (the subject faces the camera at some point)"
    if profile is not None and profile.shoulder_width_m and profile.torso_height_m:
        hip = profile.hip_width_m or 0.72 * profile.shoulder_width_m
        ratio_ref = np.array([profile.shoulder_width_m, hip]) / profile.torso_height_m
        ratio_text = "profile widths / torso height"
    fit = _torso_pass(geometry, fixed.points_px, fixed, hints, sigma_frames, up, ratio_ref, sigma_px, fps)
    if ratio_ref is None and fit.ratio_ref[0] == FACING_RATIO_PRIOR:
        ratio_text = f"anthropometric {FACING_RATIO_PRIOR} (the sequence's own was more than 20 % off)"
    choice = choose_scale(hints, profile, geometry)
    depth_sigma = DEPTH_SMOOTHING_FACTOR * sigma_frames
    shoulders = place_shoulders(choice, fit, hints, geometry, depth_sigma)                     # (N, 2, 3)
    dims = metric_dimensions(hints.metric_points_m) if hints.metric_points_m is not None else {}
    sign_text = "nose + perspective cues, two-state chain"
    if hints.arm_sign_evidence:  # the arms vote on the turn's sign (armpose.scene.arm_evidence)
        torso_m = _median_torso_m(shoulders, fit)
        provisional = {side: _arm_lengths(side, fixed, geometry, shoulders[:, k], hints, profile, dims, fps, sigma_px,
                                          rng, torso_m if choice.kind != "reference" else None)
                       for k, side in enumerate(SIDES) if _has_arm(fixed, side)}
        costs = []
        for s in (1.0, -1.0):
            hyp = _torso_pass(geometry, fixed.points_px, fixed, hints, sigma_frames, up, fit.ratio_ref, sigma_px, fps,
                              fixed_sign=np.full(fixed.n, s))
            hyp_shoulders = place_shoulders(choice, hyp, hints, geometry, depth_sigma)
            costs.append(sum(best_costs(geometry.camera, fixed, side, hyp_shoulders[:, SIDES.index(side)],
                                        hyp.R_camera_body, lengths, sigma_px) for side, lengths in provisional.items()))
        fit = _torso_pass(geometry, fixed.points_px, fixed, hints, sigma_frames, up, fit.ratio_ref, sigma_px, fps,
                          extra_llr=sign_llr(costs[0], costs[1]))
        shoulders = place_shoulders(choice, fit, hints, geometry, depth_sigma)
        sign_text += " + the arms' plausibility under each sign"
    if not np.isfinite(shoulders).all() or not (shoulders[..., 2] > 0).all():
        bad = int(np.flatnonzero(~(np.isfinite(shoulders).all(axis=(1, 2)) & (shoulders[..., 2] > 0).all(1)))[0])
        raise InvalidInputError("track", f"{track.source}: no shoulder depth in front of the camera at frame {bad} "
                                f"({choice.text})", frame=bad)

    # Monte Carlo: the same torso and depth steps on noisy replicas.
    noise = rng.normal(scale=max(sigma_px, 1e-3), size=(REPLICAS,) + fixed.points_px.shape)
    rep = _torso_pass(geometry, fixed.points_px[None] + noise, fixed, hints, sigma_frames, up, fit.ratio_ref, sigma_px,
                      fps, fixed_sign=np.broadcast_to(fit.sign, (REPLICAS, fixed.n)))
    rep_shoulders = place_shoulders(choice, rep, hints, geometry, depth_sigma)
    angle = _rotation_angle_deg(rep.R_camera_body, fit.R_camera_body[None])
    psi = np.arccos(np.clip(fit.cos_yaw, 0, 1))
    r_std = np.sqrt(np.nanmean(angle**2, axis=0) + fit.p_sign_wrong * np.degrees(2 * psi) ** 2)
    depth_std = np.nanstd(rep_shoulders[..., 2], axis=0)                          # (N, 2)

    torso_m = _median_torso_m(shoulders, fit)
    lengths = {}
    for k, side in enumerate(SIDES):
        lengths[side] = _arm_lengths(side, fixed, geometry, shoulders[:, k], hints, profile, dims, fps, sigma_px, rng,
                                     torso_m if choice.kind != "reference" else None)
    x = fit.R_camera_body[:, :, 0]
    yaw = np.degrees(np.arcsin(np.clip(-np.einsum("ni,ni->n", x, fit.view), -1, 1)))
    used = {"swaps": f"{int(swapped.any(axis=1).sum())} frame(s) corrected (two-state Viterbi per pair)",
            "pixel_sigma_px": f"{sigma_px:.2f} ({'hint' if hints.pixel_sigma_px else 'estimated from the torso jitter'})",
            "up": up_text, "facing_ratio": ratio_text, "depth": choice.text,
            "yaw_sign": sign_text,
            "lengths": "; ".join(f"{s}: {lengths[s].method}" for s in SIDES)}
    width_m = float(np.nanmedian(np.linalg.norm(shoulders[:, 0] - shoulders[:, 1], axis=1)))
    out_profile = SubjectProfile(
        arms=lengths, height_m=hints.height_m, shoulder_width_m=width_m, torso_height_m=torso_m,
        hip_width_m=float(fit.ratio_ref[1] * torso_m) if np.isfinite(fit.ratio_ref[1]) else None,
        scale="relative" if choice.kind == "reference" and hints.depth_m == 1.0 else "metric", source=track.source)
    return SceneEstimate(
        shoulder_in_camera_m={s: shoulders[:, k].copy() for k, s in enumerate(SIDES)},
        shoulder_depth_std_m={s: depth_std[:, k] for k, s in enumerate(SIDES)},
        lengths=lengths, R_camera_body=fit.R_camera_body, R_std_deg=r_std, yaw_deg=yaw, swapped=swapped,
        track=fixed, used=used, pixel_sigma_px=float(sigma_px), profile=out_profile)


def _median_torso_m(shoulders: np.ndarray, fit: TorsoFit) -> float:
    """Median torso height [m]: the midpoint's depth times the apparent torso angle."""
    z_mid = shoulders[..., 2].mean(axis=-1)
    return float(np.nanmedian(z_mid * fit.torso_angle))


def _arm_lengths(side: str, track: BodyTrack, geometry: CameraGeometry, shoulder: np.ndarray, hints: SceneHints,
                 profile: SubjectProfile | None, dims: dict, fps: float, sigma_px: float,
                 rng: np.random.Generator, torso_m: float | None) -> ArmLengths:
    """One arm's lengths: hint > profile > metric 3D hint > the sequence (module doc)."""
    given = [(hints.upper_arm_m or {}).get(side), (hints.forearm_m or {}).get(side)]
    if all(v is not None for v in given):
        return ArmLengths(given[0], given[1], 0.0, 0.0, "hint")
    if profile is not None and side in profile.arms:
        return profile.arms[side]
    if f"{side}.upper_arm_m" in dims and f"{side}.forearm_m" in dims:
        return ArmLengths(dims[f"{side}.upper_arm_m"], dims[f"{side}.forearm_m"], 0.0, 0.0, "metric 3D hint (median)")
    joints = (f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist")
    if not all(track.has(j) for j in joints):
        raise InvalidInputError("track.joints", f"{track.source}: the {side} arm needs {list(joints)} or given lengths")
    conf = np.stack([track.score(j) for j in joints], axis=1)
    est = estimate_arm_lengths(geometry.camera, shoulder, track.point(joints[1]), track.point(joints[2]), conf, fps,
                               sigma_px, rng, torso_m)
    if given[0] is not None or given[1] is not None:  # one of the two given: keep it
        est = ArmLengths(given[0] or est.upper_arm_m, given[1] or est.forearm_m,
                         0.0 if given[0] else est.upper_arm_std_m, 0.0 if given[1] else est.forearm_std_m,
                         est.method + " (one length given)")
    return est
