// armpose_example: send keypoints to an ArmPose server and print the best posture per frame.
//
//   armpose_example [--server HOST:PORT] [--batch] REQUEST.json
//   armpose_example [--server HOST:PORT] [--batch] --camera FX,FY,CX,CY KEYPOINTS.csv
//
// REQUEST.json uses the JSON schema of `armpose solve` (a tests/vectors/*.json file works
// too: its "request" is used). KEYPOINTS.csv has one frame per line,
//   elbow_u,elbow_v,wrist_u,wrist_v,shoulder_x_m,shoulder_y_m,shoulder_z_m
// (pixels; shoulder in the camera frame [m]; a first line that is not numeric is a header).
// --batch sends every frame in one SolveBatch call instead of one SolveFrame per frame.
// The server defaults to $ARMPOSE_SERVER, else 127.0.0.1:50051.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "armpose/client.h"
#include "armpose/json_request.h"

namespace {

using nlohmann::json;
namespace pb = armpose::pb;

constexpr double kDeg = 180.0 / M_PI;

std::vector<double> SplitNumbers(const std::string& line) {
  std::vector<double> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    char* end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (end == cell.c_str()) return {};
    out.push_back(v);
  }
  return out;
}

json CsvRequest(const std::string& path, const std::vector<double>& camera) {
  if (camera.size() != 4) throw std::runtime_error("--camera needs FX,FY,CX,CY for a CSV file");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  json doc = {{"camera", {{"fx", camera[0]}, {"fy", camera[1]}, {"cx", camera[2]}, {"cy", camera[3]}}},
              {"frames", json::array()}};
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    auto v = SplitNumbers(line);
    if (v.empty() && lineno == 1) continue;  // header
    if (v.size() != 7) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected 7 numbers");
    doc["frames"].push_back({{"elbow_px", {v[0], v[1]}},
                             {"wrist_px", {v[2], v[3]}},
                             {"shoulder", {{"position_in_camera_m", {v[4], v[5], v[6]}}}}});
  }
  return doc;
}

void Print(size_t i, int status, const std::vector<pb::Candidate>& candidates) {
  const std::string name = pb::FrameStatus_Name(static_cast<pb::FrameStatus>(status));
  if (candidates.empty()) {
    std::printf("frame %zu: %s, no candidate\n", i, name.c_str());
    return;
  }
  const pb::Candidate& b = candidates.front();
  std::printf(
      "frame %zu: %s, %zu candidate(s); best slot %u (%s) q_deg = [%.1f, %.1f, %.1f, %.1f] "
      "elbow_cam_m = [%.3f, %.3f, %.3f] wrist_cam_m = [%.3f, %.3f, %.3f] cost %.4f flags 0x%x\n",
      i, name.c_str(), candidates.size(), b.slot(), b.plausible() ? "plausible" : "implausible",
      b.joint_angles_rad(0) * kDeg, b.joint_angles_rad(1) * kDeg, b.joint_angles_rad(2) * kDeg,
      b.joint_angles_rad(3) * kDeg, b.elbow_in_camera_m().x(), b.elbow_in_camera_m().y(),
      b.elbow_in_camera_m().z(), b.wrist_in_camera_m().x(), b.wrist_in_camera_m().y(),
      b.wrist_in_camera_m().z(), b.cost().total(), b.flags());
}

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("ARMPOSE_SERVER");
  std::string server = (env && *env) ? env : "127.0.0.1:50051";
  std::string file;
  std::vector<double> camera;
  bool batch = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--server" && i + 1 < argc) {
      server = argv[++i];
    } else if (a == "--camera" && i + 1 < argc) {
      camera = SplitNumbers(argv[++i]);
    } else if (a == "--batch") {
      batch = true;
    } else if (a == "-h" || a == "--help") {
      std::puts("usage: armpose_example [--server HOST:PORT] [--batch] [--camera FX,FY,CX,CY] FILE.json|FILE.csv");
      return 0;
    } else {
      file = a;
    }
  }
  if (file.empty()) {
    std::fprintf(stderr, "armpose_example: give a request file (see --help)\n");
    return 2;
  }
  try {
    json doc;
    if (file.size() > 4 && file.compare(file.size() - 4, 4, ".csv") == 0) {
      doc = CsvRequest(file, camera);
    } else {
      doc = armpose::LoadJsonFile(file);
      if (doc.contains("request")) doc = doc.at("request");  // a test vector
    }
    armpose::JsonRequest request(doc);
    armpose::Client client(server);
    if (!client.WaitForConnected(std::chrono::seconds(5))) {
      std::fprintf(stderr, "armpose_example: cannot connect to %s\n", server.c_str());
      return 1;
    }
    if (batch) {
      pb::SolveBatchResponse res = client.SolveBatch(request.SolveBatchRequest());
      auto per_frame = armpose::CandidatesPerFrame(res.candidates());
      auto status = armpose::ToInts(res.status());
      for (size_t i = 0; i < per_frame.size(); ++i) Print(i, status[i], per_frame[i]);
      for (const auto& e : res.errors()) {
        std::printf("frame %u: error in %s: %s\n", e.frame_index(), e.field().c_str(), e.reason().c_str());
      }
    } else {
      for (size_t i = 0; i < request.frame_count(); ++i) {
        try {
          pb::SolveFrameResponse res = client.SolveFrame(request.SolveFrameRequest(i));
          Print(i, res.status(), {res.candidates().begin(), res.candidates().end()});
        } catch (const armpose::RpcError& e) {
          std::printf("frame %zu: %s %s: %s\n", i, e.code_name().c_str(), e.field().c_str(), e.message().c_str());
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armpose_example: %s\n", e.what());
    return 1;
  }
  return 0;
}
