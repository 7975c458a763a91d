"""Transport security and token authentication of the gRPC server (docs/SECURITY.md).

Three pieces, each usable alone:

- :func:`load_server_credentials`: TLS (server certificate + key) and, with a client CA,
  mutual TLS (every client must present a certificate signed by that CA; the handshake
  fails otherwise, before any RPC exists).
- :func:`load_tokens` + :func:`is_authorized`: bearer tokens read from a file, one per
  line; the check is a pure function of the call's metadata, compared in constant time.
- :class:`TokenAuthInterceptor` (``grpc.server``) and :class:`AioTokenAuthInterceptor`
  (``grpc.aio.server``): refuse calls without a valid ``authorization: Bearer <token>``
  with UNAUTHENTICATED. The request bytes of a refused call are never parsed.

Health checking (``grpc.health.v1.Health``) stays open so that load balancers and
orchestrators can probe the server without a token; it reveals only SERVING/NOT_SERVING.
Everything else, reflection included, needs a token when tokens are configured.

Example:
    >>> tokens = frozenset([token_digest("s3cret-token-0123456789")])
    >>> is_authorized((("authorization", "Bearer s3cret-token-0123456789"),), tokens)
    True
    >>> is_authorized((("authorization", "Bearer wrong"),), tokens)
    False
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import logging
from collections.abc import Callable, Iterable
from pathlib import Path

import grpc

from armpose.errors import InvalidInputError

LOG = logging.getLogger("armpose.service.security")

# Methods callable without a token: health only (documented in docs/SECURITY.md).
OPEN_METHODS = frozenset({"/grpc.health.v1.Health/Check", "/grpc.health.v1.Health/Watch"})
UNAUTHENTICATED_MESSAGE = "missing or invalid bearer token (metadata 'authorization: Bearer <token>')"
MAX_TOKEN_FILE_BYTES = 1 << 20  # a token file is a short list; refuse to read a huge file by mistake


def _read(path: str | Path, flag: str, limit: int | None = None) -> bytes:
    """The bytes of ``path``; a missing/unreadable file or a directory names ``flag``."""
    if not str(path) or "\x00" in str(path):
        raise InvalidInputError(flag, f"{str(path)!r} is not a valid file name")
    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(flag, f"{path} is a directory, not a file")
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1 if limit else -1)
    except OSError as exc:
        raise InvalidInputError(flag, f"cannot read {path}: {exc.strerror or exc}") from None
    if limit and len(data) > limit:
        raise InvalidInputError(flag, f"{path} is larger than {limit} bytes")
    if not data.strip():
        raise InvalidInputError(flag, f"{path} is empty")
    return data


def _pem(path: str | Path, flag: str, marker: bytes) -> bytes:
    data = _read(path, flag)
    if marker not in data:
        raise InvalidInputError(flag, f"{path} holds no PEM '{marker.decode()}' block")
    return data


def load_server_credentials(cert_path: str | Path, key_path: str | Path,
                            client_ca_path: str | Path | None = None) -> grpc.ServerCredentials:
    """TLS server credentials from PEM files.

    Args:
        cert_path: server certificate chain (PEM), leaf first.
        key_path: its private key (PEM, unencrypted).
        client_ca_path: CA bundle (PEM) that client certificates must chain to; given,
            the server requires and verifies a client certificate (mutual TLS).

    Raises:
        InvalidInputError: a file is missing, unreadable, empty or not PEM; the field is
            the command-line flag (``tls_cert``, ``tls_key``, ``tls_client_ca``).
    """
    cert = _pem(cert_path, "tls_cert", b"-----BEGIN CERTIFICATE")
    key = _pem(key_path, "tls_key", b"PRIVATE KEY-----")
    client_ca = _pem(client_ca_path, "tls_client_ca", b"-----BEGIN CERTIFICATE") if client_ca_path else None
    check_pem(cert_path, key_path, client_ca_path)
    return grpc.ssl_server_credentials([(key, cert)], root_certificates=client_ca,
                                       require_client_auth=client_ca is not None)


def check_pem(cert_path=None, key_path=None, ca_path=None, names=("tls_cert", "tls_key", "tls_client_ca")) -> None:
    """Parse the PEM files with Python's ssl module, so that a broken certificate, a key
    that is not the certificate's, or a bad CA is one error naming its flag (gRPC's own
    report of these is a handshake failure or several C log lines).

    Raises:
        InvalidInputError: on ``names[0]`` (certificate), ``names[1]`` (key) or ``names[2]`` (CA).
    """
    import ssl

    if cert_path:
        try:
            ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT).load_cert_chain(str(cert_path), str(key_path))
        except ssl.SSLError as exc:
            bad = names[1] if "KEY" in str(exc).upper() else names[0]
            raise InvalidInputError(bad, f"{cert_path} / {key_path}: not a certificate and its private key "
                                         f"({exc.reason or exc})") from None
    if ca_path:
        try:
            ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT).load_verify_locations(cafile=str(ca_path))
        except ssl.SSLError as exc:
            raise InvalidInputError(names[2], f"{ca_path}: not a PEM CA certificate ({exc.reason or exc})") from None


def token_digest(token: str | bytes) -> bytes:
    """SHA-256 of a token: digests have one length, so comparing them leaks no length."""
    return hashlib.sha256(token.encode() if isinstance(token, str) else token).digest()


def parse_tokens(text: str, source: str = "token_file") -> frozenset[bytes]:
    """Token digests from the text of a token file: one token per line; blank lines and
    lines starting with ``#`` are skipped; surrounding whitespace is stripped.

    Raises:
        InvalidInputError: no token, or a token with inner whitespace or under 16 chars.
    """
    digests = set()
    for number, line in enumerate(text.splitlines(), start=1):
        token = line.strip()
        if not token or token.startswith("#"):
            continue
        if len(token.split()) != 1 or not token.isprintable():
            raise InvalidInputError(source, f"line {number}: a token is one word of printable characters")
        if len(token) < 16:
            raise InvalidInputError(source, f"line {number}: token shorter than 16 characters")
        digests.add(token_digest(token))
    if not digests:
        raise InvalidInputError(source, "no token in the file (one per line; '#' starts a comment)")
    return frozenset(digests)


def load_tokens(path: str | Path) -> frozenset[bytes]:
    """The token digests of the file at ``path`` (format: :func:`parse_tokens`)."""
    data = _read(path, "token_file", MAX_TOKEN_FILE_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidInputError("token_file", f"{path} is not UTF-8 text") from None
    return parse_tokens(text)


def is_authorized(metadata: Iterable[tuple[str, str | bytes]] | None, digests: frozenset[bytes]) -> bool:
    """Whether the call metadata carries ``authorization: Bearer <token>`` with a token
    of ``digests``. Pure; compares every configured digest (no early exit) in constant time.
    """
    ok = False
    for key, value in metadata or ():
        if key.lower() != "authorization":
            continue
        text = value.decode("latin-1") if isinstance(value, bytes) else value
        scheme, _, token = text.strip().partition(" ")
        if scheme.lower() != "bearer" or not token.strip():
            continue
        presented = token_digest(token.strip())
        for digest in digests:
            ok |= hmac.compare_digest(presented, digest)
    return ok


def _deny(kind: grpc.RpcMethodHandler | None, abort: Callable) -> grpc.RpcMethodHandler:
    """A handler of the same streaming kind as ``kind`` whose behaviour is ``abort``; its
    requests stay raw bytes (no deserializer), so a refused call is never parsed."""
    request_streaming = bool(kind and kind.request_streaming)
    response_streaming = bool(kind and kind.response_streaming)
    make = {(False, False): grpc.unary_unary_rpc_method_handler,
            (False, True): grpc.unary_stream_rpc_method_handler,
            (True, False): grpc.stream_unary_rpc_method_handler,
            (True, True): grpc.stream_stream_rpc_method_handler}[(request_streaming, response_streaming)]
    return make(abort)


def _log_refusal(method: str) -> None:
    LOG.warning("refused %s: %s", method, UNAUTHENTICATED_MESSAGE)


class TokenAuthInterceptor(grpc.ServerInterceptor):
    """Bearer-token check for ``grpc.server``: every method but :data:`OPEN_METHODS`."""

    def __init__(self, digests: frozenset[bytes], open_methods: frozenset[str] = OPEN_METHODS) -> None:
        self.digests, self.open_methods = digests, open_methods

    def intercept_service(self, continuation, handler_call_details):
        handler = continuation(handler_call_details)
        if handler_call_details.method in self.open_methods or is_authorized(
                handler_call_details.invocation_metadata, self.digests):
            return handler
        _log_refusal(handler_call_details.method)

        def abort(request, context):
            context.abort(grpc.StatusCode.UNAUTHENTICATED, UNAUTHENTICATED_MESSAGE)

        return _deny(handler, abort)


class AioTokenAuthInterceptor(grpc.aio.ServerInterceptor):
    """The same check for ``grpc.aio.server``."""

    def __init__(self, digests: frozenset[bytes], open_methods: frozenset[str] = OPEN_METHODS) -> None:
        self.digests, self.open_methods = digests, open_methods

    async def intercept_service(self, continuation, handler_call_details):
        handler = await continuation(handler_call_details)
        if handler_call_details.method in self.open_methods or is_authorized(
                handler_call_details.invocation_metadata, self.digests):
            return handler
        _log_refusal(handler_call_details.method)

        async def abort(request, context):
            await context.abort(grpc.StatusCode.UNAUTHENTICATED, UNAUTHENTICATED_MESSAGE)

        return _deny(handler, abort)


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a bind address) only accepts local connections: ``localhost``,
    127.0.0.0/8, ``::1``. An empty host, ``0.0.0.0``, ``::`` or any other name is not."""
    name = host.strip().strip("[]")
    if name.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def server_security(tls_cert: str | None = None, tls_key: str | None = None, tls_client_ca: str | None = None,
                    token_file: str | None = None, aio: bool = True
                    ) -> tuple[grpc.ServerCredentials | None, list]:
    """Credentials and interceptors for ``create_server`` from the ``armpose serve`` options
    (``aio``: interceptors for ``grpc.aio.server``, as ``create_server`` builds; False: for
    ``grpc.server``).

    Returns:
        ``(server_credentials or None, [token interceptor] or [])``.

    Raises:
        InvalidInputError: an option without its partner (``tls_cert`` needs ``tls_key``
            and back; ``tls_client_ca`` needs both) or a file that cannot be used.
    """
    if bool(tls_cert) != bool(tls_key):
        missing = "tls_key" if tls_cert else "tls_cert"
        raise InvalidInputError(missing, "TLS needs both a certificate and its key")
    if tls_client_ca and not tls_cert:
        raise InvalidInputError("tls_client_ca", "mutual TLS needs the server's own tls_cert and tls_key too")
    credentials = load_server_credentials(tls_cert, tls_key, tls_client_ca) if tls_cert else None
    interceptors: list = []
    if token_file:
        digests = load_tokens(token_file)
        interceptors.append(AioTokenAuthInterceptor(digests) if aio else TokenAuthInterceptor(digests))
    return credentials, interceptors
