"""Python client of the ArmPose gRPC service (armpose.v1): numpy in, dataclasses out.

It depends only on the generated ``armpose_proto`` package and grpcio, never on the
``armpose`` server package. See docs/SERVICE.md.
"""

from armpose_client.client import ArmPoseClient, ArmPoseRpcError, FrameChunk
from armpose_client.credentials import read_token, tls_credentials
from armpose_client.types import (BatchResult, Camera, Candidate, CandidateArrays, CandidateFlag, FrameError,
                                  FrameResult, FrameStatus, ModelInfo, MotionResult, SolveOptions, TrackResult,
                                  Violation)

__all__ = [
    "ArmPoseClient", "ArmPoseRpcError", "BatchResult", "Camera", "Candidate", "CandidateArrays", "CandidateFlag",
    "FrameChunk", "FrameError", "FrameResult", "FrameStatus", "ModelInfo", "MotionResult", "SolveOptions",
    "TrackResult", "Violation", "read_token", "tls_credentials",
]
