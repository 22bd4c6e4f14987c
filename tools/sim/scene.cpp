#include "tools/sim/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "tools/sim/scene_yaml.hpp"

namespace refmap::sim {

std::string_view to_string(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::diffuse:
      return "diffuse";
    case MaterialKind::mirror:
      return "mirror";
    case MaterialKind::glass:
      return "glass";
    case MaterialKind::metal:
      return "metal";
  }
  return "?";
}

Material default_material(MaterialKind kind) {
  Material m;
  m.kind = kind;
  switch (kind) {
    case MaterialKind::diffuse:  // white paper: weak angle dependency (thesis fig. 7.2, 7.3a)
      m.peak = 1.0;
      m.exponent = 0.5;
      break;
    case MaterialKind::mirror:  // peak ~2.5x paper, noisier than aluminium (thesis 7.1)
      m.peak = 2.3;
      m.exponent = 150.0;
      m.echo_window_deg = 8.0;
      m.echo_probability = 0.9;
      m.reflectance = 0.9;
      m.intensity_noise = 0.25;
      break;
    case MaterialKind::metal:  // shiny aluminium: the 2.5x peak of thesis 2.8a, wider window
      m.peak = 2.5;
      m.exponent = 150.0;
      m.echo_window_deg = 10.0;
      m.echo_probability = 1.0;
      m.reflectance = 0.8;
      m.intensity_noise = 0.05;
      break;
    case MaterialKind::glass:  // weak surface echo in a narrow window, most light passes
      m.peak = 0.03;  // below what diffuse surfaces up to ~5x farther return through the pane
      m.exponent = 800.0;
      m.echo_window_deg = 3.0;
      m.echo_probability = 0.8;
      m.transmittance = 0.92;
      break;
  }
  return m;
}

double ScannerConfig::step_angle(int step) const {
  return static_cast<double>(step - afrt) * 2.0 * std::numbers::pi / static_cast<double>(ares);
}

double ScannerConfig::step_time(int step) const {
  return static_cast<double>(step) * scan_period_s / static_cast<double>(ares);
}

double ScannerConfig::range_falloff(double path_m) const {
  if (intensity_range_exponent == 0.0) return 1.0;
  const double l = std::max(path_m, 1e-3);  // a path of 0 never reaches the tracer
  return intensity_range_exponent == 2.0 ? 1.0 / (l * l) : std::pow(l, -intensity_range_exponent);
}

namespace {

using namespace scene_yaml;

std::vector<Object> parse_objects(const Context& ctx, const YAML::Node& node,
                                  const std::vector<Material>& materials) {
  if (!node.IsSequence()) ctx.fail(node, "objects", "expected a list");
  return parse_object_list<Object>(
      ctx, node, {"id", "material", "points", "closed", "z"}, materials,
      [&](const YAML::Node& o, const std::string& path, Object& obj) {
        const YAML::Node pts = o["points"];
        if (!pts || !pts.IsSequence() || pts.size() < 2)
          ctx.fail(pts ? pts : o, join(path, "points"), "expected a list of at least two [x, y]");
        for (std::size_t k = 0; k < pts.size(); ++k) {
          const auto v = as_tuple(ctx, pts[k], join(path, "points"), 2, "[x, y]");
          const Vec2 p{v[0], v[1]};
          if (!obj.points.empty() && norm(p - obj.points.back()) < 1e-6)
            ctx.fail(pts[k], join(path, "points"),
                     "value '" + scalar_text(pts[k]) +
                         "' repeats the previous point (zero-length segment)");
          obj.points.push_back(p);
        }
        if (o["closed"] && as_bool(ctx, o["closed"], join(path, "closed")) &&
            norm(obj.points.front() - obj.points.back()) > 1e-6)
          obj.points.push_back(obj.points.front());
        if (o["z"]) {
          const auto z = as_tuple(ctx, o["z"], join(path, "z"), 2, "[zmin, zmax]");
          if (!(z[0] < z[1]))
            ctx.fail(o["z"], join(path, "z"),
                     "value '" + scalar_text(o["z"]) + "' needs zmin < zmax");
          obj.zmin = z[0];
          obj.zmax = z[1];
        }
      });
}

Scene parse_root(const Context& ctx, const YAML::Node& root, const std::string& source) {
  if (!root.IsMap()) ctx.fail(root, "(root)", "expected a map");
  check_keys(ctx, root, "",
             {"version", "seed", "noise", "scanner", "materials", "objects", "trajectory"});
  read_version(ctx, root);
  for (const char* k : {"materials", "objects", "trajectory"})
    if (!root[k]) ctx.fail(root, k, "missing");
  Scene scene;
  scene.source = source;
  read_seed_and_noise(ctx, root, scene.seed, scene.noise);
  if (root["scanner"]) scene.scanner = parse_scanner(ctx, root["scanner"], ScannerHeight::allowed);
  scene.materials = parse_materials(ctx, root["materials"]);
  scene.objects = parse_objects(ctx, root["objects"], scene.materials);
  scene.trajectory = parse_trajectory(ctx, root["trajectory"]);
  return scene;
}

}  // namespace

Scene parse_scene(const std::string& yaml_text, const std::string& source_name) {
  const scene_yaml::Context ctx(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw SceneError(source_name + ": YAML syntax error: " + e.what());
  }
  return parse_root(ctx, root, source_name);
}

Scene load_scene(const std::filesystem::path& file) {
  return parse_scene(scene_yaml::read_scene_file(file), file.string());
}

}  // namespace refmap::sim
