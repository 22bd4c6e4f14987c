#include "pipeline/postfilter3d/known_mirrors3d.hpp"

#include <algorithm>

#include "pipeline/postfilter3d/ray_geometry.hpp"

namespace refmap::pipeline::postfilter3d {

KnownMirrors3d KnownMirrors3d::of(std::span<const Classified3d> objects,
                                  const PostFilter3dOptions& options) {
  KnownMirrors3d known;
  known.behind_m = options.classify.vision_cone_threshold_m;
  for (const Classified3d& o : objects) {
    if (o.kind == ObjectKind::kMirror) known.mirrors.push_back(o.rect);
  }
  return known;
}

std::size_t mark_through_known_mirrors(const sweep::Sweep& sweep,
                                       std::span<const Eigen::Vector3d> line_origins,
                                       const KnownMirrors3d& known, std::span<EchoLabel> labels) {
  if (known.empty()) return 0;
  const std::size_t slots =
      std::min({sweep.points.size(), labels.size(),
                static_cast<std::size_t>(std::max(sweep.lines, 0)) *
                    static_cast<std::size_t>(sweep.beams) * kMaxEchoesPerBeam});
  std::size_t marked = 0;
  for (std::size_t i = 0; i < slots; ++i) {
    if (labels[i] != EchoLabel::kValid) continue;
    const sweep::SweepPoint& s = sweep.points[i];
    const Eigen::Vector3f p(s.x, s.y, s.z);
    if (!(s.range > 0.0f) || !p.allFinite()) continue;
    const Eigen::Vector3f origin =
        (s.line < line_origins.size() ? line_origins[s.line] : sweep.origin).cast<float>();
    const bool reflected = std::any_of(
        known.mirrors.begin(), known.mirrors.end(), [&](const prefilter3d::PlaneRect& m) {
          return through_grown(m, origin, p, /*margin=*/0.0f, known.behind_m);
        });
    if (reflected) {
      labels[i] = EchoLabel::kAffected;
      ++marked;
    }
  }
  return marked;
}

}  // namespace refmap::pipeline::postfilter3d
