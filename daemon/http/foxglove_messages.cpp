#include "daemon/http/foxglove_messages.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "daemon/http/api_json.hpp"
#include "daemon/http/map_encoding.hpp"

namespace refmap::daemon::http::foxglove {

static_assert(
    std::endian::native == std::endian::little,
    "Foxglove's packed fields are little-endian; the cloud encoders copy floats as they are");

namespace {

using nlohmann::json;

// foxglove.NumericType
constexpr int kUint8 = 1, kInt8 = 2, kFloat32 = 7;

json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
json yaw_quaternion(double yaw) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2.0)}, {"w", std::cos(yaw / 2.0)}};
}
json pose(double x, double y, double yaw) {
  return {{"position", vec3(x, y, 0.0)}, {"orientation", yaw_quaternion(yaw)}};
}
json identity_pose() { return pose(0.0, 0.0, 0.0); }
json field(std::string_view name, int offset, int type) {
  return {{"name", name}, {"offset", offset}, {"type", type}};
}
json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

// Mirror red, glass cyan, anything else grey: the colours the live page uses too.
json kind_color(std::string_view kind) {
  if (kind == "mirror") return color(0.9, 0.1, 0.1, 1.0);
  if (kind == "glass") return color(0.0, 0.75, 0.9, 1.0);
  return color(0.6, 0.6, 0.6, 1.0);
}

std::string as_text(const json& value) {
  return value.is_string() ? value.get<std::string>() : dump(value);
}

json metadata_of(const json& object, std::initializer_list<const char*> keys) {
  json list = json::array();
  for (const char* key : keys) {
    if (object.contains(key)) list.push_back({{"key", key}, {"value", as_text(object[key])}});
  }
  if (const auto votes = object.find("votes"); votes != object.end() && votes->is_object()) {
    for (const auto& [name, vote] : votes->items()) {
      list.push_back({{"key", "vote." + name},
                      {"value", vote.is_object() && vote.contains("vote") ? as_text(vote["vote"])
                                                                          : as_text(vote)}});
      if (vote.is_object() && vote.contains("value")) {
        list.push_back({{"key", "vote." + name + ".value"}, {"value", as_text(vote["value"])}});
      }
    }
  }
  return list;
}

json entity(const json& time, std::string id, json metadata) {
  return {{"timestamp", time},          {"frame_id", kMapFrame},  {"id", std::move(id)},
          {"lifetime", time_json(0)},   {"frame_locked", false},  {"metadata", std::move(metadata)},
          {"arrows", json::array()},    {"cubes", json::array()}, {"spheres", json::array()},
          {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()},     {"models", json::array()}};
}

json line(int type, json points, const json& rgba, double thickness) {
  return {{"type", type},
          {"pose", identity_pose()},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", std::move(points)},
          {"color", rgba},
          {"colors", json::array()},
          {"indices", json::array()}};
}

json text(double x, double y, double z, std::string label, const json& rgba) {
  json at = pose(x, y, 0.0);
  at["position"]["z"] = z;
  return {{"pose", std::move(at)},   {"billboard", true}, {"font_size", 14.0},
          {"scale_invariant", true}, {"color", rgba},     {"text", std::move(label)}};
}

std::string fixed(double value, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

// 2D objects: {"id", "kind", "a": [x, y], "b": [x, y], "length_m", ...}
void add_objects2d(const json& objects, const json& time, json& entities) {
  constexpr double kLineWidth = 0.05;  // m: two map cells, visible over the walls it lies on
  for (const json& o : objects) {
    if (!o.contains("a") || !o.contains("b")) continue;
    const std::string kind = o.value("kind", std::string("unknown"));
    const double ax = o["a"][0].get<double>(), ay = o["a"][1].get<double>();
    const double bx = o["b"][0].get<double>(), by = o["b"][1].get<double>();
    const double length =
        o.contains("length_m") ? o["length_m"].get<double>() : std::hypot(bx - ax, by - ay);
    json e = entity(time, "object-" + as_text(o.value("id", json(0))),
                    metadata_of(o, {"id", "kind", "confidence", "length_m", "supporting_scans"}));
    const json rgba = kind_color(kind);
    e["lines"].push_back(
        line(/*LINE_STRIP*/ 0, {vec3(ax, ay, 0.0), vec3(bx, by, 0.0)}, rgba, kLineWidth));
    e["texts"].push_back(
        text((ax + bx) / 2.0, (ay + by) / 2.0, 0.0, kind + " " + fixed(length, 2) + " m", rgba));
    entities.push_back(std::move(e));
  }
}

// 3D objects: {"id", "kind", "corners": [[x, y, z] x 4], "width_m", "height_m", ...}
void add_objects3d(const json& objects, const json& time, json& entities) {
  constexpr double kLineWidth = 0.03;
  for (const json& o : objects) {
    if (!o.contains("corners")) continue;
    const std::string kind = o.value("kind", std::string("unknown"));
    json corners = json::array();
    double cx = 0.0, cy = 0.0, cz = 0.0;
    for (const json& c : o["corners"]) {
      corners.push_back(vec3(c[0].get<double>(), c[1].get<double>(), c[2].get<double>()));
      cx += c[0].get<double>() / 4.0;
      cy += c[1].get<double>() / 4.0;
      cz += c[2].get<double>() / 4.0;
    }
    json e =
        entity(time, "object3d-" + as_text(o.value("id", json(0))),
               metadata_of(o, {"id", "kind", "confidence", "width_m", "height_m", "sweeps_seen"}));
    const json rgba = kind_color(kind);
    e["lines"].push_back(line(/*LINE_LOOP*/ 1, std::move(corners), rgba, kLineWidth));
    json label = text(cx, cy, cz,
                      kind + " " + fixed(o.value("width_m", 0.0), 2) + " x " +
                          fixed(o.value("height_m", 0.0), 2) + " m",
                      rgba);
    e["texts"].push_back(std::move(label));
    entities.push_back(std::move(e));
  }
}

template <typename Point, typename Fill>
std::string packed_cloud(std::span<const Point> points, int stride, json fields,
                         std::int64_t time_ns, Fill&& fill) {
  std::string bytes(points.size() * static_cast<std::size_t>(stride), '\0');
  for (std::size_t i = 0; i < points.size(); ++i)
    fill(points[i], bytes.data() + i * static_cast<std::size_t>(stride));
  return dump({{"timestamp", time_json(time_ns)},
               {"frame_id", kMapFrame},
               {"pose", identity_pose()},
               {"point_stride", stride},
               {"fields", std::move(fields)},
               {"data", base64(bytes)}});
}

void put_float(char* at, float value) { std::memcpy(at, &value, sizeof value); }

}  // namespace

json time_json(std::int64_t time_ns) {
  const std::int64_t t = std::max<std::int64_t>(time_ns, 0);
  return {{"sec", t / 1'000'000'000}, {"nsec", t % 1'000'000'000}};
}

std::string grid_message(const slam::OccupancyGrid& grid, std::int64_t time_ns) {
  std::string cells(grid.cells.size(), '\0');
  for (std::size_t i = 0; i < grid.cells.size(); ++i) {
    const slam::Occupancy c = grid.cells[i];
    cells[i] = static_cast<char>(c == slam::Occupancy::kFree       ? kGridFree
                                 : c == slam::Occupancy::kOccupied ? kGridOccupied
                                                                   : kGridUnknown);
  }
  return dump({{"timestamp", time_json(time_ns)},
               {"frame_id", kMapFrame},
               {"pose", pose(grid.origin.x(), grid.origin.y(), 0.0)},
               {"column_count", grid.width},
               {"cell_size", {{"x", grid.resolution}, {"y", grid.resolution}}},
               {"row_stride", grid.width},
               {"cell_stride", 1},
               {"fields", json::array({field("occupancy", 0, kInt8)})},
               {"data", base64(cells)}});
}

std::string laser_scan_message(const pipeline::MaskedScan& scan, int echo, std::int64_t time_ns) {
  const auto beams = static_cast<std::size_t>(std::max(scan.beam_count, 0));
  std::vector<float> ranges(beams, 0.0f), intensities(beams, 0.0f);
  for (std::size_t b = 0; b < beams; ++b) {
    for (int k = 0; k < scan.echo_count[b]; ++k) {
      const pipeline::MaskedEcho& e = scan.echoes[b][static_cast<std::size_t>(k)];
      if (e.source_echo != echo) continue;
      ranges[b] = e.range_m;
      intensities[b] = e.intensity;
    }
  }
  const double end = scan.angle_min_rad +
                     static_cast<double>(beams > 0 ? beams - 1 : 0) * scan.angle_increment_rad;
  return dump({{"timestamp", time_json(time_ns)},
               {"frame_id", kLaserFrame},
               {"pose", identity_pose()},
               {"start_angle", scan.angle_min_rad},
               {"end_angle", end},
               {"ranges", ranges},
               {"intensities", intensities}});
}

std::string robot_transform_message(const slam::Pose2& p, std::int64_t time_ns) {
  return dump({{"timestamp", time_json(time_ns)},
               {"parent_frame_id", kMapFrame},
               {"child_frame_id", kBaseFrame},
               {"translation", vec3(p.x, p.y, 0.0)},
               {"rotation", yaw_quaternion(p.yaw)}});
}

std::string laser_transform_message(std::int64_t time_ns) {
  return dump({{"timestamp", time_json(time_ns)},
               {"parent_frame_id", kBaseFrame},
               {"child_frame_id", kLaserFrame},
               {"translation", vec3(0.0, 0.0, 0.0)},
               {"rotation", yaw_quaternion(0.0)}});
}

std::string trajectory_message(std::span<const slam::Pose2> poses, std::int64_t time_ns) {
  json list = json::array();
  for (const slam::Pose2& p : poses) list.push_back(pose(p.x, p.y, p.yaw));
  return dump(
      {{"timestamp", time_json(time_ns)}, {"frame_id", kMapFrame}, {"poses", std::move(list)}});
}

std::string scene_update_message(const json& objects, std::int64_t time_ns) {
  const json time = time_json(time_ns);
  json entities = json::array();
  if (objects.is_object()) {
    if (const auto o = objects.find("objects"); o != objects.end() && o->is_array()) {
      add_objects2d(*o, time, entities);
    }
    if (const auto o = objects.find("objects3d"); o != objects.end() && o->is_array()) {
      add_objects3d(*o, time, entities);
    }
  }
  return dump({{"deletions", json::array({{{"timestamp", time}, {"type", /*ALL*/ 1}, {"id", ""}}})},
               {"entities", std::move(entities)}});
}

std::string cloud_message(std::span<const Eigen::Vector3f> points, std::int64_t time_ns) {
  return packed_cloud(
      points, 12,
      json::array({field("x", 0, kFloat32), field("y", 4, kFloat32), field("z", 8, kFloat32)}),
      time_ns, [](const Eigen::Vector3f& p, char* at) {
        put_float(at, p.x());
        put_float(at + 4, p.y());
        put_float(at + 8, p.z());
      });
}

std::string sweep_message(std::span<const pipeline::CloudPoint3> points, std::int64_t time_ns) {
  return packed_cloud(
      points, 17,
      json::array({field("x", 0, kFloat32), field("y", 4, kFloat32), field("z", 8, kFloat32),
                   field("intensity", 12, kFloat32), field("label", 16, kUint8)}),
      time_ns, [](const pipeline::CloudPoint3& p, char* at) {
        put_float(at, p.x);
        put_float(at + 4, p.y);
        put_float(at + 8, p.z);
        put_float(at + 12, p.intensity);
        at[16] = static_cast<char>(p.label);
      });
}

}  // namespace refmap::daemon::http::foxglove
