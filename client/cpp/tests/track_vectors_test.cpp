// Sends every shared TrackBody vector (tests/vectors/track_body/*.json, made by
// tools/gen_track_vectors.py) to the server at $ARMPOSE_SERVER: the request is proto3
// JSON (parsed with protobuf's JsonStringToMessage); the answer must be within the
// vector's tolerances (shoulders, lengths, torso rotation, chosen elbow and wrist) with
// the same statuses, swaps and frames without a posture, or the call must fail with the
// vector's code naming its field.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "armpose/client.h"
#include "armpose/json_request.h"
#include "armpose_test_env.h"

namespace {

using nlohmann::json;
namespace pb = armpose::pb;

std::string TrackVectorsDir() {
  const char* env = std::getenv("ARMPOSE_VECTORS_DIR");
  return std::string((env && *env) ? env : ARMPOSE_VECTORS_DIR) + "/track_body";
}

std::vector<std::string> TrackNames() {
  std::vector<std::string> out;
  try {
    const json index = armpose::LoadJsonFile(TrackVectorsDir() + "/index.json");  // kept: the loop reads into it
    for (const auto& e : index.at("vectors")) out.push_back(e.at("name").get<std::string>());
  } catch (const std::exception& e) {
    std::cerr << "TrackBody vectors: " << e.what() << "\n";  // TrackBodyVectorsAreThere fails
  }
  return out;
}

// Distance of two row-major rotations as an angle [deg]: |A − B|_F / √2 [rad] (= 2 sin(θ/2)
// ≈ θ for the rotation θ between them; tools/gen_track_vectors.py rotation_angle_deg).
double RotationDeg(const double* a, const double* b) {
  double sq = 0;
  for (int k = 0; k < 9; ++k) sq += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(sq / 2) * 180.0 / std::acos(-1.0);
}

// Chosen points (or shoulders) of one arm against the vector: null where no posture.
template <typename R>
void ExpectPoints(const std::string& path, const R& got, const json& want, double tol) {
  ASSERT_EQ(static_cast<size_t>(got.size()), 3 * want.size()) << path << ": value count";
  for (size_t i = 0; i < want.size(); ++i) {
    const double g[3] = {got[3 * i], got[3 * i + 1], got[3 * i + 2]};
    const bool none = std::isnan(g[0]) || std::isnan(g[1]) || std::isnan(g[2]);
    if (want[i].is_null() || none) {
      EXPECT_TRUE(want[i].is_null() && none) << path << "[" << i << "]: got (" << g[0] << ", " << g[1] << ", "
                                             << g[2] << "), want " << want[i].dump();
      continue;
    }
    const double d = std::hypot(g[0] - want[i][0].get<double>(), g[1] - want[i][1].get<double>(),
                                g[2] - want[i][2].get<double>());
    EXPECT_LE(d, tol) << path << "[" << i << "]: " << d << " m off";
  }
}

std::string Sanitize(const testing::TestParamInfo<std::string>& info) { return info.param; }

class TrackBodyVectors : public testing::TestWithParam<std::string> {};

TEST_P(TrackBodyVectors, MatchesReference) {
  ARMPOSE_REQUIRE_SERVER();
  const json v = armpose::LoadJsonFile(TrackVectorsDir() + "/" + GetParam() + ".json");
  pb::TrackBodyRequest req;
  const auto parsed = google::protobuf::util::JsonStringToMessage(v.at("request").dump(), &req);
  ASSERT_TRUE(parsed.ok()) << GetParam() << ": " << parsed.ToString();
  armpose::Client client(armpose::test::ServerAddress());
  pb::TrackBodyResponse res;
  try {
    res = client.TrackBody(req);
  } catch (const armpose::RpcError& e) {
    ASSERT_TRUE(v.contains("expected_error")) << GetParam() << ": " << e.what();
    EXPECT_EQ(e.code_name(), v["expected_error"].at("grpc_code").get<std::string>()) << e.what();
    EXPECT_EQ(e.field(), v["expected_error"].at("field").get<std::string>()) << e.what();
    return;
  }
  ASSERT_FALSE(v.contains("expected_error")) << GetParam() << ": answered, want INVALID_ARGUMENT naming "
                                             << v["expected_error"].at("field");
  const json& want = v.at("expected");
  const json& tol = v.at("tolerance");
  const size_t n = want.at("frame_count").get<size_t>();
  ASSERT_EQ(res.frame_count(), n);
  ASSERT_EQ(static_cast<size_t>(res.r_camera_body_size()), 9 * n);
  EXPECT_EQ(std::vector<uint32_t>(res.swapped().begin(), res.swapped().end()),
            want.at("swapped").get<std::vector<uint32_t>>());
  for (size_t i = 0; i < n; ++i) {
    const auto w = want.at("r_camera_body")[i].get<std::vector<double>>();
    EXPECT_LE(RotationDeg(res.r_camera_body().data() + 9 * i, w.data()), tol.at("rotation_deg").get<double>())
        << "frame " << i << ": r_camera_body";
  }
  ASSERT_EQ(static_cast<size_t>(res.arms_size()), want.at("arms").size());
  for (int k = 0; k < res.arms_size(); ++k) {
    const pb::ArmTrack& arm = res.arms(k);
    const json& w = want["arms"][k];
    const std::string side = w.at("side");
    ASSERT_EQ(pb::ArmSide_Name(arm.side()), side) << "arm " << k;
    EXPECT_NEAR(arm.upper_arm_m(), w.at("upper_arm_m").get<double>(), tol.at("length_m").get<double>()) << side;
    EXPECT_NEAR(arm.forearm_m(), w.at("forearm_m").get<double>(), tol.at("length_m").get<double>()) << side;
    EXPECT_EQ(std::vector<int>(arm.status().begin(), arm.status().end()), w.at("status").get<std::vector<int>>())
        << side << " status";
    ExpectPoints(side + ".shoulder_in_camera_m", arm.shoulder_in_camera_m(), w.at("shoulder_in_camera_m"),
                 tol.at("shoulder_m").get<double>());
    ExpectPoints(side + ".elbow_in_camera_m", arm.elbow_in_camera_m(), w.at("elbow_in_camera_m"),
                 tol.at("point_m").get<double>());
    ExpectPoints(side + ".wrist_in_camera_m", arm.wrist_in_camera_m(), w.at("wrist_in_camera_m"),
                 tol.at("point_m").get<double>());
  }
}

INSTANTIATE_TEST_SUITE_P(Vectors, TrackBodyVectors, testing::ValuesIn(TrackNames()), Sanitize);

TEST(Vectors, TrackBodyVectorsAreThere) {
  EXPECT_GE(TrackNames().size(), 4u) << "TrackBody vectors in " << TrackVectorsDir();
}

}  // namespace
