"""The one place where errors become gRPC status codes.

=================================  ==================  ===================================
error                              code                details
=================================  ==================  ===================================
:class:`armpose.InvalidInputError` INVALID_ARGUMENT    BadRequest, one field violation
                                                       (``field`` = request path)
:class:`ResourceLimitError`        RESOURCE_EXHAUSTED  QuotaFailure (limit name, value)
:class:`Unavailable`               UNIMPLEMENTED       message only
:class:`DeadlineExceeded`          DEADLINE_EXCEEDED   message only
:class:`Cancelled`                 CANCELLED           message only
:class:`armpose.ModelFileError`,   INVALID_ARGUMENT    BadRequest (the file's field)
:class:`armpose.CalibrationFileError`
anything else                      INTERNAL            generic message; trace logged only
=================================  ==================  ===================================
"""

from __future__ import annotations

import grpc
from google.protobuf import any_pb2
from google.rpc import code_pb2, error_details_pb2, status_pb2

from armpose.errors import CalibrationFileError, InvalidInputError, ModelFileError

INTERNAL_MESSAGE = "internal error in the ArmPose server (details are in its log)"


class ResourceLimitError(Exception):
    """A request is beyond a documented size limit.

    Attributes:
        limit: name of the limit, e.g. ``"max_batch_frames"``.
        value: what the request needs.
        maximum: what the server allows.
    """

    def __init__(self, limit: str, value: int, maximum: int, hint: str = "") -> None:
        self.limit, self.value, self.maximum = limit, value, maximum
        super().__init__(f"{limit}: request needs {value}, the server allows {maximum}" + (f"; {hint}" if hint else ""))


class Unavailable(Exception):
    """A call this server build cannot answer (its core module is not installed)."""


class DeadlineExceeded(Exception):
    """The client's deadline passed while the call was running (or a stream was idle
    for longer than the server allows)."""


class Cancelled(Exception):
    """The call was cancelled (by the client, or by the server at the end of its
    shutdown grace) while its work was running."""


def to_status(exc: BaseException) -> tuple[grpc.StatusCode, status_pb2.Status]:
    """The gRPC code and the google.rpc.Status (with details) for an exception."""
    if isinstance(exc, InvalidInputError):
        return _bad_request(exc.path, exc.reason, str(exc) if exc.path else exc.reason)
    if isinstance(exc, (ModelFileError, CalibrationFileError)):
        return _bad_request(exc.field, exc.reason, str(exc))
    if isinstance(exc, ResourceLimitError):
        detail = error_details_pb2.QuotaFailure(violations=[error_details_pb2.QuotaFailure.Violation(
            subject=exc.limit, description=str(exc))])
        return grpc.StatusCode.RESOURCE_EXHAUSTED, _status(code_pb2.RESOURCE_EXHAUSTED, str(exc), detail)
    if isinstance(exc, Unavailable):
        return grpc.StatusCode.UNIMPLEMENTED, _status(code_pb2.UNIMPLEMENTED, str(exc))
    if isinstance(exc, Cancelled):
        return grpc.StatusCode.CANCELLED, _status(code_pb2.CANCELLED, str(exc) or "cancelled")
    if isinstance(exc, DeadlineExceeded):
        return grpc.StatusCode.DEADLINE_EXCEEDED, _status(code_pb2.DEADLINE_EXCEEDED, str(exc) or "deadline exceeded")
    return grpc.StatusCode.INTERNAL, _status(code_pb2.INTERNAL, INTERNAL_MESSAGE)


def _bad_request(field: str, reason: str, message: str) -> tuple[grpc.StatusCode, status_pb2.Status]:
    detail = error_details_pb2.BadRequest(field_violations=[
        error_details_pb2.BadRequest.FieldViolation(field=field, description=reason)])
    return grpc.StatusCode.INVALID_ARGUMENT, _status(code_pb2.INVALID_ARGUMENT, message, detail)


def _status(code: int, message: str, detail=None) -> status_pb2.Status:
    status = status_pb2.Status(code=code, message=message)
    if detail is not None:
        packed = any_pb2.Any()
        packed.Pack(detail)
        status.details.append(packed)
    return status
