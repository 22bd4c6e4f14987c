#include "tools/eval/scene3d_eval.hpp"

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "slam/map3d/occupancy_map3d.hpp"

namespace refmap::eval {

namespace {

using nlohmann::json;

constexpr const char* kTruth3dFormat = "refmap-sim3d-truth";

sim3d::Vec3 vec3(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }
Eigen::Vector3d eigen3(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

sim3d::MaterialKind kind_from(const std::string& name) {
  for (const auto kind : {sim3d::MaterialKind::diffuse, sim3d::MaterialKind::mirror, sim3d::MaterialKind::glass,
                          sim3d::MaterialKind::metal}) {
    if (name == sim::to_string(kind)) return kind;
  }
  throw std::runtime_error("unknown material kind '" + name + "'");
}

// Width along the side farther from the vertical, height along the one nearer to it (the
// convention of map3d_score's truth sizes).
std::pair<double, double> width_height(const std::array<Eigen::Vector3d, 4>& c) {
  const Eigen::Vector3d a = c[1] - c[0], b = c[2] - c[1];
  const Eigen::Vector3d a2 = c[2] - c[3], b2 = c[3] - c[0];
  const double along_a = 0.5 * (a.norm() + a2.norm()), along_b = 0.5 * (b.norm() + b2.norm());
  const bool a_vertical = std::abs(a.normalized().z()) > std::abs(b.normalized().z());
  return a_vertical ? std::pair{along_b, along_a} : std::pair{along_a, along_b};
}

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

bool is_truth3d_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string first;
  if (!in || !std::getline(in, first)) return false;
  const json head = json::parse(first, nullptr, false);
  return head.is_object() && head.value("format", std::string()) == kTruth3dFormat;
}

sim3d::Scene3d read_truth3d(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  sim3d::Scene3d scene;
  std::vector<sim::TimedPose> poses;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      if (number == 1) {
        if (j.value("format", std::string()) != kTruth3dFormat) throw std::runtime_error("not a refmap-sim3d-truth file");
        scene.source = j.value("scene", std::string());
        scene.seed = j.value("seed", std::uint64_t{0});
        if (j.contains("rig")) {
          const json& r = j.at("rig");
          scene.rig.mount = vec3(r.at("mount"));
          scene.rig.rpm = r.at("rpm").get<double>();
          scene.rig.start_angle = r.value("start_angle", 0.0);
          scene.rig.optical_offset = vec3(r.at("optical_offset"));
          scene.rig.tilt = r.value("tilt", 0.0);
        }
        for (const json& o : j.at("objects")) {
          sim3d::Object3 object;
          object.id = o.at("id").get<std::string>();
          sim::Material material;
          material.name = o.value("material", object.id);
          material.kind = kind_from(o.at("kind").get<std::string>());
          object.material = scene.materials.size();
          scene.materials.push_back(material);
          for (const json& face : o.at("faces")) {
            std::vector<sim3d::Vec3> polygon;
            for (const json& c : face) polygon.push_back(vec3(c));
            object.faces.push_back(std::move(polygon));
          }
          scene.objects.push_back(std::move(object));
        }
        continue;
      }
      if (!j.contains("pose")) continue;  // a trailer
      const double t = j.at("t").get<double>();
      const json& p = j.at("pose");
      if (poses.empty() || t > poses.back().t)
        poses.push_back({t, {p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()}});
    } catch (const std::exception& e) {
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": " + e.what());
    }
  }
  if (number == 0) throw std::runtime_error(file.string() + ": empty truth file");
  scene.trajectory = sim::Trajectory(std::move(poses));
  return scene;
}

std::vector<eval3d::FoundObject3d> objects3d_from_json(const json& objects_json, std::size_t* skipped) {
  std::vector<eval3d::FoundObject3d> out;
  std::size_t bad = 0;
  const json* list = nullptr;
  if (objects_json.is_object() && objects_json.contains("objects3d")) {
    list = &objects_json["objects3d"];
  } else if (objects_json.is_object() && objects_json.contains("objects")) {
    list = &objects_json["objects"];
  }
  if (list && list->is_array()) {
    const bool all_3d = list == &objects_json["objects3d"];
    for (const json& o : *list) {
      if (!o.is_object() || !o.contains("corners")) {
        bad += all_3d ? 1 : 0;  // a 2D object of the same file is not an error
        continue;
      }
      try {
        eval3d::FoundObject3d f;
        f.kind = o.at("kind").get<std::string>();
        const json& c = o.at("corners");
        if (!c.is_array() || c.size() != 4) throw std::runtime_error("corners: 4 expected");
        for (std::size_t i = 0; i < 4; ++i) f.corners[i] = eigen3(c[i]);
        const auto [w, h] = width_height(f.corners);
        f.width_m = o.contains("width_m") ? o.at("width_m").get<double>() : w;
        f.height_m = o.contains("height_m") ? o.at("height_m").get<double>() : h;
        out.push_back(f);
      } catch (const std::exception&) {
        ++bad;
      }
    }
  }
  if (skipped) *skipped = bad;
  return out;
}

std::optional<Frame2d> scene_from_run_frame(const std::filesystem::path& truth_file,
                                            const std::filesystem::path& run_dir) {
  const std::filesystem::path trajectory_file = run_dir / "trajectory.json";
  if (!std::filesystem::exists(trajectory_file)) return std::nullopt;
  const json trajectory = json::parse(read_file(trajectory_file), nullptr, false);
  if (trajectory.is_discarded() || !trajectory.contains("poses")) {
    throw std::runtime_error(trajectory_file.string() + ": not a refmapd trajectory");
  }
  std::map<std::uint32_t, Frame2d> truth_by_stamp;  // the scans' robot poses
  std::ifstream in(truth_file);
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.contains("stamp_ms") || !j.contains("pose")) continue;
    const json& p = j.at("pose");
    truth_by_stamp.emplace(j.at("stamp_ms").get<std::uint32_t>() & 0xffffffu,
                           Frame2d{p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()});
  }
  for (const json& p : trajectory.at("poses")) {
    const auto stamp = static_cast<std::uint32_t>(p.at("sensor_time_ms").get<std::uint64_t>() & 0xffffffu);
    const auto it = truth_by_stamp.find(stamp);
    if (it == truth_by_stamp.end()) continue;
    // scene_from_map = truth * run^-1 (2D rigid transforms).
    const double yaw = it->second.yaw - p.at("yaw").get<double>();
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double rx = p.at("x").get<double>(), ry = p.at("y").get<double>();
    return Frame2d{it->second.x - (c * rx - s * ry), it->second.y - (s * rx + c * ry), yaw};
  }
  throw std::runtime_error(trajectory_file.string() + ": no pose matches a truth scan by sensor stamp");
}

json evaluate_run3d(const sim3d::Scene3d& scene, const std::filesystem::path& run_dir,
                    const std::optional<Frame2d>& scene_from_map) {
  const std::filesystem::path map_file = run_dir / "map3d.bt";
  const auto map = slam3d::OccupancyMap3d::from_bt(read_file(map_file));
  if (!map) throw std::runtime_error(map_file.string() + ": not an OctoMap binary (.bt) file");
  std::vector<Eigen::Vector3f> occupied = map->occupied_voxel_centres();
  const Frame2d f = scene_from_map.value_or(Frame2d{});
  const auto to_scene = [&](double x, double y) {
    return Eigen::Vector2d(f.x + std::cos(f.yaw) * x - std::sin(f.yaw) * y,
                           f.y + std::sin(f.yaw) * x + std::cos(f.yaw) * y);
  };
  for (Eigen::Vector3f& v : occupied) {
    const Eigen::Vector2d p = to_scene(v.x(), v.y());
    v.x() = static_cast<float>(p.x());
    v.y() = static_cast<float>(p.y());
  }

  std::vector<eval3d::FoundObject3d> found;
  std::size_t skipped = 0;
  const std::filesystem::path objects_file = run_dir / "objects.json";
  if (std::filesystem::exists(objects_file)) {
    const json objects = json::parse(read_file(objects_file), nullptr, false);
    if (objects.is_discarded()) throw std::runtime_error(objects_file.string() + ": not JSON");
    found = objects3d_from_json(objects, &skipped);
    for (eval3d::FoundObject3d& o : found) {
      for (Eigen::Vector3d& c : o.corners) c.head<2>() = to_scene(c.x(), c.y());
    }
  }

  const std::vector<Eigen::Vector3d> origins = eval3d::sweep_origins(scene);
  const eval3d::Map3dScore score =
      eval3d::score_map3d(scene, occupied, map->options().resolution_m, found, origins);
  json result = eval3d::to_json(score);
  for (json& o : result["objects"]) {  // the short names of docs/eval.md beside map3d_score's
    o["truth_id"] = o["id"];
    o["kind"] = o["truth_kind"];
    o["width_err_m"] = o["found_index"].get<int>() >= 0 ? o["width_error_m"] : json();
    o["height_err_m"] = o["found_index"].get<int>() >= 0 ? o["height_error_m"] : json();
  }
  result["map_resolution_m"] = map->options().resolution_m;
  result["found_objects"] = found.size();
  result["skipped_objects"] = skipped;
  result["sweep_origins"] = origins.size();
  result["alignment"] = {{"x", f.x}, {"y", f.y}, {"yaw", f.yaw}};
  return result;
}

}  // namespace refmap::eval
