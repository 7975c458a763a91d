"""Real motion capture for the benchmarks: trials of real arm movement
(:func:`load_trial`), a detector-like observation model (:func:`observe`) and a posture
prior fitted to real motion. See docs/REAL_MOTION.md."""

from armpose.realmotion.cameras import VIEWPOINTS, CameraSetup, camera_setups
from armpose.realmotion.observation import Observation, ObservationModel, observe
from armpose.realmotion.trial import MotionTrial, list_trials, load_trial

__all__ = ["VIEWPOINTS", "CameraSetup", "MotionTrial", "Observation", "ObservationModel", "camera_setups",
           "list_trials", "load_trial", "observe"]
