"""Left/right label swaps of a pose detector, detected and corrected over a sequence.

Detectors exchange "left" and "right" now and then: a whole body seen from behind, one
limb when the arms cross. A true body does not teleport, so for each pair of joints
(shoulders, hips, elbows, wrists) a two-state chain (labels as given / exchanged) is
decoded over the sequence by Viterbi with:

- a transition cost: the squared motion of the two joints between consecutive frames,
  as labelled by the two states, over the torso size (frames without the pair are
  bridged: the last frame that had it is the reference);
- a unary cost: a constant prior against exchanging (swaps are rare), and for the
  elbows and wrists the squared excess of each limb's image length over its
  sequence-wide 95th percentile (an elbow "attached" to the wrong shoulder is far);
- the whole path and its complement cost the same motion, so of the two the one that
  exchanges fewer frames is taken: the detector is right most of the time.

The shoulders and hips are decided first, then the elbows against the corrected
shoulders, then the wrists against the corrected elbows.
"""

from __future__ import annotations

import numpy as np

from armpose.body2d import BodyTrack

PAIRS = ("shoulder", "elbow", "wrist", "hip")
#: Unary cost of an exchanged frame, in units of (torso size)²·1e-2: a swap must save more
#: motion than 10 % of the torso size to be taken.
SWAP_PRIOR = 0.01
#: Weight of the limb-length excess term.
LIMB_WEIGHT = 1.0


def _pair_columns(track: BodyTrack, pair: str) -> tuple[int, int] | None:
    left, right = f"left_{pair}", f"right_{pair}"
    if track.has(left) and track.has(right):
        return track.joints.index(left), track.joints.index(right)
    return None


def _torso_size_px(track: BodyTrack) -> float:
    """Median shoulder-to-hip distance [px] (falls back to the shoulder width, then 100)."""
    for a, b in (("right_shoulder", "right_hip"), ("left_shoulder", "left_hip"), ("right_shoulder", "left_shoulder")):
        if track.has(a) and track.has(b):
            d = np.linalg.norm(track.point(a) - track.point(b), axis=1)
            if np.isfinite(d).any():
                return float(np.nanmedian(d))
    return 100.0


def _decode_pair(left: np.ndarray, right: np.ndarray, conf: np.ndarray, unary_swap: np.ndarray,
                 scale: float) -> np.ndarray:
    """(N,) bool exchanged, by Viterbi over two states per frame (see module)."""
    n = len(left)
    present = np.isfinite(left).all(1) & np.isfinite(right).all(1) & (conf > 0)
    states = [np.stack([left, right], 1), np.stack([right, left], 1)]  # (N, 2, 2): state 1 exchanges
    cost = np.array([0.0, unary_swap[0] if present[0] else 0.0])
    back = np.zeros((n, 2), np.int8)
    last = 0 if present[0] else -1
    for t in range(1, n):
        if not present[t]:
            back[t] = [0, 1]          # carry the state across the gap
            continue
        unary = np.array([0.0, unary_swap[t]])
        if last < 0:
            cost, back[t] = cost + unary, [0, 1]
        else:
            motion = np.array([[np.sum((states[b][t] - states[a][last]) ** 2) for b in (0, 1)] for a in (0, 1)])
            total = cost[:, None] + motion / scale**2
            back[t] = np.argmin(total, axis=0)
            cost = total[back[t], [0, 1]] + unary
        last = t
    path = np.empty(n, np.int8)
    path[-1] = int(np.argmin(cost))
    for t in range(n - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    swapped = (path == 1) & present
    if swapped.sum() > present.sum() / 2:  # the complement costs the same motion: take the rarer
        swapped = (path == 0) & present
    return swapped


def _limb_excess(parent: tuple[np.ndarray, np.ndarray], child: tuple[np.ndarray, np.ndarray],
                 scale: float) -> np.ndarray:
    """(N,) cost of exchanging the child pair: squared excess of the limbs' image lengths
    over their 95th percentile, exchanged minus as given, over the torso size²."""
    (pl, pr), (cl, cr) = parent, child
    as_given = np.stack([np.linalg.norm(cl - pl, axis=1), np.linalg.norm(cr - pr, axis=1)], 1)
    exchanged = np.stack([np.linalg.norm(cr - pl, axis=1), np.linalg.norm(cl - pr, axis=1)], 1)
    reach = np.nanpercentile(as_given, 95) if np.isfinite(as_given).any() else np.inf
    excess = lambda d: np.nansum(np.maximum(d - reach, 0.0) ** 2, axis=1)  # noqa: E731
    return LIMB_WEIGHT * (excess(exchanged) - excess(as_given)) / scale**2


def correct_swaps(track: BodyTrack) -> tuple[BodyTrack, np.ndarray]:
    """The track with detected left/right exchanges undone, and the (N, 4) mask of what
    was exchanged per pair (:data:`PAIRS` order); a pair the layout lacks stays False."""
    scale = _torso_size_px(track)
    points, conf = track.points_px.copy(), track.confidence.copy()
    mask = np.zeros((track.n, len(PAIRS)), bool)
    parents = {"elbow": "shoulder", "wrist": "elbow"}
    for pair in ("shoulder", "hip", "elbow", "wrist"):
        cols = _pair_columns(track, pair)
        if cols is None:
            continue
        li, ri = cols
        unary = np.full(track.n, SWAP_PRIOR)
        parent_cols = _pair_columns(track, parents[pair]) if pair in parents else None
        if parent_cols is not None:
            pl, pr = parent_cols
            limb = _limb_excess((points[:, pl], points[:, pr]), (points[:, li], points[:, ri]), scale)
            unary = unary + np.nan_to_num(limb)
        swapped = _decode_pair(points[:, li], points[:, ri], np.minimum(conf[:, li], conf[:, ri]), unary, scale)
        points[swapped, li], points[swapped, ri] = points[swapped, ri], points[swapped, li].copy()
        conf[swapped, li], conf[swapped, ri] = conf[swapped, ri], conf[swapped, li].copy()
        mask[:, PAIRS.index(pair)] = swapped
    from dataclasses import replace

    return replace(track, points_px=points, confidence=conf), mask
