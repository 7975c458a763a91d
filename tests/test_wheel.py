"""The armpose wheel as a user installs it: built with ``python -m build``, installed into a
fresh venv, its commands run from ``/`` (no checkout around).

Slow-ish (≈ 30–60 s: the build, and numba compiling the kernels in the new install).
The fresh venv gets the wheel alone (``--no-deps``); its dependencies are those of the
test environment, visible through one ``.pth`` line (the editable install of the checkout
is a meta-path finder there, which a ``.pth`` line does not activate, so ``armpose`` can
only come from the wheel; the test checks that it does). ``ARMPOSE_WHEEL_FULL_INSTALL=1``
installs the dependencies from the package index (or pip's cache) instead: the same
checks, ≈ 90 s with a warm pip cache on a loaded machine.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
VECTOR = REPO / "tests" / "vectors" / "normal_right_0.json"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the working tree (setuptools' build/ directory in the
    tree would keep files that the tree no longer has)."""
    out = tmp_path_factory.mktemp("wheel")
    source = out / "source"
    shutil.copytree(REPO, source, symlinks=True, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "__pycache__", "*.egg-info", ".hypothesis", ".pytest_cache", "out", "cpp", "go"))
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(out), str(source)],
                   check=True, capture_output=True, cwd=out)
    wheels = list(out.glob("armpose-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _dependency_pth_lines() -> list[str]:
    """This environment's site directories, and the lines of their ``.pth`` files (e.g.
    Pinocchio's ``cmeel.pth``) except those of the editable install of the checkout."""
    lines = []
    for directory in site.getsitepackages():
        lines.append(directory + "\n")
        for pth in sorted(Path(directory).glob("*.pth")):
            if not pth.name.startswith(("__editable__", "distutils-precedence")):
                lines += [line if line.endswith("\n") else line + "\n" for line in pth.read_text().splitlines()]
    return lines


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("venv") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True)
    py = root / "bin" / "python"
    full = os.environ.get("ARMPOSE_WHEEL_FULL_INSTALL") == "1"
    if not full:
        purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 check=True, capture_output=True, text=True).stdout.strip()
        Path(purelib, "test-dependencies.pth").write_text("".join(_dependency_pth_lines()))
    cmd = [sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", str(wheel)]
    subprocess.run(cmd + ([] if full else ["--no-deps"]), check=True, capture_output=True)
    return root


def test_wheel_holds_the_package_and_its_model(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "armpose/model/data/human_arm.toml" in names and "armpose/model/data/human_arm.urdf" in names
    assert "armpose/solver/kernel.py" in names
    assert "armpose/prior/data/posture_prior.npz" in names   # the shipped ranking prior (armpose track's default)
    assert not [n for n in names if n.startswith(("tests/", "oracle/", "benchmarks/", "models/"))]
    with zipfile.ZipFile(wheel) as z:
        assert z.read("armpose/model/data/human_arm.toml") == (REPO / "models" / "human_arm.toml").read_bytes()


def run(venv: Path, *args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR")}
    return subprocess.run([str(venv / "bin" / "armpose"), *args], input=stdin, capture_output=True, text=True,
                          cwd="/", env=env, timeout=300)


def test_model_show_from_root(venv):
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import armpose; print(armpose.__file__)"],
                           capture_output=True, text=True, cwd="/", check=True).stdout.strip()
    assert where.startswith(str(venv)), f"armpose imported from {where}, not from the wheel"
    out = run(venv, "model", "show")
    assert out.returncode == 0, out.stderr
    assert "human_arm" in out.stdout and str(venv) in out.stdout  # the model file inside the install


def test_solve_from_root_answers_as_the_checkout(venv):
    vector = json.loads(VECTOR.read_text())
    out = run(venv, "solve", "-", stdin=json.dumps(vector["request"]))
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)["frames"]
    want = vector["expected"]["frames"]
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert [c["slot"] for c in g["candidates"]] == [c["slot"] for c in w["candidates"]]
        for gc, wc in zip(g["candidates"], w["candidates"]):
            assert gc["joint_angles_rad"] == pytest.approx(wc["joint_angles_rad"], abs=1e-9)
            assert gc["wrist_in_camera_m"] == pytest.approx(wc["wrist_in_camera_m"], abs=1e-9)
