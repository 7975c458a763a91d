// Consumer of the installed ArmPose C++ client: consumer host:port
#include <cstdio>
#include <exception>

#include "armpose/client.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer host:port\n");
    return 2;
  }
  try {
    armpose::Client client(argv[1]);
    armpose::pb::ForwardKinematicsRequest req;
    for (double q : {3.6, 1.3, 1.57, 1.2}) req.add_joint_angles_rad(q);
    const auto fk = client.ForwardKinematics(req);
    const auto model = client.GetModel();
    std::printf("model %s\n", model.name().c_str());
    std::printf("elbow %.12f %.12f %.12f wrist %.12f %.12f %.12f\n", fk.elbow_in_torso_m().x(),
                fk.elbow_in_torso_m().y(), fk.elbow_in_torso_m().z(), fk.wrist_in_torso_m().x(),
                fk.wrist_in_torso_m().y(), fk.wrist_in_torso_m().z());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
