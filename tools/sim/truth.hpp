// Ground-truth writer: one JSON document (docs/scene-format.md, "Truth file") with the scene's
// objects and, appended scan by scan, each scan's timed poses and every echo's label; at the end
// the parts of every object the beams reached (`seen_parts`, SeenPartsRecorder).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>

#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/seen_parts.hpp"
#include "tools/sim/truth_json.hpp"

namespace refmap::sim {

class TruthWriter {
 public:
  // Writes the header at once. The file variant throws std::runtime_error if it cannot open.
  TruthWriter(const std::filesystem::path& file, const Scene& scene);
  TruthWriter(std::ostream& out, const Scene& scene);
  // Destroying the writer finishes the file (errors swallowed: call finish() to see them).
  ~TruthWriter();
  TruthWriter(const TruthWriter&) = delete;
  TruthWriter& operator=(const TruthWriter&) = delete;

  // sensor_stamp_ms: the 24-bit SCIP stamp the server sent with this scan (matches decoded scans).
  void append(const RenderedScan& scan, std::optional<std::uint32_t> sensor_stamp_ms = std::nullopt);
  // Writes `seen_parts` and closes the document (idempotent); throws std::runtime_error if
  // writing failed.
  void finish();
  std::size_t scans_written() const { return scans_; }

 private:
  void write_header(const Scene& scene);

  truth_json::TruthStream stream_;
  SeenPartsRecorder seen_;
  std::size_t scans_ = 0;
  std::string line_;  // reused per scan
};

}  // namespace refmap::sim
