#!/usr/bin/env bash
# Generate the Go protobuf + gRPC stubs for armpose.v1 into client/go/armposepb/.
#
#   client/go/gen.sh [PROTO_DIR]
#
# PROTO_DIR : import root holding armpose/v1/*.proto (default: <repo>/proto;
#             also settable as ARMPOSE_PROTO_DIR).
# PROTOC    : protoc command to use. Default: "<repo>/.venv/bin/python -m grpc_tools.protoc"
#             when grpcio-tools is importable there, else `protoc` from PATH (Debian
#             protobuf-compiler). Either works for Go: protoc-gen-go does the codegen.
#
# Needs protoc-gen-go and protoc-gen-go-grpc (.ci/install-native-deps.sh installs
# them into "$(go env GOPATH)/bin"; that directory is added to PATH here).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
GO_MODULE="github.com/armpose/armpose/client/go"
GO_PKG="$GO_MODULE/armposepb"
OUT_DIR="$HERE/armposepb"

PROTO_DIR="${1:-${ARMPOSE_PROTO_DIR:-$REPO/proto}}"
PROTO_DIR="$(cd "$PROTO_DIR" 2>/dev/null && pwd)" || {
  echo "gen.sh: proto dir '${1:-${ARMPOSE_PROTO_DIR:-$REPO/proto}}' does not exist" >&2; exit 1; }

shopt -s nullglob
protos=()
for f in "$PROTO_DIR"/armpose/v1/*.proto; do protos+=("${f#"$PROTO_DIR"/}"); done
shopt -u nullglob
if [ "${#protos[@]}" -eq 0 ]; then
  echo "gen.sh: no .proto files in $PROTO_DIR/armpose/v1/" >&2
  exit 1
fi

# protoc
protoc_cmd=()
includes=(-I "$PROTO_DIR")
if [ -n "${PROTOC:-}" ]; then
  read -r -a protoc_cmd <<<"$PROTOC"
elif [ -x "$REPO/.venv/bin/python" ] && "$REPO/.venv/bin/python" -c 'import grpc_tools' 2>/dev/null; then
  protoc_cmd=("$REPO/.venv/bin/python" -m grpc_tools.protoc)
elif command -v protoc >/dev/null; then
  protoc_cmd=(protoc)
else
  echo "gen.sh: no protoc (install grpcio-tools in .venv or Debian protobuf-compiler)" >&2
  exit 1
fi
# Well-known types (google/protobuf/timestamp.proto, ...): grpcio-tools bundles them
# in grpc_tools/_proto; Debian's protoc finds /usr/include by itself.
if [ "${protoc_cmd[*]:1:2}" = "-m grpc_tools.protoc" ]; then
  wkt="$("${protoc_cmd[0]}" -c 'import grpc_tools, os; print(os.path.join(os.path.dirname(grpc_tools.__file__), "_proto"))')"
  includes+=(-I "$wkt")
fi

# plugins
if command -v go >/dev/null; then
  PATH="$PATH:$(go env GOPATH)/bin"
fi
for p in protoc-gen-go protoc-gen-go-grpc; do
  command -v "$p" >/dev/null || {
    echo "gen.sh: $p not found in PATH or \$(go env GOPATH)/bin; run .ci/install-native-deps.sh" >&2; exit 1; }
done

# Map every armpose/v1 file to the one Go package, whatever (or whether any)
# go_package option the .proto carries; module= strips the module prefix so the
# files land in $OUT_DIR.
go_opts=("--go_opt=module=$GO_MODULE")
grpc_opts=("--go-grpc_opt=module=$GO_MODULE")
for p in "${protos[@]}"; do
  go_opts+=("--go_opt=M$p=$GO_PKG;armposepb")
  grpc_opts+=("--go-grpc_opt=M$p=$GO_PKG;armposepb")
done

echo "gen.sh: ${protoc_cmd[*]} ($("${protoc_cmd[@]}" --version)), $(protoc-gen-go --version), $(protoc-gen-go-grpc --version)"
echo "gen.sh: ${#protos[@]} file(s) from $PROTO_DIR -> $OUT_DIR"

rm -f "$OUT_DIR"/*.pb.go
mkdir -p "$OUT_DIR"
(
  cd "$PROTO_DIR"
  "${protoc_cmd[@]}" "${includes[@]}" \
    "--go_out=$HERE" "${go_opts[@]}" \
    "--go-grpc_out=$HERE" "${grpc_opts[@]}" \
    "${protos[@]}"
)
ls -1 "$OUT_DIR"
