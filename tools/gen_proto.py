#!/usr/bin/env python3
"""Regenerate the Python protobuf/gRPC code of ``proto/armpose/v1/*.proto``.

    python tools/gen_proto.py            # write proto/python/armpose_proto/v1/
    python tools/gen_proto.py --check    # exit 1 if the checked-in code is stale
    python tools/gen_proto.py --out DIR  # write DIR/v1/ instead (used by the tests)

Runs ``grpc_tools.protoc`` (``_pb2.py``, ``_pb2.pyi``, ``_pb2_grpc.py``) and rewrites the
generated ``from armpose.v1 import ...`` lines to ``from armpose_proto.v1 import ...`` so
the generated package never collides with the ``armpose`` server package. The protobuf
descriptor names stay ``armpose/v1/*.proto`` (what reflection and other languages see).
"""

from __future__ import annotations

import argparse
import filecmp
import re
import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PROTO_ROOT = REPO / "proto"
PACKAGE_DIR = REPO / "proto" / "python" / "armpose_proto"
_IMPORT = re.compile(r"^from armpose\.v1 import ", re.MULTILINE)
_INIT = '"""Generated protobuf and gRPC code of armpose.v1 (do not edit; see tools/gen_proto.py)."""\n'


def generate(out_package: Path) -> list[Path]:
    """Generate into ``out_package/v1`` and return the written files (sorted)."""
    from grpc_tools import protoc  # local: only this tool needs grpcio-tools

    protos = sorted(str(p.relative_to(PROTO_ROOT)) for p in (PROTO_ROOT / "armpose" / "v1").glob("*.proto"))
    if not protos:
        raise SystemExit(f"gen_proto: no .proto files under {PROTO_ROOT / 'armpose' / 'v1'}")
    wkt = Path(protoc.__file__).resolve().parent / "_proto"
    with tempfile.TemporaryDirectory() as tmp:
        args = ["grpc_tools.protoc", f"-I{PROTO_ROOT}", f"-I{wkt}", f"--python_out={tmp}", f"--pyi_out={tmp}",
                f"--grpc_python_out={tmp}", *protos]
        if protoc.main(args) != 0:
            raise SystemExit("gen_proto: protoc failed")
        target = out_package / "v1"
        if target.exists():
            shutil.rmtree(target)
        target.mkdir(parents=True)
        written = []
        for src in sorted((Path(tmp) / "armpose" / "v1").iterdir()):
            text = _IMPORT.sub("from armpose_proto.v1 import ", src.read_text(encoding="utf-8"))
            dst = target / src.name
            dst.write_text(text, encoding="utf-8")
            written.append(dst)
        init = target / "__init__.py"
        init.write_text(_INIT, encoding="utf-8")
        written.append(init)
    return sorted(written)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=PACKAGE_DIR, help="package directory (default: %(default)s)")
    parser.add_argument("--check", action="store_true", help="compare a fresh generation with the checked-in code")
    args = parser.parse_args(argv)
    if not args.check:
        for path in generate(args.out):
            print(path.relative_to(args.out.parent) if args.out.parent in path.parents else path)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        fresh = generate(Path(tmp))
        stale = [p.name for p in fresh if not (PACKAGE_DIR / "v1" / p.name).is_file()
                 or not filecmp.cmp(p, PACKAGE_DIR / "v1" / p.name, shallow=False)]
        extra = sorted({p.name for p in (PACKAGE_DIR / "v1").glob("*.py*")} - {p.name for p in fresh})
    if stale or extra:
        print(f"gen_proto: stale: {stale}, unexpected: {extra}; run python tools/gen_proto.py", file=sys.stderr)
        return 1
    print("gen_proto: generated code is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
