"""Generated protobuf and gRPC code of armpose.v1 (do not edit; see tools/gen_proto.py)."""
