#include "tools/sim/world3d/scene3d.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace refmap::sim3d {

namespace {

using sim::deg_to_rad;

// The 2D loader's checks live in its own translation unit; these follow the same rules and
// message shape: "file:line: key 'a.b.c': what".
class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& key,
                         const std::string& what) const {
    std::ostringstream os;
    os << source_;
    if (node.IsDefined() && node.Mark().line >= 0) os << ':' << node.Mark().line + 1;
    os << ": key '" << key << "': " << what;
    throw SceneError(os.str());
  }

 private:
  std::string source_;
};

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string text_of(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

void require_map(const Context& ctx, const YAML::Node& node, const std::string& path) {
  if (!node.IsMap()) ctx.fail(node, path, "expected a map");
}

void check_keys(const Context& ctx, const YAML::Node& map, const std::string& path,
                std::initializer_list<std::string_view> allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    ctx.fail(kv.first, join(path, key), "unknown key (allowed here: " + list + ")");
  }
}

double as_number(const Context& ctx, const YAML::Node& node, const std::string& key, double lo,
                 double hi) {
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    ctx.fail(node, key, "value '" + text_of(node) + "' is not a number");
  }
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "value " << text_of(node) << " out of range [" << lo << ", " << hi << "]";
    ctx.fail(node, key, os.str());
  }
  return v;
}

void read_number(const Context& ctx, const YAML::Node& map, const std::string& path,
                 const char* key, double& out, double lo, double hi) {
  if (const YAML::Node n = map[key]) out = as_number(ctx, n, join(path, key), lo, hi);
}

void read_int(const Context& ctx, const YAML::Node& map, const std::string& path, const char* key,
              int& out, int lo, int hi) {
  const YAML::Node n = map[key];
  if (!n) return;
  const double v = as_number(ctx, n, join(path, key), lo, hi);
  if (v != static_cast<double>(static_cast<int>(v)))
    ctx.fail(n, join(path, key), "value " + text_of(n) + " is not an integer");
  out = static_cast<int>(v);
}

bool as_bool(const Context& ctx, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    ctx.fail(node, key, "value '" + text_of(node) + "' is not on/off (true/false)");
  }
}

std::vector<double> as_tuple(const Context& ctx, const YAML::Node& node, const std::string& key,
                             std::size_t n, const char* shape, double limit = 1e6) {
  if (!node.IsSequence() || node.size() != n)
    ctx.fail(node, key, "value '" + text_of(node) + "' is not " + shape);
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) v.push_back(as_number(ctx, node[i], key, -limit, limit));
  return v;
}

Vec3 as_vec3(const Context& ctx, const YAML::Node& node, const std::string& key,
             double limit = 1e6) {
  const auto v = as_tuple(ctx, node, key, 3, "[x, y, z]", limit);
  return {v[0], v[1], v[2]};
}

MaterialKind parse_kind(const Context& ctx, const YAML::Node& node, const std::string& key) {
  const std::string s = node ? text_of(node) : std::string();
  for (MaterialKind k :
       {MaterialKind::diffuse, MaterialKind::mirror, MaterialKind::glass, MaterialKind::metal})
    if (s == sim::to_string(k)) return k;
  ctx.fail(node, key, "value '" + s + "' is not one of diffuse, mirror, glass, metal");
}

// The 2D material rules (docs/scene-format.md, "materials").
Material parse_material(const Context& ctx, const std::string& name, const YAML::Node& node,
                        const std::string& path) {
  require_map(ctx, node, path);
  const MaterialKind kind = parse_kind(ctx, node["kind"], join(path, "kind"));
  Material m = sim::default_material(kind);
  m.name = name;
  if (kind == MaterialKind::diffuse) {
    check_keys(ctx, node, path, {"kind", "albedo", "exponent", "intensity_noise"});
    read_number(ctx, node, path, "albedo", m.peak, 0.0, 10.0);
  } else {
    if (kind == MaterialKind::glass)
      check_keys(ctx, node, path,
                 {"kind", "peak", "exponent", "echo_window_deg", "echo_probability",
                  "transmittance", "intensity_noise"});
    else
      check_keys(ctx, node, path,
                 {"kind", "peak", "exponent", "echo_window_deg", "echo_probability", "reflectance",
                  "intensity_noise"});
    read_number(ctx, node, path, "peak", m.peak, 0.0, 10.0);
    read_number(ctx, node, path, "echo_window_deg", m.echo_window_deg, 0.0, 90.0);
    read_number(ctx, node, path, "echo_probability", m.echo_probability, 0.0, 1.0);
    read_number(ctx, node, path, "reflectance", m.reflectance, 0.0, 1.0);
    read_number(ctx, node, path, "transmittance", m.transmittance, 0.0, 1.0);
  }
  read_number(ctx, node, path, "exponent", m.exponent, 0.0, 1e5);
  read_number(ctx, node, path, "intensity_noise", m.intensity_noise, 0.0, 1.0);
  return m;
}

// The 2D scanner keys without `height` (the rig's mount gives it).
ScannerConfig parse_scanner(const Context& ctx, const YAML::Node& node) {
  const std::string path = "scanner";
  ScannerConfig s;
  require_map(ctx, node, path);
  if (node["height"])
    ctx.fail(node["height"], "scanner.height",
             "not used in 3D: the height is rig.mount's z (the rotation axis)");
  check_keys(
      ctx, node, path,
      {"range_noise", "intensity_noise", "min_range", "max_range", "amin", "amax", "ares", "afrt",
       "scan_period", "echo_separation", "max_echoes", "max_bounces", "beam_divergence_deg",
       "mixed_probability", "reference_intensity", "min_intensity", "self_radius", "self_albedo"});
  read_number(ctx, node, path, "range_noise", s.range_noise_m, 0.0, 1.0);
  read_number(ctx, node, path, "intensity_noise", s.intensity_noise, 0.0, 1.0);
  read_number(ctx, node, path, "min_range", s.min_range_m, 0.023, 60.0);
  read_number(ctx, node, path, "max_range", s.max_range_m, s.min_range_m, 60.0);
  read_int(ctx, node, path, "ares", s.ares, 4, 1 << 16);
  read_int(ctx, node, path, "amin", s.amin, 0, s.ares - 1);
  read_int(ctx, node, path, "amax", s.amax, s.amin, s.ares - 1);
  read_int(ctx, node, path, "afrt", s.afrt, 0, s.ares - 1);
  read_number(ctx, node, path, "scan_period", s.scan_period_s, 1e-3, 10.0);
  read_number(ctx, node, path, "echo_separation", s.echo_separation_m, 0.0, 10.0);
  read_int(ctx, node, path, "max_echoes", s.max_echoes, 1, 3);
  read_int(ctx, node, path, "max_bounces", s.max_bounces, 0, 16);
  read_number(ctx, node, path, "beam_divergence_deg", s.beam_divergence_deg, 0.0, 5.0);
  read_number(ctx, node, path, "mixed_probability", s.mixed_probability, 0.0, 1.0);
  read_number(ctx, node, path, "reference_intensity", s.reference_intensity, 0.0, 262143.0);
  read_number(ctx, node, path, "min_intensity", s.min_intensity, 0.0, 262143.0);
  read_number(ctx, node, path, "self_radius", s.self_radius_m, 0.0, 2.0);
  read_number(ctx, node, path, "self_albedo", s.self_albedo, 0.0, 10.0);
  return s;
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

std::vector<Material> parse_materials(const Context& ctx, const YAML::Node& node) {
  require_map(ctx, node, "materials");
  std::vector<Material> out;
  for (const auto& kv : node) {
    const std::string name = kv.first.Scalar();
    out.push_back(parse_material(ctx, name, kv.second, join("materials", name)));
  }
  if (out.empty()) ctx.fail(node, "materials", "at least one material is needed");
  return out;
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
      ctx.fail(node[k], key, "value '" + text_of(node[k]) + "' repeats the previous corner");
    c.push_back(p);
  }
  if (norm(c.front() - c.back()) < 1e-6)
    ctx.fail(node[node.size() - 1], key,
             "value '" + text_of(node[node.size() - 1]) +
                 "' repeats the first corner (polygons close by themselves)");
  const Vec3 area2 = newell_normal(c);
  if (norm(area2) < 2e-6) ctx.fail(node, key, "value '" + text_of(node) + "' has no area");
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
               "value '" + text_of(node[k]) + "' is off the polygon's plane by more than 1 mm");
    const Vec3 e1 = c[(k + 1) % c.size()] - c[k];
    const Vec3 e2 = c[(k + 2) % c.size()] - c[(k + 1) % c.size()];
    if (dot(cross(e1, e2), n) < -1e-9)
      ctx.fail(node[(k + 1) % c.size()], key,
               "value '" + text_of(node[(k + 1) % c.size()]) +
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
             "value '" + text_of(node["max"]) + "' must exceed min on every axis");
  std::vector<std::string> names(kBoxFaces.begin(), kBoxFaces.end());
  if (const YAML::Node f = node["faces"]) {
    if (!f.IsSequence() || f.size() == 0)
      ctx.fail(f, join(path, "faces"),
               "expected a list of floor, ceiling, x_min, x_max, y_min, y_max");
    names.clear();
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::string s = text_of(f[i]);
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
  std::vector<Object3> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const YAML::Node o = node[i];
    const std::string path = "objects[" + std::to_string(i) + "]";
    require_map(ctx, o, path);
    check_keys(ctx, o, path, {"id", "material", "corners", "faces", "box"});
    Object3 obj;
    if (!o["id"]) ctx.fail(o, join(path, "id"), "missing");
    obj.id = text_of(o["id"]);
    for (const Object3& prev : out)
      if (prev.id == obj.id) ctx.fail(o["id"], join(path, "id"), "duplicate id '" + obj.id + "'");
    const YAML::Node mat = o["material"];
    const std::string mat_name = mat ? text_of(mat) : std::string();
    const auto it = std::find_if(materials.begin(), materials.end(),
                                 [&](const Material& m) { return m.name == mat_name; });
    if (it == materials.end())
      ctx.fail(mat ? mat : o, join(path, "material"),
               "value '" + mat_name + "' is not a material defined under 'materials'");
    obj.material = static_cast<std::size_t>(it - materials.begin());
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
    out.push_back(std::move(obj));
  }
  return out;
}

// The 2D trajectory rules (docs/scene-format.md, "trajectory").
Trajectory parse_trajectory(const Context& ctx, const YAML::Node& node) {
  const std::string path = "trajectory";
  require_map(ctx, node, path);
  check_keys(ctx, node, path, {"waypoints", "poses", "speed", "turn_rate"});
  const YAML::Node wps = node["waypoints"];
  const YAML::Node poses = node["poses"];
  if (static_cast<bool>(wps) == static_cast<bool>(poses))
    ctx.fail(node, path, "give exactly one of 'waypoints' or 'poses'");
  if (poses) {
    for (const char* k : {"speed", "turn_rate"})
      if (node[k]) ctx.fail(node[k], join(path, k), "only applies to 'waypoints'");
    if (!poses.IsSequence() || poses.size() == 0)
      ctx.fail(poses, join(path, "poses"), "expected a list of [t, x, y, yaw_deg]");
    std::vector<sim::TimedPose> out;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto v = as_tuple(ctx, poses[i], join(path, "poses"), 4, "[t, x, y, yaw_deg]");
      if (!out.empty() && !(v[0] > out.back().t))
        ctx.fail(poses[i], join(path, "poses"),
                 "value '" + text_of(poses[i]) + "': times must increase strictly");
      out.push_back({v[0], {v[1], v[2], sim::wrap_angle(deg_to_rad(v[3]))}});
    }
    return Trajectory(std::move(out));
  }
  double speed = 0.3;
  double turn_rate_deg = 30.0;
  read_number(ctx, node, path, "speed", speed, 1e-3, 10.0);
  read_number(ctx, node, path, "turn_rate", turn_rate_deg, 1e-3, 3600.0);
  if (!wps.IsSequence() || wps.size() == 0)
    ctx.fail(wps, join(path, "waypoints"), "expected a list of [x, y, yaw_deg]");
  std::vector<sim::Waypoint> list;
  for (std::size_t i = 0; i < wps.size(); ++i) {
    const auto v = as_tuple(ctx, wps[i], join(path, "waypoints"), 3, "[x, y, yaw_deg]");
    list.push_back({{v[0], v[1], sim::wrap_angle(deg_to_rad(v[2]))}});
  }
  return Trajectory(sim::time_waypoints(list, speed, deg_to_rad(turn_rate_deg)));
}

Scene3d parse_root(const Context& ctx, const YAML::Node& root, const std::string& source) {
  if (!root.IsMap()) ctx.fail(root, "(root)", "expected a map");
  check_keys(ctx, root, "",
             {"version", "dimensions", "seed", "noise", "scanner", "rig", "materials", "objects",
              "trajectory"});
  const YAML::Node version = root["version"];
  if (!version) ctx.fail(root, "version", "missing (this loader reads version 1)");
  if (text_of(version) != "1")
    ctx.fail(version, "version", "value '" + text_of(version) + "' unsupported (allowed: 1)");
  const YAML::Node dims = root["dimensions"];
  if (!dims) ctx.fail(root, "dimensions", "missing (3D scenes say 'dimensions: 3')");
  if (text_of(dims) != "3")
    ctx.fail(dims, "dimensions", "value '" + text_of(dims) + "' unsupported (allowed: 3)");
  for (const char* k : {"materials", "objects", "trajectory"})
    if (!root[k]) ctx.fail(root, k, "missing");
  Scene3d scene;
  scene.source = source;
  if (const YAML::Node seed = root["seed"]) {
    try {
      scene.seed = seed.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      ctx.fail(seed, "seed", "value '" + text_of(seed) + "' is not in [0, 2^64-1]");
    }
  }
  if (root["noise"]) scene.noise = as_bool(ctx, root["noise"], "noise");
  if (root["scanner"]) scene.scanner = parse_scanner(ctx, root["scanner"]);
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
  const Context ctx(source_name);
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
    return root.IsMap() && root["dimensions"] && text_of(root["dimensions"]) == "3";
  } catch (const YAML::Exception&) {
    return false;
  }
}

Scene3d load_scene3d(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError(file.string() + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene3d(text.str(), file.string());
}

}  // namespace refmap::sim3d
