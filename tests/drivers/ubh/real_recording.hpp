// Hokuyo's own UrgBenri recording in ../shared/captures (52 scans of a UTM-30LX-EW).
#pragma once

#include <filesystem>

#include "tests/support/shared_data.hpp"

namespace refmap::ubh::testing {

inline constexpr const char* kRecording = "captures/utm-30lx-ew-me-52scans.ubh";

inline std::filesystem::path recording_path() { return refmap::testing::shared_path(kRecording); }

}  // namespace refmap::ubh::testing
