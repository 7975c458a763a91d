"""Joint centres and the torso frame from skin markers (world frame, metres).

Convention:
    Points are (N, 3) arrays in the laboratory (world) frame [m], NaN where a marker is
    missing. The body frame has the columns of ``R_world_body``: the person's right, up
    and backwards (``z = x × y``), as ``armpose.solver.frames.FACING_CAMERA`` expects.

The joint-centre rules (docs/REAL_MOTION.md and benchmarks/data/real_motion/SOURCES.md):

- shoulder: the glenohumeral centre, :data:`SHOULDER_DROP_FRACTION` × the
  acromion–acromion distance below the acromion marker along the torso's down axis
  (Rab et al. 2002, Gait & Posture 15:113); with one acromion only, that fraction of
  :data:`TYPICAL_BIACROMIAL_M`; or the source's own glenohumeral estimate;
- elbow: the midpoint of the lateral and medial epicondyles; with a lateral marker only
  (Plug-in Gait ``ELB``), that marker moved medially along the elbow's flexion axis by
  :data:`ELBOW_OFFSET_M` (:func:`elbow_centre_from_lateral`);
- wrist: the midpoint of the radial and ulnar styloids (or the wrist-bar markers);
- hip keypoint: the hip-joint centre from the ASIS (Bell et al. 1990: from the ASIS
  midpoint, 36 % of the inter-ASIS width to the side, 30 % down, 19 % back), else a
  documented placeholder below the shoulders (:func:`placeholder_hips`).
"""

from __future__ import annotations

import warnings

import numpy as np

from armpose.solver.frames import unit

SHOULDER_DROP_FRACTION = 0.17
# Lateral elbow marker → elbow centre [m]: half a typical adult humeral epicondylar breadth
# (6–7 cm) plus a 14 mm marker's radius, as Plug-in Gait's elbow offset (width/2 + radius).
ELBOW_OFFSET_M = 0.040
TYPICAL_BIACROMIAL_M = 0.38
# Bell et al. (1990), fractions of the inter-ASIS width, from the ASIS midpoint.
HIP_LATERAL, HIP_DOWN, HIP_BACK = 0.36, 0.30, 0.19
# Placeholder hips: below the shoulder midpoint [m] (torso length and half hip width).
PLACEHOLDER_TORSO_M, PLACEHOLDER_HALF_HIP_M = 0.50, 0.09


def midpoint(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mean of two marker trajectories (N, 3)."""
    return 0.5 * (a + b)


def torso_frame(right_hint: np.ndarray, up_hint: np.ndarray) -> np.ndarray:
    """R_world_body (N, 3, 3) from a rightward and an upward vector (N, 3): y = up,
    x = right made orthogonal to y, z = x × y (backwards)."""
    y = unit(up_hint)
    x = unit(right_hint - np.sum(right_hint * y, axis=-1, keepdims=True) * y)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def thorax_frame(c7: np.ndarray, ij: np.ndarray, t8: np.ndarray, px: np.ndarray, side_hint: np.ndarray) -> np.ndarray:
    """ISB thorax frame (Wu et al. 2005) as R_world_body (N, 3, 3).

    Up: from mid(T8, PX) to mid(C7, IJ); right: normal of the plane (IJ, C7, mid(T8, PX)),
    signed to agree with ``side_hint`` (e.g. left acromion → right acromion, or the
    subject's mean rightward direction).
    """
    up = midpoint(c7, ij) - midpoint(t8, px)
    normal = np.cross(ij - midpoint(t8, px), c7 - midpoint(t8, px))
    sign = np.sign(np.sum(normal * side_hint, axis=-1, keepdims=True))
    return torso_frame(normal * np.where(sign == 0, 1.0, sign), up)


def shoulder_centre(acromion: np.ndarray, R_world_body: np.ndarray, biacromial_m: np.ndarray | float) -> np.ndarray:
    """Glenohumeral centre (N, 3): the acromion moved down the torso's y axis by
    ``SHOULDER_DROP_FRACTION · biacromial_m`` (per frame or a constant) [m]."""
    drop = SHOULDER_DROP_FRACTION * np.asarray(biacromial_m, dtype=float)
    return acromion - np.reshape(drop, (-1, 1)) * R_world_body[:, :, 1]


def elbow_centre_from_lateral(shoulder: np.ndarray, lateral_marker: np.ndarray, wrist: np.ndarray, side: str,
                              offset_m: float = ELBOW_OFFSET_M, iterations: int = 20) -> np.ndarray:
    """Elbow joint centre (N, 3) from a marker on the lateral epicondyle [m]: the marker
    moved ``offset_m`` medially along the flexion axis, the normal of the arm's plane
    (shoulder, elbow centre, wrist), found by fixed-point iteration from the marker.

    Why: taking the marker itself as the centre tilts the upper arm and the forearm in
    opposite directions along the flexion axis (``offset/l1 + offset/l2`` ≈ 0.3 rad for
    4 cm), which reads as a bend towards the midline: humeral rotation biased by tens of
    degrees towards internal where the elbow is nearly straight. The axis (right arm)
    is ``(wrist − elbow) × (shoulder − elbow)``, lateral for a flexed elbow in any
    humeral orientation; the left arm's is its opposite.
    """
    sign = {"right": 1.0, "left": -1.0}[side]
    centre = np.array(lateral_marker, dtype=float)
    for _ in range(iterations):
        axis = sign * unit(np.cross(wrist - centre, shoulder - centre))
        centre = lateral_marker - offset_m * axis
    return centre


def hips_from_asis(r_asis: np.ndarray, l_asis: np.ndarray, R_world_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left hip-joint centres (N, 3) from the two ASIS markers (Bell et al.),
    with the torso axes standing in for the pelvis axes (a keypoint-level estimate)."""
    width = np.linalg.norm(r_asis - l_asis, axis=-1, keepdims=True)
    mid = midpoint(r_asis, l_asis)
    x, y, z = R_world_body[:, :, 0], R_world_body[:, :, 1], R_world_body[:, :, 2]
    common = mid - HIP_DOWN * width * y + HIP_BACK * width * z
    return common + HIP_LATERAL * width * x, common - HIP_LATERAL * width * x


def placeholder_hips(shoulder_mid: np.ndarray, R_world_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left hip keypoints where no pelvis marker exists: a fixed torso length
    below the shoulder midpoint, a fixed half width to each side (documented, not measured)."""
    x, y = R_world_body[:, :, 0], R_world_body[:, :, 1]
    base = shoulder_mid - PLACEHOLDER_TORSO_M * y
    return base + PLACEHOLDER_HALF_HIP_M * x, base - PLACEHOLDER_HALF_HIP_M * x


def cluster_centroid(markers: list[np.ndarray]) -> np.ndarray:
    """Centroid (N, 3) of a marker cluster with gaps: each present marker stands for the
    centroid through its mean offset from it (over frames where all are present), and the
    stand-ins are averaged. NaN where no marker of the cluster is present."""
    stack = np.stack(markers)                                   # (K, N, 3)
    full = np.all(np.isfinite(stack), axis=(0, 2))
    if not full.any():
        raise ValueError("cluster has no frame with every marker present")
    centroid_full = stack[:, full].mean(axis=0)                 # (F, 3)
    offsets = (stack[:, full] - centroid_full).mean(axis=1)     # (K, 3)
    stand_ins = stack - offsets[:, None, :]
    with warnings.catch_warnings():  # frames with no marker at all: NaN, as documented
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(stand_ins, axis=0)


def rigid_segments(shoulder: np.ndarray, elbow: np.ndarray, wrist: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """Shoulder and wrist (N, 3) moved along their segments so that the upper arm and
    the forearm keep their trial-median lengths (the bones are rigid; the skin markers
    the estimates come from are not: the acromion rides on the moving scapula, the
    styloid midpoint turns with pronation). The elbow stays where the markers put it.

    Returns:
        shoulder, wrist, and ``{"upper_arm_m", "forearm_m"}``: the medians, with the raw
        spreads ``"*_raw_sd_m"`` that the projection removed.
    """
    upper, fore = elbow - shoulder, wrist - elbow
    l1_raw, l2_raw = np.linalg.norm(upper, axis=-1), np.linalg.norm(fore, axis=-1)
    l1, l2 = float(np.nanmedian(l1_raw)), float(np.nanmedian(l2_raw))
    stats = {"upper_arm_m": l1, "forearm_m": l2, "upper_arm_raw_sd_m": float(np.nanstd(l1_raw)),
             "forearm_raw_sd_m": float(np.nanstd(l2_raw))}
    return elbow - l1 * unit(upper), elbow + l2 * unit(fore), stats
