#include "pipeline/postfilter/shadow_evidence.hpp"

#include <algorithm>

#include "slam/sight_line.hpp"

namespace refmap::pipeline::postfilter {

namespace {

// The sight line from -> to went through the object (slam/sight_line.hpp: its end more than
// epsilon behind the object's line, a point on it being a hit on it, and passing within its
// beam's width of the object).
bool crosses(const slam::SightLine& s, const ReflectiveObject& o,
             const ShadowEvidenceOptions& options) {
  slam::SightCrossingOptions crossing;
  crossing.segment_margin_m = options.segment_margin_m;
  crossing.beam_increment = options.beam_increment;
  crossing.behind_m = options.plane_epsilon_m;
  return slam::sight_line_through(s, o.a, o.b, crossing).has_value();
}

}  // namespace

std::shared_ptr<const slam::DirectEvidence> direct_evidence(
    std::span<const ValidCellViews> cells, std::span<const ReflectiveObject> objects,
    const ShadowEvidenceOptions& options) {
  auto out = std::make_shared<slam::DirectEvidence>();
  out->surface_cell_m = options.cell_m;
  std::vector<const ReflectiveObject*> decided;
  for (const ReflectiveObject& o : objects) {
    if (o.kind == ObjectKind::kMirror) decided.push_back(&o);
  }
  for (const ValidCellViews& cell : cells) {
    int direct = 0;
    for (int k = 0; k < cell.view_count; ++k) {
      const Eigen::Vector2f& v = cell.views[static_cast<std::size_t>(k)];
      const slam::SightLine line{v, cell.centroid, 0.5f * options.cell_m};
      const bool clean =
          std::none_of(decided.begin(), decided.end(),
                       [&](const ReflectiveObject* o) { return crosses(line, *o, options); });
      if (!clean) continue;
      ++direct;
      out->free.push_back(line);
    }
    if (direct >= 2) out->surfaces.push_back(cell.centroid);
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
      const slam::SightLine line{v, cell.centroid, 0.5f * options.cell_m};
      if (crosses(line, mirror, options)) out.push_back(line);
    }
  }
  return out;
}

}  // namespace refmap::pipeline::postfilter
