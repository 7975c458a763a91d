"""The solver: camera rays → ray–sphere roots → inverse kinematics → limits → ranking.

Modules, in the order a solve runs them (docs/ARCHITECTURE.md walks through the chain):

- :mod:`.inputs`: :class:`SolveOptions`, :class:`BatchInput` and their validation;
- :mod:`.frames`: every rotation between camera, body, torso, model and DH base frames;
- :mod:`.batch`: :func:`solve_batch` (placeholders, rays; chunks over threads with
  :mod:`.threads`) around
- :mod:`.kernel`: the compiled per-frame solve, built from the stages in
  :mod:`.ray_sphere` (roots and their gradients), :mod:`.joints` (IK),
  :mod:`.angles` (wrapping, limit distance), :mod:`.ranking` (branch choice, costs) and
  :mod:`.numeric`;
- :mod:`.arrays`: compiled entry points on the same stages for :mod:`.posture`,
  :mod:`armpose.motion` and :mod:`.uncertainty` (covariances);
- :mod:`.solution`, :mod:`.flags`: what a solve returns.
"""

from armpose.solver.batch import solve_batch
from armpose.solver.flags import CandidateFlag, FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.solver.solution import BatchSolution, Candidate, FrameSolution

__all__ = ["BatchInput", "BatchSolution", "Candidate", "CandidateFlag", "FrameSolution", "FrameStatus",
           "SolveOptions", "solve_batch"]
