#include "tools/sim/truth.hpp"

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

namespace refmap::sim {

namespace {

using nlohmann::json;

// Positions and poses to 0.1 mm / 1e-6 rad keep the file small; nlohmann prints the shortest
// decimal that reads back as the same double.
double round_to(double v, double unit) { return std::round(v / unit) * unit; }
json pose_json(const Pose2& p) {
  return json::array({round_to(p.x, 1e-4), round_to(p.y, 1e-4), round_to(p.yaw, 1e-6)});
}

}  // namespace

TruthWriter::TruthWriter(const std::filesystem::path& file, const Scene& scene)
    : file_(file, std::ios::binary | std::ios::trunc), out_(&file_) {
  if (!file_) throw std::runtime_error(file.string() + ": cannot open truth file for writing");
  write_header(scene);
}

TruthWriter::TruthWriter(std::ostream& out, const Scene& scene) : out_(&out) {
  write_header(scene);
}

TruthWriter::~TruthWriter() {
  try {
    finish();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): destructors must not throw
  }
}

void TruthWriter::write_header(const Scene& scene) {
  const ScannerConfig& sc = scene.scanner;
  json head;
  head["format"] = "refmap-sim-truth";
  head["version"] = 1;
  head["scene"] = scene.source;
  head["seed"] = scene.seed;
  head["noise"] = scene.noise;
  head["scanner"] = {{"amin", sc.amin},
                     {"amax", sc.amax},
                     {"ares", sc.ares},
                     {"afrt", sc.afrt},
                     {"scan_period", sc.scan_period_s},
                     {"height", sc.height_m},
                     {"min_range", sc.min_range_m},
                     {"max_range", sc.max_range_m}};
  json labels = json::object();
  for (EchoLabel l : {EchoLabel::real_surface, EchoLabel::mirror_surface, EchoLabel::glass_surface,
                      EchoLabel::metal_surface, EchoLabel::mirrored_phantom,
                      EchoLabel::through_glass, EchoLabel::mixed_edge})
    labels[std::string(1, label_code(l))] = to_string(l);
  head["labels"] = labels;
  json objects = json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    const Material& m = scene.materials[o.material];
    json pts = json::array();
    for (const Vec2& p : o.points) pts.push_back({p.x, p.y});
    json z = std::isfinite(o.zmin) || std::isfinite(o.zmax)
                 ? json::array({std::isfinite(o.zmin) ? json(o.zmin) : json(nullptr),
                                std::isfinite(o.zmax) ? json(o.zmax) : json(nullptr)})
                 : json(nullptr);
    objects.push_back({{"index", i},
                       {"id", o.id},
                       {"material", m.name},
                       {"kind", std::string(to_string(m.kind))},
                       {"points", pts},
                       {"z", z}});
  }
  head["objects"] = objects;
  std::string text = head.dump();
  text.pop_back();  // reopen the object: scans follow
  *out_ << text << ",\"scans\":[\n";
}

void TruthWriter::append(const RenderedScan& scan, std::optional<std::uint32_t> sensor_stamp_ms) {
  if (finished_) throw std::logic_error("TruthWriter::append after finish");
  // Labels: one group of letters per beam (echoes in range order), groups separated by a space;
  // a beam without echoes is '-' and its SCIP error code.
  std::string& labels = line_;
  labels.clear();
  json objects = json::array();
  json phantoms = json::array();
  for (std::size_t i = 0; i < scan.beams.size(); ++i) {
    const RenderedBeam& b = scan.beams[i];
    if (i > 0) labels += ' ';
    if (b.echo_count == 0) {
      labels += '-';
      labels += std::to_string(b.error);
    }
    for (int k = 0; k < b.echo_count; ++k) {
      const Echo& e = b.echoes[static_cast<std::size_t>(k)];
      labels += label_code(e.label);
      // -1: the robot itself (kSelfObject).
      objects.push_back(e.object == kSelfObject ? -1 : static_cast<std::int64_t>(e.object));
      if (e.label == EchoLabel::mirrored_phantom)
        phantoms.push_back({scan.first_step + static_cast<int>(i), k,
                            round_to(e.true_point.x, 1e-4), round_to(e.true_point.y, 1e-4)});
    }
  }
  json j = {{"scan", scans_},
            {"t", scan.start_time_s},
            {"pose", pose_json(scan.start_pose)},
            {"t_end", scan.end_time_s},
            {"pose_end", pose_json(scan.end_pose)},
            {"first_step", scan.first_step},
            {"last_step", scan.last_step},
            {"labels", labels},
            {"objects", objects},
            {"phantoms", phantoms}};
  if (sensor_stamp_ms) j["stamp_ms"] = *sensor_stamp_ms;
  *out_ << (scans_ > 0 ? ",\n" : "") << j.dump();
  ++scans_;
}

void TruthWriter::finish() {
  if (finished_) return;
  finished_ = true;
  *out_ << "\n]}\n";
  out_->flush();
  if (file_.is_open()) file_.close();
  if (!*out_) throw std::runtime_error("truth file: write failed");
}

}  // namespace refmap::sim
