"""Real motion capture for the benchmarks: trials of real arm movement
(:func:`load_trial`), a detector-like observation model (:func:`observe`) and a posture
prior fitted to real motion. See docs/REAL_MOTION.md."""

from armpose.realmotion.trial import MotionTrial, list_trials, load_trial

__all__ = ["MotionTrial", "list_trials", "load_trial"]
