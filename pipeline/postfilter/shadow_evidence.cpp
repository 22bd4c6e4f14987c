#include "pipeline/postfilter/shadow_evidence.hpp"

#include <algorithm>

#include "slam/reflection.hpp"

namespace refmap::pipeline::postfilter {

namespace {

// The sight line from -> to crossed the object before reaching it (more than epsilon before
// its end: a point on the object's line is a hit on it, not a beam through it).
bool crosses(const Eigen::Vector2f& from, const Eigen::Vector2f& to, const ReflectiveObject& o,
             const ShadowEvidenceOptions& options) {
  const Eigen::Vector2f d = to - from;
  const float length = d.norm();
  if (!(length > options.plane_epsilon_m)) return false;
  const auto c = slam::beam_crossing(from, d, o.a, o.b, length, options.segment_margin_m);
  return c && c->range < length - options.plane_epsilon_m;
}

}  // namespace

std::shared_ptr<const slam::DirectEvidence> direct_evidence(
    std::span<const ValidCellViews> cells, std::span<const ReflectiveObject> objects,
    const ShadowEvidenceOptions& options) {
  auto out = std::make_shared<slam::DirectEvidence>();
  out->surface_cell_m = options.cell_m;
  std::vector<const ReflectiveObject*> decided;
  for (const ReflectiveObject& o : objects) {
    if (o.kind != ObjectKind::kUnknown) decided.push_back(&o);
  }
  for (const ValidCellViews& cell : cells) {
    int direct = 0;
    for (int k = 0; k < cell.view_count; ++k) {
      const Eigen::Vector2f& v = cell.views[static_cast<std::size_t>(k)];
      const bool clean = std::none_of(
          decided.begin(), decided.end(),
          [&](const ReflectiveObject* o) { return crosses(v, cell.centroid, *o, options); });
      if (!clean) continue;
      ++direct;
      out->free.push_back({v, cell.centroid, 0.5f * options.cell_m});
    }
    if (direct >= 2) {
      const Eigen::Vector2f centre =
          ((cell.centroid / options.cell_m).array().floor() + 0.5f).matrix() * options.cell_m;
      out->surfaces.push_back(centre);
    }
  }
  return out;
}

std::vector<slam::SightLine> through_sight_lines(std::span<const ValidCellViews> cells,
                                                 const ReflectiveObject& mirror,
                                                 const ShadowEvidenceOptions& options) {
  std::vector<slam::SightLine> out;
  for (const ValidCellViews& cell : cells) {
    for (int k = 0; k < cell.view_count; ++k) {
      const Eigen::Vector2f& v = cell.views[static_cast<std::size_t>(k)];
      if (crosses(v, cell.centroid, mirror, options))
        out.push_back({v, cell.centroid, 0.5f * options.cell_m});
    }
  }
  return out;
}

}  // namespace refmap::pipeline::postfilter
