#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "pipeline/postfilter3d/direction_cells.hpp"
#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "pipeline/postfilter3d/ray_geometry.hpp"

namespace refmap::pipeline::postfilter3d {

namespace {

struct CellSum {
  double x = 0.0, y = 0.0, z = 0.0;
  std::uint32_t count = 0;
};

// 21 bits per axis: +-26 km at 2.5 cm, beyond any building.
std::int64_t cell_key(int x, int y, int z) {
  constexpr std::int64_t kBias = 1 << 20, kMask = (1 << 21) - 1;
  return ((static_cast<std::int64_t>(x) + kBias) & kMask) << 42 | ((static_cast<std::int64_t>(y) + kBias) & kMask) << 21 |
         ((static_cast<std::int64_t>(z) + kBias) & kMask);
}

}  // namespace

struct SweepHistory3d::Impl {
  PostFilter3dOptions options;
  std::vector<HistorySweep3> sweeps;  // by index
  std::unordered_map<std::int64_t, CellSum> grid;
  std::size_t dropped_sweeps = 0, dropped_cells = 0;

  std::array<int, 3> cell_of(const Eigen::Vector3f& p) const {
    const float s = options.valid_cell_m;
    return {static_cast<int>(std::floor(p.x() / s)), static_cast<int>(std::floor(p.y() / s)),
            static_cast<int>(std::floor(p.z() / s))};
  }
  void add_valid(const Eigen::Vector3f& p) {
    const auto c = cell_of(p);
    const std::int64_t key = cell_key(c[0], c[1], c[2]);
    auto it = grid.find(key);
    if (it == grid.end()) {
      if (grid.size() >= options.max_valid_cells) {
        ++dropped_cells;
        return;
      }
      it = grid.emplace(key, CellSum{}).first;
    }
    it->second.x += p.x();
    it->second.y += p.y();
    it->second.z += p.z();
    ++it->second.count;
  }
};

SweepHistory3d::SweepHistory3d(const PostFilter3dOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
SweepHistory3d::~SweepHistory3d() = default;
SweepHistory3d::SweepHistory3d(SweepHistory3d&&) noexcept = default;
SweepHistory3d& SweepHistory3d::operator=(SweepHistory3d&&) noexcept = default;

bool SweepHistory3d::add(const sweep::Sweep& sweep, const prefilter3d::Prefilter3dResult& result,
                         std::span<const Eigen::Vector3d> line_origins) {
  Impl& m = *impl_;
  const auto at = std::lower_bound(m.sweeps.begin(), m.sweeps.end(), sweep.index,
                                   [](const HistorySweep3& s, std::int64_t i) { return s.index < i; });
  if (at != m.sweeps.end() && at->index == sweep.index) return false;

  HistorySweep3 h;
  h.index = sweep.index;
  h.start_ns = sweep.start_ns;
  h.end_ns = sweep.end_ns;
  h.origin = sweep.origin.cast<float>();
  h.line_origins.assign(static_cast<std::size_t>(std::max(sweep.lines, 0)), h.origin);
  if (line_origins.size() == h.line_origins.size()) {
    for (std::size_t i = 0; i < line_origins.size(); ++i) h.line_origins[i] = line_origins[i].cast<float>();
  }
  h.objects = result.objects;
  h.viewed_bits.assign(DirectionCells::kBytes, 0);

  // Only the sweep's lines: the buffer behind them may hold an earlier sweep's slots.
  const std::size_t slots =
      std::min({sweep.points.size(), result.labels.size(),
                static_cast<std::size_t>(std::max(sweep.lines, 0)) * static_cast<std::size_t>(sweep.beams) *
                    kMaxEchoesPerBeam});
  // Deep: evidence that the beam went through (or was folded by) the object; any depth from
  // -extent_min_depth_m: also the surface around it, where beams ended on it or just behind
  // (they bound the object's extent from outside).
  const auto behind_object = [&](const Eigen::Vector3f& origin, const Eigen::Vector3f& p, float depth) {
    for (const prefilter3d::Object3d& o : result.objects) {
      if (through_grown(o.rect, origin, p, m.options.keep_margin_m, depth)) return true;
    }
    return false;
  };
  const float deep = m.options.extent_min_depth_m;
  for (std::size_t i = 0; i < slots; ++i) {
    const EchoLabel l = result.labels[i];
    const sweep::SweepPoint& s = sweep.points[i];
    const Eigen::Vector3f p(s.x, s.y, s.z);
    if (!(s.range > 0.0f) || !p.allFinite()) continue;
    const Eigen::Vector3f& origin = s.line < h.line_origins.size() ? h.line_origins[s.line] : h.origin;
    if (l == EchoLabel::kInvalid) {
      // A.6.2 runs the Post-Filter without the clean-up filters (activateFilters = false): an
      // echo the Pre-Filter's outlier filter dropped is still evidence of where a beam went.
      // What a mirror shows lies far away and sparse (one wall 9 m down the folded path, lines
      // 2-4 cm apart there), so 30 neighbours in 0.1 m cut its edges off. Kept only behind an
      // object and within the distance filter's range; they are never mapped as such.
      const auto& c = m.options.classify;
      if (s.range < c.range_min_m || s.range > c.range_max_m || !behind_object(origin, p, deep)) continue;
    } else {
      DirectionCells::set(h.viewed_bits, DirectionCells::cell(h.origin, p));
    }
    if (l == EchoLabel::kValid) {
      m.add_valid(p);
      ++h.valid_points;
      if (!behind_object(origin, p, -deep)) continue;
    }
    HistoryPoint3 hp;
    hp.point = p;
    hp.origin = origin;
    hp.range_m = s.range;
    hp.intensity = s.intensity;
    hp.label = l;
    hp.object = i < result.object.size() ? result.object[i] : std::int16_t{-1};
    hp.line = s.line;
    h.points.push_back(hp);
  }
  // An even subsample when a sweep has more surface / affected / kept echoes than the bound.
  const std::size_t limit = static_cast<std::size_t>(m.options.max_object_points_per_sweep);
  if (h.points.size() > limit) {
    const std::size_t stride = (h.points.size() + limit - 1) / limit;
    std::size_t k = 0;
    for (std::size_t i = 0; i < h.points.size(); i += stride) h.points[k++] = h.points[i];
    h.points.resize(k);
  }
  h.points.shrink_to_fit();
  m.sweeps.insert(std::lower_bound(m.sweeps.begin(), m.sweeps.end(), sweep.index,
                                   [](const HistorySweep3& s, std::int64_t i) { return s.index < i; }),
                  std::move(h));
  // Bounded: the oldest sweeps go first (the valid grid keeps what they saw).
  while (m.sweeps.size() > static_cast<std::size_t>(m.options.max_sweeps)) {
    m.sweeps.erase(m.sweeps.begin());
    ++m.dropped_sweeps;
  }
  return true;
}

std::span<const HistorySweep3> SweepHistory3d::sweeps() const { return impl_->sweeps; }
std::size_t SweepHistory3d::size() const { return impl_->sweeps.size(); }
const PostFilter3dOptions& SweepHistory3d::options() const { return impl_->options; }

std::vector<Eigen::Vector3f> SweepHistory3d::valid_centroids() const {
  std::vector<std::pair<std::int64_t, Eigen::Vector3f>> cells;
  cells.reserve(impl_->grid.size());
  for (const auto& [key, sum] : impl_->grid) {
    const double n = sum.count;
    cells.emplace_back(key, Eigen::Vector3f(static_cast<float>(sum.x / n), static_cast<float>(sum.y / n),
                                            static_cast<float>(sum.z / n)));
  }
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Eigen::Vector3f> out;
  out.reserve(cells.size());
  for (const auto& c : cells) out.push_back(c.second);
  return out;
}

bool SweepHistory3d::near_valid(const Eigen::Vector3f& p) const {
  const auto c = impl_->cell_of(p);
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (impl_->grid.count(cell_key(c[0] + dx, c[1] + dy, c[2] + dz))) return true;
  return false;
}

History3dMemory SweepHistory3d::memory() const {
  History3dMemory mem;
  mem.sweeps = impl_->sweeps.size();
  mem.valid_cells = impl_->grid.size();
  mem.dropped_sweeps = impl_->dropped_sweeps;
  mem.dropped_cells = impl_->dropped_cells;
  for (const HistorySweep3& s : impl_->sweeps) {
    mem.points += s.points.size();
    mem.sweep_bytes += sizeof(HistorySweep3) + s.points.capacity() * sizeof(HistoryPoint3) +
                       s.line_origins.capacity() * sizeof(Eigen::Vector3f) +
                       s.objects.capacity() * sizeof(prefilter3d::Object3d) + s.viewed_bits.capacity();
  }
  // Node-based map: the node (key, value, next pointer, cached hash) plus the bucket array.
  mem.grid_bytes = impl_->grid.size() * (sizeof(std::int64_t) + sizeof(CellSum) + 2 * sizeof(void*)) +
                   impl_->grid.bucket_count() * sizeof(void*);
  return mem;
}

std::vector<Eigen::Vector3d> line_origins(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                                          const sweep::RigExtrinsics& rig) {
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(std::max(sweep.lines, 0)), sweep.origin);
  const sweep::RigTransform transform(rig);
  const std::size_t per_line = static_cast<std::size_t>(sweep.beams) * kMaxEchoesPerBeam;
  for (int line = 0; line < sweep.lines; ++line) {
    // The line's middle placed echo gives its time; the rig angle is taken as uniform in time
    // over the sweep (the assembler interpolated the real one per beam; the optical centre moves
    // by the optical offset only, a few cm at most).
    const std::size_t first = static_cast<std::size_t>(line) * per_line;
    std::int64_t t_lo = 0, t_hi = 0;
    bool any = false;
    for (std::size_t i = first; i < first + per_line && i < sweep.points.size(); ++i) {
      if (!(sweep.points[i].range > 0.0f)) continue;
      if (!any) t_lo = sweep.points[i].time_ns;
      t_hi = sweep.points[i].time_ns;
      any = true;
    }
    if (!any) continue;
    const std::int64_t t = t_lo + (t_hi - t_lo) / 2;
    const auto pose = robot.pose_at(t);
    if (!pose) continue;
    const double span_ns = static_cast<double>(sweep.end_ns - sweep.start_ns);
    const double f = span_ns > 0.0 ? static_cast<double>(t - sweep.start_ns) / span_ns : 0.5;
    const double angle = sweep.start_angle + f * (sweep.end_angle - sweep.start_angle);
    out[static_cast<std::size_t>(line)] = transform.optical_centre(*pose, angle);
  }
  return out;
}

}  // namespace refmap::pipeline::postfilter3d
