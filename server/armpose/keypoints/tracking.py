"""Who is who across frames when the source does not say: a small tracker.

Each frame's people are matched to the tracks seen so far by a minimum-cost assignment
(Hungarian algorithm) on the mean pixel distance between the joints both hold; a pair
farther apart than the gate starts a new track, except that a lone person in a frame
continues the lone live track (nobody else it could be). Tracks are numbered by first
appearance.
"""

from __future__ import annotations

import math

import numpy as np

#: A detection farther than this many times the track's size (the diagonal of its joints'
#: bounding box, at least MIN_GATE_PX) from a track is another person.
GATE_SCALE = 0.75
MIN_GATE_PX = 40.0


def assign(cost: np.ndarray) -> list[tuple[int, int]]:
    """Minimum-cost assignment of rows to columns (Hungarian algorithm, O(n² m)).

    Args:
        cost: (n, m) finite costs.

    Returns:
        (row, column) pairs, min(n, m) of them, minimising the summed cost.
    """
    cost = np.asarray(cost, dtype=float)
    transposed = cost.shape[0] > cost.shape[1]
    a = cost.T if transposed else cost
    n, m = a.shape
    if n == 0:
        return []
    # Potentials u (rows), v (columns); p[j] = row matched to column j (1-based, 0 = none).
    u, v = np.zeros(n + 1), np.zeros(m + 1)
    p, way = np.zeros(m + 1, dtype=int), np.zeros(m + 1, dtype=int)
    for i in range(1, n + 1):
        p[0], j0 = i, 0
        minv = np.full(m + 1, math.inf)
        used = np.zeros(m + 1, dtype=bool)
        while True:
            used[j0] = True
            i0, delta, j1 = p[j0], math.inf, 0
            for j in range(1, m + 1):
                if not used[j]:
                    cur = a[i0 - 1, j - 1] - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j], way[j] = cur, j0
                    if minv[j] < delta:
                        delta, j1 = minv[j], j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    pairs = [(int(p[j]) - 1, j - 1) for j in range(1, m + 1) if p[j]]
    return sorted((c, r) if transposed else (r, c) for r, c in pairs)


def distance_px(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance [px] between the joints present (finite) in both (J, 2) arrays; the
    distance of their centroids when they share none; inf when either is empty."""
    both = np.isfinite(a[:, 0]) & np.isfinite(b[:, 0])
    if both.any():
        return float(np.linalg.norm(a[both] - b[both], axis=1).mean())
    ca, cb = _centroid(a), _centroid(b)
    return math.inf if ca is None or cb is None else float(np.linalg.norm(ca - cb))


def size_px(points: np.ndarray) -> float:
    """Diagonal [px] of the bounding box of the present joints (0 when none)."""
    ok = np.isfinite(points[:, 0])
    if not ok.any():
        return 0.0
    span = points[ok].max(axis=0) - points[ok].min(axis=0)
    return float(np.hypot(*span))


def _centroid(points: np.ndarray) -> np.ndarray | None:
    ok = np.isfinite(points[:, 0])
    return points[ok].mean(axis=0) if ok.any() else None


def track(frames: list[list[np.ndarray]], max_gap: int = 30) -> list[dict[int, int]]:
    """Link the people of successive frames.

    Args:
        frames: per frame, the (J, 2) canonical-joint pixels of each person (NaN = absent).
        max_gap: frames a track may go unseen and still be continued.

    Returns:
        One dict per track: frame position -> index of that person in ``frames[pos]``.
    """
    tracks: list[dict[int, int]] = []
    last: list[tuple[int, np.ndarray]] = []  # per track: (frame seen, points then)
    for pos, people in enumerate(frames):
        alive = [t for t, (seen, _) in enumerate(last) if pos - seen <= max_gap]
        matched: set[int] = set()
        if alive and people:
            big = 1e12
            cost = np.full((len(alive), len(people)), big)
            for r, t in enumerate(alive):
                gate = max(MIN_GATE_PX, GATE_SCALE * size_px(last[t][1]))
                for c, pts in enumerate(people):
                    d = distance_px(last[t][1], pts)
                    if d <= gate or (len(alive) == 1 and len(people) == 1 and np.isfinite(d)):
                        cost[r, c] = d
            for r, c in assign(cost):
                if cost[r, c] < big:
                    t = alive[r]
                    tracks[t][pos] = c
                    last[t] = (pos, people[c])
                    matched.add(c)
        for c, pts in enumerate(people):
            if c not in matched and np.isfinite(pts[:, 0]).any():
                tracks.append({pos: c})
                last.append((pos, pts))
    return tracks
