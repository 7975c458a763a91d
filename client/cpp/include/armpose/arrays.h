// Packed arrays of the armpose.v1 wire format (Float64Array / Int32Array) and their
// per-frame views.
//
// Convention: arrays are C order (last index fastest). On the wire a Float64Array holds
// its values either as raw little-endian float64 bytes (`data`) or as packed doubles
// (`values`); the readers here accept both, the writers emit `data`.
#pragma once

#include <cstdint>
#include <vector>

#include "armpose/v1/armpose_service.pb.h"
#include "armpose/v1/types.pb.h"

namespace armpose {

namespace pb = ::armpose::v1;

// A Float64Array of the given shape holding `values` as little-endian bytes.
// Throws std::invalid_argument when values.size() != prod(shape).
pb::Float64Array MakeFloat64Array(const std::vector<double>& values, const std::vector<uint32_t>& shape);

// The values of a Float64Array (from `data` or `values`), C order.
// Throws std::invalid_argument when the byte count is not a multiple of 8.
std::vector<double> ToDoubles(const pb::Float64Array& array);

// The values of an Int32Array (from `data` or `values`), C order.
std::vector<int32_t> ToInts(const pb::Int32Array& array);

// Frame i's candidates (best first) rebuilt as Candidate messages from the (N, K, ...)
// arrays of a SolveBatch or TrackSequence answer, so batch and single-frame answers
// can be handled alike. Padding rows (past count[i]) are dropped.
std::vector<std::vector<pb::Candidate>> CandidatesPerFrame(const pb::CandidateArrays& arrays);

}  // namespace armpose
