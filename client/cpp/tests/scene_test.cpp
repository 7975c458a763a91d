// TrackBody against a live server ($ARMPOSE_SERVER): a person standing still 2.5 m in
// front of the camera, facing it, arms hanging, projected here; the server must find
// the shoulders at that depth (shoulder width given) and the torso facing the camera.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "armpose/client.h"
#include "armpose_test_env.h"

namespace {

using Point = std::array<double, 3>;
// Camera frame (x right, y down, z forward) [m]; the person's right is the camera's left.
const std::vector<std::string> kJoints = {"nose", "right_shoulder", "left_shoulder", "right_elbow", "left_elbow",
                                          "right_wrist", "left_wrist", "right_hip", "left_hip"};
const std::vector<Point> kPoints = {{0, -0.49, 2.4},    {-0.18, -0.25, 2.5}, {0.18, -0.25, 2.5},
                                    {-0.22, 0.04, 2.48}, {0.22, 0.04, 2.48},  {-0.20, 0.30, 2.35},
                                    {0.20, 0.30, 2.35},  {-0.13, 0.25, 2.5},  {0.13, 0.25, 2.5}};

armpose::pb::TrackBodyRequest StandingRequest(int frames) {
  armpose::pb::TrackBodyRequest req;
  auto* cam = req.mutable_camera();
  cam->set_fx_px(1400);
  cam->set_fy_px(1400);
  cam->set_cx_px(960);
  cam->set_cy_px(540);
  auto* body = req.mutable_body();
  for (const auto& j : kJoints) body->add_joints(j);
  body->set_frame_count(frames);
  for (int i = 0; i < frames; ++i) {
    for (const auto& p : kPoints) {
      body->add_points_px(1400 * p[0] / p[2] + 960);
      body->add_points_px(1400 * p[1] / p[2] + 540);
      body->add_confidence(1.0);
    }
  }
  req.mutable_hints()->set_shoulder_width_m(0.36);
  return req;
}

TEST(TrackBody, FacingCameraShouldersAtDepth) {
  ARMPOSE_REQUIRE_SERVER();
  armpose::Client client(armpose::test::ServerAddress());
  const armpose::pb::TrackBodyResponse res = client.TrackBody(StandingRequest(20));
  ASSERT_EQ(res.frame_count(), 20u);
  ASSERT_EQ(res.arms_size(), 2);
  const double want[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};  // body (right, up, backwards) = (−x, −y, +z)
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(res.r_camera_body(k), want[k], 0.02) << "R_camera_body[" << k << "]";
  for (const auto& arm : res.arms()) {
    const Point& truth = arm.side() == armpose::pb::ARM_SIDE_LEFT ? kPoints[2] : kPoints[1];
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(arm.shoulder_in_camera_m(k), truth[k], 0.02);
    for (int i = 0; i < arm.chosen_slot_size(); ++i) EXPECT_GE(arm.chosen_slot(i), 0) << arm.reason(i);
  }
}

TEST(TrackBody, BadFieldIsNamed) {
  ARMPOSE_REQUIRE_SERVER();
  armpose::Client client(armpose::test::ServerAddress());
  armpose::pb::TrackBodyRequest req = StandingRequest(5);
  req.mutable_body()->mutable_confidence()->Truncate(3);
  try {
    client.TrackBody(req);
    FAIL() << "no error";
  } catch (const armpose::RpcError& err) {
    EXPECT_EQ(err.code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(err.field(), "body.confidence");
  }
}

}  // namespace
