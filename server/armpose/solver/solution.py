"""Results of a solve: the batch arrays and their per-frame, per-candidate views."""

from __future__ import annotations

import operator
from dataclasses import dataclass, field

import numpy as np

from armpose.errors import InvalidInputError
from armpose.solver.flags import CandidateFlag, FrameStatus

ROOTS = ("near", "far")
COST_PARTS = ("limit", "comfort", "geometry", "motion")  # BatchSolution.cost[..., j]
SLOTS = 4  # slot k = 2 · elbow_root + wrist_root


@dataclass
class Candidate:
    """One arm posture that explains the keypoints.

    Attributes:
        slot: 2 · elbow_root + wrist_root (0..3), stable across frames.
        elbow_root, wrist_root: ``"near"`` or ``"far"`` root of the ray–sphere quadratic.
        elbow_in_camera_m, wrist_in_camera_m: (3,) joint centres, camera frame [m].
        elbow_in_torso_m, wrist_in_torso_m: (3,) the same in the arm's torso frame,
            origin at the shoulder [m].
        joint_angles_rad: (4,) q1..q4 [rad], wrapped into ``[lower, lower + 2π)``.
        ik_branch: which of the four IK branches (armpose.solver.joints) gave these angles.
        limit_distance_rad: (4,) per joint, how far outside its limits [rad].
        flags: bit field of :class:`CandidateFlag`.
        elbow_miss_m, wrist_miss_m: how far the ray passes outside its sphere [m].
        elbow_incidence, wrist_incidence: |cos| between ray and sphere normal (0 = tangent).
        cost: parts ``limit``, ``comfort``, ``geometry``, ``motion`` and ``total``.
        plausible: no joint beyond its soft limit margin and no gross ray miss.
        elbow_covariance_m2, wrist_covariance_m2: (3, 3) first-order covariance from the
            pixel noise, camera frame [m²] (``None`` unless requested).
    """

    slot: int
    elbow_root: str
    wrist_root: str
    elbow_in_camera_m: np.ndarray
    wrist_in_camera_m: np.ndarray
    elbow_in_torso_m: np.ndarray
    wrist_in_torso_m: np.ndarray
    joint_angles_rad: np.ndarray
    ik_branch: int
    limit_distance_rad: np.ndarray
    flags: int
    elbow_miss_m: float
    wrist_miss_m: float
    elbow_incidence: float
    wrist_incidence: float
    cost: dict[str, float]
    plausible: bool
    elbow_covariance_m2: np.ndarray | None = None
    wrist_covariance_m2: np.ndarray | None = None

    @property
    def flag_names(self) -> list[str]:
        """Names of the flags that are set."""
        return CandidateFlag.names(self.flags)


@dataclass
class FrameSolution:
    """Candidates of one frame, best first."""

    index: int
    status: FrameStatus
    candidates: list[Candidate]
    error: InvalidInputError | None = None

    @property
    def best(self) -> Candidate | None:
        """Best-ranked candidate, or None when there is none."""
        return self.candidates[0] if self.candidates else None


@dataclass
class BatchSolution:
    """Vectorised results for N frames x 4 candidate slots (see :class:`Candidate`).

    ``order[i]`` lists frame i's valid slots best first, padded with -1; ``count[i]`` is
    how many there are. Arrays of invalid slots hold zeros.
    """

    status: np.ndarray            # (N,) FrameStatus values
    valid: np.ndarray             # (N, 4) bool
    elbow_in_camera_m: np.ndarray  # (N, 4, 3)
    wrist_in_camera_m: np.ndarray  # (N, 4, 3)
    elbow_in_torso_m: np.ndarray   # (N, 4, 3)
    wrist_in_torso_m: np.ndarray   # (N, 4, 3)
    joint_angles_rad: np.ndarray  # (N, 4, 4)
    ik_branch: np.ndarray         # (N, 4) int8
    limit_distance_rad: np.ndarray  # (N, 4, 4)
    flags: np.ndarray             # (N, 4) uint32
    elbow_miss_m: np.ndarray      # (N, 4)
    wrist_miss_m: np.ndarray      # (N, 4)
    elbow_incidence: np.ndarray   # (N, 4)
    wrist_incidence: np.ndarray   # (N, 4)
    cost: np.ndarray              # (N, 4, 4) limit, comfort, geometry, motion
    total_cost: np.ndarray        # (N, 4)
    plausible: np.ndarray         # (N, 4) bool
    order: np.ndarray             # (N, 4) int8, -1 padded
    count: np.ndarray             # (N,) int8
    errors: list[InvalidInputError] = field(default_factory=list)
    elbow_covariance_m2: np.ndarray | None = None  # (N, 4, 3, 3)
    wrist_covariance_m2: np.ndarray | None = None  # (N, 4, 3, 3)

    @property
    def wrist_miss_kept(self) -> np.ndarray:
        """(N, 4) bool: slots kept although their wrist ray misses beyond the tolerance
        (``SolveOptions.keep_wrist_misses``, flag WRIST_MISS_KEPT); the paper drops them."""
        return (self.flags & np.uint32(CandidateFlag.WRIST_MISS_KEPT)) != 0

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.status.shape[0])

    @classmethod
    def allocate(cls, n: int) -> "BatchSolution":
        """Uninitialised arrays for ``n`` frames (the solver fills every one)."""
        e = np.empty
        return cls(
            status=e(n, np.int8), valid=e((n, SLOTS), bool),
            elbow_in_camera_m=e((n, SLOTS, 3)), wrist_in_camera_m=e((n, SLOTS, 3)),
            elbow_in_torso_m=e((n, SLOTS, 3)), wrist_in_torso_m=e((n, SLOTS, 3)),
            joint_angles_rad=e((n, SLOTS, 4)), ik_branch=e((n, SLOTS), np.int8),
            limit_distance_rad=e((n, SLOTS, 4)), flags=e((n, SLOTS), np.uint32),
            elbow_miss_m=e((n, SLOTS)), wrist_miss_m=e((n, SLOTS)),
            elbow_incidence=e((n, SLOTS)), wrist_incidence=e((n, SLOTS)),
            cost=e((n, SLOTS, 4)), total_cost=e((n, SLOTS)), plausible=e((n, SLOTS), bool),
            order=e((n, SLOTS), np.int8), count=e(n, np.int8),
        )

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The per-slot arrays from ``status`` to ``count``, in field order (what
        :func:`armpose.solver.kernel.solve_frames` writes)."""
        return _kernel_arrays(self)

    def merge_errors(self, errors: list[InvalidInputError]) -> None:
        """Add ``errors`` of frames found bad before the solve (e.g. while converting a
        request): they replace the solve's own error of the same frame and mark it
        INVALID_INPUT."""
        if not errors:
            return
        merged = {e.frame: e for e in self.errors}
        merged.update({e.frame: e for e in errors})
        self.errors = [merged[i] for i in sorted(merged)]
        self.status[[e.frame for e in errors]] = FrameStatus.INVALID_INPUT

    def candidate(self, frame: int, slot: int) -> Candidate:
        """The candidate in ``slot`` of ``frame`` as a dataclass."""
        i, k = frame, slot
        cost = {name: float(self.cost[i, k, j]) for j, name in enumerate(COST_PARTS)}
        cost["total"] = float(self.total_cost[i, k])
        cov = self.elbow_covariance_m2
        return Candidate(
            slot=k, elbow_root=ROOTS[k // 2], wrist_root=ROOTS[k % 2],
            elbow_in_camera_m=self.elbow_in_camera_m[i, k].copy(),
            wrist_in_camera_m=self.wrist_in_camera_m[i, k].copy(),
            elbow_in_torso_m=self.elbow_in_torso_m[i, k].copy(),
            wrist_in_torso_m=self.wrist_in_torso_m[i, k].copy(),
            joint_angles_rad=self.joint_angles_rad[i, k].copy(),
            ik_branch=int(self.ik_branch[i, k]),
            limit_distance_rad=self.limit_distance_rad[i, k].copy(),
            flags=int(self.flags[i, k]),
            elbow_miss_m=float(self.elbow_miss_m[i, k]), wrist_miss_m=float(self.wrist_miss_m[i, k]),
            elbow_incidence=float(self.elbow_incidence[i, k]),
            wrist_incidence=float(self.wrist_incidence[i, k]),
            cost=cost, plausible=bool(self.plausible[i, k]),
            elbow_covariance_m2=None if cov is None else cov[i, k].copy(),
            wrist_covariance_m2=None if self.wrist_covariance_m2 is None else self.wrist_covariance_m2[i, k].copy(),
        )

    def frame(self, index: int) -> FrameSolution:
        """Frame ``index`` with its candidates best first."""
        status = FrameStatus(int(self.status[index]))
        error = next((e for e in self.errors if e.frame == index), None)
        slots = [int(k) for k in self.order[index, : int(self.count[index])]]
        return FrameSolution(index=index, status=status, candidates=[self.candidate(index, k) for k in slots],
                             error=error)

    def frames(self) -> list[FrameSolution]:
        """Every frame (slow path; for reports and tests)."""
        return [self.frame(i) for i in range(self.n)]


KERNEL_FIELDS = ("status", "valid", "elbow_in_camera_m", "wrist_in_camera_m", "elbow_in_torso_m", "wrist_in_torso_m",
                 "joint_angles_rad", "ik_branch", "limit_distance_rad", "flags", "elbow_miss_m", "wrist_miss_m",
                 "elbow_incidence", "wrist_incidence", "cost", "total_cost", "plausible", "order", "count")
_kernel_arrays = operator.attrgetter(*KERNEL_FIELDS)
