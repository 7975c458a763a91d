// TLS credentials and bearer tokens for armpose::Client (server side: `armpose serve
// --tls-cert/--tls-key/--tls-client-ca/--token-file`, docs/SECURITY.md).
//
// Example:
//   armpose::ClientOptions opts;
//   opts.credentials = armpose::TlsCredentials("ca.pem", "client.pem", "client-key.pem");
//   opts.token = armpose::ReadToken("token");
//   armpose::Client client("server.example:50051", opts);
#pragma once

#include <memory>
#include <string>

#include <grpcpp/security/credentials.h>

namespace armpose {

// The whole content of a file; throws std::runtime_error naming the file when it cannot
// be read.
std::string ReadFile(const std::string& path);

// grpc::SslCredentials from PEM files: `ca_path` is the CA the server certificate must
// chain to ("" = the system roots); `cert_path` and `key_path` the client certificate and
// key for servers that require mutual TLS (both or neither). Throws std::runtime_error.
std::shared_ptr<grpc::ChannelCredentials> TlsCredentials(const std::string& ca_path,
                                                         const std::string& cert_path = "",
                                                         const std::string& key_path = "");

// The first token of a token file (one per line; blank lines and '#' comments skipped).
// Throws std::runtime_error when there is none.
std::string ReadToken(const std::string& path);

}  // namespace armpose
