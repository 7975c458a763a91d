#include "armpose/json_request.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace armpose {
namespace {

using nlohmann::json;

const json& Get(const json& obj, const char* key, const std::string& path) {
  if (!obj.is_object() || !obj.contains(key)) throw JsonRequestError(path + "." + key + ": missing");
  return obj.at(key);
}

std::vector<double> Numbers(const json& value, size_t size, const std::string& path) {
  if (!value.is_array() || value.size() != size) {
    throw JsonRequestError(path + ": must be a list of " + std::to_string(size) + " numbers");
  }
  std::vector<double> out;
  for (size_t i = 0; i < size; ++i) out.push_back(JsonNumber(value[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

// A 3x3 rotation given as a list of 3 rows, flattened row-major.
std::vector<double> Rows3(const json& value, const std::string& path) {
  if (!value.is_array() || value.size() != 3) throw JsonRequestError(path + ": must be 3 rows of 3 numbers");
  std::vector<double> out;
  for (size_t i = 0; i < 3; ++i) {
    auto row = Numbers(value[i], 3, path + "[" + std::to_string(i) + "]");
    out.insert(out.end(), row.begin(), row.end());
  }
  return out;
}

pb::Rotation3 Rotation(const std::vector<double>& row_major) {
  pb::Rotation3 r;
  for (double v : row_major) r.add_row_major(v);
  return r;
}

// The value of `key` in the frame, else in the request, else null.
const json* Override(const json& frame, const json& doc, const char* key) {
  if (frame.contains(key)) return &frame.at(key);
  if (doc.contains(key)) return &doc.at(key);
  return nullptr;
}

enum class ShoulderMode { kPosition, kDepth, kScaleFree };

ShoulderMode ModeOf(const json& shoulder) {
  if (shoulder.contains("position_in_camera_m")) return ShoulderMode::kPosition;
  if (shoulder.value("scale_free", false)) return ShoulderMode::kScaleFree;
  return ShoulderMode::kDepth;
}

}  // namespace

nlohmann::json LoadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw JsonRequestError(path + ": cannot open");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw JsonRequestError(path + ": " + e.what());
  }
}

double JsonNumber(const nlohmann::json& value, const std::string& path) {
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) {
    const std::string s = value.get<std::string>();
    if (s == "NaN") return std::numeric_limits<double>::quiet_NaN();
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
  }
  throw JsonRequestError(path + ": must be a number, got " + value.dump());
}

JsonRequest::JsonRequest(nlohmann::json doc) : doc_(std::move(doc)) {
  if (!doc_.is_object()) throw JsonRequestError("<root>: must be an object");
  if (doc_.contains("frames")) {
    for (const auto& f : doc_.at("frames")) frames_.push_back(f);
  } else if (doc_.contains("frame")) {
    frames_.push_back(doc_.at("frame"));
  }
  if (frames_.empty()) throw JsonRequestError("frames: give 'frame' or a non-empty 'frames' list");

  const json& c = Get(doc_, "camera", "<root>");
  camera_.set_fx_px(JsonNumber(Get(c, "fx", "camera"), "camera.fx"));
  camera_.set_fy_px(JsonNumber(Get(c, "fy", "camera"), "camera.fy"));
  camera_.set_cx_px(JsonNumber(Get(c, "cx", "camera"), "camera.cx"));
  camera_.set_cy_px(JsonNumber(Get(c, "cy", "camera"), "camera.cy"));
  if (c.contains("skew")) camera_.set_skew_px(JsonNumber(c.at("skew"), "camera.skew"));
  if (c.contains("distortion")) {
    size_t i = 0;
    for (const auto& v : c.at("distortion")) {
      camera_.add_distortion(JsonNumber(v, "camera.distortion[" + std::to_string(i++) + "]"));
    }
  }
  camera_.set_width_px(c.value("width", 0u));
  camera_.set_height_px(c.value("height", 0u));

  const std::string side = doc_.value("side", std::string("right"));
  if (side == "right") {
    side_ = pb::ARM_SIDE_RIGHT;
  } else if (side == "left") {
    side_ = pb::ARM_SIDE_LEFT;
  } else {
    throw JsonRequestError("side: must be 'right' or 'left', got '" + side + "'");
  }

  if (doc_.contains("options")) {
    const auto* desc = pb::SolveOptions::descriptor();
    const auto* refl = options_.GetReflection();
    for (const auto& [key, value] : doc_.at("options").items()) {
      const auto* field = desc->FindFieldByName(key);
      if (field == nullptr) throw JsonRequestError("options." + key + ": unknown option");
      if (field->type() == google::protobuf::FieldDescriptor::TYPE_BOOL) {
        if (!value.is_boolean()) throw JsonRequestError("options." + key + ": must be true or false");
        refl->SetBool(&options_, field, value.get<bool>());
      } else {
        refl->SetDouble(&options_, field, JsonNumber(value, "options." + key));
      }
    }
  }
}

pb::SolveFrameRequest JsonRequest::SolveFrameRequest(size_t i) const {
  const json& f = frames_.at(i);
  const std::string path = "frames[" + std::to_string(i) + "]";
  pb::SolveFrameRequest req;
  *req.mutable_camera() = camera_;
  req.set_side(side_);
  const json& s = Get(f, "shoulder", path);
  switch (ModeOf(s)) {
    case ShoulderMode::kPosition: {
      auto p = Numbers(s.at("position_in_camera_m"), 3, path + ".shoulder.position_in_camera_m");
      auto* v = req.mutable_shoulder()->mutable_position_in_camera_m();
      v->set_x(p[0]);
      v->set_y(p[1]);
      v->set_z(p[2]);
      break;
    }
    case ShoulderMode::kDepth: {
      auto px = Numbers(Get(s, "pixel_px", path + ".shoulder"), 2, path + ".shoulder.pixel_px");
      auto* d = req.mutable_shoulder()->mutable_depth();
      d->set_u_px(px[0]);
      d->set_v_px(px[1]);
      d->set_depth_m(JsonNumber(Get(s, "depth_m", path + ".shoulder"), path + ".shoulder.depth_m"));
      break;
    }
    case ShoulderMode::kScaleFree: {
      auto px = Numbers(Get(s, "pixel_px", path + ".shoulder"), 2, path + ".shoulder.pixel_px");
      req.mutable_shoulder()->mutable_scale_free()->set_u_px(px[0]);
      req.mutable_shoulder()->mutable_scale_free()->set_v_px(px[1]);
      break;
    }
  }
  auto e = Numbers(Get(f, "elbow_px", path), 2, path + ".elbow_px");
  auto w = Numbers(Get(f, "wrist_px", path), 2, path + ".wrist_px");
  req.mutable_elbow()->set_u_px(e[0]);
  req.mutable_elbow()->set_v_px(e[1]);
  req.mutable_wrist()->set_u_px(w[0]);
  req.mutable_wrist()->set_v_px(w[1]);
  if (f.contains("elbow_confidence")) {
    req.mutable_elbow()->set_confidence(JsonNumber(f.at("elbow_confidence"), path + ".elbow_confidence"));
  }
  if (f.contains("wrist_confidence")) {
    req.mutable_wrist()->set_confidence(JsonNumber(f.at("wrist_confidence"), path + ".wrist_confidence"));
  }
  if (const json* l1 = Override(f, doc_, "upper_arm_m")) req.set_upper_arm_m(JsonNumber(*l1, "upper_arm_m"));
  if (const json* l2 = Override(f, doc_, "forearm_m")) req.set_forearm_m(JsonNumber(*l2, "forearm_m"));
  if (const json* r = Override(f, doc_, "torso_rotation")) {
    *req.mutable_rotation_camera_body() = Rotation(Rows3(*r, "torso_rotation"));
  }
  if (doc_.contains("options")) *req.mutable_options() = options_;
  req.set_selection(pb::CANDIDATE_SELECTION_ALL);
  return req;
}

pb::FrameArrays JsonRequest::FrameArrays(size_t begin, size_t end) const {
  end = std::min(end, frames_.size());
  if (begin >= end) throw JsonRequestError("frames: empty range");
  const uint32_t n = static_cast<uint32_t>(end - begin);
  const ShoulderMode mode = ModeOf(Get(frames_[begin], "shoulder", "frames[" + std::to_string(begin) + "]"));
  std::vector<double> elbow, wrist, shoulder, shoulder_px, depth, l1, l2, rot, ce, cw, t;
  bool per_l1 = false, per_l2 = false, per_rot = false;
  for (size_t i = begin; i < end; ++i) {
    const json& f = frames_[i];
    per_l1 |= f.contains("upper_arm_m");
    per_l2 |= f.contains("forearm_m");
    per_rot |= f.contains("torso_rotation");
  }
  for (size_t i = begin; i < end; ++i) {
    const json& f = frames_[i];
    const std::string path = "frames[" + std::to_string(i) + "]";
    auto e = Numbers(Get(f, "elbow_px", path), 2, path + ".elbow_px");
    auto w = Numbers(Get(f, "wrist_px", path), 2, path + ".wrist_px");
    elbow.insert(elbow.end(), e.begin(), e.end());
    wrist.insert(wrist.end(), w.begin(), w.end());
    const json& s = Get(f, "shoulder", path);
    if (ModeOf(s) != mode) throw JsonRequestError(path + ".shoulder: a batch has one shoulder mode");
    if (mode == ShoulderMode::kPosition) {
      auto p = Numbers(s.at("position_in_camera_m"), 3, path + ".shoulder.position_in_camera_m");
      shoulder.insert(shoulder.end(), p.begin(), p.end());
    } else {
      auto px = Numbers(Get(s, "pixel_px", path + ".shoulder"), 2, path + ".shoulder.pixel_px");
      shoulder_px.insert(shoulder_px.end(), px.begin(), px.end());
      if (mode == ShoulderMode::kDepth) depth.push_back(JsonNumber(s.at("depth_m"), path + ".shoulder.depth_m"));
    }
    ce.push_back(f.contains("elbow_confidence") ? JsonNumber(f.at("elbow_confidence"), path) : 1.0);
    cw.push_back(f.contains("wrist_confidence") ? JsonNumber(f.at("wrist_confidence"), path) : 1.0);
    auto length = [&](const char* key, std::vector<double>* out) {
      const json* v = Override(f, doc_, key);
      if (v == nullptr) {
        throw JsonRequestError(path + "." + key + ": per-frame lengths need the request's length for the others");
      }
      out->push_back(JsonNumber(*v, path + "." + key));
    };
    if (per_l1) length("upper_arm_m", &l1);
    if (per_l2) length("forearm_m", &l2);
    if (per_rot) {
      const json* r = Override(f, doc_, "torso_rotation");
      std::vector<double> m = r ? Rows3(*r, path + ".torso_rotation")
                                : std::vector<double>{-1, 0, 0, 0, -1, 0, 0, 0, 1};
      rot.insert(rot.end(), m.begin(), m.end());
    }
    t.push_back(f.contains("timestamp_s") ? JsonNumber(f.at("timestamp_s"), path + ".timestamp_s")
                                          : static_cast<double>(i) / 30.0);
  }
  pb::FrameArrays a;
  *a.mutable_elbow_px() = MakeFloat64Array(elbow, {n, 2});
  *a.mutable_wrist_px() = MakeFloat64Array(wrist, {n, 2});
  if (mode == ShoulderMode::kPosition) {
    *a.mutable_shoulder_in_camera_m() = MakeFloat64Array(shoulder, {n, 3});
  } else {
    *a.mutable_shoulder_px() = MakeFloat64Array(shoulder_px, {n, 2});
    if (mode == ShoulderMode::kDepth) *a.mutable_shoulder_depth_m() = MakeFloat64Array(depth, {n});
  }
  if (per_l1) *a.mutable_upper_arm_m() = MakeFloat64Array(l1, {n});
  if (per_l2) *a.mutable_forearm_m() = MakeFloat64Array(l2, {n});
  if (per_rot) *a.mutable_rotation_camera_body() = MakeFloat64Array(rot, {n, 3, 3});
  *a.mutable_elbow_confidence() = MakeFloat64Array(ce, {n});
  *a.mutable_wrist_confidence() = MakeFloat64Array(cw, {n});
  *a.mutable_timestamps_s() = MakeFloat64Array(t, {n});
  return a;
}

pb::SolveBatchRequest JsonRequest::SolveBatchRequest(size_t begin, size_t end) const {
  pb::SolveBatchRequest req;
  *req.mutable_camera() = camera_;
  req.set_side(side_);
  *req.mutable_frames() = FrameArrays(begin, end);
  if (doc_.contains("upper_arm_m")) req.set_upper_arm_m(JsonNumber(doc_.at("upper_arm_m"), "upper_arm_m"));
  if (doc_.contains("forearm_m")) req.set_forearm_m(JsonNumber(doc_.at("forearm_m"), "forearm_m"));
  if (doc_.contains("torso_rotation")) {
    *req.mutable_rotation_camera_body() = Rotation(Rows3(doc_.at("torso_rotation"), "torso_rotation"));
  }
  if (doc_.contains("options")) *req.mutable_options() = options_;
  req.set_selection(pb::CANDIDATE_SELECTION_ALL);
  req.set_response_encoding(pb::ARRAY_ENCODING_BYTES);
  return req;
}

pb::TrackConfig JsonRequest::TrackConfig(const std::string& decoder, uint32_t lag_frames) const {
  pb::TrackConfig cfg;
  *cfg.mutable_camera() = camera_;
  cfg.set_side(side_);
  if (doc_.contains("upper_arm_m")) cfg.set_upper_arm_m(JsonNumber(doc_.at("upper_arm_m"), "upper_arm_m"));
  if (doc_.contains("forearm_m")) cfg.set_forearm_m(JsonNumber(doc_.at("forearm_m"), "forearm_m"));
  if (doc_.contains("torso_rotation")) {
    *cfg.mutable_rotation_camera_body() = Rotation(Rows3(doc_.at("torso_rotation"), "torso_rotation"));
  }
  if (doc_.contains("options")) *cfg.mutable_options() = options_;
  cfg.set_decoder(decoder);
  cfg.set_lag_frames(lag_frames);
  cfg.set_selection(pb::CANDIDATE_SELECTION_ALL);
  cfg.set_response_encoding(pb::ARRAY_ENCODING_BYTES);
  return cfg;
}

}  // namespace armpose
