"""The gRPC service (armpose.v1.ArmPose) around the core. The core never imports this
package.

Modules, one job each:
    server        the grpc.aio server on its own thread, health, reflection, shutdown
    servicer      the thin servicer: parse, limits, run, answer
    interceptors  log line + error mapping, concurrency limits
    requests      requests from raw bytes (enums checked), request-part cache
    messages      proto messages <-> core types
    arrays        the raw-bytes batch codec (FrameArrays, CandidateArrays)
    wire          hand-written protobuf wire bytes (the fast paths; why: its docstring)
    solving, tracking, kinematics   the calls' logic
    limits        the limits and the answer-size bounds
    work          inline / solver-thread work, deadline and cancellation checks
    status        exceptions -> gRPC status codes
"""

from armpose.service.limits import ServiceLimits
from armpose.service.server import SERVICE_NAME, Server, create_server, stop
from armpose.service.servicer import ArmPoseServicer

__all__ = ["ArmPoseServicer", "SERVICE_NAME", "Server", "ServiceLimits", "create_server", "stop"]
