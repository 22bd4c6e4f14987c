#include "pipeline/trajectory_tum.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace refmap::pipeline {

std::string tum_line(const TrajectoryEntry& entry) {
  // Seconds and nanoseconds apart: a double holds ~16 digits, a Unix time in ns needs 19.
  const std::int64_t ns = entry.host_time_ns;
  const std::lldiv_t sec = std::lldiv(ns, 1'000'000'000LL);
  const bool negative = ns < 0;
  const long long whole = negative ? -(sec.quot) : sec.quot;
  const long long frac = negative ? -(sec.rem) : sec.rem;
  const double half = 0.5 * entry.pose.yaw;
  std::array<char, 160> buf{};
  // Metres to the micrometre, quaternion components to 1e-9 (far below the map's resolution).
  const int n = std::snprintf(buf.data(), buf.size(), "%s%lld.%09lld %.6f %.6f 0 0 0 %.9f %.9f\n",
                              negative ? "-" : "", whole, frac, entry.pose.x, entry.pose.y,
                              std::sin(half), std::cos(half));
  return std::string(buf.data(), static_cast<std::size_t>(n > 0 ? n : 0));
}

std::string to_tum(std::span<const TrajectoryEntry> entries) {
  std::string out;
  out.reserve(entries.size() * 64);
  for (const TrajectoryEntry& e : entries) out += tum_line(e);
  return out;
}

}  // namespace refmap::pipeline
