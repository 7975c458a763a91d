"""The public Python API: one object that holds the model and solves requests.

Example:
    >>> import numpy as np
    >>> from armpose import ArmPose, Camera, Frame, Shoulder, SolveRequest
    >>> arm = ArmPose()                                  # embedded human-arm model
    >>> cam = Camera(fx_px=1400, fy_px=1400, cx_px=960, cy_px=540)
    >>> req = SolveRequest(cam, [Frame(elbow_px=[900, 700], wrist_px=[880, 860],
    ...                                shoulder=Shoulder("position", position_in_camera_m=[-0.1, 0.05, 2.5]))])
    >>> best = arm.solve(req)[0].best                    # FrameSolution -> Candidate
    >>> best.joint_angles_rad.shape
    (4,)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armpose.solver.batch import solve_batch
from armpose.errors import InvalidInputError
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.model.kinematics import ArmModel
from armpose.model.spec import ArmModelSpec, load_model
from armpose.request import SolveRequest
from armpose.solver.solution import BatchSolution, FrameSolution


class ArmPose:
    """The arm model and the solver behind one object (thread-safe).

    Args:
        model: a model file path, an :class:`ArmModelSpec`, or ``None`` for the embedded
            ``models/human_arm.toml``.
    """

    def __init__(self, model: str | Path | ArmModelSpec | None = None):
        self.spec = model if isinstance(model, ArmModelSpec) else load_model(model)
        self.kinematics = ArmModel(self.spec)

    def solve_arrays(self, inp: BatchInput, options: SolveOptions = SolveOptions(),
                     default_q3: np.ndarray | None = None) -> BatchSolution:
        """Vectorised solve of N frames given as arrays (the fast path)."""
        options.validate()
        return solve_batch(self.spec, inp, options, default_q3)

    def solve_batch(self, request: SolveRequest) -> BatchSolution:
        """Solve every frame of a request; bad frames are in ``errors``, others answered."""
        inp, conversion_errors = request.to_batch(self.spec)
        solution = self.solve_arrays(inp, request.options)
        solution.merge_errors(conversion_errors)
        return solution

    def solve(self, request: SolveRequest) -> list[FrameSolution]:
        """Solve and return each frame's candidates best first."""
        return self.solve_batch(request).frames()

    def solve_strict(self, request: SolveRequest) -> list[FrameSolution]:
        """As :meth:`solve` but raise the first frame's :class:`InvalidInputError`."""
        solution = self.solve_batch(request)
        if solution.errors:
            raise solution.errors[0]
        return solution.frames()


__all__ = ["ArmPose", "InvalidInputError"]
