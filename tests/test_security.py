"""TLS, mutual TLS and bearer tokens (armpose.service.security, docs/SECURITY.md): the
unauthenticated are refused, the authenticated served. Certificates are made here, at
test time (trustme); no key is committed."""

from __future__ import annotations

import asyncio
import io
import re
from contextlib import redirect_stderr, redirect_stdout

import grpc
import pytest
import trustme
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

from armpose.errors import InvalidInputError
from armpose.service import security
from armpose_client import ArmPoseClient, ArmPoseRpcError, Camera, tls_credentials

TOKEN = "tok-0123456789abcdef-right"
OTHER_TOKEN = "tok-0123456789abcdef-second"
CAM = Camera(1400, 1400, 960, 540)
Q = [3.6, 1.3, 1.57, 1.2]


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    """A CA, a server certificate for 127.0.0.1/localhost, a client certificate from the
    same CA and one from a stranger CA, and a token file; all as files."""
    d = tmp_path_factory.mktemp("pki")
    ca, stranger = trustme.CA(), trustme.CA()
    server = ca.issue_cert("127.0.0.1", "localhost")
    client = ca.issue_cert("armpose-test-client")
    rogue = stranger.issue_cert("rogue-client")
    files = {"ca": ca.cert_pem, "server_cert": server.cert_chain_pems[0], "server_key": server.private_key_pem,
             "client_cert": client.cert_chain_pems[0], "client_key": client.private_key_pem,
             "rogue_cert": rogue.cert_chain_pems[0], "rogue_key": rogue.private_key_pem,
             "stranger_ca": stranger.cert_pem}
    paths = {}
    for name, blob in files.items():
        paths[name] = d / f"{name}.pem"
        blob.write_to_path(str(paths[name]))
    paths["tokens"] = d / "tokens"
    paths["tokens"].write_text(f"# ArmPose tokens\n\n  {TOKEN}  \n{OTHER_TOKEN}\n")
    return paths


def _serve(pki, mutual: bool, tokens: bool = True):
    from armpose.service import create_server

    credentials, interceptors = security.server_security(
        str(pki["server_cert"]), str(pki["server_key"]), str(pki["ca"]) if mutual else None,
        str(pki["tokens"]) if tokens else None)
    return create_server("127.0.0.1:0", max_workers=4, warm=False, interceptors=interceptors,
                         server_credentials=credentials)


@pytest.fixture(scope="module")
def tls_server(pki):
    server, port = _serve(pki, mutual=False)
    yield port
    server.stop(0).wait()


@pytest.fixture(scope="module")
def mtls_server(pki):
    server, port = _serve(pki, mutual=True)
    yield port
    server.stop(0).wait()


def _client(port, pki, token=None, cert=False, ca="ca", rogue=False):
    creds = tls_credentials(pki[ca], pki["rogue_cert" if rogue else "client_cert"] if (cert or rogue) else None,
                            pki["rogue_key" if rogue else "client_key"] if (cert or rogue) else None)
    return ArmPoseClient(f"127.0.0.1:{port}", timeout_s=10, credentials=creds, token=token)


# --- the pure check -------------------------------------------------------------------

def test_is_authorized_pure():
    digests = security.parse_tokens(f"{TOKEN}\n{OTHER_TOKEN}\n")
    ok = security.is_authorized
    assert ok((("authorization", f"Bearer {TOKEN}"),), digests)
    assert ok((("authorization", f"bearer {OTHER_TOKEN}"),), digests)  # the scheme is case-insensitive
    assert ok((("x-other", "1"), ("authorization", f"Bearer {TOKEN}".encode())), digests)
    for metadata in [None, (), (("authorization", TOKEN),), (("authorization", f"Basic {TOKEN}"),),
                     (("authorization", "Bearer "),), (("authorization", f"Bearer {TOKEN}x"),),
                     (("authorization", f"Bearer {TOKEN[:-1]}"),), (("x-token", f"Bearer {TOKEN}"),)]:
        assert not ok(metadata, digests), metadata


def test_token_file_format(tmp_path):
    assert len(security.parse_tokens(f"# c\n\n{TOKEN}\n {TOKEN} \n{OTHER_TOKEN}")) == 2
    for text, why in [("", "no token"), ("# only a comment\n", "no token"), ("short\n", "shorter than 16"),
                      (f"{TOKEN} {OTHER_TOKEN}\n", "one word")]:
        with pytest.raises(InvalidInputError, match=why) as info:
            security.parse_tokens(text)
        assert info.value.field == "token_file"
    (tmp_path / "bin").write_bytes(b"\xff\xfe" * 20)
    for path, why in [(tmp_path / "none", "cannot read"), (tmp_path, "directory"), (tmp_path / "bin", "UTF-8")]:
        with pytest.raises(InvalidInputError, match=why):
            security.load_tokens(path)


def test_server_security_option_pairs(pki, tmp_path):
    cases = [(dict(tls_cert=pki["server_cert"]), "tls_key"), (dict(tls_key=pki["server_key"]), "tls_cert"),
             (dict(tls_client_ca=pki["ca"]), "tls_client_ca"),
             (dict(tls_cert=pki["server_key"], tls_key=pki["server_key"]), "tls_cert"),  # a key is not a cert
             (dict(tls_cert=pki["server_cert"], tls_key=pki["server_cert"]), "tls_key"),
             (dict(tls_cert=pki["server_cert"], tls_key=tmp_path / "missing.pem"), "tls_key")]
    for kwargs, field in cases:
        with pytest.raises(InvalidInputError) as info:
            security.server_security(**{k: str(v) for k, v in kwargs.items()})
        assert info.value.field == field, kwargs


def test_is_loopback():
    assert all(map(security.is_loopback, ["127.0.0.1", "127.8.9.1", "localhost", "::1", "[::1]"]))
    assert not any(map(security.is_loopback, ["0.0.0.0", "", "::", "[::]", "10.0.0.1", "example.com"]))


# --- TLS + token ----------------------------------------------------------------------

def test_tls_token_served_and_refused(tls_server, pki):
    with _client(tls_server, pki, token=TOKEN) as c:
        assert c.get_model().name
        assert c.forward_kinematics(Q)[0].shape == (3,)
    with _client(tls_server, pki, token=OTHER_TOKEN) as c:  # every token of the file works
        assert c.jacobian(Q).shape == (6, 4)
    for token in (None, "tok-0123456789abcdef-wrong"):
        with _client(tls_server, pki, token=token) as c:
            with pytest.raises(ArmPoseRpcError) as info:
                c.get_model()
            assert info.value.code == grpc.StatusCode.UNAUTHENTICATED
            assert "bearer token" in info.value.message
            # a stream is refused too, before its first message is read
            with pytest.raises(ArmPoseRpcError) as info:
                list(c.track(CAM, [dict(elbow_px=[[900.0, 700.0]], wrist_px=[[880.0, 860.0]],
                                        timestamps_s=[0.0], shoulder_in_camera_m=[-0.1, 0.05, 2.5])]))
            assert info.value.code == grpc.StatusCode.UNAUTHENTICATED
            assert c.health() == "SERVING"  # health checking stays open (docs/SECURITY.md)


def test_reflection_needs_the_token(tls_server, pki):
    def list_services(metadata):
        with grpc.secure_channel(f"127.0.0.1:{tls_server}", tls_credentials(pki["ca"])) as ch:
            stub = reflection_pb2_grpc.ServerReflectionStub(ch)
            answers = stub.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(list_services="")]),
                                                timeout=10, metadata=metadata)
            return [s.name for a in answers for s in a.list_services_response.service]

    assert "armpose.v1.ArmPose" in list_services((("authorization", f"Bearer {TOKEN}"),))
    with pytest.raises(grpc.RpcError) as info:
        list_services(())
    assert info.value.code() == grpc.StatusCode.UNAUTHENTICATED


def test_tls_refuses_plaintext_and_unknown_ca(tls_server, pki):
    with ArmPoseClient(f"127.0.0.1:{tls_server}", timeout_s=5, token=TOKEN) as c:  # no TLS at all
        with pytest.raises(ArmPoseRpcError) as info:
            c.get_model()
        assert info.value.code == grpc.StatusCode.UNAVAILABLE
    with _client(tls_server, pki, token=TOKEN, ca="stranger_ca") as c:  # server cert not trusted
        with pytest.raises(ArmPoseRpcError) as info:
            c.get_model()
        assert info.value.code == grpc.StatusCode.UNAVAILABLE


# --- mutual TLS -----------------------------------------------------------------------

def test_mtls_needs_a_client_certificate(mtls_server, pki):
    with _client(mtls_server, pki, token=TOKEN, cert=True) as c:
        assert c.get_model().name
        assert c.health() == "SERVING"
    with _client(mtls_server, pki, token=None, cert=True) as c:  # certificate, no token: still refused
        with pytest.raises(ArmPoseRpcError) as info:
            c.get_model()
        assert info.value.code == grpc.StatusCode.UNAUTHENTICATED
    # No client certificate, or one from another CA: the TLS handshake fails, so no call
    # (health included) reaches the server; gRPC reports UNAVAILABLE.
    for rogue in (False, True):
        with _client(mtls_server, pki, token=TOKEN, rogue=rogue) as c:
            for call in (c.get_model, c.health):
                with pytest.raises(ArmPoseRpcError) as info:
                    call()
                assert info.value.code == grpc.StatusCode.UNAVAILABLE, (rogue, call)


# --- the aio interceptor (for a grpc.aio server) ----------------------------------------

def test_aio_interceptor():
    digests = security.parse_tokens(TOKEN)

    async def unary(request, context):
        return b"pong:" + request

    async def bidi(requests, context):
        async for r in requests:
            yield r

    async def main():
        handler = grpc.method_handlers_generic_handler("t.Echo", {
            "Unary": grpc.unary_unary_rpc_method_handler(unary),
            "Bidi": grpc.stream_stream_rpc_method_handler(bidi)})
        server = grpc.aio.server(interceptors=[security.AioTokenAuthInterceptor(digests)])
        server.add_generic_rpc_handlers((handler,))
        from grpc_health.v1 import health

        health_pb2_grpc.add_HealthServicer_to_server(health.aio.HealthServicer(), server)
        port = server.add_insecure_port("127.0.0.1:0")
        await server.start()
        results = {}
        async with grpc.aio.insecure_channel(f"127.0.0.1:{port}") as ch:
            good = (("authorization", f"Bearer {TOKEN}"),)
            results["unary_ok"] = await ch.unary_unary("/t.Echo/Unary")(b"x", metadata=good, timeout=5)
            results["bidi_ok"] = [r async for r in ch.stream_stream("/t.Echo/Bidi")(iter([b"a", b"b"]), metadata=good,
                                                                                       timeout=5)]
            for name, call in (("unary", lambda: ch.unary_unary("/t.Echo/Unary")(b"x", timeout=5)),
                               ("bidi", lambda: _drain(ch.stream_stream("/t.Echo/Bidi")(iter([b"a"]), timeout=5)))):
                try:
                    await call()
                    results[name] = "served"
                except grpc.aio.AioRpcError as exc:
                    results[name] = exc.code()
            results["health"] = (await health_pb2_grpc.HealthStub(ch).Check(health_pb2.HealthCheckRequest(),
                                                                            timeout=5)).status
        await server.stop(0)
        return results

    async def _drain(call):
        return [r async for r in call]

    r = asyncio.run(main())
    assert r["unary_ok"] == b"pong:x" and r["bidi_ok"] == [b"a", b"b"]
    assert r["unary"] == r["bidi"] == grpc.StatusCode.UNAUTHENTICATED
    assert r["health"] == health_pb2.HealthCheckResponse.SERVING


def test_sync_interceptor():
    """The same check for a plain ``grpc.server`` (thread pool)."""
    from concurrent import futures

    from grpc_health.v1 import health

    digests = security.parse_tokens(TOKEN)
    handler = grpc.method_handlers_generic_handler("t.Echo", {
        "Unary": grpc.unary_unary_rpc_method_handler(lambda request, context: b"pong:" + request),
        "Bidi": grpc.stream_stream_rpc_method_handler(lambda requests, context: (r for r in requests))})
    server = grpc.server(futures.ThreadPoolExecutor(2), interceptors=[security.TokenAuthInterceptor(digests)])
    server.add_generic_rpc_handlers((handler,))
    health_pb2_grpc.add_HealthServicer_to_server(health.HealthServicer(), server)
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    try:
        with grpc.insecure_channel(f"127.0.0.1:{port}") as ch:
            good = (("authorization", f"Bearer {TOKEN}"),)
            assert ch.unary_unary("/t.Echo/Unary")(b"x", metadata=good, timeout=5) == b"pong:x"
            assert list(ch.stream_stream("/t.Echo/Bidi")(iter([b"a", b"b"]), metadata=good, timeout=5)) == [b"a", b"b"]
            for call in (lambda: ch.unary_unary("/t.Echo/Unary")(b"x", timeout=5),
                         lambda: list(ch.stream_stream("/t.Echo/Bidi")(iter([b"a"]), timeout=5)),
                         lambda: ch.unary_unary("/t.Nothing/Here")(b"x", timeout=5)):  # no method list for strangers
                with pytest.raises(grpc.RpcError) as info:
                    call()
                assert info.value.code() == grpc.StatusCode.UNAUTHENTICATED
            with pytest.raises(grpc.RpcError) as info:  # with a token, an unknown method is just unknown
                ch.unary_unary("/t.Nothing/Here")(b"x", metadata=good, timeout=5)
            assert info.value.code() == grpc.StatusCode.UNIMPLEMENTED
            status = health_pb2_grpc.HealthStub(ch).Check(health_pb2.HealthCheckRequest(), timeout=5).status
            assert status == health_pb2.HealthCheckResponse.SERVING
    finally:
        server.stop(0)


# --- the command lines ------------------------------------------------------------------

def _cli(argv):
    from armpose.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_client_cli_tls_and_token(mtls_server, pki):
    base = ["client", "--target", f"127.0.0.1:{mtls_server}", "--timeout-s", "10", "--tls-ca", str(pki["ca"]),
            "--tls-cert", str(pki["client_cert"]), "--tls-key", str(pki["client_key"])]
    token_file = pki["tokens"]  # the client takes the first token of the file
    code, out, err = _cli(base + ["--token-file", str(token_file), "model"])
    assert code == 0, err
    assert '"upper_arm_m"' in out
    code, out, err = _cli(base + ["model"])
    assert code == 2 and "UNAUTHENTICATED" in err and err.count("\n") == 1, err
    wrong_key = base[:-1] + [str(pki["server_key"]), "model"]  # the server's key with the client's cert
    code, out, err = _cli(wrong_key)
    assert code == 2 and err.startswith("armpose: error: --tls-key: ") and err.count("\n") == 1, err


@pytest.mark.parametrize("argv, flag", [
    (["--host", "0.0.0.0"], "--host"),
    (["--host", "::"], "--host"),
    (["--host", "10.1.2.3", "--token-file", "{tokens}"], "--host"),  # a token is no substitute for TLS
    (["--tls-cert", "{server_cert}"], "--tls-key"),
    (["--tls-key", "{server_key}"], "--tls-cert"),
    (["--tls-client-ca", "{ca}"], "--tls-client-ca"),
    (["--tls-cert", "{server_cert}", "--tls-key", "{missing}"], "--tls-key"),
    (["--tls-cert", "{server_cert}", "--tls-key", "{client_key}"], "--tls-key"),  # not the certificate's key
    (["--tls-cert", "{server_cert}", "--tls-key", "{server_key}", "--tls-client-ca", "{bad_pem}"], "--tls-client-ca"),
    (["--token-file", "{missing}"], "--token-file"),
    (["--token-file", "{dir}"], "--token-file"),
    (["--port", "70000"], "--port"),
    (["--workers", "0"], "--workers"),
    (["--grace-s", "nan"], "--grace-s"),
    (["--log-level", "LOUD"], "--log-level"),
])
def test_serve_refuses_bad_settings(pki, argv, flag):
    bad_pem = pki["ca"].parent / "bad.pem"
    bad_pem.write_text("-----BEGIN CERTIFICATE-----\nZ2FyYmFnZQ==\n-----END CERTIFICATE-----\n")
    names = {k: str(v) for k, v in pki.items()} | {"missing": str(pki["ca"]) + ".missing",
                                                    "dir": str(pki["ca"].parent), "bad_pem": str(bad_pem)}
    code, out, err = _cli(["serve", "--port", "0"] + [a.format(**names) for a in argv])
    assert code == 2, err
    assert err.count("\n") == 1 and flag in err, err
    assert "Traceback" not in err


def test_serve_env_insecure_and_plaintext_refusal(monkeypatch):
    from armpose.cli import serve

    monkeypatch.setenv("ARMPOSE_HOST", "0.0.0.0")
    code, _, err = _cli(["serve", "--port", "0"])
    assert code == 2 and re.search(r"--host: refusing plaintext on non-loopback address '0.0.0.0'", err), err
    monkeypatch.setenv("ARMPOSE_INSECURE", "maybe")
    code, _, err = _cli(["serve", "--port", "0"])
    assert code == 2 and "ARMPOSE_INSECURE" in err, err
    # --insecure (or ARMPOSE_INSECURE=1) lifts the refusal; the settings check passes
    monkeypatch.setenv("ARMPOSE_INSECURE", "1")
    args = serve_parser_args(["serve", "--port", "0"])
    assert args.insecure is True and args.host == "0.0.0.0"
    serve._check(args)  # no error


def serve_parser_args(argv):
    from armpose.cli import build_parser

    return build_parser().parse_args(argv)


def test_serve_process_tls_token(pki):
    """`armpose serve` itself with the TLS and token flags (the flags -> create_server path)."""
    import os
    import signal
    import subprocess
    import sys

    env = dict(os.environ, ARMPOSE_TOKEN_FILE=str(pki["tokens"]))  # a variable, like every flag
    proc = subprocess.Popen([sys.executable, "-m", "armpose.cli", "serve", "--port", "0", "--grace-s", "1",
                             "--drain-s", "0", "--tls-cert", str(pki["server_cert"]), "--tls-key",
                             str(pki["server_key"]), "--tls-client-ca", str(pki["ca"])],
                            env=env, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while not (match := re.search(r"listening on [\d.]+:(\d+) \((.*)\)", line := proc.stderr.readline())):
            assert line and len(lines) < 20, lines
            lines.append(line)
        assert match.group(2) == "mutual TLS, bearer tokens required"
        port = int(match.group(1))
        with _client(port, pki, token=TOKEN, cert=True) as c:
            assert c.forward_kinematics(Q)[0].shape == (3,)
        with _client(port, pki, token=None, cert=True) as c:
            with pytest.raises(ArmPoseRpcError) as info:
                c.forward_kinematics(Q)
            assert info.value.code == grpc.StatusCode.UNAUTHENTICATED
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
