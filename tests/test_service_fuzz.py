"""Fuzz every armpose.v1.ArmPose rpc (hypothesis, bounded to well under a minute): fields
overwritten by extreme or malformed values at any depth, and raw random or bit-flipped
bytes. No INTERNAL, no NaN or inf in any answer, every INVALID_ARGUMENT names a field of
the request (tests/service_fuzz_cases.py). benchmarks/fuzz.py runs the same cases longer.
"""

from __future__ import annotations

import grpc
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import service_fuzz_cases as fc
from armpose.service import ServiceLimits, create_server, stop

CASES = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


class HypothesisDraw:
    """The draws of a case from hypothesis (so that failures shrink)."""

    def __init__(self, data) -> None:
        self.data = data

    def integer(self, lo: int, hi: int) -> int:
        return self.data.draw(st.integers(lo, hi))

    def choice(self, seq):
        return self.data.draw(st.sampled_from(seq))

    def binary(self, max_len: int) -> bytes:
        return self.data.draw(st.binary(max_size=max_len))


@pytest.fixture(scope="module")
def channel():
    server, port = create_server("127.0.0.1:0", warm=False, limits=ServiceLimits(max_lag_frames=50))
    with grpc.insecure_channel(f"127.0.0.1:{port}") as ch:
        yield ch
    stop(server, 0.5)


def _run(channel, method: str, data) -> None:
    code, answers, err = fc.call(channel, method, data)
    problem = fc.check(method, data, code, answers, err)
    assert problem is None, f"{method}: {problem}"


@pytest.mark.parametrize("method", [m for m in fc.METHODS if m != "GetModel"])  # (no fields)
@CASES
@given(data=st.data())
def test_fields_of_every_rpc(channel, method, data):
    _run(channel, method, fc.serialized(fc.mutated(method, HypothesisDraw(data))))


@pytest.mark.parametrize("method", fc.METHODS)
@settings(CASES, max_examples=25)
@given(data=st.data())
def test_raw_bytes_of_every_rpc(channel, method, data):
    _run(channel, method, fc.raw_bytes(method, HypothesisDraw(data)))


def test_base_requests_are_answered(channel):
    """The unmutated requests are valid (else the mutations test nothing)."""
    for method in fc.METHODS:
        code, answers, err = fc.call(channel, method, fc.serialized(fc.base(method)))
        assert code == grpc.StatusCode.OK, (method, err and err.details())
        assert fc.check(method, None, code, answers, err) is None


def test_path_exists():
    d = fc.REQUESTS["TrackSequence"].DESCRIPTOR
    assert fc.path_exists(d, "config.camera.fx_px") and fc.path_exists(d, "frames.timestamps_s[3]")
    assert fc.path_exists(d, "frames.elbow_px.shape")
    assert not fc.path_exists(d, "camera.fx_px") and not fc.path_exists(d, "config.camera.fx_px.x")
    assert not fc.path_exists(fc.REQUESTS["CheckMotion"].DESCRIPTOR, "frames[3].timestamps_s")
