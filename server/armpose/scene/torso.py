"""Torso orientation from both shoulders and hips, per frame, smoothed over time.

The model (docs/TRACK.md, "Torso"):

1. **Up.** The torso line (hip midpoint → shoulder midpoint) lies in the plane through
   the optical centre and its image, of normal ``n``. The body's up axis ``y`` is the
   direction in that plane closest to gravity when gravity is known (from the extrinsics
   or a hint): the sideways lean is observed, the lean towards the camera is taken from
   gravity. Without gravity, ``y`` is the direction in that plane perpendicular to the
   viewing ray (no lean towards or away from the camera).
2. **Lateral.** The lateral axis ``x`` is perpendicular to ``y``:
   ``x = cos ψ · e1 + sin ψ · e2``, where ``e1`` is perpendicular to ``y`` and to the
   viewing ray, pointing from the left to the right shoulder as the image shows them (so
   a person seen from the back gets a body that faces away), and ``e2 = e1 × y``.
   Foreshortening gives ``cos ψ``: the apparent shoulder and hip widths divided by the
   apparent torso height (which a turn about ``y`` does not shorten) against the same
   ratio when facing the camera: given by the subject's profile, else the sequence's
   95th percentile (the subject faces the camera at some point).
3. **The sign of ψ** (which shoulder is nearer) is what a single view leaves ambiguous.
   Two cues vote per frame: the nose sits in front of the shoulder line, so it shifts
   sideways by ``sin ψ`` times its forward offset; and the nearer side's shoulder-to-hip
   edge looks longer (perspective). A two-state chain over the sequence
   (:mod:`armpose.scene.sign_chain`) accumulates them, its transitions the torso's turn
   between the two candidate axes of consecutive frames (free near ψ = 0, and following
   the body through edge-on); its Viterbi path is the sign, its posterior enters the
   uncertainty.
4. **Smoothing.** The observations (rays of the midpoints and of the shoulder and hip
   lines) are smoothed over time with confidence weights before the geometry.

Everything works on arrays with any leading dimensions (..., N, ·) so that the
Monte-Carlo uncertainty runs replicas in one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.scene.sign_chain import posterior_plus, transition_logp, viterbi_plus
from armpose.scene.smooth import robust_sd, weighted_smooth
from armpose.solver.frames import unit

#: Forward offset of the nose from the shoulder line over the torso height (≈ 0.10 / 0.50 m).
NOSE_FORWARD_PER_TORSO = 0.2
#: How fast a torso may turn about its up axis [rad/s] (sets the sign chain's turn cost):
#: a sport's trunk (the tennis serve of armpose.realmotion) turns faster than 3 rad/s.
MAX_YAW_RATE_RAD_S = 6.0
#: Frame-to-frame noise of the lateral axis [rad] that the sign chain tolerates.
AXIS_NOISE_FLOOR_RAD = 0.03
#: Relative spread of log(right edge / left edge) that is not perspective: a real torso
#: bends sideways and raises a shoulder (the synthetic rigid torso has none).
PERSPECTIVE_MODEL_SD = 0.08
#: Quantile of the sequence's width/height ratio taken as "facing the camera".
FACING_QUANTILE = 0.95
#: Shoulder (joint-centre) width over torso height of an adult facing the camera
#: (≈ 0.36 / 0.50 m; Winter 2009's biacromial 0.259 H less the joint-centre insets, over
#: the 0.28 H torso of armpose.scene.depth), and how far a sequence's own may stray from it.
FACING_RATIO_PRIOR = 0.72
FACING_PRIOR_TOLERANCE = 0.2
#: Smoothing (Gaussian σ) [frames] of the ratios that give the facing ratio.
RATIO_SMOOTHING_FRAMES = 2.0
#: How many noise standard deviations the facing quantile sits above the true ratio.
RATIO_NOISE_Z = 0.5


@dataclass
class TorsoObservation:
    """Per-frame torso rays at z = 1 (camera frame), NaN where absent; shapes (..., N, 3)
    and weights (..., N)."""

    shoulder_mid: np.ndarray
    hip_mid: np.ndarray
    shoulder_line: np.ndarray   # right − left shoulder ray
    hip_line: np.ndarray        # right − left hip ray (NaN without both hips)
    right_edge: np.ndarray      # right shoulder − right hip
    left_edge: np.ndarray
    nose: np.ndarray
    w_shoulder: np.ndarray
    w_hip: np.ndarray
    w_hips_lr: np.ndarray
    w_nose: np.ndarray


def observe(rays: dict[str, np.ndarray], weights: dict[str, np.ndarray]) -> TorsoObservation:
    """Torso observations from joint rays (..., N, 3) and confidences (..., N); absent
    joints may be missing from the dicts or NaN."""
    shape = next(iter(rays.values())).shape
    nan = np.full(shape, np.nan)
    zero = np.zeros(shape[:-1])
    r = {k: rays.get(k, nan) for k in ("right_shoulder", "left_shoulder", "right_hip", "left_hip", "mid_hip", "nose")}
    c = {k: np.where(np.isfinite(r[k]).all(axis=-1), weights.get(k, zero), 0.0) for k in r}
    lr_hips = np.minimum(c["right_hip"], c["left_hip"])
    hip_mid = np.where((lr_hips > 0)[..., None], (r["right_hip"] + r["left_hip"]) / 2, r["mid_hip"])
    return TorsoObservation(
        shoulder_mid=(r["right_shoulder"] + r["left_shoulder"]) / 2, hip_mid=hip_mid,
        shoulder_line=r["right_shoulder"] - r["left_shoulder"], hip_line=r["right_hip"] - r["left_hip"],
        right_edge=r["right_shoulder"] - r["right_hip"], left_edge=r["left_shoulder"] - r["left_hip"],
        nose=r["nose"], w_shoulder=np.minimum(c["right_shoulder"], c["left_shoulder"]),
        w_hip=np.where(lr_hips > 0, lr_hips, c["mid_hip"]), w_hips_lr=lr_hips, w_nose=c["nose"])


@dataclass
class TorsoFit:
    """Torso axes per frame (shapes (..., N, ·)).

    Attributes:
        R_camera_body: (..., N, 3, 3).
        cos_yaw: (..., N) foreshortening cos ψ.
        sign: (..., N) ±1, the chosen sign of ψ.
        p_sign_wrong: (..., N) posterior probability that the other sign is right.
        torso_angle: (..., N) apparent torso height corrected for lean [rad]
            (≈ torso height / depth).
        ratio_ref: (2,) facing-camera shoulder and hip width over torso height.
        view: (..., N, 3) unit viewing ray of the torso centre.
        shoulder_rays: (..., N, 2, 3) smoothed right and left shoulder rays (z = 1).
        mid_rays: (..., N, 2, 3) smoothed shoulder-midpoint and hip-midpoint rays (z = 1).
    """

    R_camera_body: np.ndarray
    cos_yaw: np.ndarray
    sign: np.ndarray
    p_sign_wrong: np.ndarray
    torso_angle: np.ndarray
    ratio_ref: np.ndarray
    view: np.ndarray
    shoulder_rays: np.ndarray
    mid_rays: np.ndarray


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def fit_torso(obs: TorsoObservation, sigma_frames: float, up_in_camera: np.ndarray | None = None,
              ratio_ref: np.ndarray | None = None, pixel_sigma_rad: float = 0.0, dt_s: float = 1 / 30,
              fixed_sign: np.ndarray | None = None, extra_llr: np.ndarray | None = None) -> TorsoFit:
    """The torso axes of every frame (model in the module docstring).

    Args:
        obs: observations (:func:`observe`).
        sigma_frames: temporal smoothing (Gaussian σ) [frames].
        up_in_camera: (3,) gravity up in the camera, or None.
        ratio_ref: (2,) facing-camera (shoulder, hip) width / torso height; None: from
            the sequence (:data:`FACING_QUANTILE`).
        pixel_sigma_rad: keypoint noise as an angle (σ_px / f) for the sign cues.
        dt_s: frame interval [s].
        fixed_sign: (..., N) ±1 to use instead of the sign chain (Monte-Carlo replicas).
        extra_llr: (..., N) more evidence for ψ > 0 [nats] (e.g. the arms',
            :mod:`armpose.scene.arm_evidence`), added to the cues'.
    """
    g = _axes(obs, sigma_frames, up_in_camera)
    s, y, e1, e2, view, torso_angle, ratios = (g[k] for k in ("s", "y", "e1", "e2", "view", "torso_angle", "ratios"))
    if ratio_ref is None:
        # The facing ratio from lightly smoothed frames: heavy smoothing flattens the
        # peak of the ratio (a turn passes through "facing" quickly), and arccos is steep
        # there: 1 % on the ratio is 8° at a 30° turn.
        light = g if sigma_frames <= RATIO_SMOOTHING_FRAMES else _axes(obs, RATIO_SMOOTHING_FRAMES, up_in_camera)
        raw = _axes(obs, 0.0, up_in_camera)["ratios"][..., 0]
        # The quantile of noisy ratios sits above the true one by about their noise: the
        # raw ratio's frame-to-frame noise, reduced by the light smoothing.
        diffs = np.diff(raw, n=2, axis=-1).ravel()  # second differences: a turn's trend drops out
        noise = robust_sd(diffs[np.isfinite(diffs)]) / np.sqrt(6.0)
        light_sigma = min(sigma_frames, RATIO_SMOOTHING_FRAMES)
        noise = noise / np.sqrt(2.0 * np.sqrt(np.pi) * light_sigma) if light_sigma > 0 else noise
        ratio_ref = facing_ratio(light["ratios"], obs.w_shoulder, obs.w_hips_lr, RATIO_NOISE_Z * noise)
    ratio_ref = np.asarray(ratio_ref, dtype=float)
    cos_parts = ratios / ratio_ref
    weight = np.stack([np.isfinite(cos_parts[..., 0]) * 2.0, np.isfinite(cos_parts[..., 1]) * 1.0], axis=-1)
    cos_yaw = np.clip(np.nansum(np.nan_to_num(cos_parts) * weight, axis=-1) / np.maximum(weight.sum(-1), 1e-9), 0, 1)
    sin_abs = np.sqrt(1.0 - cos_yaw**2)
    if fixed_sign is None:
        llr = _sign_evidence(obs, s, y, e1, e2, view, torso_angle, ratio_ref[0], sin_abs, pixel_sigma_rad)
        if extra_llr is not None:
            llr = llr + np.nan_to_num(extra_llr)
        x_plus = cos_yaw[..., None] * e1 + sin_abs[..., None] * e2
        x_minus = cos_yaw[..., None] * e1 - sin_abs[..., None] * e2
        logp = transition_logp(x_plus, x_minus, MAX_YAW_RATE_RAD_S * dt_s, AXIS_NOISE_FLOOR_RAD)
        p_plus = posterior_plus(llr, logp)
        sign = np.where(viterbi_plus(llr, logp), 1.0, -1.0)
        p_wrong = np.where(sign > 0, 1.0 - p_plus, p_plus)
    else:
        sign, p_wrong = np.asarray(fixed_sign, dtype=float), np.zeros(cos_yaw.shape)
    x = cos_yaw[..., None] * e1 + (sign * sin_abs)[..., None] * e2
    z = np.cross(x, y)
    rot = np.stack([x, y, z], axis=-1)
    return TorsoFit(rot, cos_yaw, sign, p_wrong, torso_angle, ratio_ref, view, g["shoulder_rays"], g["mid_rays"])


def _axes(obs: TorsoObservation, sigma_frames: float, up_in_camera: np.ndarray | None) -> dict[str, np.ndarray]:
    """Smoothed observations → up axis, frontal basis (e1, e2), apparent torso angle and
    width / height ratios (steps 1–2 of the module docstring, before ψ)."""
    sm = lambda v, w: weighted_smooth(v, w, sigma_frames)  # noqa: E731
    s, h = sm(obs.shoulder_mid, obs.w_shoulder), sm(obs.hip_mid, obs.w_hip)
    a_s, a_h = sm(obs.shoulder_line, obs.w_shoulder), sm(obs.hip_line, obs.w_hips_lr)
    has_hip = np.isfinite(h).all(axis=-1)
    s_hat, h_hat = unit(s), unit(np.where(has_hip[..., None], h, s + np.array([0.0, 0.3, 0.0])))
    view = unit(s_hat + h_hat)
    normal = unit(np.cross(s_hat, h_hat))
    torso_dir = h_hat - s_hat  # hip -> shoulder is −this; sign fixed below
    if up_in_camera is not None:
        g = unit(np.asarray(up_in_camera, dtype=float))
        y = unit(g - _dot(g, normal)[..., None] * normal)
        y = np.where(has_hip[..., None], y, g)
    else:
        y = unit(np.cross(normal, view))
        y = np.where(has_hip[..., None], y, np.array([0.0, -1.0, 0.0]))
    y = np.where((_dot(y, -torso_dir) < 0)[..., None], -y, y)
    v = unit(view - _dot(view, y)[..., None] * y)
    e1 = unit(np.cross(y, v))
    lateral = np.where(np.isfinite(a_s).all(axis=-1, keepdims=True), a_s, a_h)
    e1 = np.where((_dot(e1, lateral) < 0)[..., None], -e1, e1)
    e2 = np.cross(e1, y)
    # Apparent sizes as angles; the torso's is corrected for a lean towards the camera.
    lean = np.linalg.norm(y - _dot(y, view)[..., None] * view, axis=-1)
    torso_angle = np.linalg.norm(np.cross(s_hat, h_hat), axis=-1) / np.maximum(lean, 0.2)
    # Widths as angles between the unit rays of the two sides (z = 1 rays rebuilt from
    # the smoothed midpoint and line), along e1.
    width_s = np.abs(_dot(unit(s + a_s / 2) - unit(s - a_s / 2), e1))
    width_h = np.abs(_dot(unit(h + a_h / 2) - unit(h - a_h / 2), e1))
    return {"s": s, "y": y, "e1": e1, "e2": e2, "view": view, "torso_angle": torso_angle,
            "ratios": np.stack([width_s / torso_angle, width_h / torso_angle], axis=-1),
            "shoulder_rays": np.stack([s + a_s / 2, s - a_s / 2], axis=-2), "mid_rays": np.stack([s, h], axis=-2)}


def facing_ratio(ratios: np.ndarray, w_shoulder: np.ndarray, w_hips: np.ndarray, noise: float = 0.0) -> np.ndarray:
    """(2,) facing-camera (shoulder, hip) width over torso height from the sequence.

    The shoulders' is the :data:`FACING_QUANTILE` of the frames' ratios (the subject faced
    the camera at some point) less ``noise`` (the ratios' noise lifts their quantile by
    about that much), unless it is more than :data:`FACING_PRIOR_TOLERANCE` away
    from the anthropometric :data:`FACING_RATIO_PRIOR` — a sequence seen from the side, or
    noise and outliers on narrow widths — where the prior is taken. The hips' is the
    shoulders' times the median hip-to-shoulder width ratio, which a turn does not change.
    """
    shoulder = _quantile(ratios[..., 0], w_shoulder) - noise
    if not (abs(shoulder / FACING_RATIO_PRIOR - 1.0) <= FACING_PRIOR_TOLERANCE):
        shoulder = FACING_RATIO_PRIOR
    both = (w_hips > 0) & (w_shoulder > 0) & np.isfinite(ratios).all(axis=-1)
    wide = both & (ratios[..., 0] > 0.5 * shoulder)   # widths well above the noise, if any
    wide = wide if wide.any() else both
    rel = ratios[..., 1][wide] / ratios[..., 0][wide]
    rel = rel[np.isfinite(rel)]
    return np.array([shoulder, shoulder * (float(np.median(rel)) if rel.size else np.nan)])


def _quantile(values: np.ndarray, weights: np.ndarray) -> float:
    """:data:`FACING_QUANTILE` of the finite, weighted values (pooled over leading dims)."""
    v, w = np.ravel(values), np.ravel(np.broadcast_to(weights, np.shape(values)))
    ok = np.isfinite(v) & (w > 0)
    return float(np.quantile(v[ok], FACING_QUANTILE)) if ok.sum() >= 1 else np.nan


def _sign_evidence(obs: TorsoObservation, s, y, e1, e2, view, torso_angle, ratio_s, sin_abs, sigma_rad) -> np.ndarray:
    """Per-frame log-likelihood ratio of ψ > 0 against ψ < 0 (Gaussian cues, see module)."""
    llr = np.zeros(sin_abs.shape)
    # Nose: lateral offset over the torso height ≈ NOSE_FORWARD_PER_TORSO · sin ψ; the head
    # turns on its own, hence the floor of 0.1 on its spread.
    nose = unit(obs.nose) - unit(s)
    cue = _dot(nose, e1) / torso_angle
    sd = np.hypot(0.1, np.sqrt(2) * sigma_rad / torso_angle)
    k = NOSE_FORWARD_PER_TORSO * sin_abs
    llr += np.where(obs.w_nose > 0, np.nan_to_num(2 * k * cue / sd**2), 0.0)
    # Perspective: log(right edge / left edge) ≈ −(Z_R − Z_L) / Z, Z_R − Z_L = W sin ψ (e2 · view).
    ratio = np.log(np.linalg.norm(obs.right_edge, axis=-1) / np.linalg.norm(obs.left_edge, axis=-1))
    width = ratio_s * torso_angle
    cue = -ratio * np.sign(_dot(e2, view)) / width
    # 8 % for a torso that is not a rigid plane (lateral bending, a raised shoulder)
    sd = np.hypot(PERSPECTIVE_MODEL_SD, 2 * sigma_rad / torso_angle) / width
    llr += np.where(obs.w_hips_lr > 0, np.nan_to_num(2 * sin_abs * cue / sd**2), 0.0)
    return llr
