// Requests written in the JSON schema of `armpose solve` (and of the shared test vectors
// in tests/vectors/) turned into armpose.v1 messages.
//
// Schema (metres, radians, pixels):
//   { "camera": {"fx", "fy", "cx", "cy", "skew"?, "distortion"?: [...], "width"?, "height"?},
//     "side"?: "right" | "left", "upper_arm_m"?, "forearm_m"?, "torso_rotation"?: [[3], [3], [3]],
//     "options"?: {"pixel_sigma_px": ..., ...},
//     "frames": [ { "elbow_px": [u, v], "wrist_px": [u, v],
//                   "shoulder": {"position_in_camera_m": [x, y, z]}
//                             | {"pixel_px": [u, v], "depth_m": z}
//                             | {"pixel_px": [u, v], "scale_free": true},
//                   "elbow_confidence"?, "wrist_confidence"?, "upper_arm_m"?, "forearm_m"?,
//                   "torso_rotation"?, "timestamp_s"? }, ... ] }
//   (a single "frame": {...} instead of "frames" is accepted too).
// JSON has no NaN: the strings "NaN", "Infinity", "-Infinity" stand for them.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armpose/arrays.h"

namespace armpose {

// A malformed JSON request; what() names the JSON path.
class JsonRequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads and parses a JSON file (throws JsonRequestError).
nlohmann::json LoadJsonFile(const std::string& path);

// A number, or one of the strings "NaN", "Infinity", "-Infinity".
double JsonNumber(const nlohmann::json& value, const std::string& path);

// A request of the schema above, with its frames in order.
class JsonRequest {
 public:
  explicit JsonRequest(nlohmann::json doc);

  size_t frame_count() const { return frames_.size(); }
  // SolveFrame request for frame i (per-frame lengths / rotation override the request's).
  pb::SolveFrameRequest SolveFrameRequest(size_t i) const;
  // SolveBatch request for frames [begin, end) (all frames by default). Throws when the
  // frames mix shoulder modes (one mode per batch on the wire).
  pb::SolveBatchRequest SolveBatchRequest(size_t begin = 0, size_t end = size_t(-1)) const;
  // TrackSequence config (decoder, lag) and the frames [begin, end) as a chunk. Frames
  // without timestamp_s get i / 30 s.
  pb::TrackConfig TrackConfig(const std::string& decoder, uint32_t lag_frames) const;
  pb::FrameArrays FrameArrays(size_t begin, size_t end) const;

 private:
  nlohmann::json doc_;
  std::vector<nlohmann::json> frames_;
  pb::Camera camera_;
  pb::ArmSide side_ = pb::ARM_SIDE_RIGHT;
  pb::SolveOptions options_;
};

}  // namespace armpose
