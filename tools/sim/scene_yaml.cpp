#include "tools/sim/scene_yaml.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <utility>

namespace refmap::sim::scene_yaml {

void Context::fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
  std::ostringstream os;
  os << source_;
  if (node.IsDefined() && node.Mark().line >= 0) os << ':' << node.Mark().line + 1;
  os << ": key '" << key << "': " << what;
  throw SceneError(os.str());
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

void require_map(const Context& ctx, const YAML::Node& node, const std::string& path) {
  if (!node.IsMap()) ctx.fail(node, path, "expected a map");
}

void check_keys(const Context& ctx, const YAML::Node& map, const std::string& path,
                std::span<const std::string_view> allowed) {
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
    ctx.fail(node, key, "value '" + scalar_text(node) + "' is not a number");
  }
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "value " << scalar_text(node) << " out of range [" << lo << ", " << hi << "]";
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
    ctx.fail(n, join(path, key), "value " + scalar_text(n) + " is not an integer");
  out = static_cast<int>(v);
}

bool as_bool(const Context& ctx, const YAML::Node& node, const std::string& key) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    ctx.fail(node, key, "value '" + scalar_text(node) + "' is not on/off (true/false)");
  }
}

std::vector<double> as_tuple(const Context& ctx, const YAML::Node& node, const std::string& key,
                             std::size_t n, const char* shape, double limit) {
  if (!node.IsSequence() || node.size() != n)
    ctx.fail(node, key, "value '" + scalar_text(node) + "' is not " + shape);
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) v.push_back(as_number(ctx, node[i], key, -limit, limit));
  return v;
}

void read_version(const Context& ctx, const YAML::Node& root) {
  const YAML::Node version = root["version"];
  if (!version) ctx.fail(root, "version", "missing (this loader reads version 1)");
  if (scalar_text(version) != "1")
    ctx.fail(version, "version", "value '" + scalar_text(version) + "' unsupported (allowed: 1)");
}

void read_seed_and_noise(const Context& ctx, const YAML::Node& root, std::uint64_t& seed,
                         bool& noise) {
  if (const YAML::Node s = root["seed"]) {
    try {
      seed = s.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      ctx.fail(s, "seed", "value '" + scalar_text(s) + "' is not in [0, 2^64-1]");
    }
  }
  if (root["noise"]) noise = as_bool(ctx, root["noise"], "noise");
}

namespace {

MaterialKind parse_kind(const Context& ctx, const YAML::Node& node, const std::string& key) {
  const std::string s = node ? scalar_text(node) : std::string();
  for (MaterialKind k :
       {MaterialKind::diffuse, MaterialKind::mirror, MaterialKind::glass, MaterialKind::metal})
    if (s == to_string(k)) return k;
  ctx.fail(node, key, "value '" + s + "' is not one of diffuse, mirror, glass, metal");
}

Material parse_material(const Context& ctx, const std::string& name, const YAML::Node& node,
                        const std::string& path) {
  require_map(ctx, node, path);
  const MaterialKind kind = parse_kind(ctx, node["kind"], join(path, "kind"));
  Material m = default_material(kind);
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

// `height` first: 3D allows the rest.
constexpr std::array<std::string_view, 21> kScannerKeys = {
    "height",          "range_noise",         "intensity_noise",   "min_range",
    "max_range",       "amin",                "amax",              "ares",
    "afrt",            "scan_period",         "echo_separation",   "max_echoes",
    "max_bounces",     "beam_divergence_deg", "mixed_probability", "reference_intensity",
    "min_intensity",   "self_radius",         "self_albedo",       "intensity_range_exponent",
    "intensity_scale"};

}  // namespace

ScannerConfig parse_scanner(const Context& ctx, const YAML::Node& node, ScannerHeight height) {
  const std::string path = "scanner";
  ScannerConfig s;
  require_map(ctx, node, path);
  std::span<const std::string_view> allowed(kScannerKeys);
  if (height == ScannerHeight::forbidden) {
    if (node["height"])
      ctx.fail(node["height"], "scanner.height",
               "not used in 3D: the height is rig.mount's z (the rotation axis)");
    allowed = allowed.subspan(1);
  }
  check_keys(ctx, node, path, allowed);
  if (height == ScannerHeight::allowed)
    read_number(ctx, node, path, "height", s.height_m, -100.0, 100.0);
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
  read_number(ctx, node, path, "intensity_range_exponent", s.intensity_range_exponent, 0.0, 4.0);
  read_number(ctx, node, path, "intensity_scale", s.intensity_scale, 1e-3, 1e3);
  read_number(ctx, node, path, "self_radius", s.self_radius_m, 0.0, 2.0);
  read_number(ctx, node, path, "self_albedo", s.self_albedo, 0.0, 10.0);
  return s;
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
    std::vector<TimedPose> out;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto v = as_tuple(ctx, poses[i], join(path, "poses"), 4, "[t, x, y, yaw_deg]");
      if (!out.empty() && !(v[0] > out.back().t))
        ctx.fail(poses[i], join(path, "poses"),
                 "value '" + scalar_text(poses[i]) + "': times must increase strictly");
      out.push_back({v[0], {v[1], v[2], wrap_angle(deg_to_rad(v[3]))}});
    }
    return Trajectory(std::move(out));
  }
  double speed = 0.3;
  double turn_rate_deg = 30.0;
  read_number(ctx, node, path, "speed", speed, 1e-3, 10.0);
  read_number(ctx, node, path, "turn_rate", turn_rate_deg, 1e-3, 3600.0);
  if (!wps.IsSequence() || wps.size() == 0)
    ctx.fail(wps, join(path, "waypoints"), "expected a list of [x, y, yaw_deg]");
  std::vector<Waypoint> list;
  for (std::size_t i = 0; i < wps.size(); ++i) {
    const auto v = as_tuple(ctx, wps[i], join(path, "waypoints"), 3, "[x, y, yaw_deg]");
    list.push_back({{v[0], v[1], wrap_angle(deg_to_rad(v[2]))}});
  }
  return Trajectory(time_waypoints(list, speed, deg_to_rad(turn_rate_deg)));
}

std::size_t read_material_index(const Context& ctx, const YAML::Node& object,
                                const std::string& path, const std::vector<Material>& materials) {
  const YAML::Node mat = object["material"];
  const std::string name = mat ? scalar_text(mat) : std::string();
  const auto it = std::find_if(materials.begin(), materials.end(),
                               [&](const Material& m) { return m.name == name; });
  if (it == materials.end())
    ctx.fail(mat ? mat : object, join(path, "material"),
             "value '" + name + "' is not a material defined under 'materials'");
  return static_cast<std::size_t>(it - materials.begin());
}

std::string read_scene_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError(file.string() + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace refmap::sim::scene_yaml
