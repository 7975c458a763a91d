# ArmPose server image: multi-stage, runs as a non-root user, gRPC health as its probe.
#
#   docker build -f deploy/Dockerfile -t armpose:0.1.0 .        # from the repository root
#   docker run --rm -p 50051:50051 armpose:0.1.0
#
# Stage 1 builds the wheel-installed virtual environment (pip, build tools, caches stay
# there); stage 2 copies only that environment onto a slim Python base.
ARG PYTHON_IMAGE=python:3.11-slim-bookworm

FROM ${PYTHON_IMAGE} AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
COPY pyproject.toml README.md ./
COPY server ./server
COPY proto ./proto
COPY client/python ./client/python
RUN python -m venv /opt/armpose \
 && /opt/armpose/bin/pip install . \
 && /opt/armpose/bin/armpose model show >/dev/null

FROM ${PYTHON_IMAGE} AS runtime
# uid/gid 10001: not root, not a system id that a host volume would map to someone.
RUN groupadd --system --gid 10001 armpose \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin armpose
COPY --from=build /opt/armpose /opt/armpose
# numba writes its compiled kernels to NUMBA_CACHE_DIR: /tmp stays writable under a
# read-only root filesystem (Kubernetes mounts an emptyDir there).
# ARMPOSE_INSECURE=1: plaintext on 0.0.0.0, for TLS terminated by the ingress or the mesh
# (docs/SECURITY.md); for TLS in the process mount a secret, set ARMPOSE_TLS_CERT and
# ARMPOSE_TLS_KEY (and ARMPOSE_TOKEN_FILE) and drop it. Without either, serve exits 2.
ENV PATH=/opt/armpose/bin:$PATH \
    ARMPOSE_HOST=0.0.0.0 \
    ARMPOSE_INSECURE=1 \
    ARMPOSE_PORT=50051 \
    ARMPOSE_LOG_LEVEL=INFO \
    NUMBA_CACHE_DIR=/tmp/numba-cache \
    PYTHONDONTWRITEBYTECODE=1
USER 10001:10001
EXPOSE 50051
# grpc.health.v1 Check through the Python client (grpc_health_probe is a separate
# binary download); exit 0 only when the server answers SERVING.
HEALTHCHECK --interval=15s --timeout=5s --start-period=60s --retries=3 \
  CMD ["armpose", "client", "--target", "127.0.0.1:50051", "--timeout-s", "3", "health"]
# SIGTERM -> graceful stop (ARMPOSE_GRACE_S for in-flight calls).
STOPSIGNAL SIGTERM
ENTRYPOINT ["armpose", "serve"]
