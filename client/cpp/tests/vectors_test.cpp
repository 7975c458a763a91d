// Sends every shared test vector (tests/vectors/*.json, made by tools/gen_vectors.py from
// the Python reference library) to the server at $ARMPOSE_SERVER and checks the answers
// within 1e-9 (absolute, relative above 1) and the documented error codes.
//   ARMPOSE_SERVER=127.0.0.1:50051 ctest --test-dir build/cpp --output-on-failure
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "armpose/client.h"
#include "armpose/json_request.h"
#include "armpose_test_env.h"

namespace {

using nlohmann::json;
namespace pb = armpose::pb;

constexpr double kTol = 1e-9;

std::string VectorsDir() {
  const char* env = std::getenv("ARMPOSE_VECTORS_DIR");
  return (env && *env) ? env : ARMPOSE_VECTORS_DIR;
}

json LoadVector(const std::string& name) { return armpose::LoadJsonFile(VectorsDir() + "/" + name + ".json"); }

// Vector names of a kind (read when the tests are registered).
std::vector<std::string> Names(const std::string& kind, const std::string& tag = "") {
  std::vector<std::string> out;
  try {
    json index = armpose::LoadJsonFile(VectorsDir() + "/index.json");
    for (const auto& e : index.at("vectors")) {
      if (e.at("kind") != kind) continue;
      if (!tag.empty()) {
        const auto& tags = e.at("tags");
        if (std::find(tags.begin(), tags.end(), tag) == tags.end()) continue;
      }
      out.push_back(e.at("name").get<std::string>());
    }
  } catch (const std::exception&) {
    // no vectors: the count test below fails
  }
  return out;
}

armpose::Client& SharedClient() {
  static armpose::Client client(armpose::test::ServerAddress());
  return client;
}

bool Near(double got, double want) { return std::abs(got - want) <= kTol * std::max(1.0, std::abs(want)); }

void ExpectNums(const std::string& path, const std::vector<double>& got, const json& want) {
  std::vector<double> w;
  if (want.is_array()) {
    for (const auto& x : want) {
      if (x.is_array()) {
        for (const auto& y : x) w.push_back(y.get<double>());
      } else {
        w.push_back(x.get<double>());
      }
    }
  }
  ASSERT_EQ(got.size(), w.size()) << path << ": value count";
  for (size_t i = 0; i < w.size(); ++i) {
    EXPECT_TRUE(Near(got[i], w[i])) << path << "[" << i << "]: got " << got[i] << ", want " << w[i]
                                    << " (|diff| " << std::abs(got[i] - w[i]) << " > " << kTol << ")";
  }
}

std::vector<double> V(const pb::Vec3& v) { return {v.x(), v.y(), v.z()}; }
template <typename R>
std::vector<double> V(const R& repeated) {
  return {repeated.begin(), repeated.end()};
}

uint32_t FlagBits(const json& names) {
  uint32_t bits = 0;
  for (const auto& n : names) {
    pb::CandidateFlag f;
    EXPECT_TRUE(pb::CandidateFlag_Parse("CANDIDATE_FLAG_" + n.get<std::string>(), &f)) << n;
    bits |= static_cast<uint32_t>(f);
  }
  return bits;
}

int WireStatus(const std::string& name) {
  pb::FrameStatus s;
  EXPECT_TRUE(pb::FrameStatus_Parse("FRAME_STATUS_" + name, &s)) << name;
  return static_cast<int>(s);
}

pb::Root WireRoot(const std::string& r) { return r == "near" ? pb::ROOT_NEAR : pb::ROOT_FAR; }

void ExpectCandidates(const std::string& path, const std::vector<pb::Candidate>& got, const json& want) {
  ASSERT_EQ(got.size(), want.size()) << path << ": candidate count";
  for (size_t j = 0; j < got.size(); ++j) {
    const pb::Candidate& g = got[j];
    const json& w = want[j];
    const std::string p = path + ".candidates[" + std::to_string(j) + "]";
    EXPECT_EQ(g.slot(), w.at("slot").get<uint32_t>()) << p << ".slot";
    EXPECT_EQ(g.elbow_root(), WireRoot(w.at("elbow_root"))) << p << ".elbow_root";
    EXPECT_EQ(g.wrist_root(), WireRoot(w.at("wrist_root"))) << p << ".wrist_root";
    EXPECT_EQ(g.ik_branch(), w.at("ik_branch").get<uint32_t>()) << p << ".ik_branch";
    EXPECT_EQ(g.plausible(), w.at("plausible").get<bool>()) << p << ".plausible";
    EXPECT_EQ(g.flags(), FlagBits(w.at("flags"))) << p << ".flags " << w.at("flags").dump();
    ExpectNums(p + ".elbow_in_camera_m", V(g.elbow_in_camera_m()), w.at("elbow_in_camera_m"));
    ExpectNums(p + ".wrist_in_camera_m", V(g.wrist_in_camera_m()), w.at("wrist_in_camera_m"));
    ExpectNums(p + ".elbow_in_torso_m", V(g.elbow_in_torso_m()), w.at("elbow_in_torso_m"));
    ExpectNums(p + ".wrist_in_torso_m", V(g.wrist_in_torso_m()), w.at("wrist_in_torso_m"));
    ExpectNums(p + ".joint_angles_rad", V(g.joint_angles_rad()), w.at("joint_angles_rad"));
    ExpectNums(p + ".limit_distance_rad", V(g.limit_distance_rad()), w.at("limit_distance_rad"));
    ExpectNums(p + ".miss_m", {g.elbow_miss_m(), g.wrist_miss_m()}, {w.at("elbow_miss_m"), w.at("wrist_miss_m")});
    ExpectNums(p + ".incidence", {g.elbow_incidence(), g.wrist_incidence()},
               {w.at("elbow_incidence"), w.at("wrist_incidence")});
    const json& c = w.at("cost");
    ExpectNums(p + ".cost", {g.cost().limit(), g.cost().comfort(), g.cost().geometry(), g.cost().motion(),
                             g.cost().total()},
               {c.at("limit"), c.at("comfort"), c.at("geometry"), c.at("motion"), c.at("total")});
    ExpectNums(p + ".elbow_covariance_m2", V(g.elbow_covariance_m2()), w.value("elbow_covariance_m2", json()));
    ExpectNums(p + ".wrist_covariance_m2", V(g.wrist_covariance_m2()), w.value("wrist_covariance_m2", json()));
  }
}

std::string Sanitize(const testing::TestParamInfo<std::string>& info) { return info.param; }

// ------------------------------------------------------------------------------ SolveFrame
class SolveFrameVectors : public testing::TestWithParam<std::string> {};

TEST_P(SolveFrameVectors, MatchesLibrary) {
  ARMPOSE_REQUIRE_SERVER();
  const json v = LoadVector(GetParam());
  armpose::JsonRequest req(v.at("request"));
  const bool has_frames = v.contains("expected");
  for (size_t i = 0; i < req.frame_count(); ++i) {
    const std::string path = GetParam() + " frames[" + std::to_string(i) + "]";
    const bool want_error = v.contains("expected_error") &&
                            (!has_frames || !v["expected"]["frames"][i].at("error").is_null());
    try {
      pb::SolveFrameResponse res = SharedClient().SolveFrame(req.SolveFrameRequest(i));
      ASSERT_FALSE(want_error) << path << ": answered, want INVALID_ARGUMENT for "
                               << v["expected_error"].at("field");
      const json& want = v["expected"]["frames"][i];
      EXPECT_EQ(static_cast<int>(res.status()), WireStatus(want.at("status"))) << path << ".status";
      ExpectCandidates(path, {res.candidates().begin(), res.candidates().end()}, want.at("candidates"));
    } catch (const armpose::RpcError& e) {
      ASSERT_TRUE(want_error) << path << ": " << e.what();
      EXPECT_EQ(e.code_name(), v["expected_error"].at("grpc_code").get<std::string>()) << path << ": " << e.what();
      const std::string prefix = v["expected_error"].at("solve_frame_field");
      EXPECT_EQ(e.field().rfind(prefix, 0), 0u)
          << path << ": BadRequest field '" << e.field() << "', want a path starting with '" << prefix << "'";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Vectors, SolveFrameVectors, testing::ValuesIn(Names("solve")), Sanitize);

// ------------------------------------------------------------------------------ SolveBatch
class SolveBatchVectors : public testing::TestWithParam<std::string> {};

TEST_P(SolveBatchVectors, MatchesLibrary) {
  ARMPOSE_REQUIRE_SERVER();
  const json v = LoadVector(GetParam());
  armpose::JsonRequest req(v.at("request"));
  pb::SolveBatchResponse res;
  try {
    res = SharedClient().SolveBatch(req.SolveBatchRequest());
  } catch (const armpose::RpcError& e) {
    ASSERT_TRUE(v.contains("expected_error")) << GetParam() << ": " << e.what();
    EXPECT_EQ(e.code_name(), "INVALID_ARGUMENT") << e.what();
    const std::string field = v["expected_error"].at("batch_field");
    // Request-wide on the wire (camera, options, request lengths/rotation): fails the call.
    EXPECT_NE(e.field().find(field), std::string::npos)
        << GetParam() << ": BadRequest field '" << e.field() << "', want one naming '" << field << "'";
    return;
  }
  ASSERT_TRUE(v.contains("expected")) << GetParam() << ": answered, want INVALID_ARGUMENT";
  const json& frames = v["expected"]["frames"];
  auto per = armpose::CandidatesPerFrame(res.candidates());
  auto status = armpose::ToInts(res.status());
  ASSERT_EQ(per.size(), frames.size());
  ASSERT_EQ(status.size(), frames.size());
  std::vector<uint32_t> want_errors;
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string path = GetParam() + " frames[" + std::to_string(i) + "]";
    EXPECT_EQ(status[i], WireStatus(frames[i].at("status"))) << path << ".status";
    if (!frames[i].at("error").is_null()) want_errors.push_back(static_cast<uint32_t>(i));
    ExpectCandidates(path, per[i], frames[i].at("candidates"));
  }
  ASSERT_EQ(static_cast<size_t>(res.errors_size()), want_errors.size());
  for (int k = 0; k < res.errors_size(); ++k) {
    EXPECT_EQ(res.errors(k).frame_index(), want_errors[k]);
    const std::string field = v["expected_error"].at("batch_field");
    EXPECT_EQ(res.errors(k).field().rfind(field, 0), 0u)
        << "FrameError.field '" << res.errors(k).field() << "', want '" << field << "'";
  }
}

INSTANTIATE_TEST_SUITE_P(Vectors, SolveBatchVectors, testing::ValuesIn(Names("solve")), Sanitize);

// ------------------------------------------------------------------------------ TrackSequence
// Decoder "single", lag 0: each frame's final row equals its single-frame answer.
class TrackVectors : public testing::TestWithParam<std::string> {};

TEST_P(TrackVectors, FinalRowsMatchLibrary) {
  ARMPOSE_REQUIRE_SERVER();
  const json v = LoadVector(GetParam());
  armpose::JsonRequest req(v.at("request"));
  std::vector<pb::FrameArrays> chunks;
  for (size_t b = 0; b < req.frame_count(); b += 5) chunks.push_back(req.FrameArrays(b, b + 5));
  auto responses = SharedClient().TrackAll(req.TrackConfig("single", 0), chunks);
  const json& frames = v["expected"]["frames"];
  std::vector<bool> seen(frames.size(), false);
  for (const auto& res : responses) {
    auto idx = armpose::ToInts(res.frame_index());
    if (idx.empty()) continue;
    auto fin = armpose::ToInts(res.is_final());
    auto st = armpose::ToInts(res.status());
    auto per = armpose::CandidatesPerFrame(res.candidates());
    for (size_t m = 0; m < idx.size(); ++m) {
      if (fin[m] == 0) continue;
      const size_t i = static_cast<size_t>(idx[m]);
      ASSERT_LT(i, frames.size());
      EXPECT_FALSE(seen[i]) << "two final rows for frame " << i;
      seen[i] = true;
      const std::string path = GetParam() + " frames[" + std::to_string(i) + "]";
      EXPECT_EQ(st[m], WireStatus(frames[i].at("status"))) << path << ".status";
      ExpectCandidates(path, per[m], frames[i].at("candidates"));
    }
  }
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_TRUE(seen[i]) << "no final row for frame " << i;
}

INSTANTIATE_TEST_SUITE_P(Vectors, TrackVectors, testing::ValuesIn(Names("solve", "multi_frame")), Sanitize);

// ------------------------------------------------------------------------------ FK / Jacobian
class KinematicsVectors : public testing::TestWithParam<std::string> {};

TEST_P(KinematicsVectors, MatchesLibrary) {
  ARMPOSE_REQUIRE_SERVER();
  const json v = LoadVector(GetParam());
  const json& in = v.at("request");
  const json& want = v.at("expected");
  pb::ForwardKinematicsRequest fk_req;
  pb::JacobianRequest jac_req;
  for (const auto& q : in.at("joint_angles_rad")) {
    fk_req.add_joint_angles_rad(q.get<double>());
    jac_req.add_joint_angles_rad(q.get<double>());
  }
  if (in.contains("upper_arm_m")) {
    fk_req.set_upper_arm_m(in["upper_arm_m"]);
    jac_req.set_upper_arm_m(in["upper_arm_m"]);
  }
  if (in.contains("forearm_m")) {
    fk_req.set_forearm_m(in["forearm_m"]);
    jac_req.set_forearm_m(in["forearm_m"]);
  }
  auto fk = SharedClient().ForwardKinematics(fk_req);
  ExpectNums("fk.elbow_in_torso_m", V(fk.elbow_in_torso_m()), want.at("elbow_in_torso_m"));
  ExpectNums("fk.wrist_in_torso_m", V(fk.wrist_in_torso_m()), want.at("wrist_in_torso_m"));
  auto jac = SharedClient().Jacobian(jac_req);
  EXPECT_EQ(jac.rows(), 6u);
  EXPECT_EQ(jac.cols(), 4u);
  ExpectNums("jacobian", V(jac.jacobian()), want.at("point_jacobian"));
  ExpectNums("jacobian.elbow_in_torso_m", V(jac.elbow_in_torso_m()), want.at("elbow_in_torso_m"));
}

INSTANTIATE_TEST_SUITE_P(Vectors, KinematicsVectors, testing::ValuesIn(Names("forward_kinematics")), Sanitize);

// ------------------------------------------------------------------------------ the rest
TEST(Vectors, AreThere) {
  EXPECT_GE(Names("solve").size() + Names("forward_kinematics").size(), 30u) << "vectors in " << VectorsDir();
}

TEST(Service, GetModel) {
  ARMPOSE_REQUIRE_SERVER();
  pb::ArmModel m = SharedClient().GetModel();
  EXPECT_EQ(m.rows_size(), 5);
  EXPECT_FALSE(m.urdf().empty());
  EXPECT_EQ(m.modeled_side(), pb::ARM_SIDE_RIGHT);
}

TEST(Service, CheckMotionSlowTrajectory) {
  ARMPOSE_REQUIRE_SERVER();
  std::vector<double> t, q;
  for (int i = 0; i < 10; ++i) {
    t.push_back(i / 30.0);
    q.insert(q.end(), {3.6, 1.3 + 0.01 * i, 1.57, 1.2});
  }
  pb::CheckMotionRequest req;
  *req.mutable_timestamps_s() = armpose::MakeFloat64Array(t, {10});
  *req.mutable_joint_angles_rad() = armpose::MakeFloat64Array(q, {10, 4});
  try {
    pb::CheckMotionResponse res = SharedClient().CheckMotion(req);
    auto vel = armpose::ToDoubles(res.velocity_rad_s());
    ASSERT_EQ(vel.size(), 40u);
    EXPECT_TRUE(Near(vel[4 * 5 + 1], 0.3)) << vel[4 * 5 + 1];
    EXPECT_EQ(res.violations_size(), 0);
  } catch (const armpose::RpcError& e) {
    if (e.code() == grpc::StatusCode::UNIMPLEMENTED) GTEST_SKIP() << e.what();
    FAIL() << e.what();
  }
}

TEST(Service, ErrorDetailsNameTheField) {
  ARMPOSE_REQUIRE_SERVER();
  pb::SolveFrameRequest req;  // no camera, nothing
  try {
    SharedClient().SolveFrame(req);
    FAIL() << "an empty request was answered";
  } catch (const armpose::RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::INVALID_ARGUMENT) << e.what();
    EXPECT_FALSE(e.field().empty()) << "no BadRequest field violation: " << e.what();
  }
}

TEST(Arrays, RoundTrip) {
  std::vector<double> v = {1.5, -2.25, 3e-300, 4};
  auto a = armpose::MakeFloat64Array(v, {2, 2});
  EXPECT_EQ(a.data().size(), 32u);
  EXPECT_EQ(armpose::ToDoubles(a), v);
  pb::Float64Array packed;
  for (double x : v) packed.add_values(x);
  EXPECT_EQ(armpose::ToDoubles(packed), v);
}

}  // namespace
