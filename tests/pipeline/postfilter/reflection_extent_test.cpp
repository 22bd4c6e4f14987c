// Where a mirror ends (reflection_extent.hpp): the sight-line test worked by hand, and a real wall
// seen just past a mirror's end, whose phantom the Pre-Filter missed, against a real reflection
// past the fitted end.
#include "pipeline/postfilter/reflection_extent.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "pipeline/postfilter/scan_history.hpp"
#include "tests/pipeline/postfilter/segment_through.hpp"

namespace refmap::pipeline::postfilter {
namespace {

using testing::segment;

// The fitted mirror: x = 4, y 1..2; it may move out by 0.15 m (corner_gap_m).
const LineSegment kMirror = segment({4.0f, 1.0f}, {4.0f, 2.0f});
constexpr float kMaxExtension = 0.15f;

TEST(ReflectionExtent, SightLinesThatMissASegmentWorkedByHand) {
  // From (1, 1.5): to (6, 1.5) crosses x = 4 at y 1.5; to (6, 2.5) at y = 1.5 + 3/5 = 2.1.
  EXPECT_FALSE(misses({1.0f, 1.5f}, {6.0f, 1.5f}, kMirror));
  EXPECT_TRUE(misses({1.0f, 1.5f}, {6.0f, 2.5f}, kMirror));
  EXPECT_FALSE(misses({1.0f, 1.5f}, {6.0f, 2.5f}, stretched(kMirror, kMaxExtension)));
  // Ending before the line, starting behind it, or parallel to it: no crossing.
  EXPECT_TRUE(misses({1.0f, 1.5f}, {3.9f, 1.5f}, kMirror));
  EXPECT_TRUE(misses({5.0f, 1.5f}, {6.0f, 1.5f}, kMirror));
  EXPECT_TRUE(misses({3.0f, 0.0f}, {3.0f, 3.0f}, kMirror));
}

TEST(ReflectionExtent, ASurfaceNeedsTwoSightLinesPastTheMirror) {
  ValidCellViews cell;
  cell.centroid = {6.0f, 2.5f};
  cell.views[0] = {1.0f, 1.5f};  // through the stretched mirror
  cell.views[1] = {5.0f, 4.0f};  // past it
  cell.view_count = 2;
  const LineSegment reach = stretched(kMirror, kMaxExtension);
  EXPECT_FALSE(seen_directly_past(cell, reach));
  cell.views[2] = {7.0f, 4.0f};
  cell.view_count = 3;
  EXPECT_TRUE(seen_directly_past(cell, reach));
}

// A scan from `viewpoint` (yaw 0) with valid points at `world`.
std::unique_ptr<MaskedScan> valid_scan(std::uint64_t sequence, Eigen::Vector2f viewpoint,
                                       const std::vector<Eigen::Vector2f>& world) {
  auto scan = std::make_unique<MaskedScan>();
  scan->sequence = sequence;
  scan->host_time_ns = static_cast<std::int64_t>(sequence) * 25'000'000;
  std::uint16_t beam = 0;
  for (const Eigen::Vector2f& p : world) {
    const Eigen::Vector2f local = p - viewpoint;
    scan->points[static_cast<std::size_t>(scan->point_count++)] =
        ScanPoint{local.x(), local.y(), 1000.0f, beam++, 0, EchoLabel::kValid};
  }
  return scan;
}

// Five scans from x = 1 (y 1.3..1.7), each with a point behind x = 4 whose beam crossed the
// line at y = 2.1, past the fitted end: `behind_at(pose)` says where.
template <typename BehindAt>
std::vector<BehindPoint> edge_points(BehindAt behind_at) {
  std::vector<BehindPoint> out;
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector2f o(1.0f, 1.3f + 0.1f * static_cast<float>(k));
    const Eigen::Vector2f p = behind_at(o);
    out.push_back({p, 500.0f, slam::Pose2{o.x(), o.y(), 0.0}, static_cast<std::uint64_t>(k), 0});
  }
  return out;
}

float extended_end(const std::vector<BehindPoint>& behind,
                   const std::vector<Eigen::Vector2f>& valid) {
  slam::ModelIndex index(0.3f);
  index.build(valid);
  const LineSegment out =
      extend_by_reflections(kMirror, behind, index, slam::Pose2{}, {0.05f, 3, kMaxExtension});
  return out.last.y();
}

TEST(ReflectionExtent, ARealWallSeenPastTheEndDoesNotStretchTheMirror) {
  // A wall at x = 6 seen past the mirror's end: the beam from (1, y0) to (6, y) crosses x = 4 at
  // y0 + 0.6 (y - y0) = 2.1. Its phantom (the image across x = 4, at x = 2) is among the valid
  // points, as when the Pre-Filter missed a reflection: the image test alone is satisfied.
  const auto wall_point = [](const Eigen::Vector2f& o) {
    return Eigen::Vector2f(6.0f, o.y() + (2.1f - o.y()) / 0.6f);
  };
  std::vector<BehindPoint> behind = edge_points(wall_point);
  std::vector<Eigen::Vector2f> valid;
  for (const BehindPoint& p : behind) valid.emplace_back(8.0f - p.world.x(), p.world.y());
  EXPECT_NEAR(extended_end(behind, valid), 2.1f, 0.01f);  // the circular test stretches it

  // The wall seen directly from two poses on its side of the mirror: it is no reflection.
  ScanHistory history;
  std::vector<Eigen::Vector2f> wall;
  for (const BehindPoint& p : behind) wall.push_back(p.world);
  history.add(*valid_scan(100, {5.0f, 4.0f}, wall), slam::Pose2{5.0, 4.0, 0.0});
  history.add(*valid_scan(101, {7.0f, 4.0f}, wall), slam::Pose2{7.0, 4.0, 0.0});
  std::vector<BehindPoint> kept = behind;
  drop_seen_directly(kept, history, stretched(kMirror, kMaxExtension));
  EXPECT_TRUE(kept.empty());
  EXPECT_FLOAT_EQ(extended_end(kept, valid), 2.0f);

  // Seen from one pose past the mirror only, or only through it: kept as evidence.
  ScanHistory one_view;
  one_view.add(*valid_scan(100, {5.0f, 4.0f}, wall), slam::Pose2{5.0, 4.0, 0.0});
  one_view.add(*valid_scan(102, {1.0f, 1.0f}, wall), slam::Pose2{1.0, 1.0, 0.0});
  kept = behind;
  drop_seen_directly(kept, one_view, stretched(kMirror, kMaxExtension));
  EXPECT_EQ(kept.size(), behind.size());
}

TEST(ReflectionExtent, AReflectionPastTheFittedEndStillStretchesIt) {
  // The mirror really goes on to y = 2.1 (no echo there): phantoms of a real wall at x = 1.5
  // (images at x = 6.5), whose beams crossed x = 4 at y = 2.1, seen by nothing else directly.
  const auto phantom = [](const Eigen::Vector2f& o) {
    return Eigen::Vector2f(6.5f, o.y() + (2.1f - o.y()) * 5.5f / 3.0f);
  };
  const std::vector<BehindPoint> behind = edge_points(phantom);
  std::vector<Eigen::Vector2f> valid;  // the real wall the reflections showed
  for (const BehindPoint& p : behind) valid.emplace_back(8.0f - p.world.x(), p.world.y());
  ScanHistory history;  // the phantoms are valid points of the scans that saw them
  for (std::size_t k = 0; k < behind.size(); ++k) {
    const Eigen::Vector2f o = behind[k].scan_pose.translation().cast<float>();
    history.add(*valid_scan(k, o, {behind[k].world}), behind[k].scan_pose);
  }
  std::vector<BehindPoint> kept = behind;
  drop_seen_directly(kept, history, stretched(kMirror, kMaxExtension));
  EXPECT_EQ(kept.size(), behind.size());
  EXPECT_NEAR(extended_end(kept, valid), 2.1f, 0.01f);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
