#include "armpose/arrays.h"

#include <cstring>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <string>

namespace armpose {
namespace {

static_assert(sizeof(double) == 8, "float64 expected");

bool HostIsLittleEndian() {
  const uint16_t one = 1;
  uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

template <typename T>
void CopyLittleEndian(const void* src, T* dst, size_t n) {
  std::memcpy(dst, src, n * sizeof(T));
  if (!HostIsLittleEndian()) {
    for (size_t i = 0; i < n; ++i) {
      auto* b = reinterpret_cast<unsigned char*>(dst + i);
      for (size_t j = 0; j < sizeof(T) / 2; ++j) std::swap(b[j], b[sizeof(T) - 1 - j]);
    }
  }
}

pb::Vec3 MakeVec3(const double* p) {
  pb::Vec3 v;
  v.set_x(p[0]);
  v.set_y(p[1]);
  v.set_z(p[2]);
  return v;
}

// Values of an (N, K, inner...) array, or an empty vector when absent.
std::vector<double> Optional(const pb::Float64Array& a) { return ToDoubles(a); }

}  // namespace

pb::Float64Array MakeFloat64Array(const std::vector<double>& values, const std::vector<uint32_t>& shape) {
  const size_t n = std::accumulate(shape.begin(), shape.end(), size_t{1}, std::multiplies<size_t>());
  if (n != values.size()) {
    throw std::invalid_argument("MakeFloat64Array: " + std::to_string(values.size()) +
                                " values do not fill the shape (" + std::to_string(n) + " expected)");
  }
  pb::Float64Array out;
  for (uint32_t d : shape) out.add_shape(d);
  std::string bytes(values.size() * 8, '\0');
  CopyLittleEndian(values.data(), reinterpret_cast<double*>(bytes.data()), values.size());
  out.set_data(std::move(bytes));
  return out;
}

std::vector<double> ToDoubles(const pb::Float64Array& array) {
  if (!array.data().empty()) {
    if (array.data().size() % 8 != 0) {
      throw std::invalid_argument("Float64Array.data: " + std::to_string(array.data().size()) +
                                  " bytes is not a multiple of 8");
    }
    std::vector<double> out(array.data().size() / 8);
    CopyLittleEndian(array.data().data(), out.data(), out.size());
    return out;
  }
  return {array.values().begin(), array.values().end()};
}

std::vector<int32_t> ToInts(const pb::Int32Array& array) {
  if (!array.data().empty()) {
    if (array.data().size() % 4 != 0) {
      throw std::invalid_argument("Int32Array.data: " + std::to_string(array.data().size()) +
                                  " bytes is not a multiple of 4");
    }
    std::vector<int32_t> out(array.data().size() / 4);
    CopyLittleEndian(array.data().data(), out.data(), out.size());
    return out;
  }
  return {array.values().begin(), array.values().end()};
}

std::vector<std::vector<pb::Candidate>> CandidatesPerFrame(const pb::CandidateArrays& a) {
  const std::vector<int32_t> count = ToInts(a.count());
  const size_t n = count.size();
  const size_t k = a.candidates_per_frame();
  const std::vector<int32_t> slot = ToInts(a.slot()), ik = ToInts(a.ik_branch()), flags = ToInts(a.flags()),
                             plausible = ToInts(a.plausible());
  const std::vector<double> ec = ToDoubles(a.elbow_in_camera_m()), wc = ToDoubles(a.wrist_in_camera_m()),
                            et = ToDoubles(a.elbow_in_torso_m()), wt = ToDoubles(a.wrist_in_torso_m()),
                            q = ToDoubles(a.joint_angles_rad()), ld = ToDoubles(a.limit_distance_rad()),
                            em = ToDoubles(a.elbow_miss_m()), wm = ToDoubles(a.wrist_miss_m()),
                            ei = ToDoubles(a.elbow_incidence()), wi = ToDoubles(a.wrist_incidence()),
                            cost = ToDoubles(a.cost()), ecov = Optional(a.elbow_covariance_m2()),
                            wcov = Optional(a.wrist_covariance_m2());
  const size_t nk = n * k;
  auto need = [&](size_t have, size_t per, const char* name) {
    if (have != nk * per) {
      throw std::invalid_argument(std::string("CandidateArrays.") + name + ": " + std::to_string(have) +
                                  " values, expected " + std::to_string(nk * per));
    }
  };
  need(slot.size(), 1, "slot");
  need(ec.size(), 3, "elbow_in_camera_m");
  need(wc.size(), 3, "wrist_in_camera_m");
  need(et.size(), 3, "elbow_in_torso_m");
  need(wt.size(), 3, "wrist_in_torso_m");
  need(q.size(), 4, "joint_angles_rad");
  need(ik.size(), 1, "ik_branch");
  need(ld.size(), 4, "limit_distance_rad");
  need(flags.size(), 1, "flags");
  need(em.size(), 1, "elbow_miss_m");
  need(wm.size(), 1, "wrist_miss_m");
  need(ei.size(), 1, "elbow_incidence");
  need(wi.size(), 1, "wrist_incidence");
  need(cost.size(), 5, "cost");
  need(plausible.size(), 1, "plausible");

  std::vector<std::vector<pb::Candidate>> out(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t valid = std::min<size_t>(static_cast<size_t>(std::max(count[i], 0)), k);
    for (size_t j = 0; j < valid; ++j) {
      const size_t r = i * k + j;
      pb::Candidate c;
      c.set_slot(static_cast<uint32_t>(slot[r]));
      c.set_elbow_root(slot[r] / 2 == 0 ? pb::ROOT_NEAR : pb::ROOT_FAR);
      c.set_wrist_root(slot[r] % 2 == 0 ? pb::ROOT_NEAR : pb::ROOT_FAR);
      *c.mutable_elbow_in_camera_m() = MakeVec3(&ec[3 * r]);
      *c.mutable_wrist_in_camera_m() = MakeVec3(&wc[3 * r]);
      *c.mutable_elbow_in_torso_m() = MakeVec3(&et[3 * r]);
      *c.mutable_wrist_in_torso_m() = MakeVec3(&wt[3 * r]);
      for (int t = 0; t < 4; ++t) c.add_joint_angles_rad(q[4 * r + t]);
      c.set_ik_branch(static_cast<uint32_t>(ik[r]));
      for (int t = 0; t < 4; ++t) c.add_limit_distance_rad(ld[4 * r + t]);
      c.set_flags(static_cast<uint32_t>(flags[r]));
      c.set_elbow_miss_m(em[r]);
      c.set_wrist_miss_m(wm[r]);
      c.set_elbow_incidence(ei[r]);
      c.set_wrist_incidence(wi[r]);
      pb::CostParts* parts = c.mutable_cost();
      parts->set_limit(cost[5 * r + 0]);
      parts->set_comfort(cost[5 * r + 1]);
      parts->set_geometry(cost[5 * r + 2]);
      parts->set_motion(cost[5 * r + 3]);
      parts->set_total(cost[5 * r + 4]);
      c.set_plausible(plausible[r] != 0);
      if (ecov.size() == nk * 9) {
        for (int t = 0; t < 9; ++t) c.add_elbow_covariance_m2(ecov[9 * r + t]);
      }
      if (wcov.size() == nk * 9) {
        for (int t = 0; t < 9; ++t) c.add_wrist_covariance_m2(wcov[9 * r + t]);
      }
      out[i].push_back(std::move(c));
    }
  }
  return out;
}

}  // namespace armpose
