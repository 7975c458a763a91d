#!/usr/bin/env bash
# Install what the C++ (client/cpp) and Go (client/go) gRPC clients need on a
# Debian 12 (bookworm) machine. Idempotent: re-running only checks.
#
#   sudo .ci/install-native-deps.sh      # (as root: no sudo needed)
#
# - Debian packages: protobuf 3.21 + gRPC 1.51 C++ libs, protoc, grpc_cpp_plugin,
#   cmake, g++, make, pkg-config, GoogleTest, nlohmann-json.  apt is skipped when all are installed.
# - Go protoc plugins, pinned, into "$(go env GOPATH)/bin".
#   Go itself (>= 1.26, required by google.golang.org/grpc v1.85) must already be
#   installed: Debian 12's golang-go (1.19) is too old and is NOT installed here.
set -euo pipefail

PROTOC_GEN_GO_VERSION="${PROTOC_GEN_GO_VERSION:-v1.36.12}"
PROTOC_GEN_GO_GRPC_VERSION="${PROTOC_GEN_GO_GRPC_VERSION:-v1.6.2}"
GO_MIN_MINOR=26   # go 1.26, as in client/go/go.mod

APT_PACKAGES=(
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  cmake g++ make pkg-config
  libgtest-dev      # GoogleTest headers + static libs + CMake config (pulls googletest)
  nlohmann-json3-dev  # header-only JSON parser: the C++ example and tests read tests/vectors/*.json
  ca-certificates   # HTTPS to the Go module proxy
)

log() { echo "[install-native-deps] $*"; }

SUDO=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO=(sudo); fi
fi

# ---------------------------------------------------------------- apt
missing=()
for p in "${APT_PACKAGES[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
if [ "${#missing[@]}" -eq 0 ]; then
  log "apt: all ${#APT_PACKAGES[@]} packages already installed, skipping apt-get"
else
  log "apt: missing: ${missing[*]}"
  log "apt: apt-get update && apt-get install -y --no-install-recommends ${APT_PACKAGES[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${SUDO[@]}" apt-get update
  "${SUDO[@]}" apt-get install -y --no-install-recommends "${APT_PACKAGES[@]}"
fi
log "protoc: $(protoc --version), grpc++ $(pkg-config --modversion grpc++), protobuf $(pkg-config --modversion protobuf), $(cmake --version | head -n1)"

# ---------------------------------------------------------------- Go plugins
if ! command -v go >/dev/null && [ -x /usr/local/go/bin/go ]; then
  export PATH="/usr/local/go/bin:$PATH"
fi
if ! command -v go >/dev/null; then
  log "ERROR: 'go' not found. Install Go >= 1.${GO_MIN_MINOR} (not Debian 12's golang-go 1.19)." >&2
  exit 1
fi
go_version="$(go env GOVERSION)"                     # e.g. go1.26.8
go_minor="$(echo "$go_version" | sed -E 's/^go1\.([0-9]+).*/\1/')"
if [[ "$go_minor" =~ ^[0-9]+$ ]] && [ "$go_minor" -lt "$GO_MIN_MINOR" ]; then
  log "WARNING: $go_version is older than go1.${GO_MIN_MINOR}, which client/go/go.mod requires" >&2
fi

GOBIN_DIR="$(go env GOPATH)/bin"
mkdir -p "$GOBIN_DIR"

# install_plugin NAME MODULE_PATH VERSION EXPECTED_VERSION_OUTPUT
install_plugin() {
  local name="$1" pkg="$2" version="$3" expected="$4" have=""
  if [ -x "$GOBIN_DIR/$name" ]; then
    have="$("$GOBIN_DIR/$name" --version 2>/dev/null || true)"
  fi
  if [ "$have" = "$expected" ]; then
    log "go: $name already at $version in $GOBIN_DIR, skipping"
  else
    log "go: GOBIN=$GOBIN_DIR go install $pkg@$version${have:+ (had: $have)}"
    (cd / && GOBIN="$GOBIN_DIR" go install "$pkg@$version")
    "$GOBIN_DIR/$name" --version
  fi
}
install_plugin protoc-gen-go google.golang.org/protobuf/cmd/protoc-gen-go \
  "$PROTOC_GEN_GO_VERSION" "protoc-gen-go $PROTOC_GEN_GO_VERSION"
install_plugin protoc-gen-go-grpc google.golang.org/grpc/cmd/protoc-gen-go-grpc \
  "$PROTOC_GEN_GO_GRPC_VERSION" "protoc-gen-go-grpc ${PROTOC_GEN_GO_GRPC_VERSION#v}"

case ":$PATH:" in
  *":$GOBIN_DIR:"*) ;;
  *) log "note: $GOBIN_DIR is not on PATH (client/go/gen.sh adds it itself)" ;;
esac
log "done ($go_version)"
