#include "armpose/credentials.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace armpose {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("armpose: cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::shared_ptr<grpc::ChannelCredentials> TlsCredentials(const std::string& ca_path, const std::string& cert_path,
                                                         const std::string& key_path) {
  if (cert_path.empty() != key_path.empty()) {
    throw std::runtime_error("armpose: a client certificate needs its key (cert_path and key_path, or neither)");
  }
  grpc::SslCredentialsOptions options;
  if (!ca_path.empty()) options.pem_root_certs = ReadFile(ca_path);
  if (!cert_path.empty()) {
    options.pem_cert_chain = ReadFile(cert_path);
    options.pem_private_key = ReadFile(key_path);
  }
  return grpc::SslCredentials(options);
}

std::string ReadToken(const std::string& path) {
  std::istringstream lines(ReadFile(path));
  for (std::string line; std::getline(lines, line);) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    return line.substr(first, last - first + 1);
  }
  throw std::runtime_error("armpose: no token in " + path);
}

}  // namespace armpose
