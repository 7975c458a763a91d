"""ArmPose: monocular 3D arm postures from a calibrated camera (closed-form ray–sphere
solver + a Denavit–Hartenberg arm model in Pinocchio). See README.md for the API."""

from armpose.api import ArmPose
from armpose.camera import Camera
from armpose.errors import ArmPoseError, CalibrationFileError, InvalidInputError, ModelFileError
from armpose.solver.flags import CandidateFlag, FrameStatus
from armpose.solver.inputs import BatchInput, SolveOptions
from armpose.model.spec import ArmModelSpec, load_model
from armpose.request import Frame, Shoulder, SolveRequest
from armpose.solver.solution import BatchSolution, Candidate, FrameSolution

__all__ = [
    "ArmPose", "ArmModelSpec", "ArmPoseError", "BatchInput", "BatchSolution", "CalibrationFileError",
    "Camera", "Candidate", "CandidateFlag", "Frame", "FrameSolution", "FrameStatus", "InvalidInputError",
    "ModelFileError", "Shoulder", "SolveOptions", "SolveRequest", "load_model",
]
