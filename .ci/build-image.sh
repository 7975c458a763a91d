#!/usr/bin/env bash
# Build the server image (deploy/Dockerfile) where a container engine answers; elsewhere
# say so and succeed (this CI machine has the docker CLI but no daemon).
#
#   .ci/build-image.sh [TAG]      # default armpose:ci; ARMPOSE_IMAGE_ENGINE=podman to choose
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TAG="${1:-armpose:ci}"
engine="${ARMPOSE_IMAGE_ENGINE:-}"
if [ -z "$engine" ]; then
  for e in docker podman; do
    if command -v "$e" >/dev/null && "$e" info >/dev/null 2>&1; then engine="$e"; break; fi
  done
fi
if [ -z "$engine" ]; then
  echo "[build-image] skipped: no container engine answers here (docker info / podman info failed)"
  exit 0
fi
echo "[build-image] $engine build -f deploy/Dockerfile -t $TAG ."
"$engine" build -f "$REPO/deploy/Dockerfile" -t "$TAG" "$REPO"
# The image's own probe must pass against the image's own server.
cid="$("$engine" run -d --rm "$TAG")"
trap '"$engine" stop "$cid" >/dev/null 2>&1 || true' EXIT
for _ in $(seq 1 60); do
  if "$engine" exec "$cid" armpose client --target 127.0.0.1:50051 --timeout-s 2 health >/dev/null 2>&1; then
    echo "[build-image] $TAG: health probe SERVING; user $("$engine" exec "$cid" id -u)"
    exit 0
  fi
  sleep 2
done
echo "[build-image] $TAG: server never became SERVING" >&2
exit 1
