"""Torso orientation from both shoulders and hips, per frame, smoothed over time.

The model (docs/TRACK.md, "Torso"):

1. **Planes** (:mod:`armpose.scene.planes`). The lateral axis ``x`` lies in the plane
   through the optical centre and both shoulder keypoints, the up axis ``y`` (⊥ x) in the
   plane through the centre and the torso line's image (hip midpoint → shoulder
   midpoint): a one-parameter curve of rotations with two branches, one per sign of the
   turn (which shoulder is nearer). On each branch the foreshortening picks the point
   (apparent shoulder and hip widths over the apparent torso height against the same
   ratio facing the camera: the profile's, else the sequence's 95th percentile, with the
   planes' own lean), gravity (from the extrinsics or a hint) being a soft prior on ``y``
   (a trunk bends sideways and backwards), without gravity a prior against leaning
   towards or away from the camera. A shoulder line that tilts nearly vertical in the
   image is then what it looks like, not a turn.
2. **The sign** (which branch) is what a single view leaves ambiguous. Cues vote per
   frame, each observation against what each branch's axes predict: the nose sits in
   front of the shoulder line, so it shifts sideways; the nearer side's shoulder-to-hip
   edge looks longer (perspective); outside evidence (the arms) counts as far as the two
   candidates are apart. A two-state chain over the sequence
   (:mod:`armpose.scene.sign_chain`) accumulates them, its transitions the torso's turn
   between the two candidate lateral axes of consecutive frames; its Viterbi path is the
   sign, its posterior enters the uncertainty.
3. **Smoothing.** The observations (rays of the midpoints and of the shoulder and hip
   lines) are smoothed over time with confidence weights before the geometry.

Everything works on arrays with any leading dimensions (..., N, ·) so that the
Monte-Carlo uncertainty runs replicas in one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpose.scene import planes
from armpose.scene.sign_chain import posterior_plus, transition_logp, viterbi_plus
from armpose.scene.smooth import robust_sd, weighted_smooth
from armpose.solver.frames import unit

#: Forward offset of the nose from the shoulder line over the torso height (≈ 0.10 / 0.50 m).
NOSE_FORWARD_PER_TORSO = 0.2
#: How fast a torso may turn about its up axis [rad/s] (sets the sign chain's turn cost):
#: a sport's trunk (the tennis serve of armpose.realmotion) turns faster than 3 rad/s.
MAX_YAW_RATE_RAD_S = 9.0
#: Frame-to-frame noise of the lateral axis [rad] that the sign chain tolerates.
AXIS_NOISE_FLOOR_RAD = 0.03
#: Relative spread of log(right edge / left edge) that is not perspective: a real torso
#: bends sideways and raises a shoulder (the synthetic rigid torso has none); a serve's
#: lateral flexion changes one edge by as much as perspective does.
PERSPECTIVE_MODEL_SD = 0.15
#: Weight of the two branches' cost difference (foreshortening, gravity prior) as sign evidence.
BRANCH_COST_WEIGHT = 0.0
#: Angle between the two candidate lateral axes above which outside evidence (the arms)
#: counts fully (below it, by the squared fraction).
EXTRA_EVIDENCE_APART_RAD = np.radians(45.0)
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
#: Passes of the facing ratio with the planes' lean (:func:`fit_torso`).
FACING_ITERATIONS = 1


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
    s, view = g["s"], g["view"]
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
        # That ratio corrects the torso's apparent height with gravity's lean, which a
        # bending trunk does not follow: redo it with the planes' own lean (β).
        for _ in range(FACING_ITERATIONS):
            _, _, light_branch = _branches(light, ratio_ref, up_in_camera, (1.0, -1.0))
            lower = light_branch[1.0][2] <= light_branch[-1.0][2]
            cos_b = np.cos(np.where(lower, light_branch[1.0][1], light_branch[-1.0][1]))
            ratios = light["widths"] / (light["torso_raw"] / np.maximum(cos_b, 0.2))[..., None]
            ratio_ref = facing_ratio(ratios, obs.w_shoulder, obs.w_hips_lr, RATIO_NOISE_Z * noise)
    ratio_ref = np.asarray(ratio_ref, dtype=float)
    b, _, branch = _branches(g, ratio_ref, up_in_camera, (1.0, -1.0))
    if fixed_sign is None:
        rots = {sgn: planes.axes(b, a, bt) for sgn, (a, bt, _) in branch.items()}
        llr = _sign_evidence(obs, s, view, g["torso_raw"], ratio_ref[0], pixel_sigma_rad, b, branch, rots)
        x_plus, x_minus = rots[1.0][..., :, 0], rots[-1.0][..., :, 0]
        if extra_llr is not None:
            # Two nearly equal rotations leave the arms' costs apart by noise only: their
            # vote counts as far as the two candidate axes are apart.
            apart = np.arccos(np.clip(_dot(x_plus, x_minus), -1, 1)) / EXTRA_EVIDENCE_APART_RAD
            llr = llr + np.minimum(apart, 1.0) ** 2 * np.nan_to_num(extra_llr)
        logp = transition_logp(x_plus, x_minus, MAX_YAW_RATE_RAD_S * dt_s, AXIS_NOISE_FLOOR_RAD)
        p_plus = posterior_plus(llr, logp)
        sign = np.where(viterbi_plus(llr, logp), 1.0, -1.0)
        p_wrong = np.where(sign > 0, 1.0 - p_plus, p_plus)
    else:
        sign = np.broadcast_to(np.asarray(fixed_sign, dtype=float), s.shape[:-1])
        p_wrong = np.zeros(sign.shape)
    alpha, beta = (np.where(sign > 0, branch[1.0][k], branch[-1.0][k]) for k in (0, 1))
    rot = planes.axes(b, alpha, beta)
    torso_angle = g["torso_raw"] / np.maximum(np.cos(beta), 0.2)
    return TorsoFit(rot, np.cos(alpha), sign, p_wrong, torso_angle, ratio_ref, view, g["shoulder_rays"], g["mid_rays"])


def _branches(g: dict, ratio_ref: np.ndarray, up: np.ndarray | None, signs: tuple) -> tuple:
    """The planes' bases, the costs and {sign: (α, β, cost)} of each branch asked for, for
    the smoothed observations ``g`` of :func:`_axes`. Sign +1 (the chain's "+" state): the
    right shoulder nearer (α ≤ 0), as ``yaw_deg > 0``."""
    b = planes.bases(g["shoulder_rays"][..., 0, :], g["shoulder_rays"][..., 1, :], g["s"], g["h"])
    with np.errstate(divide="ignore", invalid="ignore"):
        costs = planes.Costs(np.log(g["widths"][..., 0] / g["torso_raw"]), np.log(g["widths"][..., 1] / g["torso_raw"]),
                             float(np.log(ratio_ref[0])), float(np.log(ratio_ref[1])), up)
    return b, costs, {sgn: planes.solve_branch(b, costs, -sgn) for sgn in signs}


def _axes(obs: TorsoObservation, sigma_frames: float, up_in_camera: np.ndarray | None) -> dict[str, np.ndarray]:
    """Smoothed observations: the midpoints' and shoulders' rays, the apparent widths and
    torso angle that the planes take (:func:`_branches`), and the width / height ratios
    with gravity's lean (the facing ratio's first pass: ``e1`` perpendicular to gravity's
    up and to the view, the torso angle corrected for that up's lean)."""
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
    # Apparent sizes as angles; the torso's is corrected for a lean towards the camera.
    lean = np.linalg.norm(y - _dot(y, view)[..., None] * view, axis=-1)
    torso_angle = np.linalg.norm(np.cross(s_hat, h_hat), axis=-1) / np.maximum(lean, 0.2)
    # Widths as angles between the unit rays of the two sides (z = 1 rays rebuilt from
    # the smoothed midpoint and line), along e1.
    width_s = np.abs(_dot(unit(s + a_s / 2) - unit(s - a_s / 2), e1))
    width_h = np.abs(_dot(unit(h + a_h / 2) - unit(h - a_h / 2), e1))
    # Full apparent widths (the angles between the two sides' rays) for the plane geometry.
    widths = np.stack([np.linalg.norm(unit(s + a_s / 2) - unit(s - a_s / 2), axis=-1),
                       np.linalg.norm(unit(h + a_h / 2) - unit(h - a_h / 2), axis=-1)], axis=-1)
    return {"s": s, "h": np.where(has_hip[..., None], h, s + np.array([0.0, 0.3, 0.0])), "view": view,
            "torso_raw": np.linalg.norm(np.cross(s_hat, h_hat), axis=-1), "widths": widths,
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


def _sign_evidence(obs: TorsoObservation, s, view, torso_raw, ratio_s, sigma_rad, b, branch, rots) -> np.ndarray:
    """Per-frame log-likelihood ratio of the state "+" (right shoulder nearer) against "−":
    each cue's observation against what each state's axes predict (Gaussian), and the
    difference of the two branches' own costs (foreshortening and the gravity prior)."""
    def gauss_llr(obs_value, mu_plus, mu_minus, sd):
        return np.nan_to_num(((obs_value - mu_minus) ** 2 - (obs_value - mu_plus) ** 2) / (2 * sd**2))

    betas = {k: branch[k][1] for k in branch}
    per_depth = {k: torso_raw / np.maximum(np.cos(betas[k]), 0.2) for k in branch}   # ≈ H / Z
    llr = BRANCH_COST_WEIGHT * np.nan_to_num(branch[-1.0][2] - branch[1.0][2])
    # Nose: in front of the shoulder line by NOSE_FORWARD_PER_TORSO · H, seen across the
    # torso line's image (the head turns on its own: a floor of 0.1 on its spread).
    across = unit(np.cross(b.p, b.v))
    across = np.where((_dot(across, b.u1) < 0)[..., None], -across, across)
    cue = _dot(unit(obs.nose) - unit(s), across) / torso_raw
    mu = {k: NOSE_FORWARD_PER_TORSO * _dot(-rots[k][..., :, 2], across) * per_depth[k] / torso_raw for k in branch}
    sd = np.hypot(0.1, np.sqrt(2) * sigma_rad / torso_raw)
    llr += np.where(obs.w_nose > 0, gauss_llr(cue, mu[1.0], mu[-1.0], sd), 0.0)
    # Perspective: log(right edge / left edge) ≈ −(Z_R − Z_L) / Z = −ρ (H / Z) (x · view).
    ratio = np.log(np.linalg.norm(obs.right_edge, axis=-1) / np.linalg.norm(obs.left_edge, axis=-1))
    mu = {k: -ratio_s * per_depth[k] * _dot(rots[k][..., :, 0], view) for k in branch}
    sd = np.hypot(PERSPECTIVE_MODEL_SD, 2 * sigma_rad / torso_raw)
    llr += np.where(obs.w_hips_lr > 0, gauss_llr(ratio, mu[1.0], mu[-1.0], sd), 0.0)
    return llr
