"""Client-side load balancing over several ArmPose replicas (gRPC ``round_robin``).

One channel, one subchannel per replica: each unary call goes to the next READY replica
in turn; a call that fails with UNAVAILABLE (replica gone, connection reset) is retried
on another one by gRPC itself, following the service config below, because every unary
ArmPose call is idempotent (a pure function of its request). A TrackSequence stream
is pinned to the replica that accepted it (its decoder state lives there) and is never
retried: if that replica dies the stream ends with UNAVAILABLE and the caller restarts
the session (docs/DEPLOY.md).

Targets: a list of ``host:port`` (IPv4 literals become the static resolver
``ipv4:h1:p1,h2:p2``; IPv6 ``[::1]:p`` ``ipv6:``), or one gRPC target string such as
``dns:///armpose-headless.default.svc.cluster.local:50051`` (a headless Kubernetes
Service: DNS answers one A record per ready pod).
"""

from __future__ import annotations

import ipaddress
import json
from collections.abc import Sequence

SERVICE = "armpose.v1.ArmPose"
# Unary and idempotent: safe to send again to another replica.
IDEMPOTENT_METHODS = ("GetModel", "SolveFrame", "SolveBatch", "CheckMotion", "ForwardKinematics", "Jacobian")


def replicas_target(replicas: str | Sequence[str]) -> str:
    """One gRPC target naming every replica (see the module docstring).

    Raises:
        ValueError: an empty list, an entry without a port, or IPv4 and IPv6 mixed or
            names in a list (a name is resolved with ``dns:///name:port`` instead).
    """
    if isinstance(replicas, str):
        return replicas
    if not replicas:
        raise ValueError("replicas: give at least one host:port")
    families = set()
    for address in replicas:
        host, sep, port = address.rpartition(":")
        if not sep or not port.isdigit():
            raise ValueError(f"replicas: {address!r} is not host:port")
        try:
            families.add(ipaddress.ip_address(host.strip("[]")).version)
        except ValueError:
            raise ValueError(f"replicas: {address!r}: a list holds IP literals; for a name use "
                             f"'dns:///{address}'") from None
    if len(families) != 1:
        raise ValueError("replicas: IPv4 and IPv6 addresses cannot share one static list")
    return f"ipv{families.pop()}:" + ",".join(replicas)


def service_config(max_attempts: int = 4, initial_backoff_s: float = 0.05, max_backoff_s: float = 1.0) -> str:
    """The channel's service config (JSON): ``round_robin`` and a retry policy on
    UNAVAILABLE for the idempotent unary calls (and grpc.health.v1 Check).

    Args:
        max_attempts: attempts per call, the first included (gRPC caps it at 5).
        initial_backoff_s, max_backoff_s: retry backoff bounds [s] (randomised by gRPC).
    """
    if not 2 <= max_attempts <= 5:
        raise ValueError(f"max_attempts: must be in [2, 5], got {max_attempts}")
    names = [{"service": SERVICE, "method": m} for m in IDEMPOTENT_METHODS]
    names.append({"service": "grpc.health.v1.Health", "method": "Check"})
    return json.dumps({
        "loadBalancingConfig": [{"round_robin": {}}],
        "methodConfig": [{
            "name": names,
            "retryPolicy": {"maxAttempts": max_attempts, "initialBackoff": f"{initial_backoff_s}s",
                            "maxBackoff": f"{max_backoff_s}s", "backoffMultiplier": 2,
                            "retryableStatusCodes": ["UNAVAILABLE"]},
        }],
    })


def channel_options(max_attempts: int = 4) -> list[tuple[str, object]]:
    """Channel options for a replicated target: the service config, retries on, and
    no service config from DNS TXT records (ours is the one that applies)."""
    return [("grpc.service_config", service_config(max_attempts)), ("grpc.enable_retries", 1),
            ("grpc.service_config_disable_resolution", 1)]
