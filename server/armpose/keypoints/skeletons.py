"""Named 2D keypoint layouts: which index of a detector's output is which canonical joint
(:data:`armpose.body2d.JOINTS`).

Sources of the tables: OpenPose's ``poseParameters.cpp`` (BODY_25, COCO-18, BODY_25B),
the COCO keypoint and COCO-WholeBody definitions as MMPose's dataset metainfo writes them
(COCO-17, 133), AlphaPose's HALPE_26, MediaPipe's ``PoseLandmark`` (BlazePose 33) and
MMPose's ``h36m.py`` (H36M-17); cross-checked with Pose2Sim's ``skeletons.py``.

Convention:
    "left"/"right" are the person's own sides. ``neck`` is the point between the shoulders
    where the layout has one: OpenPose BODY_25 / COCO-18 ``Neck``, HALPE ``Neck``, BODY_25B
    ``UpperNeck`` (a little above the shoulder line), H36M ``Thorax``. ``mid_hip`` is the
    pelvis centre (BODY_25 ``MidHip``, HALPE ``Hip``, H36M ``Root``). Layouts without one
    simply do not hold that joint.
"""

from __future__ import annotations

from dataclasses import dataclass

from armpose.body2d import JOINTS
from armpose.errors import InvalidInputError


@dataclass(frozen=True)
class Skeleton:
    """One layout.

    Attributes:
        name: canonical lower-case name, e.g. ``"body25b"``.
        n_points: number of keypoints the detector writes per person.
        index: canonical joint name -> index in the detector's output.
        description: who writes it, for docs and messages.
    """

    name: str
    n_points: int
    index: dict[str, int]
    description: str

    @property
    def joints(self) -> tuple[str, ...]:
        """The canonical joints this layout holds, in :data:`JOINTS` order."""
        return tuple(j for j in JOINTS if j in self.index)


def _coco_like(n_points: int, name: str, description: str) -> Skeleton:
    # COCO-17 order, shared by HALPE_26 and COCO-WholeBody for their first 17 points.
    index = {"nose": 0, "left_shoulder": 5, "right_shoulder": 6, "left_elbow": 7, "right_elbow": 8,
             "left_wrist": 9, "right_wrist": 10, "left_hip": 11, "right_hip": 12}
    return Skeleton(name, n_points, index, description)


_HALPE = _coco_like(26, "halpe26", "AlphaPose / RTMPose HALPE_26 (Pose2Sim 0.10 default)")
_HALPE.index.update({"neck": 18, "mid_hip": 19})

SKELETONS: dict[str, Skeleton] = {s.name: s for s in (
    Skeleton("body25", 25, {"nose": 0, "neck": 1, "right_shoulder": 2, "right_elbow": 3, "right_wrist": 4,
                            "left_shoulder": 5, "left_elbow": 6, "left_wrist": 7, "mid_hip": 8,
                            "right_hip": 9, "left_hip": 12},
             "OpenPose BODY_25 (its default model)"),
    Skeleton("body25b", 25, {"nose": 0, "left_shoulder": 5, "right_shoulder": 6, "left_elbow": 7,
                             "right_elbow": 8, "left_wrist": 9, "right_wrist": 10, "left_hip": 11,
                             "right_hip": 12, "neck": 17},
             "OpenPose BODY_25B (experimental model; Pose2Sim's OpenPose default)"),
    Skeleton("coco18", 18, {"nose": 0, "neck": 1, "right_shoulder": 2, "right_elbow": 3, "right_wrist": 4,
                            "left_shoulder": 5, "left_elbow": 6, "left_wrist": 7, "right_hip": 8, "left_hip": 11},
             "OpenPose COCO model (18 points)"),
    _coco_like(17, "coco17", "COCO-17 as MMPose, RTMPose, YOLO-pose and COCO tools write it"),
    _HALPE,
    _coco_like(133, "wholebody133", "COCO-WholeBody 133 (MMPose / RTMW / DWPose)"),
    Skeleton("blazepose33", 33, {"nose": 0, "left_shoulder": 11, "right_shoulder": 12, "left_elbow": 13,
                                 "right_elbow": 14, "left_wrist": 15, "right_wrist": 16, "left_hip": 23,
                                 "right_hip": 24},
             "MediaPipe Pose / BlazePose 33 landmarks"),
    Skeleton("h36m17", 17, {"mid_hip": 0, "right_hip": 1, "left_hip": 4, "neck": 8, "left_shoulder": 11,
                            "left_elbow": 12, "left_wrist": 13, "right_shoulder": 14, "right_elbow": 15,
                            "right_wrist": 16},
             "Human3.6M 17 joints (MMPose h36m, VideoPose3D, MotionBERT)"),
)}

#: Spellings users type (Pose2Sim's, OpenPose's, MMPose's) -> canonical name.
ALIASES: dict[str, str] = {
    "body_25": "body25", "body_25b": "body25b", "coco": "coco18", "coco_18": "coco18", "coco-18": "coco18",
    "coco_17": "coco17", "coco-17": "coco17", "halpe_26": "halpe26", "halpe-26": "halpe26",
    "coco_133": "wholebody133", "coco-wholebody": "wholebody133", "wholebody": "wholebody133",
    "blazepose": "blazepose33", "mediapipe": "blazepose33", "blazepose_33": "blazepose33",
    "h36m": "h36m17", "h36m_17": "h36m17", "h36m-17": "h36m17",
}


def skeleton_named(name: str) -> Skeleton:
    """The layout called ``name`` (any spelling of :data:`ALIASES`, case-insensitive).

    Raises:
        InvalidInputError: on field ``skeleton``, listing the known names.
    """
    key = str(name).strip().lower()
    key = ALIASES.get(key, key)
    if key not in SKELETONS:
        raise InvalidInputError("skeleton", f"unknown skeleton {name!r}; known: {', '.join(SKELETONS)}")
    return SKELETONS[key]


def skeleton_for(n_points: int, name: str | None = None, source: str = "<input>") -> Skeleton:
    """The layout of a person with ``n_points`` keypoints: ``name`` when given (checked
    against the count), else the only layout with that count.

    Raises:
        InvalidInputError: naming ``source`` when the count does not fit ``name``, when two
            layouts share the count (25: BODY_25 or BODY_25B; 17: COCO-17 or H36M-17) or
            when no layout has it.
    """
    if name is not None:
        skeleton = skeleton_named(name)
        if skeleton.n_points != n_points:
            raise InvalidInputError(f"{source}: keypoints",
                                    f"{n_points} points per person, skeleton {skeleton.name} has {skeleton.n_points}")
        return skeleton
    matches = [s.name for s in SKELETONS.values() if s.n_points == n_points]
    if len(matches) == 1:
        return SKELETONS[matches[0]]
    if matches:
        raise InvalidInputError("skeleton", f"{source}: {n_points} points per person could be {' or '.join(matches)}; "
                                            f"say which with --skeleton (skeleton=...)")
    known = ", ".join(f"{s.name} ({s.n_points})" for s in SKELETONS.values())
    raise InvalidInputError(f"{source}: keypoints", f"{n_points} points per person fit no known skeleton: {known}")
