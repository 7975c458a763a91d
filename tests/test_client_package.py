"""armpose-client as a user installs it: its wheel alone in a fresh venv, calling a live server.

The venv gets only the wheel of client/python and its declared dependencies (from the
package index or pip's cache); the consumer script then checks that none of the server's
packages (armpose, numba, Pinocchio, OpenCV, matplotlib) is importable there and solves a
shared test vector, compared with the reference answers in tests/vectors (1e-9 m).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from server_procs import start_server

REPO = Path(__file__).resolve().parents[1]
VECTOR = REPO / "tests" / "vectors" / "sequence_gesture_24.json"

CONSUMER = r'''
import importlib.util, json, sys
import numpy as np
forbidden = [m for m in ("armpose", "numba", "pinocchio", "cv2", "matplotlib", "dask") if importlib.util.find_spec(m)]
assert not forbidden, f"server-side packages in the client venv: {forbidden}"
from armpose_client import ArmPoseClient, Camera, CandidateFlag
import armpose_client
target, vector = sys.argv[1], json.load(open(sys.argv[2]))
req = vector["request"]
cam = req["camera"]
get = lambda key: cam.get(key + "_px", cam.get(key, 0))
camera = Camera(get("fx"), get("fy"), get("cx"), get("cy"), get("skew"), tuple(cam.get("distortion", ())),
                int(get("width")), int(get("height")))
frames = req["frames"]
with ArmPoseClient(target, timeout_s=20) as client:
    assert client.health() == "SERVING"
    model = client.get_model()
    result = client.solve_batch(
        camera, np.array([f["elbow_px"] for f in frames]), np.array([f["wrist_px"] for f in frames]),
        shoulder_in_camera_m=np.array([f["shoulder"]["position_in_camera_m"] for f in frames]),
        upper_arm_m=req["upper_arm_m"], forearm_m=req["forearm_m"],
        rotation_camera_body=np.array(req.get("R_camera_body", req.get("torso_rotation"))), side=req["side"])
print(json.dumps({"module": armpose_client.__file__, "n": result.n,
                  "elbow": result.candidates.elbow_in_camera_m[:, 0].tolist(),
                  "wrist": result.candidates.wrist_in_camera_m[:, 0].tolist(),
                  "flag_bits": sorted(f.value for f in CandidateFlag)}))
'''


@pytest.fixture(scope="module")
def client_venv(tmp_path_factory) -> Path:
    """A venv (no pip of its own) holding the armpose-client wheel and its dependencies only."""
    tmp = tmp_path_factory.mktemp("client_pkg")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(tmp / "dist"),
                    str(REPO / "client" / "python")], check=True, capture_output=True)
    wheels = list((tmp / "dist").glob("armpose_client-*.whl"))
    assert len(wheels) == 1, wheels
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(tmp / "venv")], check=True)
    py = tmp / "venv" / "bin" / "python"
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", str(wheels[0])],
                             capture_output=True, text=True)
    if install.returncode != 0 and "Could not find a version" in install.stderr:
        pytest.skip(f"package index unreachable: {install.stderr.strip().splitlines()[-1]}")
    assert install.returncode == 0, install.stderr
    return py


def test_wheel_alone_calls_a_live_server(client_venv, tmp_path):
    server = start_server()
    try:
        out = subprocess.run([str(client_venv), "-c", CONSUMER, server.target, str(VECTOR)], cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    finally:
        server.stop()
    assert out.returncode == 0, out.stderr
    answer = json.loads(out.stdout)
    assert str(client_venv.parent.parent) in answer["module"], "imported from the venv, not the tree"
    expected = json.loads(VECTOR.read_text())["expected"]["frames"]
    assert answer["n"] == len(expected)
    for i, frame in enumerate(expected):
        best = frame["candidates"][0]
        assert answer["elbow"][i] == pytest.approx(best["elbow_in_camera_m"], abs=1e-9), i
        assert answer["wrist"][i] == pytest.approx(best["wrist_in_camera_m"], abs=1e-9), i
    assert 1 << 9 in answer["flag_bits"], "WRIST_MISS_KEPT"


def test_installed_files_are_the_two_packages(client_venv):
    listing = subprocess.run([str(client_venv), "-c", "import importlib.metadata as m; "
                              "print('\\n'.join(str(f) for f in m.files('armpose-client')))"],
                             capture_output=True, text=True, check=True).stdout.split()
    tops = {f.split("/")[0] for f in listing if not f.split("/")[0].endswith(".dist-info")}
    assert tops == {"armpose_client", "armpose_proto"}
    requires = subprocess.run([str(client_venv), "-c", "import importlib.metadata as m; "
                               "print('\\n'.join(m.requires('armpose-client')))"],
                              capture_output=True, text=True, check=True).stdout.split("\n")
    names = {r.split(">")[0].split("=")[0].split("<")[0].strip() for r in requires if r.strip()}
    assert names == {"grpcio", "protobuf", "numpy", "grpcio-health-checking", "grpcio-status"}
