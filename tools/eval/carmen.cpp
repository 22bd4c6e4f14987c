#include "tools/eval/carmen.hpp"

#include <zlib.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace refmap::eval {

namespace {

// Splits on blanks; views into `line`.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

template <typename T>
bool number(std::string_view s, T& out) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

std::string gunzip(const std::filesystem::path& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) throw std::runtime_error("cannot open " + path.string());
  std::unique_ptr<gzFile_s, int (*)(gzFile)> guard(f, gzclose);
  std::string out;
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  if (n < 0) throw std::runtime_error("corrupt gzip data in " + path.string());
  return out;
}

}  // namespace

std::optional<CarmenLaserScan> parse_flaser(std::string_view line) {
  const auto f = fields(line);
  if (f.size() < 2 || f[0] != "FLASER") return std::nullopt;
  int n = 0;
  if (!number(f[1], n) || n < 0 || f.size() != static_cast<std::size_t>(n) + 11) {
    return std::nullopt;
  }
  CarmenLaserScan s;
  s.ranges.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    if (!number(f[static_cast<std::size_t>(2 + i)], s.ranges[static_cast<std::size_t>(i)])) {
      return std::nullopt;
    }
  }
  const std::size_t k = static_cast<std::size_t>(2 + n);
  double v[6];
  for (std::size_t j = 0; j < 6; ++j) {
    if (!number(f[k + j], v[j])) return std::nullopt;
  }
  s.pose = {v[0], v[1], v[2]};
  s.odom = {v[3], v[4], v[5]};
  if (!number(f[k + 6], s.ipc_timestamp) || !number(f[k + 8], s.logger_timestamp)) {
    return std::nullopt;
  }
  s.hostname = std::string(f[k + 7]);
  return s;
}

CarmenLog parse_carmen(std::istream& in) {
  CarmenLog log;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("PARAM ", 0) == 0) {
      const auto f = fields(line);
      double fov = 0.0;
      if (f.size() >= 3 && (f[1] == "laser_front_laser_fov" || f[1] == "laser_frontlaser_fov") &&
          number(f[2], fov) && fov > 0.0) {
        log.front_fov_rad = fov > 2.0 * std::numbers::pi ? fov * std::numbers::pi / 180.0 : fov;
      }
      continue;
    }
    if (line.rfind("FLASER", 0) != 0) continue;
    if (auto s = parse_flaser(line)) {
      log.scans.push_back(std::move(*s));
    } else {
      ++log.malformed;
    }
  }
  return log;
}

CarmenLog read_carmen_file(const std::filesystem::path& path) {
  if (path.extension() == ".gz") {
    std::istringstream in(gunzip(path));
    return parse_carmen(in);
  }
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  return parse_carmen(in);
}

slam::BeamGeometry flaser_geometry(int count, double fov_rad, float max_range) {
  const double fov = fov_rad > 0.0 ? fov_rad : kCarmenDefaultFov;
  slam::BeamGeometry g;
  g.angle_min = -static_cast<float>(fov / 2.0);
  const int intervals = count % 2 == 1 ? count - 1 : count;
  g.angle_increment = intervals > 0 ? static_cast<float>(fov / intervals) : 0.0f;
  g.count = count;
  g.max_range = max_range;
  return g;
}

}  // namespace refmap::eval
