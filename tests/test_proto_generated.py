"""The checked-in generated code is what tools/gen_proto.py makes from proto/, and the
contract keeps the rules other languages rely on (proto3, go_package, *_UNSPECIFIED = 0)."""

from __future__ import annotations

import filecmp
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PROTO_DIR = REPO / "proto" / "armpose" / "v1"
GENERATED = REPO / "proto" / "python" / "armpose_proto" / "v1"


def test_regenerating_gives_identical_files(tmp_path):
    subprocess.run([sys.executable, str(REPO / "tools" / "gen_proto.py"), "--out", str(tmp_path)], check=True,
                   capture_output=True)
    fresh = sorted(p.name for p in (tmp_path / "v1").iterdir())
    checked_in = sorted(p.name for p in GENERATED.iterdir() if p.suffix in (".py", ".pyi"))
    assert fresh == checked_in
    stale = [n for n in fresh if not filecmp.cmp(tmp_path / "v1" / n, GENERATED / n, shallow=False)]
    assert not stale, f"run `python tools/gen_proto.py`: stale {stale}"


def test_generated_imports_do_not_touch_the_server_package():
    for path in GENERATED.glob("*.py*"):
        text = path.read_text(encoding="utf-8")
        assert not re.search(r"^from armpose\.", text, re.MULTILINE), path.name
        assert not re.search(r"^import armpose\b", text, re.MULTILINE), path.name


def test_contract_rules():
    for path in PROTO_DIR.glob("*.proto"):
        text = path.read_text(encoding="utf-8")
        assert 'syntax = "proto3";' in text and "edition" not in text, path.name
        assert "package armpose.v1;" in text, path.name
        assert 'option go_package = "github.com/armpose/armpose/client/go/armposepb;armposepb";' in text
        for enum, body in re.findall(r"enum (\w+) \{(.*?)\}", text, re.S):
            first = re.search(r"(\w+) = (\d+);", body)
            assert first.group(2) == "0" and first.group(1).endswith("_UNSPECIFIED"), f"{path.name}: {enum}"
        # Every field and message carries a comment on the line above.
        lines = text.splitlines()
        for i, line in enumerate(lines):
            if re.match(r"\s*(optional |repeated )?[\w.]+ \w+ = \d+;", line) or re.match(r"\s*(message|enum) \w+", line):
                assert lines[i - 1].strip().startswith("//"), f"{path.name}:{i + 1} uncommented: {line.strip()}"


def test_client_package_never_imports_the_server():
    code = "import sys, armpose_client; assert not any(m == 'armpose' or m.startswith('armpose.') for m in sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_system_protoc_compiles_the_contract(tmp_path):
    """The C++ client builds with Debian's protoc 3.21: the contract must compile there too."""
    import shutil

    import pytest

    protoc = shutil.which("protoc")
    if protoc is None:
        pytest.skip("no system protoc")
    files = [str(p.relative_to(REPO / "proto")) for p in sorted(PROTO_DIR.glob("*.proto"))]
    subprocess.run([protoc, f"-I{REPO / 'proto'}", f"--cpp_out={tmp_path}", *files], check=True, capture_output=True)
