// The UTC time stamp in the names of set-aside checkpoints and session recordings.
#pragma once

#include <array>
#include <chrono>
#include <ctime>
#include <string>

namespace refmap::persistence {

// Now as YYYYMMDDTHHMMSSZ: sorts as text in time order, safe in file names.
inline std::string utc_stamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::array<char, 24> buf{};
  const std::size_t n = std::strftime(buf.data(), buf.size(), "%Y%m%dT%H%M%SZ", &tm);
  return std::string(buf.data(), n);
}

}  // namespace refmap::persistence
