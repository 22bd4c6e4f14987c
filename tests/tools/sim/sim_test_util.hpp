// Tiny synthetic worlds for the simulator tests.
#pragma once

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "tools/sim/scene.hpp"

namespace refmap::sim::testing {

// One material of each kind with its defaults, named paper, mirror, glass, metal.
inline std::vector<Material> one_material_of_each_kind() {
  std::vector<Material> out;
  for (auto [name, kind] :
       {std::pair{"paper", MaterialKind::diffuse}, std::pair{"mirror", MaterialKind::mirror},
        std::pair{"glass", MaterialKind::glass}, std::pair{"metal", MaterialKind::metal}}) {
    Material m = default_material(kind);
    m.name = name;
    out.push_back(m);
  }
  return out;
}

// Index of a material by name in a 2D or 3D scene (0 if absent).
template <class SceneT>
std::size_t material_index(const SceneT& s, const std::string& name) {
  for (std::size_t i = 0; i < s.materials.size(); ++i)
    if (s.materials[i].name == name) return i;
  return 0;
}

// A scene with noise off, the standard scanner, one material of each kind and a scanner standing at
// the origin looking along +x (unless poses are given).
inline Scene tiny_scene(std::vector<TimedPose> poses = {{0.0, {0.0, 0.0, 0.0}}}) {
  Scene s;
  s.source = "tiny";
  s.noise = false;
  s.seed = 7;
  s.materials = one_material_of_each_kind();
  s.trajectory = Trajectory(std::move(poses));
  return s;
}

inline void add_object(Scene& s, const std::string& id, const std::string& material,
                       std::initializer_list<Vec2> points) {
  Object o;
  o.id = id;
  o.material = material_index(s, material);
  o.points = points;
  s.objects.push_back(o);
}

}  // namespace refmap::sim::testing
