"""The arms as evidence for the sign of the torso's turn.

Which shoulder is nearer is what one view of the torso leaves ambiguous
(:mod:`armpose.scene.torso`). The arms are not ambiguous in the same way: under the wrong
sign, the arm postures that explain the keypoints are, in most frames, less plausible for
the arm model (joints past their limits, far from the comfortable workspace). So each
frame's arms are solved under both signs, and the difference of the best candidates'
total costs (the solver's own ranking cost, taken as a negative log-likelihood in nats,
times :data:`COST_WEIGHT`) votes for a sign in the same two-state chain as the torso cues.
"""

from __future__ import annotations

import numpy as np

from armpose.body2d import BodyTrack
from armpose.camera import Camera
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.scene.types import ArmLengths

#: Nats per unit of the solver's total cost.
COST_WEIGHT = 1.0
#: Cost of a frame whose arm has no candidate under a hypothesis.
NO_CANDIDATE_COST = 20.0


def best_costs(camera: Camera, track: BodyTrack, side: str, shoulders: np.ndarray, R_camera_body: np.ndarray,
               lengths: ArmLengths, sigma_px: float) -> np.ndarray:
    """(N,) the best candidate's total cost of one arm per frame (0 where the keypoints
    are absent: no evidence)."""
    from armpose.api import ArmPose  # local: the scene needs the solver only here

    elbow, wrist = track.point(f"{side}_elbow"), track.point(f"{side}_wrist")
    ok = np.isfinite(elbow).all(1) & np.isfinite(wrist).all(1) & np.isfinite(shoulders).all(1)
    ok &= (track.score(f"{side}_elbow") > 0.05) & (track.score(f"{side}_wrist") > 0.05)
    if not ok.any() or not (np.isfinite(lengths.upper_arm_m) and np.isfinite(lengths.forearm_m)):
        return np.zeros(track.n)
    inp = BatchInput.build(camera, np.where(ok[:, None], elbow, 0.0), np.where(ok[:, None], wrist, 0.0),
                           np.where(ok[:, None], shoulders, [0.0, 0.0, 1.0]), lengths.upper_arm_m, lengths.forearm_m,
                           R_camera_body=R_camera_body, elbow_confidence=ok.astype(float),
                           wrist_confidence=ok.astype(float), side=side)
    sol = _solver().solve_arrays(inp, SolveOptions(pixel_sigma_px=max(sigma_px, 1.0)))
    cost = np.where(sol.valid, sol.total_cost, np.inf).min(axis=1)
    cost = np.where(np.isfinite(cost), cost, NO_CANDIDATE_COST)
    return np.where(ok, np.minimum(cost, NO_CANDIDATE_COST), 0.0)


_SOLVER = None


def _solver():
    global _SOLVER
    if _SOLVER is None:
        from armpose.api import ArmPose

        _SOLVER = ArmPose()
    return _SOLVER


def sign_llr(costs_plus: np.ndarray, costs_minus: np.ndarray) -> np.ndarray:
    """(N,) log-odds of ψ > 0 from the arms' costs under ψ > 0 and ψ < 0."""
    return COST_WEIGHT * (costs_minus - costs_plus)
