// Access to ../shared for tests: present in CI and on developer machines, never needed by
// the product. Tests that need it skip with a message naming the missing path.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace refmap::testing {

inline std::filesystem::path shared_path(const std::string& relative) {
  return std::filesystem::path(REFMAP_SHARED_DIR) / relative;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace refmap::testing

// Skips the current test when a file of ../shared is absent.
#define REFMAP_REQUIRE_SHARED(relative)                                                    \
  do {                                                                                     \
    if (!std::filesystem::exists(::refmap::testing::shared_path(relative))) {              \
      GTEST_SKIP() << "../shared is not present (" << ::refmap::testing::shared_path(relative) \
                   << " missing): skipping a test that needs real captures";               \
    }                                                                                      \
  } while (0)
