"""2D keypoints from the pose estimators users already run (docs/KEYPOINTS.md).

- :func:`read_body_tracks`: OpenPose / MMPose / MediaPipe JSON -> one
  :class:`armpose.body2d.BodyTrack` per person, in any of the layouts of :data:`SKELETONS`.
- :func:`frames_from_files`, :func:`read_arm`: the arm-only path behind ``armpose keypoints``.
"""

from armpose.keypoints.arm import ARM_INDICES, FORMATS, ArmKeypoints, arm_frames, frames_from_files, read_arm
from armpose.keypoints.reader import expand_paths, frame_number, read_body_tracks
from armpose.keypoints.skeletons import SKELETONS, Skeleton, skeleton_for, skeleton_named

__all__ = ["ARM_INDICES", "FORMATS", "SKELETONS", "ArmKeypoints", "Skeleton", "arm_frames", "expand_paths",
           "frame_number", "frames_from_files", "read_arm", "read_body_tracks", "skeleton_for", "skeleton_named"]
