"""benchmarks/real_motion.py and tools/build_real_motion.py: bad input is one line, exit 2."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(path: str):
    spec = importlib.util.spec_from_file_location(Path(path).stem, ROOT / path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def bench():
    return _load("benchmarks/real_motion.py")


@pytest.fixture(scope="module")
def build():
    return _load("tools/build_real_motion.py")


@pytest.mark.parametrize("argv, message", [
    (["--viewpoints", "top"], "unknown 'top'"),
    (["--sources", "nobody", "--quick"], "no trial of ['nobody']"),
    (["--sigmas", "x"], "could not convert"),
])
def test_bench_bad_input_one_line(bench, capsys, argv, message):
    assert bench.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message in err, err


def test_bench_estimated_scene_needs_both_shoulders(bench, capsys):
    # The box lift has one arm: no second shoulder, no torso from 2D: said in one line, exit 2.
    assert bench.main(["--scene", "estimated", "--quick", "--sources", "pyomeca", "--viewpoints", "front"]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("error: nothing to score: pyomeca_box_lift skipped") and "both shoulders" in last, last


def test_bench_quick_runs_and_writes_a_section(bench, tmp_path, capsys):
    page = tmp_path / "RESULTS.md"
    page.write_text("# Results\n\nbefore\n")
    argv = ["--quick", "--sources", "pyomeca", "--viewpoints", "oblique", "--page", str(page)]
    assert bench.main(argv) == 0
    out = capsys.readouterr().out
    assert "ORACLE" in out and "viterbi" in out
    assert bench.main(argv) == 0  # the section is replaced, not appended twice
    text = page.read_text()
    assert text.count(bench.SECTION_START) == 1 and text.startswith("# Results\n\nbefore\n")


@pytest.mark.parametrize("argv, message", [
    ([], "name trials or pass --all"),
    (["hamner_running", "--file", "hamner_running=x.trc"], "may not be committed: give --out"),
    (["nope", "--out", "x"], "unknown trial 'nope'"),
    (["pyomeca_box_lift", "--out", "x"], "give --git-dir pyomeca/pyomeca=PATH"),
])
def test_build_bad_input_one_line(build, capsys, argv, message):
    assert build.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message in err, err


def test_observation_seeds_are_distinct_per_case():
    """Every (seed, viewpoint, setup, σ) of the benchmark draws its own noise: the tuning
    seed 1000 never replays a case of the reported seed 0."""
    from armpose.realmotion.observation import observation_seed

    cases = [(s, vp, k, sigma) for s in (0, 1000) for vp in ("front", "oblique", "side") for k in range(4)
             for sigma in (3.0, 5.0, 10.0)]
    seeds = [observation_seed(*c) for c in cases]
    assert len(set(seeds)) == len(cases)
    assert observation_seed(0, "front", 0, 5.0) == observation_seed(0, "front", 0, 5.0)
