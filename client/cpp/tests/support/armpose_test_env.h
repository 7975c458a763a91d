// Test helpers shared by every tests/*.cpp.
//
// Tests that need a running ArmPose server read its address (host:port) from
// the environment variable ARMPOSE_SERVER, e.g.
//   ARMPOSE_SERVER=127.0.0.1:50051 ctest --test-dir build/cpp --output-on-failure
// (or configure with -DARMPOSE_SERVER=127.0.0.1:50051 to bake it into ctest).
#pragma once

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

namespace armpose::test {

// The value of ARMPOSE_SERVER, or "" when unset/empty.
inline std::string ServerAddress() {
  const char* v = std::getenv("ARMPOSE_SERVER");
  return (v != nullptr) ? std::string(v) : std::string();
}

}  // namespace armpose::test

// Skips the current test when no server address is configured.
#define ARMPOSE_REQUIRE_SERVER()                                      \
  do {                                                                \
    if (::armpose::test::ServerAddress().empty()) {                   \
      GTEST_SKIP() << "ARMPOSE_SERVER (host:port) not set";           \
    }                                                                 \
  } while (0)
