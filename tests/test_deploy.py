"""deploy/: the image recipe and the Kubernetes manifests hold the fields that matter, and
the image's probe command (`armpose client health`) tells SERVING from not.

kubectl's own validation needs an API server (none here), so the manifests are checked
field by field; where kubectl exists, `kubectl kustomize` must also render them.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from server_procs import start_server

REPO = Path(__file__).resolve().parents[1]
DEPLOY = REPO / "deploy"
PORT = 50051


def _docs() -> dict[str, dict]:
    docs = {}
    for path in sorted((DEPLOY / "k8s").glob("*.yaml")):
        for doc in yaml.safe_load_all(path.read_text()):
            docs[doc["kind"]] = doc
    return docs


def test_dockerfile_is_multistage_non_root_with_grpc_health_probe():
    text = (DEPLOY / "Dockerfile").read_text()
    stages = re.findall(r"^FROM\s+\S+(?:\s+AS\s+(\w+))?", text, re.M)
    assert len(stages) >= 2, "multi-stage"
    final = text[text.rindex("\nFROM "):]
    assert "COPY --from=build" in final
    user = re.search(r"^USER\s+(\S+)", final, re.M)
    assert user and user.group(1).split(":")[0] not in ("0", "root"), "runs as non-root"
    probe = re.search(r"^HEALTHCHECK .*\n\s*CMD (\[.*\])", final, re.M)
    assert probe and '"armpose", "client"' in probe.group(1) and '"health"' in probe.group(1)
    assert f"EXPOSE {PORT}" in final and 'ENTRYPOINT ["armpose", "serve"]' in final
    for src in re.findall(r"^COPY (?!--from)(.+?) \S+$", text, re.M):  # every COPY source exists
        for item in src.split():
            assert (REPO / item).exists(), item


def test_manifests_fields_that_matter():
    docs = _docs()
    dep, svc = docs["Deployment"], docs["Service"]
    assert dep["apiVersion"] == "apps/v1" and svc["apiVersion"] == "v1"
    labels = dep["spec"]["template"]["metadata"]["labels"]
    assert dep["spec"]["selector"]["matchLabels"].items() <= labels.items()
    assert svc["spec"]["selector"].items() <= labels.items()
    assert dep["spec"]["replicas"] >= 2
    pod = dep["spec"]["template"]["spec"]
    assert pod["securityContext"]["runAsNonRoot"] is True and pod["securityContext"]["runAsUser"] != 0
    (container,) = pod["containers"]
    port = {p["name"]: p["containerPort"] for p in container["ports"]}["grpc"]
    assert port == PORT
    assert container["readinessProbe"]["grpc"] == {"port": PORT, "service": "armpose.v1.ArmPose"}
    assert container["livenessProbe"]["grpc"]["port"] == PORT
    assert container["securityContext"]["readOnlyRootFilesystem"] is True
    env = {e["name"]: e["value"] for e in container["env"]}
    assert env["ARMPOSE_HOST"] == "0.0.0.0" and int(env["ARMPOSE_PORT"]) == PORT
    assert pod["terminationGracePeriodSeconds"] > float(env["ARMPOSE_GRACE_S"]), "in-flight calls finish first"
    assert env["NUMBA_CACHE_DIR"].startswith("/tmp") and any(m["mountPath"] == "/tmp" for m in container["volumeMounts"])
    assert svc["spec"]["clusterIP"] == "None", "headless: one DNS record per pod for client-side round_robin"
    (svc_port,) = svc["spec"]["ports"]
    assert svc_port["port"] == PORT and svc_port["targetPort"] in ("grpc", PORT)


@pytest.mark.skipif(shutil.which("kubectl") is None, reason="no kubectl")
def test_kubectl_renders_the_manifests():
    out = subprocess.run(["kubectl", "kustomize", str(DEPLOY / "k8s")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    kinds = [d["kind"] for d in yaml.safe_load_all(out.stdout)]
    assert sorted(kinds) == ["Deployment", "Service"]


def test_probe_command_exit_codes(tmp_path):
    server = start_server()
    try:
        ok = subprocess.run([sys.executable, "-m", "armpose.cli", "client", "--target", server.target, "--timeout-s",
                             "5", "health"], capture_output=True, text=True, timeout=60)
        assert ok.returncode == 0 and '"SERVING"' in ok.stdout, ok.stderr
    finally:
        server.stop()
    gone = subprocess.run([sys.executable, "-m", "armpose.cli", "client", "--target", server.target, "--timeout-s",
                           "1", "health"], capture_output=True, text=True, timeout=60)
    assert gone.returncode == 2 and len(gone.stderr.strip().splitlines()) == 1, gone.stderr
