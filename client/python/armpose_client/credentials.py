"""TLS channel credentials and bearer tokens for :class:`armpose_client.ArmPoseClient`
(server side: ``armpose serve --tls-cert/--tls-key/--tls-client-ca/--token-file``,
docs/SECURITY.md).

Example:
    >>> creds = tls_credentials("ca.pem", "client.pem", "client-key.pem")   # doctest: +SKIP
    >>> ArmPoseClient("server:50051", credentials=creds, token=read_token("token"))  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path

import grpc


def _read(path: str | Path | None) -> bytes | None:
    return None if path is None else Path(path).read_bytes()


def tls_credentials(ca_path: str | Path | None = None, cert_path: str | Path | None = None,
                    key_path: str | Path | None = None) -> grpc.ChannelCredentials:
    """TLS credentials from PEM files.

    Args:
        ca_path: CA bundle that the server's certificate must chain to; None = the
            system's roots.
        cert_path, key_path: the client's certificate chain and key, for servers that
            require mutual TLS (``--tls-client-ca``); both or neither.

    Raises:
        ValueError: only one of ``cert_path`` and ``key_path``.
        OSError: a file cannot be read.
    """
    if (cert_path is None) != (key_path is None):
        raise ValueError("a client certificate needs its key (cert_path and key_path, or neither)")
    return grpc.ssl_channel_credentials(root_certificates=_read(ca_path), private_key=_read(key_path),
                                        certificate_chain=_read(cert_path))


def read_token(path: str | Path) -> str:
    """The first token of a token file (one per line, ``#`` comments, blank lines skipped).

    Raises:
        ValueError: the file holds no token.
    """
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        token = line.strip()
        if token and not token.startswith("#"):
            return token
    raise ValueError(f"{path}: no token in the file")


def token_metadata(token: str | None) -> tuple[tuple[str, str], ...]:
    """The call metadata that carries ``token`` (empty without one)."""
    if token is None:
        return ()
    if not token or token != token.strip() or any(c in token for c in "\r\n"):
        raise ValueError("a token is one non-empty word without surrounding whitespace")
    return (("authorization", f"Bearer {token}"),)
