// Ground truth of 3D scans as JSON lines (docs/simulator-3d.md, "Truth file"): a header line with
// the scene's objects and rig, then one line per rendered scan with its poses, rig angles and
// every echo's label, object and (for mirrored phantoms) true 3D point.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>

#include "tools/sim/truth_json.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"

namespace refmap::sim3d {

class TruthWriter3d {
 public:
  // Writes the header line at once. The file variant throws std::runtime_error if it cannot open.
  TruthWriter3d(const std::filesystem::path& file, const Scene3d& scene);
  TruthWriter3d(std::ostream& out, const Scene3d& scene);
  // Destroying the writer finishes the file (errors swallowed: call finish() to see them).

  void append(const RenderedScan3& scan,
              std::optional<std::uint32_t> sensor_stamp_ms = std::nullopt);
  // Flushes and closes (idempotent); throws std::runtime_error if writing failed.
  void finish();
  std::size_t scans_written() const { return scans_; }

 private:
  void write_header(const Scene3d& scene);

  sim::truth_json::TruthStream stream_;
  std::size_t scans_ = 0;
  std::string labels_;  // reused per scan
};

}  // namespace refmap::sim3d
