// Polls a condition until it holds or its deadline passes. The deadline follows the build's
// REFMAP_TEST_TIMEOUT_SCALE (timeout_scale.hpp): a sanitizer build waits longer, and asserts
// the same.
#pragma once

#include <chrono>
#include <functional>
#include <thread>

#include "tests/support/timeout_scale.hpp"

namespace refmap::testing {

// The default deadline is long: it only bounds how long a failing test waits.
inline bool eventually(const std::function<bool()>& done,
                       std::chrono::milliseconds timeout = std::chrono::seconds(60),
                       std::chrono::milliseconds poll = std::chrono::milliseconds(1)) {
  const auto until = std::chrono::steady_clock::now() + scaled(timeout);
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(poll);
  }
  return true;
}

}  // namespace refmap::testing
