#include "tools/sim/world3d/truth3d.hpp"

#include <array>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

namespace refmap::sim3d {

namespace {

using nlohmann::json;
using sim::truth_json::round_to;

json vec_json(Vec3 v) { return json::array({v.x, v.y, v.z}); }
std::array<double, 3> coords(Vec3 p) { return {p.x, p.y, p.z}; }

}  // namespace

TruthWriter3d::TruthWriter3d(const std::filesystem::path& file, const Scene3d& scene)
    : stream_(file, "", "3D truth file") {
  write_header(scene);
}

TruthWriter3d::TruthWriter3d(std::ostream& out, const Scene3d& scene) : stream_(out, "", "3D truth file") {
  write_header(scene);
}

void TruthWriter3d::write_header(const Scene3d& scene) {
  const RigConfig& rig = scene.rig;
  json head = sim::truth_json::header("refmap-sim3d-truth", scene.source, scene.seed, scene.noise,
                                      scene.scanner);
  head["rig"] = {{"mount", vec_json(rig.mount)},
                 {"rpm", rig.rpm},
                 {"start_angle", rig.start_angle},
                 {"optical_offset", vec_json(rig.optical_offset)},
                 {"tilt", rig.tilt}};
  json objects = json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object3& o = scene.objects[i];
    json faces = json::array();
    for (const auto& face : o.faces) {
      json corners = json::array();
      for (Vec3 c : face) corners.push_back(vec_json(c));
      faces.push_back(corners);
    }
    json obj = sim::truth_json::object_json(i, o.id, scene.materials[o.material]);
    obj["faces"] = faces;
    objects.push_back(std::move(obj));
  }
  head["objects"] = objects;
  stream_.out() << head.dump() << '\n';
}

void TruthWriter3d::append(const RenderedScan3& scan,
                           std::optional<std::uint32_t> sensor_stamp_ms) {
  if (stream_.finished()) throw std::logic_error("TruthWriter3d::append after finish");
  json j = sim::truth_json::scan_json(scans_, scan, coords, labels_, sensor_stamp_ms);
  j["rig_angle"] = round_to(scan.start_rig_angle, 1e-7);
  j["rig_angle_end"] = round_to(scan.end_rig_angle, 1e-7);
  stream_.out() << j.dump() << '\n';
  ++scans_;
}

void TruthWriter3d::finish() { stream_.finish(); }

}  // namespace refmap::sim3d
