#include "tools/sim/world3d/truth3d.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

namespace refmap::sim3d {

namespace {

using nlohmann::json;

double round_to(double v, double unit) { return std::round(v / unit) * unit; }
json pose_json(const sim::Pose2& p) {
  return json::array({round_to(p.x, 1e-4), round_to(p.y, 1e-4), round_to(p.yaw, 1e-6)});
}
json vec_json(Vec3 v) { return json::array({v.x, v.y, v.z}); }

}  // namespace

TruthWriter3d::TruthWriter3d(const std::filesystem::path& file, const Scene3d& scene)
    : file_(file, std::ios::binary | std::ios::trunc), out_(&file_) {
  if (!file_) throw std::runtime_error(file.string() + ": cannot open truth file for writing");
  write_header(scene);
}

TruthWriter3d::TruthWriter3d(std::ostream& out, const Scene3d& scene) : out_(&out) {
  write_header(scene);
}

TruthWriter3d::~TruthWriter3d() {
  try {
    finish();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): destructors must not throw
  }
}

void TruthWriter3d::write_header(const Scene3d& scene) {
  const ScannerConfig& sc = scene.scanner;
  const RigConfig& rig = scene.rig;
  json head;
  head["format"] = "refmap-sim3d-truth";
  head["version"] = 1;
  head["scene"] = scene.source;
  head["seed"] = scene.seed;
  head["noise"] = scene.noise;
  head["scanner"] = {{"amin", sc.amin},
                     {"amax", sc.amax},
                     {"ares", sc.ares},
                     {"afrt", sc.afrt},
                     {"scan_period", sc.scan_period_s},
                     {"min_range", sc.min_range_m},
                     {"max_range", sc.max_range_m}};
  head["rig"] = {{"mount", vec_json(rig.mount)},
                 {"rpm", rig.rpm},
                 {"start_angle", rig.start_angle},
                 {"optical_offset", vec_json(rig.optical_offset)},
                 {"tilt", rig.tilt}};
  json labels = json::object();
  for (EchoLabel l : {EchoLabel::real_surface, EchoLabel::mirror_surface, EchoLabel::glass_surface,
                      EchoLabel::metal_surface, EchoLabel::mirrored_phantom,
                      EchoLabel::through_glass, EchoLabel::mixed_edge})
    labels[std::string(1, sim::label_code(l))] = sim::to_string(l);
  head["labels"] = labels;
  json objects = json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object3& o = scene.objects[i];
    const Material& m = scene.materials[o.material];
    json faces = json::array();
    for (const auto& face : o.faces) {
      json corners = json::array();
      for (Vec3 c : face) corners.push_back(vec_json(c));
      faces.push_back(corners);
    }
    objects.push_back({{"index", i},
                       {"id", o.id},
                       {"material", m.name},
                       {"kind", std::string(sim::to_string(m.kind))},
                       {"faces", faces}});
  }
  head["objects"] = objects;
  *out_ << head.dump() << '\n';
}

void TruthWriter3d::append(const RenderedScan3& scan,
                           std::optional<std::uint32_t> sensor_stamp_ms) {
  if (finished_) throw std::logic_error("TruthWriter3d::append after finish");
  labels_.clear();
  json objects = json::array();
  json phantoms = json::array();
  for (std::size_t i = 0; i < scan.beams.size(); ++i) {
    const RenderedBeam3& b = scan.beams[i];
    if (i > 0) labels_ += ' ';
    if (b.echo_count == 0) {
      labels_ += '-';
      labels_ += std::to_string(b.error);
    }
    for (int k = 0; k < b.echo_count; ++k) {
      const Echo3& e = b.echoes[static_cast<std::size_t>(k)];
      labels_ += sim::label_code(e.label);
      objects.push_back(e.object == kSelfObject ? -1 : static_cast<std::int64_t>(e.object));
      if (e.label == EchoLabel::mirrored_phantom)
        phantoms.push_back({scan.first_step + static_cast<int>(i), k,
                            round_to(e.true_point.x, 1e-4), round_to(e.true_point.y, 1e-4),
                            round_to(e.true_point.z, 1e-4)});
    }
  }
  json j = {{"scan", scans_},
            {"t", scan.start_time_s},
            {"pose", pose_json(scan.start_pose)},
            {"rig_angle", round_to(scan.start_rig_angle, 1e-7)},
            {"t_end", scan.end_time_s},
            {"pose_end", pose_json(scan.end_pose)},
            {"rig_angle_end", round_to(scan.end_rig_angle, 1e-7)},
            {"first_step", scan.first_step},
            {"last_step", scan.last_step},
            {"labels", labels_},
            {"objects", objects},
            {"phantoms", phantoms}};
  if (sensor_stamp_ms) j["stamp_ms"] = *sensor_stamp_ms;
  *out_ << j.dump() << '\n';
  ++scans_;
}

void TruthWriter3d::finish() {
  if (finished_) return;
  finished_ = true;
  out_->flush();
  if (file_.is_open()) file_.close();
  if (!*out_) throw std::runtime_error("3D truth file: write failed");
}

}  // namespace refmap::sim3d
