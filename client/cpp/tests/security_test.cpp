// TLS, mutual TLS and bearer tokens against the servers .ci/test-clients.sh starts:
//   ARMPOSE_TLS_SERVER   host:port of a server with --tls-cert/--tls-key and --token-file
//   ARMPOSE_MTLS_SERVER  host:port of one that also has --tls-client-ca
//   ARMPOSE_TLS_CA, ARMPOSE_TLS_CLIENT_CERT, ARMPOSE_TLS_CLIENT_KEY  PEM files
//   ARMPOSE_TOKEN        a token of the servers' token file
// Skipped when unset, unless ARMPOSE_REQUIRE_SECURITY_TESTS=1 (then they fail).
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "armpose/client.h"
#include "armpose/credentials.h"

namespace {

namespace pb = armpose::pb;

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

#define ARMPOSE_REQUIRE_ENV(NAME)                                                   \
  do {                                                                              \
    if (Env(NAME).empty()) {                                                        \
      if (Env("ARMPOSE_REQUIRE_SECURITY_TESTS") == "1") FAIL() << NAME " not set";  \
      GTEST_SKIP() << NAME " not set";                                              \
    }                                                                               \
  } while (0)

armpose::Client MakeClient(const std::string& server, const std::string& token, bool client_cert,
                           bool tls = true) {
  armpose::ClientOptions opts;
  opts.timeout = std::chrono::seconds(10);
  if (tls) {
    opts.credentials = client_cert ? armpose::TlsCredentials(Env("ARMPOSE_TLS_CA"), Env("ARMPOSE_TLS_CLIENT_CERT"),
                                                             Env("ARMPOSE_TLS_CLIENT_KEY"))
                                   : armpose::TlsCredentials(Env("ARMPOSE_TLS_CA"));
  }
  opts.token = token;
  return armpose::Client(server, opts);
}

// The status code of GetModel (OK when it answered).
grpc::StatusCode GetModelCode(armpose::Client& client) {
  try {
    EXPECT_FALSE(client.GetModel().name().empty());
    return grpc::StatusCode::OK;
  } catch (const armpose::RpcError& e) {
    return e.code();
  }
}

pb::FrameArrays OneFrame() {
  pb::FrameArrays f;
  *f.mutable_elbow_px() = armpose::MakeFloat64Array({900, 700}, {1, 2});
  *f.mutable_wrist_px() = armpose::MakeFloat64Array({880, 860}, {1, 2});
  *f.mutable_shoulder_in_camera_m() = armpose::MakeFloat64Array({-0.1, 0.05, 2.5}, {1, 3});
  *f.mutable_timestamps_s() = armpose::MakeFloat64Array({0.0}, {1});
  return f;
}

pb::TrackConfig Config() {
  pb::TrackConfig c;
  c.mutable_camera()->set_fx_px(1400);
  c.mutable_camera()->set_fy_px(1400);
  c.mutable_camera()->set_cx_px(960);
  c.mutable_camera()->set_cy_px(540);
  c.set_side(pb::ARM_SIDE_RIGHT);
  return c;
}

TEST(Tls, TokenServed) {
  ARMPOSE_REQUIRE_ENV("ARMPOSE_TLS_SERVER");
  auto client = MakeClient(Env("ARMPOSE_TLS_SERVER"), Env("ARMPOSE_TOKEN"), false);
  EXPECT_EQ(GetModelCode(client), grpc::StatusCode::OK);
  auto responses = client.TrackAll(Config(), {OneFrame()});
  EXPECT_FALSE(responses.empty());
}

TEST(Tls, NoOrWrongTokenUnauthenticated) {
  ARMPOSE_REQUIRE_ENV("ARMPOSE_TLS_SERVER");
  for (const std::string token : {std::string(), std::string("tok-not-one-of-the-server-tokens")}) {
    auto client = MakeClient(Env("ARMPOSE_TLS_SERVER"), token, false);
    EXPECT_EQ(GetModelCode(client), grpc::StatusCode::UNAUTHENTICATED) << "token '" << token << "'";
    try {
      client.TrackAll(Config(), {OneFrame()});
      ADD_FAILURE() << "TrackSequence answered without a valid token";
    } catch (const armpose::RpcError& e) {
      EXPECT_EQ(e.code(), grpc::StatusCode::UNAUTHENTICATED) << e.what();
    }
  }
}

TEST(Tls, PlaintextClientRefused) {
  ARMPOSE_REQUIRE_ENV("ARMPOSE_TLS_SERVER");
  auto client = MakeClient(Env("ARMPOSE_TLS_SERVER"), Env("ARMPOSE_TOKEN"), false, /*tls=*/false);
  EXPECT_EQ(GetModelCode(client), grpc::StatusCode::UNAVAILABLE);
}

TEST(MutualTls, CertificateAndTokenNeeded) {
  ARMPOSE_REQUIRE_ENV("ARMPOSE_MTLS_SERVER");
  struct Case {
    const char* name;
    std::string token;
    bool client_cert;
    grpc::StatusCode want;
  };
  const Case cases[] = {
      {"certificate + token", Env("ARMPOSE_TOKEN"), true, grpc::StatusCode::OK},
      {"certificate, no token", "", true, grpc::StatusCode::UNAUTHENTICATED},
      // The TLS handshake fails before any call exists: gRPC reports UNAVAILABLE.
      {"no certificate", Env("ARMPOSE_TOKEN"), false, grpc::StatusCode::UNAVAILABLE},
  };
  for (const Case& c : cases) {
    auto client = MakeClient(Env("ARMPOSE_MTLS_SERVER"), c.token, c.client_cert);
    EXPECT_EQ(GetModelCode(client), c.want) << c.name;
  }
}

TEST(Credentials, BadFilesThrow) {
  EXPECT_THROW(armpose::TlsCredentials("/nonexistent/ca.pem"), std::runtime_error);
  EXPECT_THROW(armpose::TlsCredentials("", "/tmp/cert-without-key.pem"), std::runtime_error);
  EXPECT_THROW(armpose::ReadToken("/nonexistent/token"), std::runtime_error);
}

}  // namespace
