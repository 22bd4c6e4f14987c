// The YAML reading rules the 2D and 3D scene loaders share (docs/scene-format.md): checked keys,
// numbers in range, messages "file:line: key 'a.b.c': what", and the parsers of the sections
// both formats have (materials, scanner, trajectory, seed/noise). Internal to tools/sim.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tools/sim/scene.hpp"
#include "tools/sim/trajectory.hpp"

namespace refmap::sim::scene_yaml {

// Names the file in every message; the node's line is added when it has one.
class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key,
                         const std::string& what) const;

 private:
  std::string source_;
};

std::string join(const std::string& parent, const std::string& key);
// The node as written: a scalar's text, anything else in flow style.
std::string scalar_text(const YAML::Node& node);
void require_map(const Context& ctx, const YAML::Node& node, const std::string& path);

// Every key of a map must be one of `allowed` (unknown keys are fatal: style.md).
void check_keys(const Context& ctx, const YAML::Node& map, const std::string& path,
                std::span<const std::string_view> allowed);
inline void check_keys(const Context& ctx, const YAML::Node& map, const std::string& path,
                       std::initializer_list<std::string_view> allowed) {
  check_keys(ctx, map, path, std::span<const std::string_view>(allowed.begin(), allowed.size()));
}

double as_number(const Context& ctx, const YAML::Node& node, const std::string& key, double lo,
                 double hi);
// Sets `out` only when the key is present.
void read_number(const Context& ctx, const YAML::Node& map, const std::string& path,
                 const char* key, double& out, double lo, double hi);
void read_int(const Context& ctx, const YAML::Node& map, const std::string& path, const char* key,
              int& out, int lo, int hi);
bool as_bool(const Context& ctx, const YAML::Node& node, const std::string& key);
// A flow sequence of exactly n numbers within +-limit, e.g. [x, y]; `shape` names it.
std::vector<double> as_tuple(const Context& ctx, const YAML::Node& node, const std::string& key,
                             std::size_t n, const char* shape, double limit = 1e6);

// `version: 1` (required); `seed`, `noise` (optional, left as they are when absent).
void read_version(const Context& ctx, const YAML::Node& root);
void read_seed_and_noise(const Context& ctx, const YAML::Node& root, std::uint64_t& seed,
                         bool& noise);

// The section parsers of docs/scene-format.md.
enum class ScannerHeight : std::uint8_t {
  allowed,    // 2D: the scan plane's height
  forbidden,  // 3D: the rig's mount gives the height; the key is an error naming rig.mount
};
ScannerConfig parse_scanner(const Context& ctx, const YAML::Node& node, ScannerHeight height);
std::vector<Material> parse_materials(const Context& ctx, const YAML::Node& node);
Trajectory parse_trajectory(const Context& ctx, const YAML::Node& node);

// The index of the object's `material` among `materials`.
std::size_t read_material_index(const Context& ctx, const YAML::Node& object,
                                const std::string& path, const std::vector<Material>& materials);

// The entries of an `objects` list: maps with only `keys`, a unique `id` and a `material`
// defined under `materials`; read_shape(node, path, object) reads the rest.
template <class ObjectT, class ReadShape>
std::vector<ObjectT> parse_object_list(const Context& ctx, const YAML::Node& list,
                                       std::initializer_list<std::string_view> keys,
                                       const std::vector<Material>& materials,
                                       const ReadShape& read_shape) {
  std::vector<ObjectT> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node o = list[i];
    const std::string path = "objects[" + std::to_string(i) + "]";
    require_map(ctx, o, path);
    check_keys(ctx, o, path, keys);
    ObjectT obj;
    if (!o["id"]) ctx.fail(o, join(path, "id"), "missing");
    obj.id = scalar_text(o["id"]);
    for (const ObjectT& prev : out)
      if (prev.id == obj.id) ctx.fail(o["id"], join(path, "id"), "duplicate id '" + obj.id + "'");
    obj.material = read_material_index(ctx, o, path, materials);
    read_shape(o, path, obj);
    out.push_back(std::move(obj));
  }
  return out;
}

// The whole file as text; SceneError if it cannot be opened.
std::string read_scene_file(const std::filesystem::path& file);

}  // namespace refmap::sim::scene_yaml
