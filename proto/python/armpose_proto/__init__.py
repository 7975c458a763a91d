"""Generated protobuf/gRPC code of the armpose.v1 API (``armpose_proto.v1``); regenerate with
``python tools/gen_proto.py``. Hand-written code lives in ``armpose_client``."""
