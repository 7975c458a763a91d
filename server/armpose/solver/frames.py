"""Every rotation between the solver's frames, in one place (SPEC §2).

Naming: ``R_a_b`` holds the axes of frame b expressed in frame a, so that
``x_a = R_a_b · x_b`` and ``R_a_c = R_a_b · R_b_c`` (Pinocchio writes the placement as
``aMb``). Points are ``<point>_in_<frame>_m``. Frames:

- ``camera``: OpenCV's, x right, y down, z forward; origin at the optical centre.
- ``body``: the person's, x = their right, y = up, z = backwards; ``R_camera_body`` is
  an input (default :data:`FACING_CAMERA`).
- ``torso``: the arm's torso frame, origin at the shoulder, x lateral (away from the
  body's midline), y up, z = x × y. For the right arm it is the body frame; the left
  arm's is the body frame turned by π about y (:data:`R_TORSO_BODY_LEFT`).
- ``model torso``: the torso frame of the right-arm model. The left arm is solved as the
  mirror image of the right: its torso coordinates map to the model's by
  :data:`MIRROR_LEFT` (z → −z), i.e. body coordinates by :data:`MIRROR_LATERAL` (x → −x),
  so the right-arm model and its limits serve both arms.
- ``base``: DH frame 0 of the model; ``R_torso_base`` comes from the model file
  (``[base] rotation_rpy_deg``).
"""

from __future__ import annotations

import numpy as np

# R_camera_body of a person upright and facing the camera.
FACING_CAMERA = np.diag([-1.0, -1.0, 1.0])
# The left arm's torso frame in body axes (π about y); the right arm's is the identity.
R_TORSO_BODY_LEFT = np.diag([-1.0, 1.0, -1.0])
# Sagittal mirror of body coordinates (x → −x): the left arm seen as a right arm.
MIRROR_LATERAL = np.diag([-1.0, 1.0, 1.0])
# The same mirror on the left arm's torso coordinates (z → −z), = MIRROR_LATERAL · R_TORSO_BODY_LEFTᵀ.
MIRROR_LEFT = np.array([1.0, 1.0, -1.0])


def arm_rotations(R_camera_body: np.ndarray, side: str, R_torso_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R_torso_camera, R_base_camera)`` (K, 3, 3) of body rotations ``R_camera_body``
    (K, 3, 3): camera axes in the arm's torso axes and in DH base axes (the latter with the
    left arm's mirror)."""
    R_body_camera = np.swapaxes(R_camera_body, 1, 2)
    R_base_torso = R_torso_base.T
    if side == "left":
        return R_TORSO_BODY_LEFT @ R_body_camera, R_base_torso @ MIRROR_LATERAL @ R_body_camera
    return R_body_camera, R_base_torso @ R_body_camera


def R_camera_model_torso(R_camera_body: np.ndarray, side: str) -> np.ndarray:
    """(3, 3) the right-arm model's torso axes in camera axes (for the left arm, mirrored)."""
    return R_camera_body @ MIRROR_LATERAL if side == "left" else R_camera_body


def R_camera_base(R_camera_body: np.ndarray, side: str, R_torso_base: np.ndarray) -> np.ndarray:
    """(3, 3) DH base axes in camera axes (the inverse of :func:`arm_rotations`' second)."""
    return R_camera_model_torso(R_camera_body, side) @ R_torso_base


def R_torso_camera(R_camera_body: np.ndarray, side: str) -> np.ndarray:
    """(3, 3) camera axes in the arm's torso axes."""
    return R_TORSO_BODY_LEFT @ R_camera_body.T if side == "left" else R_camera_body.T


def to_model_torso(points_in_torso: np.ndarray, side: str) -> np.ndarray:
    """Points (..., 3) in the arm's torso frame → the right-arm model's torso frame
    (the mirror is its own inverse, so this also maps back)."""
    return points_in_torso * MIRROR_LEFT if side == "left" else points_in_torso


def unit(v: np.ndarray) -> np.ndarray:
    """Rows of ``v`` (..., 3) divided by their norms; NaN (or a zero row) gives NaN, never a
    warning: callers mark absent joints with NaN and keep going."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)
