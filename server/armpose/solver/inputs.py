"""What a solve needs, as arrays, and its validation (one place, field paths named).

Frames are validated one by one so that a batch can report a bad frame by index and
still answer the others (``BatchInput.validate`` returns the errors, it does not raise).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from armpose.camera import Camera
from armpose.errors import InvalidInputError
from armpose.solver.frames import FACING_CAMERA

SIDES = ("right", "left")
ROTATION_TOL = 1e-6  # max |RᵀR − I| of an accepted rotation matrix

# Physical ranges of the inputs (also documented in docs/SERVICE.md, "Ranges"). Beyond
# them the arithmetic loses its digits or overflows, so a value outside is a bad input,
# not a pose: keypoints within ±1e7 px (off-image points are allowed), the shoulder
# within 1 km of the camera, segment lengths 1 cm to 5 m.
MAX_PIXEL_PX = 1e7
MAX_DISTANCE_M = 1e3
MIN_SEGMENT_M, MAX_SEGMENT_M = 0.01, 5.0
# Options: (low, high) of each numeric field.
OPTION_RANGES = {
    "pixel_sigma_px": (0.0, 1e4), "limit_margin_sigmas": (0.0, 1e3), "miss_tolerance_sigmas": (0.0, 1e3),
    "double_root_tol_m": (0.0, 1.0), "straight_arm_tol_rad": (0.0, math.pi), "min_confidence": (0.0, 1.0),
    "weight_limit": (0.0, 1e6), "weight_comfort": (0.0, 1e6), "weight_geometry": (0.0, 1e6),
}


@dataclass(frozen=True)
class SolveOptions:
    """Tunable parts of the solver and the ranking.

    Attributes:
        pixel_sigma_px: standard deviation of the keypoint noise [px]; scales the soft
            limit margin, the miss tolerance and the covariance.
        limit_margin_sigmas: soft joint-limit margin, in standard deviations of the
            angular noise that ``pixel_sigma_px`` causes.
        miss_tolerance_sigmas: a ray may miss its sphere by this many σ (converted to
            metres at the shoulder's depth) and still count as a graze.
        keep_wrist_misses: keep the slots whose wrist ray misses its sphere by more than
            the tolerance, as the ray's point closest to the elbow (flagged GROSS_MISS,
            implausible, ranked by their geometry cost), instead of dropping them as the
            paper does (SPEC §4.3). The Viterbi decoder wants them: a frame where noise
            takes the wrist roots of the right elbow branch away would otherwise push a
            whole stretch of frames onto the other branch.
        double_root_tol_m: half-chord below which the two roots of a sphere are one [m].
        straight_arm_tol_rad: elbow flexion below which θ3 is flagged unobservable [rad].
        min_confidence: keypoints below this confidence make the frame LOW_CONFIDENCE.
        weight_limit, weight_comfort, weight_geometry: weights of the cost parts.
        covariance: also propagate ``pixel_sigma_px`` to each candidate's 3D covariance
            (armpose.solver.uncertainty: analytic first order, less than one solve's time).
    """

    pixel_sigma_px: float = 1.0
    limit_margin_sigmas: float = 3.0
    miss_tolerance_sigmas: float = 3.0
    keep_wrist_misses: bool = False
    double_root_tol_m: float = 1e-7
    straight_arm_tol_rad: float = 1e-3
    min_confidence: float = 0.05
    weight_limit: float = 10.0
    weight_comfort: float = 1.0
    weight_geometry: float = 1.0
    covariance: bool = False

    def validate(self, prefix: str = "options") -> None:
        """Raise :class:`InvalidInputError` for an option outside its range
        (:data:`OPTION_RANGES`; NaN and inf are outside every range)."""
        for name, value in self.__dict__.items():
            if isinstance(value, bool):
                continue
            low, high = OPTION_RANGES.get(name, (0.0, math.inf))
            if not (low <= value <= high) or not math.isfinite(value):  # math: 10x cheaper than numpy
                raise InvalidInputError(f"{prefix}.{name}", f"must be finite and in [{low:g}, {high:g}], got {value!r}")


@dataclass
class BatchInput:
    """N frames of one arm seen by one camera. Shapes are per frame (N, ...).

    Attributes:
        camera: intrinsics.
        elbow_px, wrist_px: (N, 2) keypoints [px].
        shoulder_in_camera_m: (N, 3) shoulder centre in the camera frame [m] (already
            resolved from its mode, see :func:`shoulder_from_depth`).
        upper_arm_m, forearm_m: (N,) segment lengths [m].
        R_camera_body: (N, 3, 3) body frame in the camera (columns: the person's
            right, up, backwards), default :data:`FACING_CAMERA`.
        elbow_confidence, wrist_confidence: (N,) detector confidences in [0, 1].
        side: ``"right"`` or ``"left"``.
    """

    camera: Camera
    elbow_px: np.ndarray
    wrist_px: np.ndarray
    shoulder_in_camera_m: np.ndarray
    upper_arm_m: np.ndarray
    forearm_m: np.ndarray
    R_camera_body: np.ndarray
    elbow_confidence: np.ndarray
    wrist_confidence: np.ndarray
    side: str = "right"
    field_names: dict[str, str] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.elbow_px.shape[0])

    @classmethod
    def build(cls, camera: Camera, elbow_px, wrist_px, shoulder_in_camera_m, upper_arm_m, forearm_m,
              R_camera_body=None, elbow_confidence=None, wrist_confidence=None,
              side: str = "right") -> "BatchInput":
        """Broadcast per-batch values to per-frame arrays and check shapes (raises)."""
        elbow_px = shaped_array(elbow_px, "elbow_px", (None, 2))
        n = elbow_px.shape[0]
        if side not in SIDES:
            raise InvalidInputError("side", f"must be 'right' or 'left', got {side!r}")
        rot = FACING_CAMERA if R_camera_body is None else R_camera_body
        return cls(
            camera=camera,
            elbow_px=elbow_px,
            wrist_px=shaped_array(wrist_px, "wrist_px", (n, 2)),
            shoulder_in_camera_m=_broadcast(shoulder_in_camera_m, "shoulder_in_camera_m", (n, 3)),
            upper_arm_m=_broadcast(upper_arm_m, "upper_arm_m", (n,)),
            forearm_m=_broadcast(forearm_m, "forearm_m", (n,)),
            R_camera_body=_broadcast(rot, "R_camera_body", (n, 3, 3)),
            elbow_confidence=_broadcast(1.0 if elbow_confidence is None else elbow_confidence,
                                        "elbow_confidence", (n,)),
            wrist_confidence=_broadcast(1.0 if wrist_confidence is None else wrist_confidence,
                                        "wrist_confidence", (n,)),
            side=side,
        )

    def _clearly_valid(self) -> bool:
        """Cheap test that every frame passes (a few reductions, so that small batches do
        not pay for the per-field search below); False means "look closer"."""
        if self.n == 0:
            return True
        if self.n == 1:
            return self._one_frame_clearly_valid()
        # A value shared by every frame may be a broadcast view (stride 0): check it once.
        shoulder, l1, l2, rot = (_distinct(a) for a in (self.shoulder_in_camera_m, self.upper_arm_m,
                                                         self.forearm_m, self.R_camera_body))
        total = self.elbow_px.sum() + self.wrist_px.sum() + shoulder.sum() + l1.sum() + l2.sum() + rot.sum()
        if not np.isfinite(total):
            return False
        conf = np.concatenate([_distinct(self.elbow_confidence), _distinct(self.wrist_confidence)])
        if not (shoulder[:, 2].min() > 0 and conf.min() >= 0 and conf.max() <= 1):
            return False
        lengths = np.concatenate([l1, l2])
        pixels = (self.elbow_px.min(), self.elbow_px.max(), self.wrist_px.min(), self.wrist_px.max())
        if not (MIN_SEGMENT_M <= lengths.min() and lengths.max() <= MAX_SEGMENT_M
                and max(map(abs, pixels)) <= MAX_PIXEL_PX and np.abs(shoulder).max() <= MAX_DISTANCE_M):
            return False
        if not (rot == rot[:1]).all():
            return False
        return _proper_rotation(tuple(rot[0].ravel().tolist()))

    def _one_frame_clearly_valid(self) -> bool:
        """:meth:`_clearly_valid` of a single frame on Python floats: the numpy reductions
        cost about as much as the compiled solve of one frame."""
        points = self.elbow_px.ravel().tolist() + self.wrist_px.ravel().tolist()
        shoulder = self.shoulder_in_camera_m.ravel().tolist()
        lengths = self.upper_arm_m.ravel().tolist() + self.forearm_m.ravel().tolist()
        conf = self.elbow_confidence.ravel().tolist() + self.wrist_confidence.ravel().tolist()
        rot = tuple(self.R_camera_body.ravel().tolist())
        if len(points) != 4 or len(shoulder) != 3 or len(lengths) != 2 or len(conf) != 2 or len(rot) != 9:
            return False
        if not all(map(math.isfinite, points + shoulder + lengths + list(rot))):
            return False
        return (shoulder[2] > 0 and MIN_SEGMENT_M <= min(lengths) and max(lengths) <= MAX_SEGMENT_M
                and all(0 <= c <= 1 for c in conf) and max(map(abs, points)) <= MAX_PIXEL_PX
                and max(map(abs, shoulder)) <= MAX_DISTANCE_M and _proper_rotation(rot))

    def slice(self, start: int, stop: int) -> "BatchInput":
        """Frames ``start:stop`` (views, no copy)."""
        per_frame = ("elbow_px", "wrist_px", "shoulder_in_camera_m", "upper_arm_m", "forearm_m",
                     "R_camera_body", "elbow_confidence", "wrist_confidence")
        return replace(self, **{name: getattr(self, name)[start:stop] for name in per_frame})

    def placeholders(self, skip: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """(shoulder, l1, l2, elbow_px, wrist_px) with harmless values in the frames that
        ``skip`` (N,) bool marks (None: none), so that no computation meets NaN or zero there."""
        arrays = (self.shoulder_in_camera_m, self.upper_arm_m, self.forearm_m, self.elbow_px, self.wrist_px)
        if skip is None:
            return arrays
        shoulder, l1, l2, elbow_px, wrist_px = arrays
        return (np.where(skip[:, None], np.array([0.0, 0.0, 1.0]), shoulder), np.where(skip, 0.5, l1),
                np.where(skip, 0.5, l2), np.where(skip[:, None], 0.0, elbow_px), np.where(skip[:, None], 0.0, wrist_px))

    def validate(self) -> list[InvalidInputError]:
        """Check every frame; return one error per bad frame (first bad field), in order."""
        if self._clearly_valid():
            return []
        bad: dict[int, InvalidInputError] = {}

        def check(mask: np.ndarray, name: str, reason: str) -> None:
            for i in np.flatnonzero(mask):
                bad.setdefault(int(i), InvalidInputError(name, reason, frame=int(i)))

        shoulder = self.shoulder_in_camera_m
        with np.errstate(invalid="ignore"):
            for name in ("elbow_px", "wrist_px"):
                value = getattr(self, name)
                check(~np.isfinite(value).all(axis=1), name, "must be finite (got NaN or inf)")
                check(~(np.abs(value) <= MAX_PIXEL_PX).all(axis=1), name, f"must be within ±{MAX_PIXEL_PX:g} px")
            check(~np.isfinite(shoulder).all(axis=1), "shoulder", "must be finite (got NaN or inf)")
            check(~(shoulder[:, 2] > 0), "shoulder", "must be in front of the camera (z > 0)")
            check(~(np.abs(shoulder) <= MAX_DISTANCE_M).all(axis=1), "shoulder",
                  f"must be within {MAX_DISTANCE_M:g} m of the camera")
            for name in ("upper_arm_m", "forearm_m"):
                value = getattr(self, name)
                check(~np.isfinite(value), name, "must be finite")
                check(~(value > 0), name, "segment length must be > 0")
                check(~((value >= MIN_SEGMENT_M) & (value <= MAX_SEGMENT_M)), name,
                      f"segment length must be in [{MIN_SEGMENT_M:g}, {MAX_SEGMENT_M:g}] m")
            rot = self.R_camera_body
            # Usually every frame shares one rotation: check it once.
            shared = rot.shape[0] > 0 and bool(np.all(rot == rot[:1]))
            problems = rotation_problems(rot[:1] if shared else rot)
            for reason, mask in problems.items():
                check(np.broadcast_to(mask, rot.shape[:1]) if shared else mask, "R_camera_body", reason)
            for name in ("elbow_confidence", "wrist_confidence"):
                value = getattr(self, name)
                check(~((value >= 0) & (value <= 1)), name, "must be in [0, 1]")
        return [bad[i] for i in sorted(bad)]


def _distinct(a: np.ndarray) -> np.ndarray:
    """``a[:1]`` when ``a`` repeats one row along axis 0 by a zero stride (a broadcast
    view: every frame shares the value), else ``a``."""
    return a[:1] if a.ndim and a.shape[0] > 1 and a.strides[0] == 0 else a


def rotation_problems(rot: np.ndarray) -> dict[str, np.ndarray]:
    """Why each of the (K, 3, 3) matrices is not a proper rotation: reason -> (K,) mask
    (the one rotation check of the product; a matrix fails at most one, in this order)."""
    finite = np.isfinite(rot).all(axis=(1, 2))
    safe = np.where(finite[:, None, None], rot, np.eye(3))
    ortho = np.abs(np.einsum("nji,njk->nik", safe, safe) - np.eye(3)).max(axis=(1, 2)) < ROTATION_TOL
    proper = np.linalg.det(safe) > 0
    return {"must be finite": ~finite,
            "must be a rotation matrix (RᵀR = I within 1e-6)": finite & ~ortho,
            "must be a proper rotation (det = +1)": finite & ortho & ~proper}


def check_rotation(value, name: str) -> np.ndarray:
    """``value`` (3 × 3, or 9 numbers row-major) as a (3, 3) proper rotation; raises
    :class:`InvalidInputError` naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"must be a 3x3 rotation (9 numbers, row-major): {exc}") from exc
    arr = shaped_array(arr.reshape(3, 3) if arr.size == 9 else arr, name, (3, 3))
    for reason, mask in rotation_problems(arr[None]).items():
        if mask[0]:
            raise InvalidInputError(name, reason)
    return arr


@functools.lru_cache(maxsize=256)
def _proper_rotation(row_major: tuple[float, ...]) -> bool:
    """True when the finite 3x3 ``row_major`` is a proper rotation (:func:`rotation_problems`).
    Cached: a stream or a client usually sends one rotation again and again."""
    return not any(mask[0] for mask in rotation_problems(np.array(row_major).reshape(1, 3, 3)).values())


def shoulder_from_depth(camera: Camera, shoulder_px, depth_m) -> np.ndarray:
    """Shoulder centres (N, 3) [m] from their pixels (N, 2) and depths Z0 (N,) (SPEC §5 b, c).

    ``P1 = Z0 · d1 / d1_z``; the scale-free mode is ``depth_m = 1``.
    """
    px = np.atleast_2d(np.asarray(shoulder_px, dtype=float))
    depth = np.broadcast_to(np.asarray(depth_m, dtype=float), px.shape[:1])
    return camera.pixels_to_rays(px) * depth[:, None]


def shaped_array(value, name: str, shape: tuple, free_dim: str = "N") -> np.ndarray:
    """``value`` as float64 of ``shape`` (``None`` = any length, shown as ``free_dim``);
    raises :class:`InvalidInputError` naming ``name`` otherwise."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"must be numbers: {exc}") from exc
    if arr.ndim != len(shape) or any(want is not None and got != want for got, want in zip(arr.shape, shape)):
        want = tuple(free_dim if s is None else s for s in shape)
        raise InvalidInputError(name, f"must have shape {want}, got {arr.shape}")
    return arr


def _broadcast(value, name: str, shape: tuple) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
        return np.ascontiguousarray(np.broadcast_to(arr, shape))
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"cannot be read as shape {shape}: {exc}") from exc
