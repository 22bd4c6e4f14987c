#include "tools/sim/truth.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

namespace refmap::sim {

namespace {

using nlohmann::json;

std::array<double, 2> coords(Vec2 p) { return {p.x, p.y}; }

}  // namespace

TruthWriter::TruthWriter(const std::filesystem::path& file, const Scene& scene)
    : stream_(file, "\n]}\n", "truth file"), seen_(scene) {
  write_header(scene);
}

TruthWriter::TruthWriter(std::ostream& out, const Scene& scene)
    : stream_(out, "\n]}\n", "truth file"), seen_(scene) {
  write_header(scene);
}

void TruthWriter::write_header(const Scene& scene) {
  json head =
      truth_json::header("refmap-sim-truth", scene.source, scene.seed, scene.noise, scene.scanner);
  head["scanner"]["height"] = scene.scanner.height_m;
  json objects = json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    json pts = json::array();
    for (const Vec2& p : o.points) pts.push_back({p.x, p.y});
    json z = std::isfinite(o.zmin) || std::isfinite(o.zmax)
                 ? json::array({std::isfinite(o.zmin) ? json(o.zmin) : json(nullptr),
                                std::isfinite(o.zmax) ? json(o.zmax) : json(nullptr)})
                 : json(nullptr);
    json obj = truth_json::object_json(i, o.id, scene.materials[o.material]);
    obj["points"] = pts;
    obj["z"] = z;
    objects.push_back(std::move(obj));
  }
  head["objects"] = objects;
  std::string text = head.dump();
  text.pop_back();  // reopen the object: scans follow
  stream_.out() << text << ",\"scans\":[\n";
}

void TruthWriter::append(const RenderedScan& scan, std::optional<std::uint32_t> sensor_stamp_ms) {
  if (stream_.finished()) throw std::logic_error("TruthWriter::append after finish");
  const json j = truth_json::scan_json(scans_, scan, coords, line_, sensor_stamp_ms);
  stream_.out() << (scans_ > 0 ? ",\n" : "") << j.dump();
  seen_.add(scan);
  ++scans_;
}

TruthWriter::~TruthWriter() {
  try {
    finish();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): destructors must not throw
  }
}

void TruthWriter::finish() {
  if (stream_.finished()) return;
  // After the scans: one entry per object, each kind of sighting as [from, to] arc lengths.
  json parts = json::array();
  for (std::size_t i = 0; i < seen_.object_count(); ++i) {
    json entry = {{"index", i}};
    for (std::size_t v = 0; v < kSeenViaCount; ++v) {
      const auto via = static_cast<SeenVia>(v);
      json intervals = json::array();
      for (const SeenInterval& s : seen_.parts(i, via))
        intervals.push_back({truth_json::round_to(s.from, 1e-4), truth_json::round_to(s.to, 1e-4)});
      entry[to_string(via)] = std::move(intervals);
    }
    parts.push_back(std::move(entry));
  }
  stream_.set_trailer("\n],\"seen_parts\":" + parts.dump() + "}\n");
  stream_.finish();
}

}  // namespace refmap::sim
