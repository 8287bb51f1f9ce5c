// Helpers shared by the tests that need a real SocketCAN interface (label `can`).
//
// These tests run on a real vcan0: directly when this kernel has one, otherwise inside user-mode
// Linux through tests/integration/uml/run-in-uml (the CTest test can_tests_on_vcan). The runner
// sets AHRS_VCAN_REQUIRED=1: there, a missing vcan0 is a failure. A plain `ctest` on a kernel
// without CAN skips them with the reason instead.
#pragma once

#include <net/if.h>

#include <cstdlib>
#include <string>

namespace ahrs::test {

/// Name of the interface the CAN tests use (AHRS_TEST_CAN_IFACE, default vcan0).
inline std::string can_test_iface() {
  const char* name = std::getenv("AHRS_TEST_CAN_IFACE");
  return (name != nullptr && *name != '\0') ? std::string(name) : std::string("vcan0");
}

/// True when the runner demands the interface (a missing one is then a failure, not a skip).
inline bool vcan_required() {
  const char* v = std::getenv("AHRS_VCAN_REQUIRED");
  return v != nullptr && std::string(v) == "1";
}

/// True when the interface exists on this kernel.
inline bool can_iface_exists(const std::string& name) { return if_nametoindex(name.c_str()) != 0; }

}  // namespace ahrs::test

/// Skips the test (or fails it under the runner) when the CAN test interface is missing.
#define AHRS_REQUIRE_VCAN()                                                       \
  do {                                                                            \
    const std::string ahrs_iface_ = ::ahrs::test::can_test_iface();               \
    if (!::ahrs::test::can_iface_exists(ahrs_iface_)) {                           \
      if (::ahrs::test::vcan_required()) {                                        \
        FAIL() << ahrs_iface_ << " is missing although the CAN runner set it up"; \
      }                                                                           \
      GTEST_SKIP() << ahrs_iface_                                                 \
                   << " is missing: this kernel has no vcan; the CTest test "     \
                      "can_tests_on_vcan runs this test inside user-mode Linux";  \
    }                                                                             \
  } while (false)
