"""The arm loaded into Pinocchio: forward kinematics, Jacobians, joint limits.

Frames (Pinocchio notation, ``oMf`` = placement of frame f in the root): the root
link is the arm's ``torso`` frame (x lateral, y up, z = x × y), ``base`` is DH frame 0,
``elbow`` and ``wrist`` are the joint centres.
"""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

from armpose.model.spec import ArmModelSpec
from armpose.model.urdf import BASE_FRAME, ELBOW_FRAME, WRIST_FRAME, generate_urdf
from armpose.solver.angles import limit_distances, wrap_angles


class PinocchioArm:
    """One arm size loaded into Pinocchio.

    Args:
        spec: the model file's content.
        upper_arm_m, forearm_m: segment lengths [m]; default: the model's.

    Not thread-safe (one ``pinocchio.Data``); use :class:`ArmModel` to share.
    """

    def __init__(self, spec: ArmModelSpec, upper_arm_m: float | None = None, forearm_m: float | None = None):
        self.spec = spec
        self.upper_arm_m = spec.upper_arm_m if upper_arm_m is None else float(upper_arm_m)
        self.forearm_m = spec.forearm_m if forearm_m is None else float(forearm_m)
        self.urdf = generate_urdf(spec, self.upper_arm_m, self.forearm_m)
        self.model = pin.buildModelFromXML(self.urdf)
        self.data = self.model.createData()
        self.base_id = self.model.getFrameId(BASE_FRAME)
        self.elbow_id = self.model.getFrameId(ELBOW_FRAME)
        self.wrist_id = self.model.getFrameId(WRIST_FRAME)
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)

    def forward(self, q: np.ndarray) -> None:
        """Run forward kinematics and update frame placements for q (4,) [rad]."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))

    def elbow_wrist_in_torso(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and wrist centres (3,) in the torso frame, origin at the shoulder [m]."""
        self.forward(q)
        return (self.data.oMf[self.elbow_id].translation.copy(),
                self.data.oMf[self.wrist_id].translation.copy())

    def frame_in_base(self, q: np.ndarray, frame_id: int) -> np.ndarray:
        """(4, 4) placement ``baseMf`` of a frame in DH frame 0 for q (4,) [rad, m]."""
        self.forward(q)
        return (self.data.oMf[self.base_id].inverse() * self.data.oMf[frame_id]).homogeneous

    def point_jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, 4) stacked linear Jacobians of elbow (rows 0–2) and wrist (3–5), torso axes [m/rad]."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        j_elbow = pin.getFrameJacobian(self.model, self.data, self.elbow_id, rf)[:3]
        j_wrist = pin.getFrameJacobian(self.model, self.data, self.wrist_id, rf)[:3]
        return np.vstack([j_elbow, j_wrist])

    def point_jacobian_dot_times_v(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(6,) ``J̇(q, q̇) · q̇`` of the elbow and wrist points in torso axes [m/s²].

        From Pinocchio's classical frame acceleration with zero joint acceleration.
        """
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros_like(v))
        pin.updateFramePlacements(self.model, self.data)
        rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return np.concatenate([
            pin.getFrameClassicalAcceleration(self.model, self.data, self.elbow_id, rf).linear,
            pin.getFrameClassicalAcceleration(self.model, self.data, self.wrist_id, rf).linear,
        ])

    def limit_distance(self, q: np.ndarray) -> np.ndarray:
        """(4,) how far each joint is outside its position limits, modulo 2π [rad] (0 inside)."""
        return limit_distances(wrap_angles(np.asarray(q, dtype=float), self.lower), self.lower, self.upper)

    def within_limits(self, q: np.ndarray, margin_rad: float = 0.0) -> bool:
        """True when every joint is within its limits (modulo 2π) up to ``margin_rad``."""
        return bool(np.all(self.limit_distance(q) <= margin_rad))


class ArmModel:
    """The loaded arm model with one Pinocchio instance per segment-length pair.

    Thread-safe: each thread gets its own Pinocchio data.
    """

    def __init__(self, spec: ArmModelSpec):
        self.spec = spec
        self._local = threading.local()

    def arm(self, upper_arm_m: float | None = None, forearm_m: float | None = None) -> PinocchioArm:
        """The Pinocchio arm for these lengths [m] (cached per thread)."""
        key = (self.spec.upper_arm_m if upper_arm_m is None else float(upper_arm_m),
               self.spec.forearm_m if forearm_m is None else float(forearm_m))
        cache = getattr(self._local, "arms", None)
        if cache is None:
            cache = self._local.arms = {}
        arm = cache.get(key)
        if arm is None:
            if len(cache) > 64:
                cache.clear()
            arm = cache[key] = PinocchioArm(self.spec, *key)
        return arm

    @property
    def urdf(self) -> str:
        """URDF text with the default lengths."""
        return self.arm().urdf
