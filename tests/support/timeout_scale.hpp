// Waits for slow builds. REFMAP_TEST_TIMEOUT_SCALE (the CMake option of the same name, which
// ctest passes to every test in its environment: 5 in the sanitizer trees of scripts/sanitize.sh)
// multiplies a test's deadlines and the paced waits it cannot shorten. Only how long a test
// waits changes, never what it asserts.
#pragma once

#include <chrono>
#include <cstdlib>
#include <string>

namespace refmap::testing {

// The factor, 1 when unset or not a positive number.
inline double timeout_scale() {
  static const double scale = [] {
    const char* v = std::getenv("REFMAP_TEST_TIMEOUT_SCALE");
    if (v == nullptr) return 1.0;
    try {
      const double s = std::stod(v);
      return s > 0.0 ? s : 1.0;
    } catch (const std::exception&) {
      return 1.0;
    }
  }();
  return scale;
}

// `d` times the factor.
template <typename Rep, typename Period>
std::chrono::milliseconds scaled(std::chrono::duration<Rep, Period> d) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::duration<double, std::milli>(d) * timeout_scale());
}

// A live simulation's --speed for this build: `speed` divided by the factor, so that a slow
// build keeps up with the scans as a normal one does (dropping scans under overload would
// change what a live test sees, not only how long it waits).
inline std::string scaled_speed(double speed) { return std::to_string(speed / timeout_scale()); }

}  // namespace refmap::testing
