"""The shared test vectors (tests/vectors/*.json) are up to date with the library.

Regenerates every vector in memory with ``tools/gen_vectors.py`` and compares it with
the committed file: numbers within 1e-12 (absolute, or relative for large values),
everything else exactly. When this fails after an intended change of the library, run
``python tools/gen_vectors.py`` and commit the new vectors (the C++ and Go clients'
tests read them).
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
VECTORS = REPO / "tests" / "vectors"
TOL = 1e-12


def _load_generator():
    spec = importlib.util.spec_from_file_location("gen_vectors", REPO / "tools" / "gen_vectors.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gen = _load_generator()


@pytest.fixture(scope="module")
def fresh() -> dict[str, dict]:
    return {v["name"]: v for v in gen.build_vectors()}


def _diff(a, b, path: str, out: list[str]) -> None:
    """Append to ``out`` every place where the stored ``a`` and fresh ``b`` differ."""
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str) or a is None or b is None:
        if a != b:
            out.append(f"{path}: stored {a!r} != fresh {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not math.isclose(a, b, rel_tol=TOL, abs_tol=TOL):
            out.append(f"{path}: stored {a!r} != fresh {b!r} (|Δ| = {abs(a - b):.3g} > {TOL})")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: stored length {len(a)} != fresh length {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{path}[{i}]", out)
    elif isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'stored' if k in a else 'fresh'}")
            else:
                _diff(a[k], b[k], f"{path}.{k}", out)
    else:
        out.append(f"{path}: stored {type(a).__name__} != fresh {type(b).__name__}")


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
