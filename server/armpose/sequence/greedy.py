"""The paper's trajectory building (§2.4), kept as a baseline (SPEC §8).

Two elbow trajectories are grown frame by frame: of the two elbow candidates, the one
with the smallest linearity criterion ``‖v_k × v_{k+1}‖`` (``v_k`` = the trajectory's last
step, ``v_{k+1}`` = the step to the candidate) goes to the trajectory that gave it, the
other to the other trajectory. A double root (one elbow root) is appended to both
trajectories: that is where they cross. Each elbow trajectory carries two wrist
trajectories built the same way from the wrist roots of its current elbow root; a
trajectory whose elbow root has no wrist root is killed. With fewer than two points a
trajectory falls back to the distance criterion.

The four resulting trajectories are then ranked by their mean unary cost (limits and
comfort, the paper's §3.1 biomechanical model) over the frames where they are alive;
the best one alive at the end gives the slot of every frame. When every trajectory
has died, building restarts at the next frame with candidates.
"""

from __future__ import annotations

import numpy as np

from armpose.sequence.costs import FrameCandidates


def _criterion(history: list[np.ndarray], point: np.ndarray) -> float:
    if not history:
        return 0.0
    if len(history) < 2:
        return float(np.linalg.norm(point - history[-1]))
    v_k = history[-1] - history[-2]
    v_next = point - history[-1]
    return float(np.linalg.norm(np.cross(v_k, v_next)))


def _assign(histories: list[list[np.ndarray]], points: list[np.ndarray]) -> list[int]:
    """Which of the (one or two) points each of the two trajectories takes."""
    if len(points) == 1:
        return [0, 0]  # double root: appended to both trajectories (they cross here)
    crit = np.array([[_criterion(h, p) for p in points] for h in histories])
    t, c = np.unravel_index(int(np.argmin(crit)), crit.shape)
    out = [0, 0]
    out[t], out[1 - t] = c, 1 - c
    return out


class _Epoch:
    """Trajectories built since the last (re)start."""

    def __init__(self) -> None:
        self.elbow_hist: list[list[np.ndarray]] = [[], []]
        self.elbow_root = [0, 1]
        self.wrist_hist: list[list[list[np.ndarray]]] = [[[], []], [[], []]]
        self.alive = np.ones(4, bool)                      # track 2·e + w
        self.slots: list[list[int]] = [[] for _ in range(4)]  # per track, slot per frame (-1 dead)
        self.cost_sum = np.zeros(4)
        self.cost_n = np.zeros(4)
        self.frames: list[int] = []

    def add(self, f: FrameCandidates) -> bool:
        """Grow by one frame; False when every trajectory is dead (restart needed)."""
        roots = [r for r in (0, 1) if f.valid[2 * r] or f.valid[2 * r + 1]]
        if not roots:
            return False
        pts = [f.elbow[2 * r] if f.valid[2 * r] else f.elbow[2 * r + 1] for r in roots]
        pick = _assign(self.elbow_hist, pts)
        slots_now = [-1] * 4
        for e in (0, 1):
            root = roots[pick[e]]
            self.elbow_root[e] = root
            self.elbow_hist[e] = (self.elbow_hist[e] + [pts[pick[e]]])[-2:]
            wr = [w for w in (0, 1) if f.valid[2 * root + w]]
            if not wr:
                for w in (0, 1):
                    self.alive[2 * e + w] = False
                continue
            wpick = _assign(self.wrist_hist[e], [f.wrist[2 * root + w] for w in wr])
            for w in (0, 1):
                slot = 2 * root + wr[wpick[w]]
                self.wrist_hist[e][w] = (self.wrist_hist[e][w] + [f.wrist[slot]])[-2:]
                slots_now[2 * e + w] = slot
        for k in range(4):
            slot = slots_now[k] if self.alive[k] else -1
            self.slots[k].append(slot)
            if slot >= 0:
                self.cost_sum[k] += min(f.unary[slot], 1e6)
                self.cost_n[k] += 1
        self.frames.append(f.index)
        return bool(self.alive.any())

    def choice(self) -> tuple[list[int], list[int]]:
        """Frames and slots of the best trajectory (alive at the end if any)."""
        mean = np.where(self.cost_n > 0, self.cost_sum / np.maximum(self.cost_n, 1), np.inf)
        rank = np.where(self.alive, mean, mean + 1e9)
        best = int(np.argmin(rank))
        return self.frames, self.slots[best]


def greedy(frames: list[FrameCandidates], n_frames: int) -> np.ndarray:
    """Slots (n_frames,) chosen by the paper's trajectory building (-1 = none)."""
    out = np.full(n_frames, -1, np.int64)
    epoch = _Epoch()
    for f in frames:
        if not epoch.add(f):
            idx, slots = epoch.choice()
            out[idx] = slots
            epoch = _Epoch()
            epoch.add(f)
    idx, slots = epoch.choice()
    if idx:
        out[idx] = slots
    return out
