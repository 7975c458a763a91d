"""The scene from 2D keypoints alone (issue 12, docs/TRACK.md): torso orientation,
shoulder depth, segment lengths and left/right swaps of a :class:`armpose.body2d.BodyTrack`.

    >>> from armpose.scene import SceneHints, estimate_scene
    >>> scene = estimate_scene(track, camera, SceneHints(height_m=1.75))  # doctest: +SKIP
    >>> scene.shoulder_in_camera_m["right"].shape, scene.lengths["right"].upper_arm_m  # doctest: +SKIP
"""

from armpose.scene.estimate import estimate_scene
from armpose.scene.profile import SubjectProfile
from armpose.scene.types import ArmLengths, CameraGeometry, SceneEstimate, SceneHints, camera_geometry

__all__ = ["ArmLengths", "CameraGeometry", "SceneEstimate", "SceneHints", "SubjectProfile", "camera_geometry",
           "estimate_scene"]
