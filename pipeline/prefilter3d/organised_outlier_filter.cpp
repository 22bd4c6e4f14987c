#include "pipeline/prefilter3d/organised_outlier_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace refmap::pipeline::prefilter3d {

namespace {

// Window bounds: enough for the thesis' 0.1 m at 0.25 deg from 0.5 m on (23 beams) and for the
// lines a 0.1 m disc spans 1 m beside a 10 rpm axis (4 lines); a denser lattice meets the count
// in fewer, a sparser one goes to the tree.
constexpr int kMaxBeamsEachSide = 24;
constexpr int kMaxLinesEachSide = 4;

std::int64_t line_time(const sweep::Sweep& sweep, int line) {
  const std::size_t per_line = static_cast<std::size_t>(sweep.beams) * kMaxEchoesPerBeam;
  const std::size_t begin = static_cast<std::size_t>(line) * per_line;
  const std::size_t middle = begin + per_line / 2;
  // The middle beam's time, else the nearest echo's of the line.
  for (std::size_t d = 0; d <= per_line / 2; ++d) {
    for (const std::size_t s :
         {middle - std::min(d, middle - begin), std::min(middle + d, begin + per_line - 1)}) {
      if (s < sweep.points.size() && sweep.points[s].range > 0.0f) return sweep.points[s].time_ns;
    }
  }
  return (sweep.start_ns + sweep.end_ns) / 2;
}

}  // namespace

void OrganisedOutlierFilter::set_sweep(const sweep::Sweep& sweep,
                                       const sweep::RobotPoseSource& robot) {
  sweep_ = &sweep;
  const double turned = std::abs(sweep.end_angle - sweep.start_angle);
  rule_.line_step_rad = static_cast<float>(sweep.lines >= 2 && turned > 0.0
                                               ? turned / (sweep.lines - 1)
                                               : std::numbers::pi / std::max(sweep.lines, 1));
  const std::optional<slam::Pose2> middle = robot.pose_at((sweep.start_ns + sweep.end_ns) / 2);
  axes_.assign(static_cast<std::size_t>(std::max(sweep.lines, 0)), Axis{});
  for (int line = 0; line < sweep.lines; ++line) {
    std::optional<slam::Pose2> pose = robot.pose_at(line_time(sweep, line));
    if (!pose) pose = middle;
    if (!pose) continue;  // no axis: every echo reads as beside it (the sparsest lattice)
    Axis& axis = axes_[static_cast<std::size_t>(line)];
    axis.direction = {static_cast<float>(std::cos(pose->yaw)),
                      static_cast<float>(std::sin(pose->yaw)), 0.0f};
    // The origin is the optical centre at the sweep's middle; the robot carried it since.
    const Eigen::Vector3f moved =
        middle ? Eigen::Vector3f(static_cast<float>(pose->x - middle->x),
                                 static_cast<float>(pose->y - middle->y), 0.0f)
               : Eigen::Vector3f::Zero();
    axis.point = sweep.origin.cast<float>() + moved;
    axis.known = true;
  }
}

int OrganisedOutlierFilter::window_count(const Cloud& cloud, std::uint32_t slot,
                                         const Eigen::Vector3f& p, float radius,
                                         int lines_each_side, int beams_each_side,
                                         int needed) const {
  const sweep::Sweep& sweep = *sweep_;
  const std::size_t per_line = static_cast<std::size_t>(sweep.beams) * kMaxEchoesPerBeam;
  const int line = static_cast<int>(slot / per_line);
  const int beam = static_cast<int>((slot % per_line) / kMaxEchoesPerBeam);
  const float r2 = radius * radius;
  const int first_beam = std::max(0, beam - beams_each_side);
  const int last_beam = std::min(sweep.beams - 1, beam + beams_each_side);
  int count = 0;
  // The echo's own line first, then the nearer ones: a dense patch settles in one or two.
  for (int step = 0; step <= 2 * lines_each_side; ++step) {
    const int l = line + (step + 1) / 2 * (step % 2 == 1 ? 1 : -1);
    if (l < 0 || l >= sweep.lines) continue;
    const std::size_t base = static_cast<std::size_t>(l) * per_line;
    for (std::size_t s = base + static_cast<std::size_t>(first_beam) * kMaxEchoesPerBeam,
                     end = base + static_cast<std::size_t>(last_beam + 1) * kMaxEchoesPerBeam;
         s < end; ++s) {
      const std::int32_t j = slot_index_[s];
      if (j < 0 || s == slot) continue;
      const Point& q = cloud[static_cast<std::size_t>(j)];
      const float dx = q.x - p.x(), dy = q.y - p.y(), dz = q.z - p.z();
      if (dx * dx + dy * dy + dz * dz <= r2 && ++count >= needed) return count;
    }
  }
  return count;
}

void OrganisedOutlierFilter::filter(const Cloud::Ptr& cloud,
                                    const std::vector<std::uint32_t>& slots, pcl::Indices& kept) {
  const sweep::Sweep& sweep = *sweep_;
  const std::size_t per_line = static_cast<std::size_t>(sweep.beams) * kMaxEchoesPerBeam;
  kept.clear();
  tree_queries_ = 0;
  slot_index_.assign(sweep.points.size(), -1);
  for (std::size_t i = 0; i < slots.size(); ++i)
    slot_index_[slots[i]] = static_cast<std::int32_t>(i);
  bool tree_built = false;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const std::uint32_t slot = slots[i];
    const Point& point = (*cloud)[i];
    const Eigen::Vector3f p(point.x, point.y, point.z);
    const float range = sweep.points[slot].range;
    const Axis& axis = axes_[slot / per_line];
    const float axis_distance = axis.known ? (p - axis.point).cross(axis.direction).norm() : range;
    const OutlierNeed need = rule_.need(range, axis_distance);
    if (need.min_neighbours <= 0) {
      kept.push_back(static_cast<pcl::index_t>(i));
      continue;
    }
    // The window the lattice spans within the radius (at least the neighbouring beams and lines).
    const float a = std::max(range * rule_.beam_step_rad, 1e-6f);
    const float b = std::max(axis_distance * rule_.line_step_rad, 1e-6f);
    const int beams_each_side =
        static_cast<int>(std::min<float>(kMaxBeamsEachSide, std::ceil(need.radius_m / a)));
    const int lines_each_side =
        static_cast<int>(std::min<float>(kMaxLinesEachSide, std::ceil(need.radius_m / b)));
    if (window_count(*cloud, slot, p, need.radius_m, std::max(lines_each_side, 1),
                     std::max(beams_each_side, 1), need.min_neighbours) >= need.min_neighbours) {
      kept.push_back(static_cast<pcl::index_t>(i));
      continue;
    }
    if (!tree_built) {
      tree_->setInputCloud(cloud);
      tree_built = true;
    }
    ++tree_queries_;
    // The echo itself is in the cloud: one more than the neighbours asked for.
    const int found = tree_->radiusSearch(point, need.radius_m, found_, distances_,
                                          static_cast<unsigned int>(need.min_neighbours) + 1u);
    if (found > need.min_neighbours) kept.push_back(static_cast<pcl::index_t>(i));
  }
}

}  // namespace refmap::pipeline::prefilter3d
