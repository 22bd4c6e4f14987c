// What the 2D and the 3D truth files have in common (docs/scene-format.md, "Truth file";
// docs/simulator-3d.md, "Truth file"): the output stream, rounding, the header's scene, scanner,
// labels and object fields, and per scan the poses, label groups, object indices and phantoms.
// Internal to tools/sim.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "tools/sim/echo.hpp"
#include "tools/sim/scene.hpp"

namespace refmap::sim::truth_json {

using nlohmann::json;

// Positions and poses to 0.1 mm / 1e-6 rad keep the files small; nlohmann prints the shortest
// decimal that reads back as the same double.
inline double round_to(double v, double unit) { return std::round(v / unit) * unit; }
json pose_json(const Pose2& p);

// The header's common fields: format, version 1, scene, seed, noise, scanner (without height),
// labels (code -> name).
json header(std::string_view format, const std::string& source, std::uint64_t seed, bool noise,
            const ScannerConfig& sc);
// An object's common fields: index, id, material, kind.
json object_json(std::size_t index, const std::string& id, const Material& material);

// The echoes of a scan's beams: `labels` one letter group per beam separated by spaces ('-' and
// the SCIP error code for a beam without echoes), `objects` the object index of every echo (-1:
// the robot itself), `phantoms` [step, echo, coordinates...] of every mirrored phantom, its true
// point rounded to 0.1 mm (`coords(point)` lists the coordinates).
template <class Point, class Coords>
void describe_echoes(const BasicRenderedScan<Point>& scan, const Coords& coords,
                     std::string& labels, json& objects, json& phantoms) {
  labels.clear();
  objects = json::array();
  phantoms = json::array();
  for (std::size_t i = 0; i < scan.beams.size(); ++i) {
    const BasicRenderedBeam<Point>& b = scan.beams[i];
    if (i > 0) labels += ' ';
    if (b.echo_count == 0) {
      labels += '-';
      labels += std::to_string(b.error);
    }
    for (int k = 0; k < b.echo_count; ++k) {
      const BasicEcho<Point>& e = b.echoes[static_cast<std::size_t>(k)];
      labels += label_code(e.label);
      objects.push_back(e.object == kSelfObject ? -1 : static_cast<std::int64_t>(e.object));
      if (e.label == EchoLabel::mirrored_phantom) {
        json phantom = json::array({scan.first_step + static_cast<int>(i), k});
        for (double c : coords(e.true_point)) phantom.push_back(round_to(c, 1e-4));
        phantoms.push_back(std::move(phantom));
      }
    }
  }
}

// A scan entry's common fields: scan, t, pose, t_end, pose_end, first_step, last_step, labels,
// objects, phantoms and, when sent by a server, stamp_ms.
template <class Point, class Coords>
json scan_json(std::size_t index, const BasicRenderedScan<Point>& scan, const Coords& coords,
               std::string& labels, std::optional<std::uint32_t> sensor_stamp_ms) {
  json objects;
  json phantoms;
  describe_echoes(scan, coords, labels, objects, phantoms);
  json j = {{"scan", index},
            {"t", scan.start_time_s},
            {"pose", pose_json(scan.start_pose)},
            {"t_end", scan.end_time_s},
            {"pose_end", pose_json(scan.end_pose)},
            {"first_step", scan.first_step},
            {"last_step", scan.last_step},
            {"labels", labels},
            {"objects", std::move(objects)},
            {"phantoms", std::move(phantoms)}};
  if (sensor_stamp_ms) j["stamp_ms"] = *sensor_stamp_ms;
  return j;
}

// A truth file or a caller's stream, closed once with the format's trailer: by finish(), or
// by the destructor (errors swallowed there: call finish() to see them).
class TruthStream {
 public:
  // `what` names the file in errors. Throws std::runtime_error if the file cannot be opened.
  TruthStream(const std::filesystem::path& file, std::string trailer, std::string what);
  TruthStream(std::ostream& out, std::string trailer, std::string what);
  ~TruthStream();
  TruthStream(const TruthStream&) = delete;
  TruthStream& operator=(const TruthStream&) = delete;

  std::ostream& out() { return *out_; }
  bool finished() const { return finished_; }
  // Replaces the trailer (a format that closes with data gathered while writing).
  void set_trailer(std::string trailer) { trailer_ = std::move(trailer); }
  // Writes the trailer, flushes and closes (idempotent); throws std::runtime_error if writing
  // failed.
  void finish();

 private:
  std::ofstream file_;
  std::ostream* out_;
  std::string trailer_;
  std::string what_;
  bool finished_ = false;
};

}  // namespace refmap::sim::truth_json
