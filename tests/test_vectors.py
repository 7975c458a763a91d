"""The shared test vectors (tests/vectors/*.json) are up to date with the library.

Regenerates every vector in memory with ``tools/gen_vectors.py`` and compares it with
the committed file: numbers within 1e-12 (absolute, or relative for large values),
everything else exactly. When this fails after an intended change of the library, run
``python tools/gen_vectors.py`` and commit the new vectors (the C++ and Go clients'
tests read them).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import load_tool

REPO = Path(__file__).resolve().parents[1]
VECTORS = REPO / "tests" / "vectors"


gen = load_tool("gen_vectors")


@pytest.fixture(scope="module")
def fresh() -> dict[str, dict]:
    return {v["name"]: v for v in gen.build_vectors()}


_diff = gen.differences


def test_count_and_index(fresh):
    index = json.loads((VECTORS / "index.json").read_text(encoding="utf-8"))
    assert [e["name"] for e in index["vectors"]] == list(fresh), \
        "tests/vectors/index.json lists other vectors than the generator: run python tools/gen_vectors.py"
    assert 30 <= len(fresh) <= 80
    stored = sorted(p.name for p in VECTORS.glob("*.json") if p.name != "index.json")
    assert stored == sorted(f"{n}.json" for n in fresh), "stale or missing vector files"


def test_every_kind_is_covered(fresh):
    tags = {t for v in fresh.values() for t in v["tags"]}
    for want in ("normal", "right", "left", "position", "depth", "scale_free", "distortion", "double_root",
                 "eliminated", "ray_missed", "error", "multi_frame", "forward_kinematics"):
        assert want in tags, f"no vector tagged {want!r}"
    codes = {v["expected_error"]["grpc_code"] for v in fresh.values() if "expected_error" in v}
    assert codes == {"INVALID_ARGUMENT"}


@pytest.mark.parametrize("name", [e["name"] for e in json.loads((VECTORS / "index.json").read_text())["vectors"]]
                         if (VECTORS / "index.json").exists() else [])
def test_vector_up_to_date(fresh, name):
    stored = json.loads((VECTORS / f"{name}.json").read_text(encoding="utf-8"))
    assert name in fresh, f"{name}: no longer generated"
    problems: list[str] = []
    _diff(stored, fresh[name], name, problems)
    assert not problems, "vector out of date (run python tools/gen_vectors.py):\n  " + "\n  ".join(problems[:20])


def test_json_schema_route_agrees(fresh):
    """Finite vectors parse with armpose.io_json.parse_request and give the same answer,
    so the vectors' request schema is the JSON CLI's."""
    from armpose import ArmPose
    from armpose.io_json import frame_to_dict, parse_request

    arm = ArmPose()
    checked = 0
    for v in fresh.values():
        if v["kind"] != "solve" or "expected_error" in v:
            continue
        frames = [frame_to_dict(f) for f in arm.solve(parse_request(v["request"]))]
        for f in frames:
            f.pop("index")
        problems: list[str] = []
        _diff(v["expected"]["frames"], frames, v["name"], problems)
        assert not problems, "\n".join(problems[:10])
        checked += 1
    assert checked >= 25
