"""``armpose track``'s library side: whole-body 2D keypoints to arm postures over a
sequence (docs/TRACK.md)."""

from armpose.track.pipeline import ArmTrack, TrackOptions, TrackResult, arm_input, run_track

__all__ = ["ArmTrack", "TrackOptions", "TrackResult", "arm_input", "run_track"]
