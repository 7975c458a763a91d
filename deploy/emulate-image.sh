#!/usr/bin/env bash
# Check what deploy/Dockerfile does, without a container engine (run as root on Debian):
# the build stage's `pip install .` from the same context (pyproject.toml, README.md,
# server/, proto/, client/python/) into a fresh venv of the system Python 3.11, its
# `armpose model show`, then the runtime stage's command as uid/gid 10001 with only the
# image's environment, probed with the image's HEALTHCHECK command until SERVING, then
# SIGTERM (graceful stop, exit 0). Not the base image itself: that needs an engine.
#
#   sudo deploy/emulate-image.sh          # prints each step; exit 0 when all pass
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-/usr/bin/python3.11}"
WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() {
  [ -n "$SERVER_PID" ] && kill -KILL "$SERVER_PID" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
log() { echo "[emulate-image] $*"; }

[ "$(id -u)" -eq 0 ] || { log "needs root (setpriv to uid 10001)"; exit 1; }
mkdir -p "$WORK/src/client"
cp "$REPO/pyproject.toml" "$REPO/README.md" "$WORK/src/"
cp -r "$REPO/server" "$REPO/proto" "$WORK/src/"
cp -r "$REPO/client/python" "$WORK/src/client/"
find "$WORK/src" \( -name __pycache__ -o -name "*.egg-info" -o -name build \) -prune -exec rm -rf {} +

log "build stage: $PYTHON -m venv + pip install . (context as deploy/Dockerfile.dockerignore)"
"$PYTHON" -m venv "$WORK/opt"
(cd "$WORK/src" && "$WORK/opt/bin/pip" install --quiet .)
"$WORK/opt/bin/armpose" model show >/dev/null
log "build stage: armpose model show ok"
chmod -R a+rX "$WORK/opt"
chmod a+rx "$WORK"

# uid/gid 10001 and only the image's environment (ENV of deploy/Dockerfile, host 127.0.0.1)
AS_IMAGE_USER=(setpriv --reuid 10001 --regid 10001 --clear-groups env -i PATH="$WORK/opt/bin:/usr/bin:/bin"
               ARMPOSE_HOST=127.0.0.1 ARMPOSE_LOG_LEVEL=INFO NUMBA_CACHE_DIR="$WORK/numba-cache"
               PYTHONDONTWRITEBYTECODE=1)
mkdir -p "$WORK/numba-cache" && chown 10001:10001 "$WORK/numba-cache"
(cd / && exec "${AS_IMAGE_USER[@]}" armpose serve --port 0 >"$WORK/server.log" 2>&1) &
SERVER_PID=$!
port=""
for _ in $(seq 1 600); do
  port="$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p' "$WORK/server.log" | head -n1)"
  [ -n "$port" ] && break
  kill -0 "$SERVER_PID" 2>/dev/null || { cat "$WORK/server.log"; exit 1; }
  sleep 0.2
done
[ -n "$port" ] || { log "server never listened"; cat "$WORK/server.log"; exit 1; }
uid="$(ps -o uid= -p "$SERVER_PID" | tr -d ' ')"
log "runtime stage: armpose serve as uid $uid on 127.0.0.1:$port"
for i in $(seq 1 60); do
  if "${AS_IMAGE_USER[@]}" armpose client --target "127.0.0.1:$port" --timeout-s 3 health >"$WORK/probe.txt" 2>&1; then
    log "HEALTHCHECK command: $(tr -d ' \n' <"$WORK/probe.txt") (try $i)"
    break
  fi
  [ "$i" -lt 60 ] || { log "probe never SERVING: $(cat "$WORK/probe.txt")"; exit 1; }
  sleep 1
done
kill -TERM "$SERVER_PID"
rc=0
wait "$SERVER_PID" || rc=$?
SERVER_PID=""
log "SIGTERM: exit $rc; $(tail -n 1 "$WORK/server.log")"
[ "$rc" -eq 0 ]
