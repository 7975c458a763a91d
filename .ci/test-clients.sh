#!/usr/bin/env bash
# Build the C++ and Go clients and run their tests against a live ArmPose server.
#
#   .ci/test-clients.sh            # from anywhere; exits non-zero on any failure
#
# Steps: native deps (.ci/install-native-deps.sh), shared vectors up to date
# (tools/gen_vectors.py --check; tools/gen_track_vectors.py --check: the TrackBody
# vectors' answers recomputed within their tolerances), `armpose serve --host 127.0.0.1 --port 0` (port read
# from its log), wait for grpc.health.v1 SERVING, C++ configure/build/ctest, Go
# generated code up to date (gen.sh + git diff), build/vet/test, both example programs
# once, then the consumer checks from outside the tree (tests/consumers/): the C++ client
# installed to a temporary prefix and used through find_package(armpose_client), a Go
# module that requires the client through a replace with no protoc on PATH, both
# compared with the Python client's answer; servers stopped (SIGTERM) on exit.
# Security: a throw-away CA + certificates + token file (openssl), a TLS + token server
# and a mutual-TLS + token server; their addresses, the CA, client certificate and
# token go to the tests as ARMPOSE_TLS_SERVER, ARMPOSE_MTLS_SERVER, ARMPOSE_TLS_CA,
# ARMPOSE_TLS_CLIENT_CERT/_KEY, ARMPOSE_TOKEN; the keys are deleted on exit.
#
# Environment:
#   PYTHON                     python with armpose installed (default <repo>/.venv/bin/python)
#   ARMPOSE_CPP_BUILD_DIR      CMake build tree (default <repo>/build/cpp)
#   ARMPOSE_SKIP_NATIVE_DEPS=1 skip .ci/install-native-deps.sh
#   ARMPOSE_SERVER=host:port   use this running server instead of starting one
set -uo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
PY="${PYTHON:-$REPO/.venv/bin/python}"
BUILD_DIR="${ARMPOSE_CPP_BUILD_DIR:-$REPO/build/cpp}"
LOG_DIR="$REPO/build/test-clients"
mkdir -p "$LOG_DIR"
if ! command -v go >/dev/null && [ -x /usr/local/go/bin/go ]; then export PATH="/usr/local/go/bin:$PATH"; fi

failures=()
SERVER_PIDS=()
PKI="$LOG_DIR/pki"

log() { echo "[test-clients] $*"; }

# step NAME CMD...: runs CMD, prints its duration, records a failure without stopping.
step() {
  local name="$1"; shift
  local t0=$SECONDS
  log "── $name"
  if "$@"; then
    log "   $name: ok ($((SECONDS - t0)) s)"
  else
    local rc=$?
    log "   $name: FAILED (exit $rc, $((SECONDS - t0)) s)"
    failures+=("$name")
    return $rc
  fi
}

cleanup() {
  local pid
  for pid in "${SERVER_PIDS[@]}"; do
    kill -0 "$pid" 2>/dev/null || continue
    log "stopping server (pid $pid)"
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  rm -rf "$PKI"  # the throw-away keys
}
trap cleanup EXIT

# start_server NAME VAR [serve flags...]: `armpose serve --host 127.0.0.1 --port 0 FLAGS` in
# the background, its log in $LOG_DIR/NAME.log; exports VAR=127.0.0.1:<port>.
start_server() {
  local name="$1" var="$2"; shift 2
  local logfile="$LOG_DIR/$name.log"
  : >"$logfile"
  "$PY" -m armpose.cli serve --host 127.0.0.1 --port 0 "$@" >>"$logfile" 2>&1 &
  local pid=$!
  SERVER_PIDS+=("$pid")
  local port=""
  for _ in $(seq 1 300); do
    port="$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p' "$logfile" | head -n1)"
    [ -n "$port" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if [ -z "$port" ]; then
    log "server $name did not report its port; log:"; cat "$logfile"
    return 1
  fi
  export "$var=127.0.0.1:$port"
  log "server $name pid $pid on 127.0.0.1:$port (log: $logfile)"
}

# A throw-away CA, server certificate (IP 127.0.0.1) and client certificate, made with
# the openssl CLI under $PKI (build/, never committed), and a token file.
make_pki() {
  rm -rf "$PKI" && mkdir -p "$PKI" && chmod 700 "$PKI"
  (
    cd "$PKI" || exit 1
    openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 1 -subj "/CN=armpose test CA" \
      -keyout ca-key.pem -out ca.pem
    openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=127.0.0.1" \
      -keyout server-key.pem -out server.csr
    openssl x509 -req -in server.csr -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 1 -out server.pem \
      -extfile <(printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\nextendedKeyUsage=serverAuth\n')
    openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=armpose test client" \
      -keyout client-key.pem -out client.csr
    openssl x509 -req -in client.csr -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 1 -out client.pem \
      -extfile <(printf 'extendedKeyUsage=clientAuth\n')
    printf '# test tokens\n%s\n%s\n' "$(openssl rand -hex 24)" "$(openssl rand -hex 24)" >tokens
  ) >"$LOG_DIR/pki.log" 2>&1 || { cat "$LOG_DIR/pki.log"; return 1; }
  export ARMPOSE_TLS_CA="$PKI/ca.pem" ARMPOSE_TLS_CLIENT_CERT="$PKI/client.pem"
  export ARMPOSE_TLS_CLIENT_KEY="$PKI/client-key.pem"
  ARMPOSE_TOKEN="$(sed -n 2p "$PKI/tokens")"
  export ARMPOSE_TOKEN ARMPOSE_REQUIRE_SECURITY_TESTS=1
}

start_secure_servers() {
  local tls=(--tls-cert "$PKI/server.pem" --tls-key "$PKI/server-key.pem" --token-file "$PKI/tokens")
  start_server tls-server ARMPOSE_TLS_SERVER "${tls[@]}" \
    && start_server mtls-server ARMPOSE_MTLS_SERVER "${tls[@]}" --tls-client-ca "$PKI/ca.pem"
}

wait_healthy() {
  "$PY" - "$ARMPOSE_SERVER" <<'EOF'
import sys, time
import grpc
from grpc_health.v1 import health_pb2, health_pb2_grpc

target, deadline = sys.argv[1], time.monotonic() + 30
with grpc.insecure_channel(target) as channel:
    stub = health_pb2_grpc.HealthStub(channel)
    while True:
        try:
            status = stub.Check(health_pb2.HealthCheckRequest(service="armpose.v1.ArmPose"), timeout=1).status
            if status == health_pb2.HealthCheckResponse.SERVING:
                print(f"[test-clients]    {target}: SERVING")
                sys.exit(0)
        except grpc.RpcError as exc:
            status = exc.code()
        if time.monotonic() > deadline:
            sys.exit(f"[test-clients] {target} not SERVING after 30 s (last: {status})")
        time.sleep(0.1)
EOF
}

cpp_build() {
  cmake -S client/cpp -B "$BUILD_DIR" -DARMPOSE_BUILD_TESTS=ON >"$LOG_DIR/cmake.log" 2>&1 \
    || { cat "$LOG_DIR/cmake.log"; return 1; }
  cmake --build "$BUILD_DIR" -j"$(nproc)" >"$LOG_DIR/cpp-build.log" 2>&1 \
    || { tail -n 60 "$LOG_DIR/cpp-build.log"; return 1; }
}

cpp_test() {
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 >"$LOG_DIR/ctest.log" 2>&1
  local rc=$?
  grep -E "tests passed|Failed|\*\*\*|FAILED|Skipped" "$LOG_DIR/ctest.log" | tail -n 40
  [ "$rc" -eq 0 ] || sed -n '/Failure\|FAILED\|Expected/p' "$LOG_DIR/ctest.log" | head -n 60
  return "$rc"
}

cpp_example() {
  "$BUILD_DIR/armpose_example" --server "$ARMPOSE_SERVER" tests/vectors/sequence_gesture_24.json >"$LOG_DIR/cpp-example.log" \
    && head -n 3 "$LOG_DIR/cpp-example.log"
}

# The generated Go code is committed (consumers need no protoc): regenerating must not
# change it (the protoc version line in the headers is ignored: it names the local protoc).
go_generated_up_to_date() {
  (cd client/go && ./gen.sh >/dev/null) || return 1
  git diff --exit-code -I '^//[[:space:]]+protoc[[:space:]]+v' -- client/go/armposepb || { log "run client/go/gen.sh and commit"; return 1; }
  local untracked
  untracked="$(git ls-files --others --exclude-standard -- client/go/armposepb)"
  [ -z "$untracked" ] || { log "uncommitted generated files: $untracked"; return 1; }
}

go_build() { (cd client/go && go build ./... && go vet ./...); }

go_test() { (cd client/go && go test -count=1 ./...); }

go_example() {
  (cd client/go && go run ./cmd/armpose-example -batch ../../tests/vectors/sequence_left_distorted_12.json) \
    >"$LOG_DIR/go-example.log" && head -n 3 "$LOG_DIR/go-example.log"
}

CONSUMER_DIR="$(mktemp -d)"
trap 'cleanup; rm -rf "$CONSUMER_DIR"' EXIT

# What the Python client answers: the line both consumers must print.
python_reference() {
  "$PY" - "$ARMPOSE_SERVER" >"$CONSUMER_DIR/expected.txt" <<'EOF'
import sys
from armpose_client import ArmPoseClient
with ArmPoseClient(sys.argv[1]) as c:
    e, w = c.forward_kinematics([3.6, 1.3, 1.57, 1.2])
    print(f"model {c.get_model().name}")
    print("elbow " + " ".join(f"{v:.12f}" for v in e) + " wrist " + " ".join(f"{v:.12f}" for v in w))
EOF
  cat "$CONSUMER_DIR/expected.txt"
}

same_as_python() { diff -u "$CONSUMER_DIR/expected.txt" "$1" && head -n 2 "$1"; }

cpp_install_and_consume() {
  local prefix="$CONSUMER_DIR/prefix" src="$CONSUMER_DIR/cpp" build="$CONSUMER_DIR/cpp-build"
  cmake --install "$BUILD_DIR" --prefix "$prefix" >"$LOG_DIR/cpp-install.log" 2>&1 \
    || { cat "$LOG_DIR/cpp-install.log"; return 1; }
  cp -r tests/consumers/cpp "$src"
  cmake -S "$src" -B "$build" -DCMAKE_PREFIX_PATH="$prefix" >"$LOG_DIR/cpp-consumer.log" 2>&1 \
    && cmake --build "$build" -j"$(nproc)" >>"$LOG_DIR/cpp-consumer.log" 2>&1 \
    || { tail -n 40 "$LOG_DIR/cpp-consumer.log"; return 1; }
  "$build/consumer" "$ARMPOSE_SERVER" >"$CONSUMER_DIR/cpp.txt" && same_as_python "$CONSUMER_DIR/cpp.txt"
}

# As FetchContent / add_subdirectory would: tests and example off, no GoogleTest looked
# for. Configure only (what is checked is decided there; the find_package consumer above
# already builds and runs the same program; a second full build would cost minutes).
cpp_subdirectory_consume() {
  local src="$CONSUMER_DIR/cpp-sub" build="$CONSUMER_DIR/cpp-sub-build"
  cp -r tests/consumers/cpp "$src"
  cmake -S "$src" -B "$build" -DARMPOSE_CLIENT_SOURCE_DIR="$REPO/client/cpp" >"$LOG_DIR/cpp-subdir.log" 2>&1 \
    || { tail -n 40 "$LOG_DIR/cpp-subdir.log"; return 1; }
  grep -q "ArmPose: protobuf" "$LOG_DIR/cpp-subdir.log" && ! grep -qi "gtest" "$build/CMakeCache.txt"
}

go_consume() {
  local dir="$CONSUMER_DIR/go" gobin
  gobin="$(dirname "$(command -v go)")"
  mkdir -p "$dir" && cp tests/consumers/go/main.go "$dir/"
  cat >"$dir/go.mod" <<EOF
module example.com/armpose-consumer

go 1.26.0

require github.com/armpose/armpose/client/go v0.1.0

replace github.com/armpose/armpose/client/go => $REPO/client/go
EOF
  # PATH holds the go tool only: no protoc, no protoc-gen-go(-grpc), no C compiler.
  (cd "$dir" && env PATH="$gobin" CGO_ENABLED=0 go mod tidy >"$LOG_DIR/go-consumer.log" 2>&1 \
     && env PATH="$gobin" CGO_ENABLED=0 go build -o consumer . >>"$LOG_DIR/go-consumer.log" 2>&1) \
    || { cat "$LOG_DIR/go-consumer.log"; return 1; }
  "$dir/consumer" "$ARMPOSE_SERVER" >"$CONSUMER_DIR/go.txt" && same_as_python "$CONSUMER_DIR/go.txt"
}

t_start=$SECONDS
if [ "${ARMPOSE_SKIP_NATIVE_DEPS:-0}" != 1 ]; then
  step "native deps" .ci/install-native-deps.sh || { log "cannot install the native deps"; exit 1; }
fi
step "vectors up to date" "$PY" tools/gen_vectors.py --check
step "TrackBody vectors up to date" "$PY" tools/gen_track_vectors.py --check
if [ -z "${ARMPOSE_SERVER:-}" ]; then
  step "start server" start_server server ARMPOSE_SERVER || exit 1
fi
step "server healthy" wait_healthy || exit 1
step "test certificates (openssl)" make_pki || exit 1
step "start TLS + token and mTLS + token servers" start_secure_servers || exit 1
step "Python client reference" python_reference
step "C++ build" cpp_build && { step "C++ tests (ctest)" cpp_test; step "C++ example" cpp_example;
                                step "C++ install + find_package consumer" cpp_install_and_consume;
                                step "C++ add_subdirectory consumer (tests off, configure)" cpp_subdirectory_consume; }
step "Go generated code up to date" go_generated_up_to_date
step "Go build + vet" go_build && { step "Go tests" go_test; step "Go example" go_example;
                                    step "Go consumer (replace, no protoc)" go_consume; }

log "total $((SECONDS - t_start)) s"
if [ "${#failures[@]}" -gt 0 ]; then
  log "FAILED: ${failures[*]}"
  exit 1
fi
log "all client checks passed"
