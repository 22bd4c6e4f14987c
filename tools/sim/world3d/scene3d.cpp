#include "tools/sim/world3d/scene3d.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "tools/sim/scene_yaml.hpp"

namespace refmap::sim3d {

namespace {

using sim::deg_to_rad;
using namespace sim::scene_yaml;

Vec3 as_vec3(const Context& ctx, const YAML::Node& node, const std::string& key,
             double limit = 1e6) {
  const auto v = as_tuple(ctx, node, key, 3, "[x, y, z]", limit);
  return {v[0], v[1], v[2]};
}

RigConfig parse_rig(const Context& ctx, const YAML::Node& node) {
  const std::string path = "rig";
  RigConfig r;
  require_map(ctx, node, path);
  check_keys(ctx, node, path, {"mount", "rpm", "start_angle_deg", "optical_offset", "tilt_deg"});
  if (node["mount"]) r.mount = as_vec3(ctx, node["mount"], "rig.mount", 10.0);
  read_number(ctx, node, path, "rpm", r.rpm, -120.0, 120.0);
  double start_deg = 0.0;
  read_number(ctx, node, path, "start_angle_deg", start_deg, -360.0, 360.0);
  r.start_angle = deg_to_rad(start_deg);
  if (node["optical_offset"])
    r.optical_offset = as_vec3(ctx, node["optical_offset"], "rig.optical_offset", 0.5);
  double tilt_deg = 0.0;
  read_number(ctx, node, path, "tilt_deg", tilt_deg, -10.0, 10.0);
  r.tilt = deg_to_rad(tilt_deg);
  return r;
}

// Newell's normal: robust for any planar polygon, its length twice the area.
Vec3 newell_normal(const std::vector<Vec3>& c) {
  Vec3 n;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3 a = c[i];
    const Vec3 b = c[(i + 1) % c.size()];
    n = n + Vec3{(a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)};
  }
  return n;
}

constexpr double kPlanarTolerance = 1e-3;  // m: corners farther from their plane are an error

std::vector<Vec3> parse_corners(const Context& ctx, const YAML::Node& node,
                                const std::string& key) {
  if (!node.IsSequence() || node.size() < 3)
    ctx.fail(node, key, "expected a list of at least three [x, y, z] (a planar convex polygon)");
  std::vector<Vec3> c;
  for (std::size_t k = 0; k < node.size(); ++k) {
    const Vec3 p = as_vec3(ctx, node[k], key);
    if (!c.empty() && norm(p - c.back()) < 1e-6)
      ctx.fail(node[k], key, "value '" + scalar_text(node[k]) + "' repeats the previous corner");
    c.push_back(p);
  }
  if (norm(c.front() - c.back()) < 1e-6)
    ctx.fail(node[node.size() - 1], key,
             "value '" + scalar_text(node[node.size() - 1]) +
                 "' repeats the first corner (polygons close by themselves)");
  const Vec3 area2 = newell_normal(c);
  if (norm(area2) < 2e-6) ctx.fail(node, key, "value '" + scalar_text(node) + "' has no area");
  // Planarity against the plane of the first three corners that span one, so the message names
  // the corner that leaves it (a best-fit plane would spread one bad corner over all).
  Vec3 plane = normalized(area2);
  for (std::size_t k = 2; k < c.size(); ++k) {
    const Vec3 n3 = cross(c[1] - c[0], c[k] - c[0]);
    if (norm(n3) > 1e-6 * norm(c[1] - c[0]) * norm(c[k] - c[0])) {
      plane = normalized(n3);
      break;
    }
  }
  const Vec3 n = normalized(area2);
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (std::abs(dot(c[k] - c[0], plane)) > kPlanarTolerance)
      ctx.fail(node[k], key,
               "value '" + scalar_text(node[k]) + "' is off the polygon's plane by more than 1 mm");
    const Vec3 e1 = c[(k + 1) % c.size()] - c[k];
    const Vec3 e2 = c[(k + 2) % c.size()] - c[(k + 1) % c.size()];
    if (dot(cross(e1, e2), n) < -1e-9)
      ctx.fail(node[(k + 1) % c.size()], key,
               "value '" + scalar_text(node[(k + 1) % c.size()]) +
                   "' makes the polygon non-convex (split it into convex parts)");
  }
  return c;
}

constexpr std::array<const char*, 6> kBoxFaces = {"floor", "ceiling", "x_min",
                                                  "x_max", "y_min",   "y_max"};

std::vector<std::vector<Vec3>> parse_box(const Context& ctx, const YAML::Node& node,
                                         const std::string& path) {
  require_map(ctx, node, path);
  check_keys(ctx, node, path, {"min", "max", "faces"});
  for (const char* k : {"min", "max"})
    if (!node[k]) ctx.fail(node, join(path, k), "missing");
  const Vec3 lo = as_vec3(ctx, node["min"], join(path, "min"));
  const Vec3 hi = as_vec3(ctx, node["max"], join(path, "max"));
  if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
    ctx.fail(node["max"], join(path, "max"),
             "value '" + scalar_text(node["max"]) + "' must exceed min on every axis");
  std::vector<std::string> names(kBoxFaces.begin(), kBoxFaces.end());
  if (const YAML::Node f = node["faces"]) {
    if (!f.IsSequence() || f.size() == 0)
      ctx.fail(f, join(path, "faces"),
               "expected a list of floor, ceiling, x_min, x_max, y_min, y_max");
    names.clear();
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::string s = scalar_text(f[i]);
      if (std::find(kBoxFaces.begin(), kBoxFaces.end(), s) == kBoxFaces.end())
        ctx.fail(f[i], join(path, "faces"),
                 "value '" + s + "' is not one of floor, ceiling, x_min, x_max, y_min, y_max");
      if (std::find(names.begin(), names.end(), s) != names.end())
        ctx.fail(f[i], join(path, "faces"), "value '" + s + "' is listed twice");
      names.push_back(s);
    }
  }
  std::vector<std::vector<Vec3>> faces;
  for (const std::string& s : names) faces.push_back(box_face(lo, hi, s));
  return faces;
}

std::vector<Object3> parse_objects(const Context& ctx, const YAML::Node& node,
                                   const std::vector<Material>& materials) {
  if (!node.IsSequence() || node.size() == 0) ctx.fail(node, "objects", "expected a list");
  return parse_object_list<Object3>(
      ctx, node, {"id", "material", "corners", "faces", "box"}, materials,
      [&](const YAML::Node& o, const std::string& path, Object3& obj) {
        const int shapes = static_cast<int>(static_cast<bool>(o["corners"])) +
                           static_cast<int>(static_cast<bool>(o["faces"])) +
                           static_cast<int>(static_cast<bool>(o["box"]));
        if (shapes != 1) ctx.fail(o, path, "give exactly one of 'corners', 'faces' or 'box'");
        if (o["corners"]) {
          obj.faces.push_back(parse_corners(ctx, o["corners"], join(path, "corners")));
        } else if (const YAML::Node faces = o["faces"]) {
          if (!faces.IsSequence() || faces.size() == 0)
            ctx.fail(faces, join(path, "faces"), "expected a list of polygons [[x, y, z], ...]");
          for (std::size_t k = 0; k < faces.size(); ++k)
            obj.faces.push_back(
                parse_corners(ctx, faces[k], join(path, "faces[" + std::to_string(k) + "]")));
        } else {
          obj.faces = parse_box(ctx, o["box"], join(path, "box"));
        }
      });
}

Scene3d parse_root(const Context& ctx, const YAML::Node& root, const std::string& source) {
  if (!root.IsMap()) ctx.fail(root, "(root)", "expected a map");
  check_keys(ctx, root, "",
             {"version", "dimensions", "seed", "noise", "scanner", "rig", "materials", "objects",
              "trajectory"});
  read_version(ctx, root);
  const YAML::Node dims = root["dimensions"];
  if (!dims) ctx.fail(root, "dimensions", "missing (3D scenes say 'dimensions: 3')");
  if (scalar_text(dims) != "3")
    ctx.fail(dims, "dimensions", "value '" + scalar_text(dims) + "' unsupported (allowed: 3)");
  for (const char* k : {"materials", "objects", "trajectory"})
    if (!root[k]) ctx.fail(root, k, "missing");
  Scene3d scene;
  scene.source = source;
  read_seed_and_noise(ctx, root, scene.seed, scene.noise);
  if (root["scanner"])
    scene.scanner = parse_scanner(ctx, root["scanner"], ScannerHeight::forbidden);
  if (root["rig"]) scene.rig = parse_rig(ctx, root["rig"]);
  scene.scanner.height_m = scene.rig.mount.z;
  scene.materials = parse_materials(ctx, root["materials"]);
  scene.objects = parse_objects(ctx, root["objects"], scene.materials);
  scene.trajectory = parse_trajectory(ctx, root["trajectory"]);
  return scene;
}

}  // namespace

std::vector<Vec3> box_face(Vec3 lo, Vec3 hi, const std::string& face) {
  if (face == "floor")
    return {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z}};
  if (face == "ceiling")
    return {{lo.x, lo.y, hi.z}, {lo.x, hi.y, hi.z}, {hi.x, hi.y, hi.z}, {hi.x, lo.y, hi.z}};
  if (face == "x_min")
    return {{lo.x, lo.y, lo.z}, {lo.x, hi.y, lo.z}, {lo.x, hi.y, hi.z}, {lo.x, lo.y, hi.z}};
  if (face == "x_max")
    return {{hi.x, lo.y, lo.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {hi.x, hi.y, lo.z}};
  if (face == "y_min")
    return {{lo.x, lo.y, lo.z}, {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, lo.y, lo.z}};
  if (face == "y_max")
    return {{lo.x, hi.y, lo.z}, {hi.x, hi.y, lo.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  throw std::invalid_argument("box_face: unknown face '" + face + "'");
}

Scene3d parse_scene3d(const std::string& yaml_text, const std::string& source_name) {
  const sim::scene_yaml::Context ctx(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << source_name << ':' << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw SceneError(os.str());
  }
  return parse_root(ctx, root, source_name);
}

bool is_scene3d_file(const std::filesystem::path& file) {
  try {
    const YAML::Node root = YAML::LoadFile(file.string());
    return root.IsMap() && root["dimensions"] &&
           sim::scene_yaml::scalar_text(root["dimensions"]) == "3";
  } catch (const YAML::Exception&) {
    return false;
  }
}

Scene3d load_scene3d(const std::filesystem::path& file) {
  return parse_scene3d(sim::scene_yaml::read_scene_file(file), file.string());
}

}  // namespace refmap::sim3d
